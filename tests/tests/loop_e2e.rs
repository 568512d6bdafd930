//! The whole loop over real parts on the real clock, as hil-runner's real-time
//! rig runs it: the host-built reference firmware (a process) on a pty against
//! fake-3pi (default physics: wheel lag, scale error, slip) and on loopback TCP
//! against fake-robotat (object framing, marker offset 3.2 rad, mocap noise,
//! camera dead zones), waypoints over TCP, telemetry over UDP. Both controllers
//! reach a goal a metre away and stay there; on route 2 at 0.7 m/s the
//! look-ahead beats the PID. Real-time runs take turns (`realtime_turn`).

use hil_runner::{ClockKind, FirmwareTarget, RunOutput, Scenario};
use rig_tests::{
    assert_lookahead_beats_the_pid, assert_reached_the_goal, goal_a_metre_away, out_dir,
    reference_firmware, scenario,
};
use robotat_firmware::ControllerKind;

/// The host-built reference firmware, configured by the run: every address and
/// the scenario's `[firmware]` section come in `HIL_*` variables.
fn host_firmware() -> FirmwareTarget {
    FirmwareTarget::Exec(format!("{} --quiet", reference_firmware().display()))
}

fn on_the_rig(s: Scenario) -> RunOutput {
    let name = s.name.clone();
    s.firmware(host_firmware())
        .clock(ClockKind::Real)
        .run_full()
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn reaches_a_goal_a_metre_away(controller: ControllerKind) {
    let _turn = realtime_turn::take();
    let dir = out_dir(&format!("loop-goal-{controller:?}"));
    let out = on_the_rig(goal_a_metre_away(controller, 5.0, &dir));
    assert_eq!(out.summary.clock, "real");
    assert_reached_the_goal(&out, &format!("{controller:?} on the rig"));
}

#[test]
fn the_pid_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Pid);
}

#[test]
fn the_lookahead_reaches_a_goal_a_metre_away() {
    reaches_a_goal_a_metre_away(ControllerKind::Lookahead);
}

/// Route 2 streamed at 0.7 m/s; the run ends when the robot reaches the end.
fn follow_route_2(controller: ControllerKind) -> RunOutput {
    let mut s = scenario("route2", &[]);
    s.file.firmware.controller = controller;
    let out = on_the_rig(s);
    let s = &out.summary;
    let end = *out.setup.route.points.last().unwrap();
    let got_the_end = out
        .record
        .trace
        .iter()
        .filter_map(|step| step.telemetry.as_ref())
        .any(|t| (t.xg - end.x).abs() < 1e-3 && (t.yg - end.y).abs() < 1e-3);
    assert!(s.firmware_failure.is_none(), "{controller:?}: {s:?}");
    assert_eq!(s.waypoints_sent, out.setup.route.points.len(), "{s:?}");
    assert!(
        got_the_end,
        "{controller:?}: the firmware's goal reached the route's last point"
    );
    out
}

#[test]
fn on_route_2_at_0_7_m_s_the_lookahead_beats_the_pid_on_the_rig() {
    let _turn = realtime_turn::take();
    let pid = follow_route_2(ControllerKind::Pid).summary;
    let lookahead = follow_route_2(ControllerKind::Lookahead).summary;
    assert_lookahead_beats_the_pid(
        "route 2, 0.7 m/s over fake-robotat + fake-3pi",
        &pid,
        &lookahead,
    );
}
