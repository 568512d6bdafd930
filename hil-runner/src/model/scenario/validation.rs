//! Validation: the ranges scenario values must lie in ([`limits`]) and the
//! checks of every section against them ([`check`], and [`check_route`] for
//! a loaded route's points).

use fake_robotat::MocapConfig;
use robotat_firmware::control::{Geometry, PidGains};
use robotat_firmware::FirmwareConfig;

use super::{Control, ScenarioFile};

/// The ranges scenario values must lie in (hil-runner/README.md, "Value
/// ranges"). They are generous: they keep out what cannot be meant (a run of
/// 10³⁰⁰ s, a speed of 10⁻³⁰⁰ m/s, a robot a kilometre off the platform),
/// not what is merely unusual.
pub mod limits {
    /// Longest run, s (a day).
    pub const DURATION_S: f64 = 86_400.0;
    /// Coordinates (robot start, route points, goals, dead zones) lie in
    /// |x| ≤ 3.9 m, |y| ≤ 4.4 m: the 3.8 × 4.8 m platform with 2 m around it.
    pub const BOX_HALF_X: f64 = 3.9;
    pub const BOX_HALF_Y: f64 = 4.4;
    /// Angles (headings, offsets), |rad|.
    pub const ANGLE_RAD: f64 = 4.0 * std::f64::consts::PI;
    /// Every delay, period, latency and timeout, ms (a minute).
    pub const TIME_MS: f64 = 60_000.0;
    /// Wheel speeds and clamps, rpm.
    pub const RPM: f64 = 10_000.0;
    /// Robot dimensions (wheel radius, half separation), m.
    pub const ROBOT_SIZE_M: f64 = 1.0;
    /// Assertion limits and completion radius, m.
    pub const DISTANCE_M: f64 = 100.0;
    /// An access point's DTIM period, beacons (APs offer 1–255; 1–10 are in use).
    pub const DTIM_PERIOD: u32 = 255;
    /// The tilt fault's lean from the vertical, degrees (upside down at most).
    pub const TILT_DEG: f64 = 180.0;

    /// The documented range of one key (a row of the README's ranges table): its bounds,
    /// whether the lower one is included (the upper one always is), and its unit as the
    /// refusal states it (` m/s`).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ValueRange {
        pub key: &'static str,
        pub lo: f64,
        pub lo_in: bool,
        pub hi: f64,
        pub unit: &'static str,
    }

    impl ValueRange {
        /// Whether `v` is finite and inside.
        pub fn holds(&self, v: f64) -> bool {
            let above = if self.lo_in {
                v >= self.lo
            } else {
                v > self.lo
            };
            v.is_finite() && above && v <= self.hi
        }

        /// The range as the refusal and the README write it: `[0.01, 2]`, `(0, 86400]`.
        pub fn stated(&self) -> String {
            let open = if self.lo_in { '[' } else { '(' };
            format!("{open}{}, {}]", self.lo, self.hi)
        }
    }

    /// `duration`, s: (0, a day].
    pub const DURATION: ValueRange = ValueRange {
        key: "duration",
        lo: 0.0,
        lo_in: false,
        hi: DURATION_S,
        unit: " s",
    };
    /// `speed` (and `feed_speed`), m/s: the 3pi+'s top speed is about 1.5 m/s.
    pub const SPEED: ValueRange = ValueRange {
        key: "speed",
        lo: 0.01,
        lo_in: true,
        hi: 2.0,
        unit: " m/s",
    };
    /// `mocap.frame_rate_hz` (PrimeX 41: 250 at most).
    pub const FRAME_RATE_HZ: ValueRange = ValueRange {
        key: "mocap.frame_rate_hz",
        lo: 0.0,
        lo_in: false,
        hi: 250.0,
        unit: " Hz",
    };
    /// `firmware.stale_pose_stop_m` (0: no safety stop).
    pub const STALE_POSE_STOP_M: ValueRange = ValueRange {
        key: "firmware.stale_pose_stop_m",
        lo: 0.0,
        lo_in: true,
        hi: 10.0,
        unit: " m",
    };
    /// `bench.wait_s`: at most an hour.
    pub const BENCH_WAIT_S: ValueRange = ValueRange {
        key: "bench.wait_s",
        lo: 0.0,
        lo_in: false,
        hi: 3600.0,
        unit: " s",
    };
    /// `network.beacon_interval_ms` (802.11 allows 1–65535 TU; APs offer 20–1000 TU).
    pub const BEACON_INTERVAL_MS: ValueRange = ValueRange {
        key: "network.beacon_interval_ms",
        lo: 10.0,
        lo_in: true,
        hi: 2000.0,
        unit: " ms",
    };
    /// `bench.console_baud`, the bench's USB console (a whole number).
    pub const CONSOLE_BAUD: ValueRange = ValueRange {
        key: "bench.console_baud",
        lo: 300.0,
        lo_in: true,
        hi: 4_000_000.0,
        unit: "",
    };

    /// The README's ranges table's rows of one key, as the checks use them: the README
    /// and the tests read this table (`tests/bad_scenarios.rs`).
    pub const RANGES: &[ValueRange] = &[
        DURATION,
        SPEED,
        FRAME_RATE_HZ,
        STALE_POSE_STOP_M,
        BENCH_WAIT_S,
        BEACON_INTERVAL_MS,
        CONSOLE_BAUD,
    ];
}

