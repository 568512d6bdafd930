//! Kinematics of the emulated robot: straight lines, turns in place, the speed lag, top speed,
//! odometry against the true pose with and without slip, its origin, and the watchdog.

use std::f64::consts::{PI, TAU};
use std::time::Duration;

use fake_3pi::{
    DeviceEvent, Edition, Fake3pi, Fake3piConfig, OdometryOrigin, ReportMode, TruePose,
    WheelCommand,
};

const R: f64 = 0.016;
const L: f64 = 0.0395;

fn ms(ms: u64) -> Duration {
    Duration::from_millis(ms)
}

fn command(robot: &mut Fake3pi, at: Duration, left_rpm: f32, right_rpm: f32) {
    let frame = WheelCommand {
        left_rpm,
        right_rpm,
    }
    .encode();
    robot.receive(at, &frame);
}

/// The 32U4's odometry at `at`: the report it sends in reply to a repeated command.
fn odometry_at(
    robot: &mut Fake3pi,
    at: Duration,
    left_rpm: f32,
    right_rpm: f32,
) -> (f64, f64, f64) {
    command(robot, at, left_rpm, right_rpm);
    let report = robot
        .drain_events()
        .into_iter()
        .rev()
        .find_map(|e| match e {
            DeviceEvent::Report { report, .. } => Some(report),
            _ => None,
        })
        .expect("a report in reply to the command");
    (report.x_mm / 1000.0, report.y_mm / 1000.0, report.theta)
}

fn instant() -> Fake3piConfig {
    Fake3piConfig {
        time_constant_ms: 0.0,
        ..Fake3piConfig::ideal()
    }
}

/// One encoder count of ground travel, Standard edition.
fn count_m() -> f64 {
    TAU * R / Edition::Standard.counts_per_wheel_rev()
}

#[test]
fn encoder_resolution_per_edition() {
    assert!((Edition::Standard.counts_per_wheel_rev() - 358.32).abs() < 1e-9);
    assert!((Edition::Turtle.counts_per_wheel_rev() - 909.72).abs() < 1e-9);
    assert!((Edition::Hyper.counts_per_wheel_rev() - 183.0).abs() < 1e-9);
}

#[test]
fn equal_speeds_drive_a_straight_line() {
    let mut robot = Fake3pi::new(instant(), TruePose::default(), 1);
    command(&mut robot, ms(0), 500.0, 500.0);
    let (ox, oy, otheta) = odometry_at(&mut robot, ms(1000), 500.0, 500.0);
    let expected = R * 500.0 * TAU / 60.0 * 1.0;
    let truth = robot.true_pose();
    assert!((truth.x - expected).abs() < 1e-9, "{truth:?} vs {expected}");
    assert!(truth.y.abs() < 1e-12 && truth.theta.abs() < 1e-12);
    // Odometry: within one count, plus the report's 0.1 mm rounding.
    assert!(
        (ox - expected).abs() <= count_m() + 5e-5,
        "{ox} vs {expected}"
    );
    assert!(oy.abs() < 1e-9 && otheta.abs() < 1e-9);
}

#[test]
fn opposite_speeds_turn_in_place_at_the_analytic_rate() {
    let mut robot = Fake3pi::new(instant(), TruePose::default(), 1);
    command(&mut robot, ms(0), -500.0, 500.0);
    let (_, _, otheta) = odometry_at(&mut robot, ms(100), -500.0, 500.0);
    let rate = R * (2.0 * 500.0 * TAU / 60.0) / (2.0 * L);
    let truth = robot.true_pose();
    assert!((truth.theta - rate * 0.1).abs() < 1e-9, "{truth:?}");
    assert!(truth.x.abs() < 1e-12 && truth.y.abs() < 1e-12);
    // Heading from counts: within one count per wheel.
    assert!(
        (otheta - rate * 0.1).abs() <= count_m() / L + 5e-5,
        "{otheta}"
    );
}

#[test]
fn first_order_lag_with_the_documented_time_constant() {
    let config = Fake3piConfig::ideal();
    assert_eq!(config.time_constant_ms, 50.0);
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    command(&mut robot, ms(0), 500.0, 500.0);
    robot.advance(ms(50));
    let target = 500.0;
    let speed = robot.wheel_speeds_rpm()[0];
    assert!(
        (speed - target * (1.0 - (-1.0f64).exp())).abs() < 1e-6,
        "{speed}"
    );
    robot.advance(ms(1000));
    let v = R * 500.0 * TAU / 60.0;
    let expected = v * (1.0 - 0.05 * (1.0 - (-20.0f64).exp()));
    assert!(
        (robot.true_pose().x - expected).abs() < 1e-9,
        "{:?}",
        robot.true_pose()
    );
}

