//! Both controllers follow a streamed route through the whole firmware (EKF,
//! links, codecs) in virtual time, and the look-ahead tracks tighter curves.

mod common;

use common::{curvy_route, fixture_route, start_of, tightest_radius, Tracking, Untracked, World};
use robotat_firmware::control::{PidGains, Point};
use robotat_firmware::{ControllerKind, FirmwareConfig};
use std::time::Duration;

fn run(controller: ControllerKind, pid: PidGains, v_max: f64, radius: f64) -> Tracking {
    follow(&curvy_route(radius), controller, pid, v_max)
}

/// Streams `route` at 0.7 m/s to a robot standing on its first point, facing along it.
fn follow(route: &[Point], controller: ControllerKind, pid: PidGains, v_max: f64) -> Tracking {
    world_at_start(route, controller, pid, v_max).follow(route, 0.7, Duration::from_millis(500))
}

/// A world whose firmware (`controller`, `pid`, `v_max`, first goal the route's
/// start) drives a robot standing on the route's first point, facing along it.
fn world_at_start(route: &[Point], controller: ControllerKind, pid: PidGains, v_max: f64) -> World {
    let config = FirmwareConfig {
        controller,
        pid,
        v_max,
        first_goal: route[0],
        ..FirmwareConfig::default()
    };
    World::new(config, start_of(route))
}

#[test]
fn lookahead_beats_the_pid_on_tight_curves_at_0_7_m_s() {
    let pid = run(ControllerKind::Pid, PidGains::default(), 0.7, 0.3);
    let lookahead = run(ControllerKind::Lookahead, PidGains::default(), 0.7, 0.3);
    eprintln!("0.3 m curves, 0.7 m/s: pid {pid:?}, lookahead {lookahead:?}");
    for t in [pid, lookahead] {
        assert!(t.end_distance_m < 0.15, "reaches the end: {t:?}");
        assert!(t.max_m < 0.5, "follows: {t:?}");
    }
    assert!(
        lookahead.max_m < pid.max_m,
        "lookahead {lookahead:?} vs pid {pid:?}"
    );
}

#[test]
fn lookahead_beats_the_pid_on_route_2_at_0_7_m_s() {
    let route = fixture_route(2);
    let pid = follow(&route, ControllerKind::Pid, PidGains::default(), 0.7);
    let lookahead = follow(&route, ControllerKind::Lookahead, PidGains::default(), 0.7);
    eprintln!(
        "route 2 (tightest radius {:.2} m), 0.7 m/s: pid {pid:?}, lookahead {lookahead:?}",
        tightest_radius(&route)
    );
    for t in [pid, lookahead] {
        assert!(t.end_distance_m < 0.15, "reaches the end: {t:?}");
    }
    assert!(
        lookahead.max_m < pid.max_m,
        "lookahead {lookahead:?} vs pid {pid:?}"
    );
}

#[test]
fn dead_zones_are_crossed_on_odometry_in_every_untracked_mode() {
    let route = fixture_route(2);
    // A 0.6 m stretch of the route's middle goes dark.
    let middle = route[route.len() / 2];
    for untracked in [Untracked::Freeze, Untracked::Zeros, Untracked::Silent] {
        let mut world = world_at_start(&route, ControllerKind::Lookahead, PidGains::default(), 0.7);
        world.robot.slip = 0.03;
        world.dead_zone = Some([
            middle.x - 0.3,
            middle.x + 0.3,
            middle.y - 0.3,
            middle.y + 0.3,
        ]);
        world.untracked = untracked;
        let t = world.follow(&route, 0.7, Duration::from_millis(500));
        let mocap = world.firmware.state().mocap;
        eprintln!("{untracked:?}: {t:?} {mocap:?}");
        // About 0.9 s in the dark: nine requests, or one 1 s timeout when silent.
        let skipped_enough = match untracked {
            Untracked::Freeze => mocap.frozen >= 5,
            Untracked::Zeros => mocap.untracked >= 5,
            Untracked::Silent => mocap.timeouts >= 1,
        };
        assert!(skipped_enough, "{untracked:?}: {mocap:?}");
        assert!(
            t.end_distance_m < 0.15 && t.max_m < 0.1,
            "{untracked:?}: {t:?}"
        );
    }
}

#[test]
fn slow_mocap_replies_are_aligned_by_their_request_time() {
    let route = fixture_route(2);
    for latency_ms in [5, 150, 400] {
        let mut world = world_at_start(&route, ControllerKind::Lookahead, PidGains::default(), 0.7);
        world.robot.slip = 0.02;
        world.mocap_latency = Duration::from_millis(latency_ms);
        let t = world.follow(&route, 0.7, Duration::from_millis(1000));
        eprintln!("mocap latency {latency_ms} ms: {t:?}");
        assert!(
            t.end_distance_m < 0.15 && t.max_m < 0.06,
            "latency {latency_ms} ms: {t:?}"
        );
    }
}

/// The figures for the report: `cargo test -p robotat-firmware --test route_following -- --ignored --nocapture`.
#[test]
#[ignore]
fn tracking_table() {
    for radius in [0.3, 0.35] {
        for (name, kind, gains) in [
            ("pid field", ControllerKind::Pid, PidGains::default()),
            (
                "pid published-sim",
                ControllerKind::Pid,
                PidGains::published_sim(),
            ),
            ("lookahead", ControllerKind::Lookahead, PidGains::default()),
        ] {
            for v_max in [0.5, 0.7, 1.0] {
                let t = run(kind, gains, v_max, radius);
                eprintln!(
                    "radius {radius:.2} {name:18} vMax {v_max:.1}: max {:.3} m mean {:.3} m end {:.3} m",
                    t.max_m, t.mean_m, t.end_distance_m
                );
            }
        }
    }
    for n in 1..=3 {
        let route = fixture_route(n);
        for (name, kind, gains) in [
            ("pid field", ControllerKind::Pid, PidGains::default()),
            (
                "pid published-sim",
                ControllerKind::Pid,
                PidGains::published_sim(),
            ),
            ("lookahead", ControllerKind::Lookahead, PidGains::default()),
        ] {
            for v_max in [0.5, 0.7] {
                let t = follow(&route, kind, gains, v_max);
                eprintln!(
                    "route {n} (R {:.2}) {name:18} vMax {v_max:.1}: max {:.3} m mean {:.3} m end {:.3} m",
                    tightest_radius(&route),
                    t.max_m,
                    t.mean_m,
                    t.end_distance_m
                );
            }
        }
    }
}