/// A value outside its range: the dotted key (`mocap.frame_rate_hz`,
/// `faults.robotat.stalls[0]`) and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub key: String,
    pub message: String,
}

/// A number as a reader would write it: `1e300`, not 301 digits.
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Collects [`Problem`]s.
#[derive(Default)]
struct Checker {
    problems: Vec<Problem>,
}

impl Checker {
    fn fail(&mut self, key: &str, message: String) {
        self.problems.push(Problem {
            key: key.to_string(),
            message,
        });
    }

    /// `lo ≤ v ≤ hi`, finite.
    fn within(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && (lo..=hi).contains(&v)) {
            self.fail(
                key,
                format!("{key} = {}: must be in [{lo}, {hi}]{unit}", num(v)),
            );
        }
    }

    /// `0 < v ≤ hi`, finite.
    fn positive(&mut self, key: &str, v: f64, hi: f64, unit: &str) {
        if !(v.is_finite() && v > 0.0 && v <= hi) {
            self.fail(
                key,
                format!("{key} = {}: must be in (0, {hi}]{unit}", num(v)),
            );
        }
    }

    /// `v` in the documented `range`, refused under `key` (the range's own key, or one that
    /// shares it: `feed_speed`), `shown` as the reader wrote it.
    fn range(&mut self, key: &str, range: &limits::ValueRange, v: f64, shown: String) {
        if !range.holds(v) {
            self.fail(
                key,
                format!(
                    "{key} = {shown}: must be in {}{}",
                    range.stated(),
                    range.unit
                ),
            );
        }
    }

    /// `v` in the documented `range` under its own key.
    fn in_range(&mut self, range: &limits::ValueRange, v: f64) {
        self.range(range.key, range, v, num(v));
    }

    fn probability(&mut self, key: &str, v: f64) {
        self.within(key, v, 0.0, 1.0, " (a probability)");
    }

    fn angle(&mut self, key: &str, v: f64) {
        let a = limits::ANGLE_RAD;
        if !(v.is_finite() && v.abs() <= a) {
            self.fail(
                key,
                format!("{key} = {}: must be finite, |θ| ≤ {a:.2} rad", num(v)),
            );
        }
    }

    fn millis(&mut self, key: &str, v: f64) {
        self.within(key, v, 0.0, limits::TIME_MS, " ms");
    }

    /// A period or timeout in whole ms: at least 1.
    fn period(&mut self, key: &str, v: u64) {
        if !(1..=limits::TIME_MS as u64).contains(&v) {
            self.fail(
                key,
                format!("{key} = {v}: must be in [1, {}] ms", limits::TIME_MS),
            );
        }
    }

    fn point(&mut self, key: &str, x: f64, y: f64) {
        if !within_box(x, y) {
            self.fail(
                key,
                format!("{key} = ({}, {}): {}", num(x), num(y), outside_box()),
            );
        }
    }

    fn agent(&mut self, key: &str, id: u32) {
        if id == 0 {
            self.fail(key, format!("{key} = 0: rigid-body ids are positive"));
        }
    }
}

/// Inside the generous box around the platform ([`limits::BOX_HALF_X`]).
pub fn within_box(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite() && x.abs() <= limits::BOX_HALF_X && y.abs() <= limits::BOX_HALF_Y
}

fn outside_box() -> String {
    format!(
        "outside |x| ≤ {}, |y| ≤ {} m (the 3.8 × 4.8 m platform with 2 m around it)",
        limits::BOX_HALF_X,
        limits::BOX_HALF_Y
    )
}

