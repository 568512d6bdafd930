//! Both controllers of the reference firmware follow streamed routes through
//! the whole loop on the virtual clock — fake-3pi's motors, odometry and
//! reports, fake-robotat's mocap, the route feeder, `track`'s cross-track
//! error — and the look-ahead tracks tighter curves; mocap dead zones are
//! crossed on odometry in every untracked mode, and slow pose replies are
//! aligned by their request time. Each run starts from `route2.toml`, the
//! field set-up (agent 125, marker offset 3.2 rad, object framing, reply-mode
//! odometry, 0.7 m/s).

use hil_runner::trace::MocapRecord;
use hil_runner::{RunOutput, Scenario};
use rig_tests::{
    assert_lookahead_beats_the_pid, assert_reached_the_goal, goal_a_metre_away, on_route, out_dir,
    s_curves, scenario,
};
use robotat_firmware::ControllerKind;

/// The field set-up with `controller`, and `overrides` on top.
fn field(controller: ControllerKind, overrides: &[&str]) -> Scenario {
    let mut s = scenario("route2", overrides);
    s.file.firmware.controller = controller;
    s
}

fn run(s: &Scenario) -> RunOutput {
    s.run_full().unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// Run `s` with either controller: (pid, lookahead).
fn both(s: impl Fn(ControllerKind) -> Scenario) -> (RunOutput, RunOutput) {
    (
        run(&s(ControllerKind::Pid)),
        run(&s(ControllerKind::Lookahead)),
    )
}

/// How many times the firmware logged `what` (`firmware: …` events, one per step it counted in).
fn firmware_counted(run: &RunOutput, what: &str) -> usize {
    let event = format!("firmware: {what}");
    run.record
        .trace
        .iter()
        .flat_map(|s| &s.events)
        .filter(|e| **e == event)
        .count()
}

/// The robot's odometry reports `slip` too much distance (the wrinkled canvas), its heading
/// change as it is: the 32U4's assumed wheel radius and half separation both scaled.
fn slip(slip: f64) -> [String; 2] {
    let robot = fake_3pi::Fake3piConfig::default();
    [
        format!(
            "robot.odometry_wheel_radius_m={}",
            robot.wheel_radius_m * (1.0 + slip)
        ),
        format!(
            "robot.odometry_half_separation_m={}",
            robot.half_separation_m * (1.0 + slip)
        ),
    ]
}

/// The reference firmware in-process: its own counters (as `firmware: …` events) show that
/// every pose reply it read from fake-robotat was a correction (none malformed, frozen or
/// untracked) and every odometry report from fake-3pi parsed.
#[test]
fn both_controllers_reach_a_goal_a_metre_away() {
    let dir = out_dir("route-following-goal");
    for controller in [ControllerKind::Pid, ControllerKind::Lookahead] {
        let out = run(&goal_a_metre_away(controller, 5.0, &dir));
        assert_reached_the_goal(&out, &format!("{controller:?}"));
        for bad in [
            "malformed pose reply",
            "frozen pose skipped",
            "untracked pose skipped",
            "bad odometry report",
        ] {
            assert_eq!(firmware_counted(&out, bad), 0, "{controller:?}: {bad}");
        }
    }
}

#[test]
fn lookahead_beats_the_pid_on_tight_curves_at_0_7_m_s() {
    let dir = out_dir("route-following-s-curves");
    let route = s_curves(0.3);
    let (pid, lookahead) = both(|c| on_route(field(c, &[]), &route, &dir, "s-curves-0.30"));
    let (p, l) = (&pid.summary, &lookahead.summary);
    assert_lookahead_beats_the_pid("0.3 m curves, 0.7 m/s", p, l);
    for s in [p, l] {
        assert!(s.cross_track_error_m.max < 0.5, "follows: {s:?}");
    }
}

#[test]
fn lookahead_beats_the_pid_on_route_2_at_0_7_m_s() {
    let (pid, lookahead) = both(|c| field(c, &[]));
    let what = format!(
        "route 2 (tightest radius {:.2} m), 0.7 m/s",
        pid.setup.route.tightest_radius().0
    );
    assert_lookahead_beats_the_pid(&what, &pid.summary, &lookahead.summary);
}

#[test]
fn dead_zones_are_crossed_on_odometry_in_every_untracked_mode() {
    let route = track::Route::builtin(2).unwrap();
    // A 0.6 m square around the route's middle point goes dark; the mocap sees everywhere else.
    let m = route.points[route.points.len() / 2];
    let (x0, x1, y0, y1) = (m.x - 0.3, m.x + 0.3, m.y - 0.3, m.y + 0.3);
    let zone =
        format!("mocap.dead_zones=[{{polygon=[[{x0},{y0}],[{x1},{y0}],[{x1},{y1}],[{x0},{y1}]]}}]");
    let [radius, separation] = slip(0.03);
    for untracked in ["freeze", "zeros", "silent"] {
        let mode = format!("mocap.untracked=\"{untracked}\"");
        let overrides = [
            "mocap.visibility=\"everywhere\"",
            &zone,
            &mode,
            &radius,
            &separation,
        ];
        let out = run(&field(ControllerKind::Lookahead, &overrides));
        let s = &out.summary;
        let skipped = match untracked {
            "freeze" => firmware_counted(&out, "frozen pose skipped"),
            "zeros" => firmware_counted(&out, "untracked pose skipped"),
            _ => firmware_counted(&out, "pose reply timed out"),
        };
        eprintln!(
            "{untracked}: {:?}, firmware skipped {skipped}, mocap {:?}",
            s.cross_track_error_m, s.mocap
        );
        // About 0.9 s in the dark: nine requests, or one 1 s timeout when silent.
        let enough = if untracked == "silent" { 1 } else { 5 };
        assert!(
            skipped >= enough,
            "{untracked}: {skipped} skipped: {:?}",
            s.mocap
        );
        assert!(
            s.mocap.longest_untracked_s > 0.5,
            "{untracked}: the robot was in the dark: {:?}",
            s.mocap
        );
        assert!(
            s.completed && s.cross_track_error_m.max < 0.1,
            "{untracked}: {s:?}"
        );
    }
}

/// The wheels turn the robot as the 32U4's odometry assumes (`wheel_scale_error = [0, 0]`;
/// the canvas' slip stays): with fake-3pi's default ±0.3 % scale error, an odometry heading
/// that drifts, replies 150 ms and 400 ms late leave up to 0.10 m and 0.11 m — the mocap
/// corrects the heading too seldom then.
#[test]
fn slow_mocap_replies_are_aligned_by_their_request_time() {
    let [radius, separation] = slip(0.02);
    for latency_ms in [5, 150, 400] {
        let latency = format!("faults.robotat.latency_ms={latency_ms}");
        let out = run(&field(
            ControllerKind::Lookahead,
            &[
                &latency,
                // the fixed latency alone (no lab profile on top): every reply exactly that late
                "faults.robotat.latency_profile=\"none\"",
                &radius,
                &separation,
                "robot.wheel_scale_error=[0,0]",
            ],
        ));
        let s = &out.summary;
        eprintln!("mocap latency {latency_ms} ms: {:?}", s.cross_track_error_m);
        let latencies: Vec<f64> = out
            .record
            .trace
            .iter()
            .flat_map(|step| &step.mocap)
            .filter_map(|m| match m {
                MocapRecord::Reply { latency_s, .. } => Some(*latency_s),
                _ => None,
            })
            .collect();
        assert!(
            latencies.len() >= 20
                && latencies
                    .iter()
                    .all(|l| (l - latency_ms as f64 / 1000.0).abs() < 1e-6),
            "every reply {latency_ms} ms late: {latencies:?}"
        );
        assert!(
            s.completed && s.cross_track_error_m.max < 0.06,
            "latency {latency_ms} ms: {s:?}"
        );
    }
}
