//! The controllers and the wheel conversion: straight ahead, turning left,
//! stopping near the goal, the clamp, and the look-ahead converging onto a
//! circle.

use robotat_firmware::control::{
    wrap_angle, ExpPid, Geometry, Lookahead, LookaheadConfig, PidGains, Point, Pose, Twist,
    STOP_RADIUS_M,
};
use std::f64::consts::PI;

const ORIGIN: Pose = Pose {
    x: 0.0,
    y: 0.0,
    theta: 0.0,
};

fn wheels(twist: Twist) -> (f64, f64) {
    let w = Geometry::default().wheel_speeds(twist, 850.0);
    (w.left_rpm, w.right_rpm)
}

#[test]
fn goal_straight_ahead_gives_equal_wheel_speeds() {
    let mut pid = ExpPid::new(PidGains::default(), 0.5);
    let (left, right) = wheels(pid.step(ORIGIN, Point { x: 1.0, y: 0.0 }));
    assert!(left > 0.0 && left == right, "{left} {right}");
    // v = 0.5 (1 − e^(−50·1)) ≈ 0.5 m/s: 0.5 / 0.016 · 60/2π ≈ 298.4 rpm.
    assert!(
        (left - 0.5 / 0.016 * 60.0 / (2.0 * PI)).abs() < 1e-6,
        "{left}"
    );
}

#[test]
fn goal_to_the_left_turns_left() {
    for gains in [PidGains::default(), PidGains::published_sim()] {
        let mut pid = ExpPid::new(gains, 0.5);
        let (left, right) = wheels(pid.step(ORIGIN, Point { x: 0.5, y: 0.5 }));
        assert!(right > left, "{gains:?}: {left} {right}");
    }
    let mut lookahead = Lookahead::new(LookaheadConfig::default(), 0.5);
    lookahead.push_waypoint(Point { x: 0.5, y: 0.5 });
    let (left, right) = wheels(lookahead.step(ORIGIN));
    assert!(right > left, "{left} {right}");
}

#[test]
fn the_pid_step_matches_the_field_formula() {
    let gains = PidGains::default();
    let mut pid = ExpPid::new(gains, 0.5);
    let twist = pid.step(ORIGIN, Point { x: 0.3, y: 0.3 });
    let e_p2 = 0.18;
    let e_o = PI / 4.0;
    assert!((twist.v - 0.5 * (1.0 - (-gains.alpha * e_p2).exp())).abs() < 1e-12);
    // First step: ΣeO = eO, ΔeO = eO − 0.
    assert!((twist.omega - (gains.kp_o + gains.ki_o + gains.kd_o) * e_o).abs() < 1e-12);
    let twist = pid.step(ORIGIN, Point { x: 0.3, y: 0.3 });
    assert!((twist.omega - (gains.kp_o * e_o + gains.ki_o * 2.0 * e_o)).abs() < 1e-12);
}

#[test]
fn within_a_tenth_of_a_metre_both_stop() {
    let goal = Point {
        x: STOP_RADIUS_M - 0.01,
        y: 0.0,
    };
    let mut pid = ExpPid::new(PidGains::default(), 0.5);
    assert_eq!(pid.step(ORIGIN, goal), Twist::default());
    let mut lookahead = Lookahead::new(LookaheadConfig::default(), 0.5);
    lookahead.push_waypoint(Point { x: -0.5, y: 0.0 });
    lookahead.push_waypoint(goal);
    assert_eq!(lookahead.step(ORIGIN), Twist::default());
    // Just outside, they move.
    let mut pid = ExpPid::new(PidGains::default(), 0.5);
    assert!(pid.step(ORIGIN, Point { x: 0.11, y: 0.0 }).v > 0.0);
    assert_eq!(STOP_RADIUS_M, 0.1, "the field firmware's stop radius");
}

#[test]
fn the_clamp_holds() {
    let g = Geometry::default();
    for twist in [
        Twist {
            v: 10.0,
            omega: 0.0,
        },
        Twist {
            v: -10.0,
            omega: 0.0,
        },
        Twist {
            v: 0.0,
            omega: 500.0,
        },
        Twist {
            v: 3.0,
            omega: -80.0,
        },
    ] {
        let w = g.wheel_speeds(twist, 850.0);
        assert!(
            w.left_rpm.abs() <= 850.0 && w.right_rpm.abs() <= 850.0,
            "{twist:?} → {w:?}"
        );
        assert!(
            w.left_rpm.abs() == 850.0 || w.right_rpm.abs() == 850.0,
            "{twist:?} → {w:?}"
        );
    }
    let w = g.wheel_speeds(
        Twist {
            v: 10.0,
            omega: 0.0,
        },
        850.0,
    );
    assert_eq!((w.left_rpm, w.right_rpm), (850.0, 850.0));
}