/// Checks every value of a scenario against its documented range; the
/// route's points are checked once the route is loaded ([`check_route`]).
pub fn check(f: &ScenarioFile) -> Vec<Problem> {
    let mut c = Checker::default();
    c.in_range(&limits::DURATION, f.duration);
    c.in_range(&limits::SPEED, f.speed);
    if let Some(feed) = f.feed_speed {
        c.range("feed_speed", &limits::SPEED, feed, num(feed));
    }
    if let Some(s) = f.robot.start {
        c.point("robot.start", s.x, s.y);
        if let Some(theta) = s.theta {
            c.angle("robot.start.theta", theta);
        }
    }
    check_robot(&mut c, &f.robot.model, &f.faults.serial);
    check_firmware(&mut c, &f.firmware);
    check_mocap(&mut c, &f.mocap.model);
    let r = &f.faults.robotat;
    c.millis("faults.robotat.latency_ms", r.latency_ms);
    c.millis("faults.robotat.jitter_ms", r.jitter_ms);
    c.probability("faults.robotat.drop_probability", r.drop_probability);
    c.probability("faults.robotat.reset_probability", r.reset_probability);
    c.probability("faults.robotat.tilt_probability", r.tilt_probability);
    c.positive("faults.robotat.tilt_deg", r.tilt_deg, limits::TILT_DEG, "°");
    for (i, s) in r.stalls.iter().enumerate() {
        let key = format!("faults.robotat.stalls[{i}]");
        let ok = s.start_s.is_finite()
            && s.end_s.is_finite()
            && 0.0 <= s.start_s
            && s.start_s < s.end_s
            && s.end_s <= limits::DURATION_S;
        if !ok {
            c.fail(
                &key,
                format!(
                    "{key} = [{}, {}): needs 0 ≤ start_s < end_s ≤ {} s",
                    num(s.start_s),
                    num(s.end_s),
                    limits::DURATION_S
                ),
            );
        }
    }
    check_network(&mut c, f);
    let rm = &f.remote;
    c.agent("remote.agent", rm.agent);
    c.angle("remote.marker_offset_rad", rm.marker_offset_rad);
    c.period("remote.loop_ms", rm.loop_ms);
    c.millis("remote.pose_read_ms", rm.pose_read_ms as f64);
    c.millis("remote.command_latency_ms", rm.command_latency_ms as f64);
    if f.control == Control::Remote && rm.pose_read_ms > rm.loop_ms {
        c.fail(
            "remote.pose_read_ms",
            format!(
                "remote.pose_read_ms = {} ms: must be at most remote.loop_ms = {} ms (each \
                 request puts the read off by pose_read_ms, so a shorter loop never reads a \
                 reply and never commands the robot)",
                rm.pose_read_ms, rm.loop_ms
            ),
        );
    }
    check_pid(&mut c, "remote.pid", &rm.pid);
    check_geometry(&mut c, "remote.geometry", &rm.geometry);
    c.positive("remote.clamp_rpm", rm.clamp_rpm, limits::RPM, " rpm");
    c.in_range(&limits::BENCH_WAIT_S, f.bench.wait_s);
    let baud = f.bench.console_baud;
    c.range(
        limits::CONSOLE_BAUD.key,
        &limits::CONSOLE_BAUD,
        baud as f64,
        baud.to_string(),
    );
    for (key, message) in crate::model::console::problems(&f.expect, &f.fail_on, limits::DURATION_S)
    {
        c.fail(&key, message);
    }
    c.positive("lost_after_s", f.lost_after_s, limits::DURATION_S, " s");
    c.positive(
        "lost_distance_m",
        f.lost_distance_m,
        limits::DISTANCE_M,
        " m",
    );
    c.positive("stall_after_s", f.stall_after_s, limits::DURATION_S, " s");
    let a = &f.assertions;
    for (key, v) in [
        ("assertions.max_cross_track_m", a.max_cross_track_m),
        ("assertions.mean_cross_track_m", a.mean_cross_track_m),
        (
            "assertions.min_mean_cross_track_m",
            a.min_mean_cross_track_m,
        ),
    ] {
        if let Some(v) = v {
            c.within(key, v, 0.0, limits::DISTANCE_M, " m");
        }
    }
    c.positive(
        "assertions.completion_radius_m",
        a.completion_radius_m,
        limits::DISTANCE_M,
        " m",
    );
    let w = &f.world;
    c.positive(
        "world.robot_diameter_m",
        w.robot_diameter_m,
        limits::ROBOT_SIZE_M,
        " m",
    );
    c.within(
        "world.near_miss_m",
        w.near_miss_m,
        0.0,
        limits::ROBOT_SIZE_M,
        " m",
    );
    c.problems.extend(super::fleet::check_robots(f));
    c.problems
}