#[test]
fn clamp_and_top_speed() {
    let mut standard = Fake3pi::new(instant(), TruePose::default(), 1);
    command(&mut standard, ms(0), 2000.0, -2000.0);
    standard.advance(ms(10));
    assert_eq!(standard.wheel_speeds_rpm(), [850.0, -850.0]);

    let turtle = Fake3piConfig {
        edition: Edition::Turtle,
        ..instant()
    };
    let mut turtle = Fake3pi::new(turtle, TruePose::default(), 1);
    command(&mut turtle, ms(0), 850.0, 850.0);
    turtle.advance(ms(10));
    let top_rpm = 0.4 / R * 60.0 / TAU;
    assert!((turtle.wheel_speeds_rpm()[0] - top_rpm).abs() < 1e-9);
}

#[test]
fn start_pose_is_the_world_frame_origin_of_the_truth_only() {
    let start = TruePose {
        x: 1.0,
        y: -0.5,
        theta: PI / 2.0,
    };
    let mut robot = Fake3pi::new(instant(), start, 1);
    command(&mut robot, ms(0), 500.0, 500.0);
    let (ox, oy, _) = odometry_at(&mut robot, ms(1000), 500.0, 500.0);
    let d = R * 500.0 * TAU / 60.0;
    let truth = robot.true_pose();
    assert!((truth.x - 1.0).abs() < 1e-9 && (truth.y - (-0.5 + d)).abs() < 1e-9);
    // The 32U4 starts at 0, 0, 0 wherever it stands.
    assert!((ox - d).abs() <= count_m() + 5e-5 && oy.abs() < 1e-9);
}

/// Drives a curvy path; returns |odometry − truth| at the end (position, m).
fn curvy_run(config: Fake3piConfig, seed: u64, seconds: u64) -> f64 {
    let mut robot = Fake3pi::new(config, TruePose::default(), seed);
    let mut odometry = (0.0, 0.0, 0.0);
    for step in 0..seconds * 10 {
        let phase = step as f64 / 10.0;
        let left = (400.0 + 200.0 * phase.sin()) as f32;
        let right = (400.0 - 200.0 * phase.sin()) as f32;
        odometry = odometry_at(&mut robot, ms(step * 100), left, right);
    }
    let truth = robot.true_pose();
    (odometry.0 - truth.x).hypot(odometry.1 - truth.y)
}

#[test]
fn without_slip_odometry_matches_the_truth_to_quantisation() {
    let error = curvy_run(Fake3piConfig::ideal(), 7, 10);
    // 10 s of driving, ~6.7 m: the quantisation error of a count or two in heading
    // compounds only a little.
    assert!(error < 0.005, "odometry off by {error} m without slip");
}

#[test]
fn with_slip_odometry_error_grows_with_distance() {
    let slippery = Fake3piConfig {
        slip_sigma: 0.005,
        ..Fake3piConfig::ideal()
    };
    let rms = |seconds| {
        let total: f64 = (0..16)
            .map(|seed| curvy_run(slippery.clone(), seed, seconds).powi(2))
            .sum();
        (total / 16.0).sqrt()
    };
    let (short, long) = (rms(2), rms(8));
    assert!(short > 0.001, "slip should show after 1.3 m: {short}");
    assert!(
        long > 1.5 * short,
        "error should grow: {short} m → {long} m"
    );
}

#[test]
fn scale_error_makes_odometry_drift() {
    let scaled = Fake3piConfig {
        wheel_scale_error: [0.01, 0.01],
        ..instant()
    };
    let mut robot = Fake3pi::new(scaled, TruePose::default(), 1);
    command(&mut robot, ms(0), 500.0, 500.0);
    let (ox, _, _) = odometry_at(&mut robot, ms(1000), 500.0, 500.0);
    let truth = robot.true_pose();
    assert!((truth.x / ox - 1.01).abs() < 0.001, "{} vs {ox}", truth.x);
}