#[test]
fn wheel_speeds_and_twist_are_inverse() {
    let g = Geometry::default();
    let twist = Twist {
        v: 0.3,
        omega: -1.2,
    };
    let back = g.twist(g.wheel_speeds(twist, 850.0));
    assert!((back.v - twist.v).abs() < 1e-12 && (back.omega - twist.omega).abs() < 1e-12);
}

/// A unicycle driven by the look-ahead every 100 ms, integrated at 1 ms.
fn drive(
    lookahead: &mut Lookahead,
    mut pose: Pose,
    steps: usize,
    mut each: impl FnMut(Pose),
) -> Pose {
    for _ in 0..steps {
        let t = lookahead.step(pose);
        for _ in 0..100 {
            let dt = 0.001;
            pose.theta = wrap_angle(pose.theta + t.omega * dt);
            pose.x += t.v * dt * pose.theta.cos();
            pose.y += t.v * dt * pose.theta.sin();
        }
        each(pose);
    }
    pose
}

#[test]
fn the_lookahead_converges_onto_a_circle() {
    let radius = 0.5;
    // Two laps counter-clockwise, points every 10 cm; the ring keeps the most recent.
    let n = (2.0 * 2.0 * PI * radius / 0.1) as usize;
    let mut lookahead = Lookahead::new(
        LookaheadConfig {
            latency_ms: 0.0,
            ..LookaheadConfig::default()
        },
        0.5,
    );
    for i in 0..=n {
        let a = i as f64 * 0.1 / radius;
        lookahead.push_waypoint(Point {
            x: radius * a.cos(),
            y: radius * a.sin(),
        });
    }
    // Start 0.2 m outside, heading along the circle.
    let start = Pose {
        x: radius + 0.2,
        y: 0.0,
        theta: PI / 2.0,
    };
    let mut late_error = 0.0f64;
    let mut step = 0;
    drive(&mut lookahead, start, 80, |p| {
        step += 1;
        let error = (p.x.hypot(p.y) - radius).abs();
        if step > 40 {
            late_error = late_error.max(error);
        }
    });
    assert!(
        late_error < 0.01,
        "still {late_error} m off the circle after 4 s"
    );
}

#[test]
fn the_lookahead_turns_round_to_a_target_behind() {
    let mut lookahead = Lookahead::new(LookaheadConfig::default(), 0.5);
    lookahead.push_waypoint(Point { x: -1.0, y: 0.0 });
    let t = lookahead.step(ORIGIN);
    assert_eq!(t.v, 0.0);
    assert!(t.omega.abs() > 1.0);
    let end = drive(&mut lookahead, ORIGIN, 60, |_| {});
    assert!(
        end.x.hypot(end.y).is_finite() && (end.x + 1.0).hypot(end.y) < 0.12,
        "{end:?}"
    );
}

#[test]
fn the_lookahead_slows_for_curvature() {
    let config = LookaheadConfig {
        max_lateral_accel: 0.5,
        latency_ms: 0.0,
        ..LookaheadConfig::default()
    };
    let mut straight = Lookahead::new(config, 1.0);
    let mut curved = Lookahead::new(config, 1.0);
    for i in 0..40 {
        let s = f64::from(i) * 0.1;
        straight.push_waypoint(Point { x: s, y: 0.0 });
        // A circle of radius 0.3 m tangent to the x axis at the origin.
        let a = s / 0.3;
        curved.push_waypoint(Point {
            x: 0.3 * a.sin(),
            y: 0.3 * (1.0 - a.cos()),
        });
    }
    let v_straight = straight.step(ORIGIN).v;
    let v_curved = curved.step(ORIGIN).v;
    assert!((v_straight - 1.0).abs() < 1e-9, "{v_straight}");
    // √(a/κ) = √(0.5 · 0.3) ≈ 0.39 m/s.
    assert!(v_curved < 0.4 && v_curved > 0.3, "{v_curved}");
}

#[test]
fn the_lookahead_follows_a_route_that_comes_back_close_in_order() {
    // Out along y = 0 for 2 m, a tight U-turn, back along y = 0.12: at the
    // start the return leg is as close as the outward one.
    let mut lookahead = Lookahead::new(
        LookaheadConfig {
            latency_ms: 0.0,
            ..LookaheadConfig::default()
        },
        0.5,
    );
    for i in 0..=20 {
        lookahead.push_waypoint(Point {
            x: f64::from(i) * 0.1,
            y: 0.0,
        });
    }
    for i in (0..=20).rev() {
        lookahead.push_waypoint(Point {
            x: f64::from(i) * 0.1,
            y: 0.12,
        });
    }
    let mut furthest = 0.0f64;
    drive(
        &mut lookahead,
        Pose {
            x: 0.0,
            y: 0.06,
            theta: 0.0,
        },
        30,
        |p| furthest = furthest.max(p.x),
    );
    assert!(
        furthest > 1.4,
        "went out along the first leg first: reached x = {furthest}"
    );
}