/// `[network]`: beacon timing within what access points offer; the profile only where it
/// applies (the onboard firmware's links).
fn check_network(c: &mut Checker, f: &ScenarioFile) {
    let n = &f.network;
    c.in_range(&limits::BEACON_INTERVAL_MS, n.beacon_interval_ms);
    if !(1..=limits::DTIM_PERIOD).contains(&n.dtim_period) {
        c.fail(
            "network.dtim_period",
            format!(
                "network.dtim_period = {}: must be in [1, {}] beacons",
                n.dtim_period,
                limits::DTIM_PERIOD
            ),
        );
    }
    c.millis("network.awake_after_packet_ms", n.awake_after_packet_ms);
    let modelled = n
        .profile
        .is_some_and(|p| p != crate::model::link::Profile::Ideal);
    if f.control == Control::Remote && modelled {
        c.fail(
            "network.profile",
            "network.profile: the Wi-Fi model shapes the onboard firmware's links; with \
             control = \"remote\" the PC's delays are remote.pose_read_ms and \
             remote.command_latency_ms (use profile = \"ideal\")"
                .into(),
        );
    }
}

/// fake-3pi's own checks (keys under `[robot]`, its faults under
/// `[faults.serial]`) and the upper ends of its ranges.
fn check_robot(c: &mut Checker, model: &fake_3pi::Fake3piConfig, serial: &fake_3pi::SerialFaults) {
    let mut robot = model.clone();
    robot.faults = serial.clone();
    if let Err(e) = robot.validate() {
        let key = match e.field.strip_prefix("faults.") {
            Some(rest) => format!("faults.serial.{rest}"),
            None => format!("robot.{}", e.field),
        };
        c.fail(&key, format!("{key}: {}", e.problem));
        return;
    }
    let rpm = limits::RPM;
    c.positive("robot.clamp_rpm", model.clamp_rpm, rpm, " rpm");
    c.positive("robot.max_command_rpm", model.max_command_rpm, rpm, " rpm");
    let size = limits::ROBOT_SIZE_M;
    c.positive("robot.wheel_radius_m", model.wheel_radius_m, size, " m");
    c.positive(
        "robot.half_separation_m",
        model.half_separation_m,
        size,
        " m",
    );
    c.positive(
        "robot.odometry_wheel_radius_m",
        model.odometry_wheel_radius_m,
        size,
        " m",
    );
    c.positive(
        "robot.odometry_half_separation_m",
        model.odometry_half_separation_m,
        size,
        " m",
    );
    c.millis("robot.time_constant_ms", model.time_constant_ms);
    c.millis("robot.frame_timeout_ms", model.frame_timeout_ms);
    c.within("robot.slip_sigma", model.slip_sigma, 0.0, 1.0, "");
    if let fake_3pi::ReportMode::Periodic { ms } = model.report {
        c.period("robot.report", ms);
    }
    if let Some(ms) = model.watchdog_ms {
        c.period("robot.watchdog_ms", ms);
    }
    c.millis("faults.serial.split_gap_ms", serial.split_gap_ms);
    c.millis("faults.serial.delay_ms", serial.delay_ms);
}