#[test]
fn watchdog_stops_the_wheels_when_on() {
    let config = Fake3piConfig {
        watchdog_ms: Some(300),
        report: ReportMode::Off,
        ..instant()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    command(&mut robot, ms(0), 500.0, 500.0);
    assert_eq!(robot.next_deadline(), Some(ms(300)));
    robot.advance(ms(1000));
    let d = R * 500.0 * TAU / 60.0 * 0.3;
    assert!((robot.true_pose().x - d).abs() < 1e-9);
    assert_eq!(robot.counters().watchdog_stops, 1);
    assert!(robot
        .drain_events()
        .contains(&DeviceEvent::WatchdogStop { at: ms(300) }));

    // Off by default: the wheels keep turning.
    let mut field = Fake3pi::new(instant(), TruePose::default(), 1);
    command(&mut field, ms(0), 500.0, 500.0);
    field.advance(ms(1000));
    assert!((field.true_pose().x - d / 0.3).abs() < 1e-9);
}

#[test]
fn same_seed_same_truth_however_often_advanced() {
    let run = |chunk_ms: u64| {
        let mut robot = Fake3pi::new(Fake3piConfig::default(), TruePose::default(), 42);
        command(&mut robot, ms(0), 600.0, 300.0);
        let mut t = 0;
        while t < 2000 {
            t = (t + chunk_ms).min(2000);
            robot.advance(ms(t));
        }
        robot.true_pose()
    };
    assert_eq!(run(1), run(100));
    assert_eq!(run(7), run(1000));
}

/// `odometry_origin`: from power-on the reports start at 0, 0, 0 wherever the robot stands; with
/// `start_pose` they start at the true start pose, and driving moves both alike.
#[test]
fn odometry_starts_at_power_on_or_at_the_start_pose() {
    let start = TruePose {
        x: -0.8,
        y: 1.75,
        theta: PI / 2.0,
    };
    let straight = |origin| {
        let config = Fake3piConfig {
            odometry_origin: origin,
            ..instant()
        };
        let mut robot = Fake3pi::new(config, start, 1);
        let first = odometry_at(&mut robot, ms(0), 0.0, 0.0);
        let rpm = 100.0;
        let _ = odometry_at(&mut robot, ms(100), rpm, rpm);
        let after = odometry_at(&mut robot, ms(1100), 0.0, 0.0);
        (first, after)
    };
    let ((x0, y0, t0), (x1, y1, t1)) = straight(OdometryOrigin::PowerOn);
    assert_eq!((x0, y0, t0), (0.0, 0.0, 0.0));
    let travelled = 100.0 / 60.0 * TAU * R; // 1 s at 100 rpm
    assert!((x1 - travelled).abs() < 2.0 * count_m() && y1.abs() < 1e-3 && t1.abs() < 1e-3);

    let ((x0, y0, t0), (x1, y1, t1)) = straight(OdometryOrigin::StartPose);
    assert!((x0 - start.x).abs() < 1e-3 && (y0 - start.y).abs() < 1e-3);
    assert!((t0 - start.theta).abs() < 1e-4);
    // heading π/2: the robot drives along +y from the start pose
    assert!((x1 - start.x).abs() < 1e-3, "{x1}");
    assert!((y1 - start.y - travelled).abs() < 2.0 * count_m(), "{y1}");
    assert!((t1 - start.theta).abs() < 1e-3);
}

#[test]
fn a_displaced_robot_moves_but_its_odometry_counts_only_the_wheels() {
    let mut robot = Fake3pi::new(instant(), TruePose::default(), 1);
    // driving straight at 100 rpm for 1 s, pushed back 2 cm half-way (a contact)
    command(&mut robot, ms(0), 100.0, 100.0);
    robot.advance(ms(500));
    robot.displace(-0.02, 0.01);
    let (odo_x, _, _) = odometry_at(&mut robot, ms(1000), 100.0, 100.0);
    let truth = robot.true_pose();
    let rolled = 100.0 / 60.0 * TAU * R;
    assert!((truth.x - (rolled - 0.02)).abs() < 1e-6, "{truth:?}");
    assert!((truth.y - 0.01).abs() < 1e-12, "{truth:?}");
    assert_eq!(truth.theta, 0.0);
    assert!(
        (odo_x - rolled).abs() < 2.0 * count_m(),
        "{odo_x} against {rolled}"
    );
}