fn check_firmware(c: &mut Checker, fw: &FirmwareConfig) {
    c.agent("firmware.agent", fw.agent);
    c.angle("firmware.marker_offset_rad", fw.marker_offset_rad);
    check_pid(c, "firmware.pid", &fw.pid);
    check_geometry(c, "firmware.geometry", &fw.geometry);
    c.positive("firmware.clamp_rpm", fw.clamp_rpm, limits::RPM, " rpm");
    c.point("firmware.first_goal", fw.first_goal.x, fw.first_goal.y);
    for (key, v) in [
        ("firmware.command_period_ms", fw.command_period_ms),
        ("firmware.robotat_period_ms", fw.robotat_period_ms),
        ("firmware.robotat_timeout_ms", fw.robotat_timeout_ms),
        ("firmware.telemetry_period_ms", fw.telemetry_period_ms),
        ("firmware.reconnect_initial_ms", fw.reconnect_initial_ms),
        ("firmware.reconnect_max_ms", fw.reconnect_max_ms),
        ("firmware.odometry_timeout_ms", fw.odometry_timeout_ms),
    ] {
        c.period(key, v);
    }
    if fw.serial_baud == 0 {
        c.fail(
            "firmware.serial_baud",
            "firmware.serial_baud = 0: must be positive".into(),
        );
    }
    c.millis("firmware.robotat_retry_ms", fw.robotat_retry_ms as f64);
    c.in_range(&limits::STALE_POSE_STOP_M, fw.stale_pose_stop_m);
    let e = &fw.ekf;
    for (key, v) in [
        ("firmware.ekf.sigma_drho", e.sigma_drho),
        ("firmware.ekf.sigma_dtheta", e.sigma_dtheta),
        ("firmware.ekf.sigma_x", e.sigma_x),
        ("firmware.ekf.sigma_y", e.sigma_y),
        ("firmware.ekf.sigma_theta", e.sigma_theta),
        ("firmware.ekf.initial_p", e.initial_p),
    ] {
        c.within(key, v, 0.0, 1e6, "");
    }
    let l = &fw.lookahead;
    c.within(
        "firmware.lookahead.lookahead_m",
        l.lookahead_m,
        0.0,
        10.0,
        " m",
    );
    c.within("firmware.lookahead.preview_m", l.preview_m, 0.0, 10.0, " m");
    c.millis("firmware.lookahead.latency_ms", l.latency_ms);
    for (key, v) in [
        ("firmware.lookahead.max_lateral_accel", l.max_lateral_accel),
        ("firmware.lookahead.max_decel", l.max_decel),
        ("firmware.lookahead.turn_rate", l.turn_rate),
    ] {
        c.within(key, v, 0.0, 1e6, "");
    }
}

fn check_pid(c: &mut Checker, section: &str, pid: &PidGains) {
    for (name, v) in [
        ("alpha", pid.alpha),
        ("kp_o", pid.kp_o),
        ("ki_o", pid.ki_o),
        ("kd_o", pid.kd_o),
    ] {
        c.within(&format!("{section}.{name}"), v, -1e6, 1e6, "");
    }
}

fn check_geometry(c: &mut Checker, section: &str, g: &Geometry) {
    let mm = limits::ROBOT_SIZE_M * 1000.0;
    c.positive(
        &format!("{section}.wheel_radius_mm"),
        g.wheel_radius_mm,
        mm,
        " mm",
    );
    c.positive(
        &format!("{section}.half_axle_mm"),
        g.half_axle_mm,
        mm,
        " mm",
    );
}

fn check_mocap(c: &mut Checker, m: &MocapConfig) {
    c.in_range(&limits::FRAME_RATE_HZ, m.frame_rate_hz);
    c.within(
        "mocap.noise.position_sigma_mm",
        m.noise.position_sigma_mm,
        0.0,
        1000.0,
        " mm",
    );
    c.within(
        "mocap.noise.yaw_sigma_deg",
        m.noise.yaw_sigma_deg,
        0.0,
        180.0,
        " °",
    );
    if let Err(e) = m.cameras.validate() {
        c.fail("mocap.cameras", format!("mocap.cameras: {e}"));
    }
    c.within("mocap.band_depth_m", m.band_depth_m, -1.0, 1.0, " m");
    for (i, zone) in m.dead_zones.iter().enumerate() {
        let key = format!("mocap.dead_zones[{i}]");
        if zone.polygon.len() < 3 {
            c.fail(&key, format!("{key}: a polygon needs at least 3 points"));
        }
        if let Some([x, y]) = zone.polygon.iter().find(|[x, y]| !within_box(*x, *y)) {
            c.fail(
                &key,
                format!("{key}: point ({}, {}) {}", num(*x), num(*y), outside_box()),
            );
        }
    }
    let mut ids = std::collections::BTreeSet::new();
    for (i, a) in m.agents.iter().enumerate() {
        let key = format!("mocap.agents[{i}]");
        c.agent(&format!("{key}.id"), a.id);
        if !ids.insert(a.id) {
            c.fail(
                &format!("{key}.id"),
                format!("{key}.id = {}: defined twice", a.id),
            );
        }
        c.within(
            &format!("{key}.marker_height_m"),
            a.marker_height_m,
            0.0,
            3.0,
            " m",
        );
        c.angle(
            &format!("{key}.marker_yaw_offset_rad"),
            a.marker_yaw_offset_rad,
        );
        if let fake_robotat::MarkerLayout::Custom(points) = &a.markers {
            let markers = format!("{key}.markers");
            if points.len() < 3 {
                c.fail(
                    &markers,
                    format!("{markers}: a rigid body needs at least 3 markers"),
                );
            }
            if points
                .iter()
                .any(|p| !(p.iter().all(|v| v.is_finite() && v.abs() <= 0.5)))
            {
                c.fail(
                    &markers,
                    format!("{markers}: markers lie within 0.5 m of the robot's centre"),
                );
            }
        }
    }
}

/// A loaded route's points: all inside the box, at least two distinct.
pub fn check_route(points: &[track::Point]) -> Result<(), String> {
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !within_box(p.x, p.y))
    {
        return Err(format!(
            "point {} ({}, {}) is {}",
            i + 1,
            num(p.x),
            num(p.y),
            outside_box()
        ));
    }
    let first = points.first().copied();
    let distinct =
        first.is_some_and(|a| points.iter().any(|p| (p.x - a.x).hypot(p.y - a.y) > 1e-3));
    if !distinct {
        return Err(format!(
            "needs at least two distinct points (1 mm apart); it has {} point(s), all at one place",
            points.len()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check_route;
    use crate::model::scenario::testing::place;

    #[test]
    fn the_issues_values_are_errors_not_panics() {
        for (text, sets) in [
            ("route = \"route1\"\nspeed = 1e-300\n", vec![]),
            ("route = \"route1\"\nspeed = 1e300\n", vec![]),
            ("route = \"route1\"\n", vec!["duration=1e300"]),
            (
                "route = \"route1\"\n",
                vec!["robot.start={ x = nan, y = 0.0 }"],
            ),
        ] {
            let err = place(text, &sets).unwrap_err().to_string();
            assert!(
                err.contains("s.toml:2:1:") || err.starts_with("--set "),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn a_modelled_network_is_refused_for_remote_control() {
        let text = "route = \"route1\"\ncontrol = \"remote\"\n\n[network]\nprofile = \"esp32-modem-sleep\"\n";
        let err = place(text, &[]).unwrap_err().to_string();
        assert!(err.starts_with("s.toml:5:1:"), "{err}");
        assert!(err.contains("remote.command_latency_ms"), "{err}");
        let f = place(text, &["network.profile=ideal"]).unwrap();
        assert_eq!(f.network.profile, Some(crate::model::link::Profile::Ideal));
        let f = place("route = \"route1\"\n", &["network.profile=esp32-no-sleep"]).unwrap();
        assert_eq!(
            f.network.profile,
            Some(crate::model::link::Profile::Esp32NoSleep)
        );
    }

    #[test]
    fn the_pc_reads_each_reply_before_its_next_request() {
        let text = "route = \"route1\"\ncontrol = \"remote\"\n";
        let err = place(text, &["remote.loop_ms=59"]).unwrap_err().to_string();
        assert!(
            err.contains("remote.pose_read_ms = 60 ms: must be at most remote.loop_ms = 59 ms"),
            "{err}"
        );
        assert!(place(text, &["remote.loop_ms=60"]).is_ok());
        // the PC's settings only bind when the PC drives
        assert!(place("route = \"route1\"\n", &["remote.loop_ms=20"]).is_ok());
    }

    #[test]
    fn the_tilt_faults_keys_are_checked_at_both_ends() {
        let route = "route = \"route1\"\n";
        let f = place(
            route,
            &[
                "faults.robotat.tilt_probability=1",
                "faults.robotat.tilt_deg=180",
            ],
        )
        .unwrap();
        assert_eq!(
            (f.faults.robotat.tilt_probability, f.faults.robotat.tilt_deg),
            (1.0, 180.0)
        );
        for (set, message) in [
            (
                "faults.robotat.tilt_probability=1.01",
                "[0, 1] (a probability)",
            ),
            ("faults.robotat.tilt_deg=0", "(0, 180]°"),
            ("faults.robotat.tilt_deg=180.5", "(0, 180]°"),
        ] {
            let err = place(route, &[set]).unwrap_err().to_string();
            assert!(
                err.starts_with("--set ") && err.contains(message),
                "{set}: {err}"
            );
        }
    }

    #[test]
    fn routes_need_two_distinct_points_inside_the_box() {
        let p = |x, y| track::Point { x, y };
        assert!(check_route(&[p(0.0, 0.0), p(0.1, 0.0)]).is_ok());
        assert!(check_route(&vec![p(0.5, 0.5); 20])
            .unwrap_err()
            .contains("distinct"));
        assert!(check_route(&[p(0.0, 0.0), p(1e30, 0.0)])
            .unwrap_err()
            .contains("point 2"));
        assert!(check_route(&[]).is_err());
    }
}
