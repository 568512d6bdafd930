//! The firmware's tasks over in-memory links in virtual time: command and
//! telemetry cadence, the pose request and its reply, skipped stale poses,
//! timeouts, reconnecting with backoff, serial errors and waypoint streams.

use fake_3pi::{DeadReckoning, Fake3piConfig};
use fake_robotat::{
    AgentConfig, MocapNoise, Motion, Outcome, PlanarPose, Robotat, RobotatConfig, ScriptedPoses,
    VisibilityMode,
};
use robot_wire::{encode_waypoint, Decoded, WheelCommand, WheelCommandDecoder};
use robotat_firmware::control::Point;
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::{Firmware, FirmwareConfig};
use std::f64::consts::TAU;
use std::io;
use std::time::Duration;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

/// Polls every millisecond from `from` to `to` (inclusive), answering nothing.
fn run(firmware: &mut Firmware, io: &mut MemoryIo, from: u64, to: u64) {
    for t in from..=to {
        firmware.poll(ms(t), io);
    }
}

/// The firmware's pose request for agent 125 (tests/wire.rs checks its bytes).
const REQUEST: &[u8] = br#"{"dst":1,"cmd":1,"pld":125}"#;

/// fake-robotat's reply to [`REQUEST`] for agent 125 standing at (x, y) with body yaw
/// `body_yaw` (noise off, tracked everywhere).
fn pose_reply(x: f64, y: f64, body_yaw: f64) -> Vec<u8> {
    let mut config = RobotatConfig::default();
    config.mocap.noise = MocapNoise::OFF;
    config.mocap.visibility = VisibilityMode::Everywhere;
    config.mocap.agents.push(AgentConfig {
        id: 125,
        marker_yaw_offset_rad: 0.0,
        ..AgentConfig::default()
    });
    let mut robotat = Robotat::new(config, 1).expect("valid mocap config");
    let mut poses = ScriptedPoses::new();
    poses.insert(
        125,
        Motion::Static(PlanarPose {
            x,
            y,
            yaw: body_yaw,
        }),
    );
    let mut session = robotat.session();
    match &session.receive(&mut robotat, &mut poses, Duration::ZERO, REQUEST)[..] {
        [Outcome::Reply { bytes, .. }] => bytes.clone(),
        other => panic!("fake-robotat did not answer the request: {other:?}"),
    }
}

/// The 32U4's side of the odometry line: fake-3pi's dead reckoning, driven straight ahead on
/// encoders of 0.1 mm a count (so every move here is whole counts and the reports' motion is
/// exact); its pose advances by each report's motion, as on the robot (the firmware checks the
/// deltas against the pose's step).
struct Odometer {
    reckoning: DeadReckoning,
    counts: i64,
}

impl Odometer {
    const METRES_PER_COUNT: f64 = 1e-4;

    /// The report line after both wheels rolled `drho` m more.
    fn report(&mut self, drho: f64) -> Vec<u8> {
        self.counts += (drho / Self::METRES_PER_COUNT).round() as i64;
        self.reckoning.update([self.counts; 2]);
        self.reckoning.take_report().encode().as_bytes().to_vec()
    }
}

impl Default for Odometer {
    fn default() -> Self {
        // A wheel of 1/τ m radius: one turn is 1 m, 10 000 counts.
        let reckoning = DeadReckoning::new(1.0 / Self::METRES_PER_COUNT, 1.0 / TAU, 0.05);
        Odometer {
            reckoning,
            counts: 0,
        }
    }
}

/// The wheel commands in `bytes` as fake-3pi's decoder (robot-wire's) reads them; anything else
/// fails the test.
fn commands(bytes: &[u8]) -> Vec<WheelCommand> {
    let mut decoder = WheelCommandDecoder::new(
        Fake3piConfig::default().max_command_rpm,
        Duration::from_secs(1),
    );
    let mut decoded = Vec::new();
    decoder.feed(Duration::ZERO, bytes, |d| decoded.push(d));
    assert_eq!(decoder.pending(), 0, "a partial command in {bytes:02x?}");
    decoded
        .into_iter()
        .map(|d| match d {
            Decoded::Command(command) => command,
            other => panic!("not a wheel command: {other:?} in {bytes:02x?}"),
        })
        .collect()
}

#[test]
fn commands_and_telemetry_go_out_every_100_ms() {
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    run(&mut firmware, &mut io, 0, 1000);
    let serial = io.take_serial();
    assert_eq!(serial.len(), 11 * 11, "commands at 0, 100, …, 1000 ms");
    let commands = commands(&serial);
    assert_eq!(commands.len(), 11);
    for command in commands {
        assert_eq!(command.left_rpm, 0.0, "holds still until localised");
    }
    let telemetry = io.take_telemetry();
    assert_eq!(telemetry.len(), 11);
    let value: serde_json::Value = serde_json::from_slice(&telemetry[0]).unwrap();
    let keys: Vec<_> = value.as_object().unwrap().keys().cloned().collect();
    assert_eq!(keys.len(), 5);
    for key in ["x", "y", "thetaK", "xg", "yg"] {
        assert!(value[key].is_number(), "{key} in {value}");
    }
    assert_eq!(firmware.next_wakeup(), ms(1100));
}

#[test]
fn a_pose_reply_localises_and_the_robot_drives_to_the_first_goal() {
    let mut odometer = Odometer::default();
    let config = FirmwareConfig {
        first_goal: Point { x: 1.0, y: 0.0 },
        ..FirmwareConfig::default()
    };
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    assert_eq!(io.take_robotat(), REQUEST);
    // Body yaw 3.2 + 0 → robot heading 0, facing the goal.
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    firmware.poll(ms(5), &mut io);
    let state = firmware.state();
    assert!(state.localised && state.mocap.corrections == 1, "{state:?}");
    assert!(state.estimate.theta.abs() < 1e-3, "{:?}", state.estimate);
    // The controller runs on the next odometry report; the command goes out at 100 ms.
    io.serial_to_firmware.extend(odometer.report(0.0));
    firmware.poll(ms(20), &mut io);
    io.take_serial();
    firmware.poll(ms(100), &mut io);
    let [command] = commands(&io.take_serial())[..] else {
        panic!("one command at 100 ms");
    };
    assert!(
        command.left_rpm > 100.0 && (command.left_rpm - command.right_rpm).abs() < 1.0,
        "{command:?}"
    );
}

#[test]
fn frozen_zero_and_missing_poses_are_skipped_and_counted() {
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    let mut t = 0;
    let mut answer = |firmware: &mut Firmware, io: &mut MemoryIo, reply: &[u8]| {
        // Each request follows a report (or the 120 ms fallback).
        io.serial_to_firmware.extend(odometer.report(0.01));
        for _ in 0..200 {
            t += 1;
            firmware.poll(ms(t), io);
            if !io.take_robotat().is_empty() {
                io.robotat_to_firmware.extend(reply);
                t += 2;
                firmware.poll(ms(t), io);
                return;
            }
        }
        panic!("no request within 200 ms at {t} ms");
    };
    let fresh = pose_reply(0.5, 0.5, 1.0);
    answer(&mut firmware, &mut io, &fresh);
    answer(&mut firmware, &mut io, &fresh);
    answer(&mut firmware, &mut io, b"[0,0,0,0,0,0,0]");
    answer(&mut firmware, &mut io, br#"{"data":[]}"#);
    answer(&mut firmware, &mut io, b"not json at all");
    let estimate = firmware.state().estimate;
    answer(&mut firmware, &mut io, &pose_reply(0.6, 0.5, 1.0));
    let mocap = firmware.state().mocap;
    assert_eq!(
        (
            mocap.corrections,
            mocap.frozen,
            mocap.untracked,
            mocap.malformed
        ),
        (2, 1, 2, 1),
        "{mocap:?}"
    );
    assert_eq!(mocap.replies, 6);
    // The skipped ones left the estimate to odometry; the fresh one moved it.
    assert!((firmware.state().estimate.x - estimate.x).abs() > 0.05);
}

#[test]
fn a_missing_reply_times_out_after_a_second_and_odometry_carries_on() {
    // the published client: one request at a time, awaited for the whole timeout
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig {
        robotat_retry_ms: 0,
        ..FirmwareConfig::default()
    });
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    firmware.poll(ms(3), &mut io);
    io.take_robotat();
    // The next request (the 120 ms fallback without reports), then silence.
    let mut t = 3;
    while io.take_robotat().is_empty() {
        t += 1;
        assert!(t < 200, "no second request");
        firmware.poll(ms(t), &mut io);
    }
    let asked_at = t;
    let requests = firmware.state().mocap.requests;
    for _ in 0..10 {
        io.serial_to_firmware.extend(odometer.report(0.01));
        run(&mut firmware, &mut io, t + 1, t + 99);
        t += 99;
    }
    run(&mut firmware, &mut io, t + 1, asked_at + 999);
    let state = firmware.state();
    assert_eq!(state.mocap.timeouts, 0, "not before 1 s");
    assert_eq!(state.mocap.requests, requests, "one request outstanding");
    assert!(
        (state.estimate.x - 0.1).abs() < 1e-9,
        "odometry carried on: {:?}",
        state.estimate
    );
    firmware.poll(ms(asked_at + 1000), &mut io);
    let state = firmware.state();
    assert_eq!(state.mocap.timeouts, 1);
    assert_eq!(state.mocap.requests, requests + 1, "asks again at once");
}

/// Polls every millisecond from `from` to `to`, a report of `drho` every 100 ms (at
/// multiples of 100 ms); the times at which a pose request went out.
fn drive(
    firmware: &mut Firmware,
    io: &mut MemoryIo,
    odometer: &mut Odometer,
    drho: f64,
    from: u64,
    to: u64,
) -> Vec<u64> {
    let mut asked = Vec::new();
    for t in from..=to {
        if t % 100 == 0 {
            io.serial_to_firmware.extend(odometer.report(drho));
        }
        firmware.poll(ms(t), io);
        let requests = io.take_robotat();
        if !requests.is_empty() {
            assert_eq!(requests, REQUEST, "one request at {t} ms");
            asked.push(t);
        }
    }
    asked
}

/// A firmware of `config` that asked at 0 ms and was answered at 1 ms with the robot at rest
/// at the origin: localised, reports every 100 ms from then on.
fn localised_at_rest(config: FirmwareConfig) -> (Firmware, MemoryIo, Odometer) {
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    drive(&mut firmware, &mut io, &mut odometer, 0.0, 0, 0);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.0, 1, 99);
    (firmware, io, odometer)
}

#[test]
fn a_dropped_reply_is_asked_for_again_after_the_retry_deadline() {
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig {
        first_goal: Point { x: 5.0, y: 0.0 },
        ..FirmwareConfig::default()
    });
    let mut io = MemoryIo::new();
    // localised at rest, then driving 0.05 m per 100 ms report, a request with each
    assert_eq!(drive(&mut firmware, &mut io, &mut odometer, 0.0, 0, 0), [0]);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.0, 1, 99);
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 100, 100),
        [100]
    );
    // the request at 100 ms is dropped: the next report (200 ms) is within the 150 ms
    // retry deadline, the one after (300 ms) is past it
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 101, 299),
        [0u64; 0]
    );
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 300, 300),
        [300]
    );
    let mocap = firmware.state().mocap;
    assert_eq!((mocap.requests, mocap.retries, mocap.timeouts), (3, 1, 0));
    // the retry's reply (the robot at 0.15 m): lined up with the first request it would be
    // 0.1 m ahead of the estimate, with the retry it fits — so the first one was dropped
    io.robotat_to_firmware.extend(pose_reply(0.15, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.05, 301, 301);
    let state = firmware.state();
    assert_eq!((state.mocap.replies, state.mocap.corrections), (2, 2));
    assert_eq!(state.mocap.timeouts, 1, "{:?}", state.mocap);
    assert!(
        (state.estimate.x - 0.15).abs() < 0.005,
        "{:?}",
        state.estimate
    );
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 302, 400),
        [400],
        "nothing outstanding: the next request with the next report"
    );
    // the published client waits the whole second instead
    let mut odometer = Odometer::default();
    let mut published = Firmware::new(FirmwareConfig {
        robotat_retry_ms: 0,
        ..FirmwareConfig::default()
    });
    let mut io = MemoryIo::new();
    drive(&mut published, &mut io, &mut odometer, 0.0, 0, 0);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    let asked = drive(&mut published, &mut io, &mut odometer, 0.0, 1, 1200);
    assert_eq!(
        asked,
        [100, 1100],
        "the second request waits out the timeout"
    );
}

/// At rest: a request at 100 ms dropped, its retry at 300 ms answered a millisecond later
/// with the robot at `(x, 0)`; the times at which requests went out from then to 1 s.
fn requests_after_a_retry_answered_at_rest(x: f64) -> Vec<u64> {
    let (mut firmware, mut io, mut odometer) = localised_at_rest(FirmwareConfig::default());
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.0, 100, 300),
        [100, 300]
    );
    io.robotat_to_firmware.extend(pose_reply(x, 0.0, 3.2));
    let asked = drive(&mut firmware, &mut io, &mut odometer, 0.0, 301, 1000);
    assert_eq!(firmware.state().mocap.replies, 2);
    asked
}

#[test]
fn a_retry_answered_at_rest_is_timed_from_the_retry() {
    // standing still, both outstanding requests fit the reply alike. A fresh pose (1 mm
    // from the last, within the 1 cm match margin of both requests) is taken for the
    // request whose round trip is the usual one: the retry (1 ms, as the first reply's),
    // not the first (201 ms); nothing is left outstanding and the next request goes with
    // the next report and every 200 ms after.
    assert_eq!(
        requests_after_a_retry_answered_at_rest(0.001),
        [400, 600, 800, 1000]
    );
    // the very same pose as before (a frozen marker's reply, no pose to tell by): taken for
    // the oldest, so the retry is awaited still; timed from the oldest, the drop and its
    // retry would read as one 201 ms round trip and the retry deadline would be twice that
    // (the next retry at the first report past 702 ms: 800 ms). Timed from the retry
    // (1 ms), it is asked for again at the first report past 450 ms and every 200 ms after.
    assert_eq!(
        requests_after_a_retry_answered_at_rest(0.0),
        [500, 700, 900]
    );
}

#[test]
fn a_late_reply_answers_the_older_request_it_fits() {
    // the robot drives 0.05 m per report; the first request's reply comes late, after the
    // retry went out: lined up with the older request it fits the estimate, with the newer
    // one it would be 0.05 m behind
    let (mut firmware, mut io, mut odometer) = localised_at_rest(FirmwareConfig {
        stale_pose_stop_m: 0.0,
        ..FirmwareConfig::default()
    });
    assert!(firmware.state().localised);
    // estimate x at each report: 0.05 per report from 100 ms on; request at 100 ms (x 0.05),
    // its retry at 300 ms (x 0.15); the late reply is the truth at 100 ms
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 100, 300),
        [100, 300]
    );
    let before = firmware.state().estimate;
    io.robotat_to_firmware.extend(pose_reply(0.05, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.05, 301, 301);
    let state = firmware.state();
    assert_eq!(
        (state.mocap.corrections, state.mocap.timeouts),
        (2, 0),
        "{:?}",
        state.mocap
    );
    assert!(
        (state.estimate.x - before.x).abs() < 0.005,
        "taken for the older request: no jump ({:?} → {:?})",
        before,
        state.estimate
    );
    // its retry is still awaited and answered in turn
    io.robotat_to_firmware.extend(pose_reply(0.15, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.05, 302, 302);
    let state = firmware.state();
    assert_eq!(state.mocap.corrections, 3, "{:?}", state.mocap);
    assert!(
        (state.estimate.x - before.x).abs() < 0.005,
        "{:?}",
        state.estimate
    );
}

#[test]
fn a_reply_that_fits_two_requests_alike_is_taken_for_the_one_with_the_usual_round_trip() {
    // the robot drives 0.05 m per report, but the estimate has drifted: the reply to the
    // retry (sent at 300 ms, the estimate then at x 0.15) puts the robot at x 0.10, so
    // lined up with the first request (100 ms, x 0.05) it would be 0.05 m ahead of the
    // estimate and with the retry 0.05 m behind — the poses do not tell them apart. The
    // round trips do: the replies so far came within a millisecond, and this one came a
    // millisecond after the retry, 201 ms after the first request.
    let (before, after, mocap) = reply_fitting_both_requests_alike();
    assert_eq!((mocap.corrections, mocap.timeouts), (2, 1), "{mocap:?}");
    assert!(
        after < before - 0.01,
        "taken for the retry: pulled back toward 0.10 (x {before} → {after}); taken for the \
         first request it would have been pushed on toward 0.20"
    );
}

/// Localised at rest, then driving 0.05 m per report with requests at 100 ms and (the
/// first dropped) 300 ms; a reply putting the robot at x 0.10 arrives a millisecond after
/// the retry. The estimate's x before and after it, and the counters.
fn reply_fitting_both_requests_alike() -> (f64, f64, robotat_firmware::MocapCounters) {
    let (mut firmware, mut io, mut odometer) = localised_at_rest(FirmwareConfig {
        stale_pose_stop_m: 0.0,
        ..FirmwareConfig::default()
    });
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 100, 300),
        [100, 300]
    );
    let before = firmware.state().estimate.x;
    io.robotat_to_firmware.extend(pose_reply(0.10, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.0, 301, 301);
    let state = firmware.state();
    (before, state.estimate.x, state.mocap)
}

#[test]
fn a_reply_taken_for_the_request_after_its_own_is_caught_at_the_next_reply() {
    // at rest, the request at 100 ms is answered late, a millisecond after its retry at
    // 300 ms: both fit alike and the usual round trip (1 ms) says the retry — a slip, the
    // reply was the first request's. The robot then drives 0.05 m per report, and the
    // retry's own reply (the robot at rest, x 0) comes after the next request (400 ms, x
    // 0.05): taken for that one it would pull the estimate back 0.05 m; it fits the retry
    // it answers, and the matching catches up.
    let (mut firmware, mut io, mut odometer) = localised_at_rest(FirmwareConfig {
        first_goal: Point { x: 5.0, y: 0.0 },
        stale_pose_stop_m: 0.0,
        ..FirmwareConfig::default()
    });
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.0, 100, 300),
        [100, 300]
    );
    // (a millimetre from the last pose: the same pose again would be a frozen marker's)
    io.robotat_to_firmware.extend(pose_reply(0.001, 0.0, 3.2));
    assert_eq!(
        drive(&mut firmware, &mut io, &mut odometer, 0.05, 301, 400),
        [400],
        "nothing outstanding after the slip: the next request when one is due"
    );
    let before = firmware.state().estimate.x;
    io.robotat_to_firmware.extend(pose_reply(0.002, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.05, 401, 401);
    let state = firmware.state();
    assert_eq!(state.mocap.rematched, 1, "{:?}", state.mocap);
    assert!(
        (state.estimate.x - before).abs() < 0.005,
        "taken for the retry it answers: no jump (x {before} → {})",
        state.estimate.x
    );
    // the request at 400 ms is still awaited, and its reply is taken for it
    io.robotat_to_firmware.extend(pose_reply(0.05, 0.0, 3.2));
    drive(&mut firmware, &mut io, &mut odometer, 0.05, 402, 402);
    let state = firmware.state();
    assert_eq!(
        (
            state.mocap.replies,
            state.mocap.rematched,
            state.mocap.corrections
        ),
        (4, 1, 4),
        "{:?}",
        state.mocap
    );
    assert!(
        (state.estimate.x - before).abs() < 0.005,
        "{:?}",
        state.estimate
    );
}

#[test]
fn a_stale_pose_slows_then_stops_the_robot_and_it_retraces_its_steps() {
    let (mut firmware, mut io, mut odometer) = localised_at_rest(FirmwareConfig {
        first_goal: Point { x: 5.0, y: 0.0 },
        stale_pose_stop_m: 0.4,
        ..FirmwareConfig::default()
    });
    io.take_serial();
    // no more replies; the robot reports 0.06 m per 100 ms until it stops (one command per
    // 100 ms block, sent after that block's report)
    let (mut forward, mut back) = (Vec::new(), Vec::new());
    let mut t = 100;
    while back.is_empty() {
        let retraced = firmware.state().mocap.retrace_steps;
        drive(&mut firmware, &mut io, &mut odometer, 0.06, t, t + 99);
        let sent = commands(&io.take_serial());
        assert_eq!(sent.len(), 1);
        if firmware.state().mocap.retrace_steps > retraced {
            back.extend(sent);
        } else {
            forward.extend(sent);
        }
        t += 100;
        assert!(t < 2000, "{:?}", firmware.state());
    }
    assert_eq!(forward.len(), 6, "0.42 m after the 7th report: {forward:?}");
    assert!(
        forward[0].left_rpm > 250.0,
        "full speed at first: {forward:?}"
    );
    assert!(
        forward[5].left_rpm < 0.3 * forward[0].left_rpm,
        "slowed past 0.2 m: {forward:?}"
    );
    assert!(firmware.state().mocap.stale_pose_slowdowns > 0);
    // stopped: for a second nothing, then the commands since the last correction, newest
    // first, negated, then none
    drive(&mut firmware, &mut io, &mut odometer, 0.0, t, t + 1599);
    back.extend(commands(&io.take_serial()));
    let waited = back.len() - back.iter().skip_while(|c| c.left_rpm == 0.0).count();
    assert_eq!(waited, 10, "{back:?}");
    back.drain(..waited);
    for (i, command) in back.iter().enumerate() {
        let expected = match forward.len().checked_sub(i + 1) {
            Some(j) => (-forward[j].left_rpm, -forward[j].right_rpm),
            None => (0.0, 0.0),
        };
        assert_eq!((command.left_rpm, command.right_rpm), expected, "step {i}");
    }
    assert_eq!(back.len(), 7, "six undone, then none");
    // a pose: driving on at full speed
    io.robotat_to_firmware.extend(pose_reply(0.3, 0.0, 3.2));
    drive(
        &mut firmware,
        &mut io,
        &mut odometer,
        0.0,
        t + 1600,
        t + 1799,
    );
    assert_eq!(firmware.state().dead_reckoned_m, 0.0);
    let on = commands(&io.take_serial());
    assert!(on.last().unwrap().left_rpm > 250.0, "{on:?}");
}

#[test]
fn a_split_reply_is_reassembled_and_a_late_one_discarded() {
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    let reply = pose_reply(0.25, -0.5, 3.2);
    io.robotat_to_firmware.extend(&reply[..10]);
    firmware.poll(ms(1), &mut io);
    assert_eq!(firmware.state().mocap.replies, 0);
    io.robotat_to_firmware.extend(&reply[10..]);
    firmware.poll(ms(2), &mut io);
    assert_eq!(firmware.state().mocap.corrections, 1);
    assert!((firmware.state().estimate.x - 0.25).abs() < 1e-6);
    // Bytes with no request outstanding are dropped, not taken for the next reply.
    io.robotat_to_firmware.extend(b"[9,9,0");
    firmware.poll(ms(50), &mut io);
    assert!(io.robotat_to_firmware.is_empty());
}

#[test]
fn the_robotat_link_reconnects_with_backoff() {
    let config = FirmwareConfig {
        reconnect_initial_ms: 500,
        reconnect_max_ms: 2000,
        ..FirmwareConfig::default()
    };
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    io.robotat_reachable = false;
    run(&mut firmware, &mut io, 0, 4000);
    // Attempts at 0, 0.5, 1.5, 3.5 s (waits 0.5, 1, 2, then capped at 2).
    let state = firmware.state();
    assert_eq!(state.mocap.connect_failures, 4, "{:?}", state.mocap);
    assert!(!state.robotat_connected);
    assert_eq!(
        io.take_serial().len() / 11,
        41,
        "commands go on without the server"
    );
    io.robotat_reachable = true;
    run(&mut firmware, &mut io, 4001, 5600);
    assert_eq!(firmware.state().mocap.connects, 1);
    assert!(firmware.state().robotat_connected);
    // The server drops the connection: the next read fails, the firmware reconnects.
    io.close_robotat();
    run(&mut firmware, &mut io, 5601, 6400);
    let mocap = firmware.state().mocap;
    assert_eq!(mocap.disconnects, 1, "{mocap:?}");
    assert_eq!(
        mocap.connects, 2,
        "back after the initial backoff: {mocap:?}"
    );
}

#[test]
fn serial_errors_are_counted_and_the_firmware_resumes() {
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    io.serial_fault = Some(io::ErrorKind::BrokenPipe);
    run(&mut firmware, &mut io, 0, 300);
    io.serial_to_firmware.extend(odometer.report(0.02));
    run(&mut firmware, &mut io, 301, 400);
    let serial = firmware.state().serial;
    assert_eq!(serial.read_errors + serial.write_errors, 1, "{serial:?}");
    assert_eq!(serial.reports, 1);
    assert!(serial.commands_sent >= 3);
}

#[test]
fn waypoints_replace_the_goal_however_the_packets_fall() {
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    let points = [
        Point { x: 0.5, y: 0.25 },
        Point { x: 0.75, y: 0.5 },
        Point { x: 1.0, y: 0.75 },
    ];
    let mut bytes = Vec::new();
    for p in points {
        bytes.extend_from_slice(&encode_waypoint(p));
    }
    firmware.poll(ms(0), &mut io);
    // Two records coalesced plus half of the third.
    io.waypoints_to_firmware.extend(&bytes[..20]);
    firmware.poll(ms(1), &mut io);
    assert_eq!(firmware.state().goal, points[1]);
    io.waypoints_to_firmware.extend(&bytes[20..]);
    firmware.poll(ms(2), &mut io);
    assert_eq!(firmware.state().goal, points[2]);
    assert_eq!(firmware.state().links.waypoints, 3);
    // A client that leaves mid-record: the partial record is dropped.
    io.waypoints_to_firmware.extend(&bytes[..4]);
    firmware.poll(ms(3), &mut io);
    io.waypoint_client_dropped = true;
    firmware.poll(ms(4), &mut io);
    io.waypoints_to_firmware.extend(&bytes[..8]);
    firmware.poll(ms(5), &mut io);
    assert_eq!(firmware.state().goal, points[0]);
    assert_eq!(firmware.state().links.waypoint_client_drops, 1);
    let telemetry = io.take_telemetry();
    let first: serde_json::Value = serde_json::from_slice(&telemetry[0]).unwrap();
    assert_eq!(
        (first["xg"].as_f64(), first["yg"].as_f64()),
        (Some(0.0), Some(0.0)),
        "the first goal at 0 ms"
    );
    firmware.poll(ms(100), &mut io);
    let telemetry = io.take_telemetry();
    let next: serde_json::Value = serde_json::from_slice(&telemetry[0]).unwrap();
    assert_eq!(
        (next["xg"].as_f64(), next["yg"].as_f64()),
        (Some(0.5), Some(0.25)),
        "the latest waypoint"
    );
}

/// The wheel commands of a firmware localised at rest at the origin, driving toward a goal
/// 0.35 m ahead with reports every 200 ms (twice the command period), each reporting the
/// motion the commands sent since the last one stand for; no mocap replies after the first.
fn commands_between_slow_reports(predict_between_reports: bool) -> Vec<WheelCommand> {
    let config = FirmwareConfig {
        first_goal: Point { x: 0.35, y: 0.0 },
        predict_between_reports,
        ..FirmwareConfig::default()
    };
    let geometry = config.geometry;
    let (mut firmware, mut io, mut odometer) = localised_at_rest(config);
    io.take_serial();
    let mut sent = Vec::new();
    let mut rolled = 0.0;
    for t in 100..=1000 {
        if t % 200 == 0 {
            io.serial_to_firmware.extend(odometer.report(rolled));
            rolled = 0.0;
        }
        firmware.poll(ms(t), &mut io);
        io.take_robotat();
        for command in commands(&io.take_serial()) {
            let twist = geometry.twist(robotat_firmware::control::WheelSpeeds {
                left_rpm: command.left_rpm.into(),
                right_rpm: command.right_rpm.into(),
            });
            rolled += twist.v * 0.1;
            sent.push(command);
        }
    }
    assert_eq!(sent.len(), 10, "commands at 100, 200, …, 1000 ms");
    sent
}

#[test]
fn between_slow_reports_the_controller_acts_on_the_estimate_carried_by_the_commands() {
    // commands at 200, 400, … ms follow a report; those at 300, 500, … ms have none since
    let carried = commands_between_slow_reports(true);
    let repeated = commands_between_slow_reports(false);
    for i in [1, 3, 5] {
        assert_eq!(
            repeated[i + 1],
            repeated[i],
            "without: the command after a tick with no report repeats the last one"
        );
        // with: the robot is carried on by the command it was sent, nearer the goal, and
        // the field PID slows as the goal nears
        assert!(
            carried[i + 1].left_rpm < carried[i].left_rpm - 1.0,
            "tick {}: {:?} then {:?}",
            i + 1,
            carried[i],
            carried[i + 1]
        );
    }
    assert!(carried[1].left_rpm > 100.0, "{carried:?}");
    // by how much: the field PID's speed v = vMax(1 − e^(−α d²)) (vMax 0.5 m/s, α 50) tells
    // the distance d to the goal it was computed at; between a report's tick and the next
    // the estimate is carried by the command in force since the report, ≈ v · 0.1 s
    let geometry = FirmwareConfig::default().geometry;
    let speed = |c: &WheelCommand| {
        geometry
            .twist(robotat_firmware::control::WheelSpeeds {
                left_rpm: c.left_rpm.into(),
                right_rpm: c.right_rpm.into(),
            })
            .v
    };
    let to_goal = |v: f64| (-(1.0 - v / 0.5).ln() / 50.0).sqrt();
    for i in [1, 3] {
        let (v, v_next) = (speed(&carried[i]), speed(&carried[i + 1]));
        let moved = to_goal(v) - to_goal(v_next);
        assert!(
            (moved - v * 0.1).abs() < 0.01,
            "tick {}: carried {moved} m, commanded {} m",
            i + 1,
            v * 0.1
        );
    }
}

#[test]
fn without_odometry_the_controller_runs_on_the_mocap_estimate() {
    let config = FirmwareConfig {
        first_goal: Point { x: 1.0, y: 0.0 },
        ..FirmwareConfig::default()
    };
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    run(&mut firmware, &mut io, 1, 400);
    let state = firmware.state();
    assert!(state.serial.stale_odometry_steps >= 1, "{:?}", state.serial);
    assert!(state.wheels.left_rpm > 100.0, "{:?}", state.wheels);
}

#[test]
fn the_pose_request_follows_an_odometry_report_not_the_clock() {
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    assert_eq!(io.take_robotat().len(), 27, "first request at once");
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    // A report soon after the request is too early to trigger the next one.
    io.serial_to_firmware.extend(odometer.report(0.0));
    firmware.poll(ms(2), &mut io);
    // Polls between reports send nothing, even once 80 ms have passed.
    for t in [50, 85, 99] {
        firmware.poll(ms(t), &mut io);
        assert!(io.take_robotat().is_empty(), "no request at {t} ms");
    }
    io.serial_to_firmware.extend(odometer.report(0.01));
    firmware.poll(ms(101), &mut io);
    assert_eq!(io.take_robotat(), REQUEST, "request with the report");
    // Without reports, the fallback period (120 ms) still asks.
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    firmware.poll(ms(103), &mut io);
    firmware.poll(ms(220), &mut io);
    assert!(io.take_robotat().is_empty());
    firmware.poll(ms(221), &mut io);
    assert!(!io.take_robotat().is_empty(), "fallback at 101 + 120 ms");
}

#[test]
fn an_unvalidated_bad_config_keeps_the_wheels_stopped() {
    let mut odometer = Odometer::default();
    let config = FirmwareConfig {
        v_max: f64::NAN,
        first_goal: Point { x: 1.0, y: 0.0 },
        ..FirmwareConfig::default()
    };
    assert!(config.validate().is_err());
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
    io.serial_to_firmware.extend(odometer.report(0.0));
    firmware.poll(ms(5), &mut io);
    firmware.poll(ms(100), &mut io);
    let commands = commands(&io.take_serial());
    assert_eq!(commands.len(), 2, "at 0 and 100 ms");
    for wheels in commands {
        assert_eq!((wheels.left_rpm, wheels.right_rpm), (0.0, 0.0));
    }
}

/// After a lost line, a line whose 32U4 pose is corrupted (here y 0.99 m off, as a dropped digit
/// did in the search, `"y":104.6` for 1040.6):
/// its deltas are taken but not its pose, so the next good line brings back the lost line's
/// motion; the published form takes the bad pose as the reference and loses it (and the
/// next line's too).
#[test]
fn the_motion_of_lost_lines_comes_back_after_a_corrupted_pose() {
    let estimate_after = |catch_up: bool| {
        let mut odometer = Odometer::default();
        let mut firmware = Firmware::new(FirmwareConfig {
            first_goal: Point { x: 5.0, y: 0.0 },
            odometry_catch_up: catch_up,
            ..FirmwareConfig::default()
        });
        let mut io = MemoryIo::new();
        firmware.poll(ms(0), &mut io);
        io.robotat_to_firmware.extend(pose_reply(0.0, 0.0, 3.2));
        run(&mut firmware, &mut io, 1, 99);
        for (i, t) in (100..=500).step_by(100).enumerate() {
            let mut line = odometer.report(0.05);
            match i {
                1 => line.retain(|&b| b != b','), // unreadable: lost
                2 => {
                    let text = String::from_utf8(line).unwrap();
                    let y = text.find("\"y\":").expect("a y field") + 4;
                    line = format!("{}99{}", &text[..y], &text[y..]).into_bytes();
                }
                _ => {}
            }
            io.serial_to_firmware.extend(line);
            run(&mut firmware, &mut io, t, t + 99);
        }
        let state = firmware.state();
        assert_eq!(
            state.mocap.corrections, 1,
            "no more poses: {:?}",
            state.mocap
        );
        state.estimate.x
    };
    let caught_up = estimate_after(true);
    assert!(
        (caught_up - 0.25).abs() < 0.005,
        "all five lines' motion: {caught_up}"
    );
    let published = estimate_after(false);
    assert!(
        (published - 0.15).abs() < 0.005,
        "the lost line's and the next one's motion lost: {published}"
    );
}

/// fake-robotat's tilt fault (a tracked body's row leaning 45°, SPEC §3a: clients reject
/// poses tilted more than 30°) reaches the firmware through the server core and is refused:
/// every tilted row is counted malformed and corrects nothing, every upright one corrects.
/// The estimate after a first report at rest, a lost line and then `line`, a report
/// 0.2 s after the first (the firmware at rest: no command moves it, so the screens allow
/// 0.5 m/s and 5 rad/s of slack).
fn estimate_after_a_lost_line_and(line: &str) -> robotat_firmware::control::Pose {
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    let at_rest = r#"{"x":0.0,"y":0.0,"theta":0.0000,"drho":0.00000,"dtheta":0.00000}"#;
    for (t, bytes) in [(10, at_rest), (110, "{\"x\":1"), (210, line)] {
        run(&mut firmware, &mut io, t - 9, t - 1);
        io.serial_to_firmware.extend(bytes.as_bytes());
        io.serial_to_firmware.push_back(b'\n');
        firmware.poll(ms(t), &mut io);
    }
    let state = firmware.state();
    assert_eq!(state.serial.bad_reports, 1, "{:?}", state.serial);
    state.estimate
}

#[test]
fn after_a_lost_line_the_lost_part_of_a_span_must_be_a_motion_the_robot_can_have_made() {
    // the lost line's share of the span (0.04 m of 0.08) fits its 0.1 s: the catch-up
    // brings it back
    let caught_up = estimate_after_a_lost_line_and(
        r#"{"x":80.0,"y":0.0,"theta":0.0000,"drho":0.04000,"dtheta":0.00000}"#,
    );
    assert!((caught_up.x - 0.08).abs() < 1e-9, "{caught_up:?}");
    // a span of 1 rad fits 0.2 s, but with the report's own −0.5 rad the lost line would
    // have turned 1.5 rad in 0.1 s (a corrupted theta): only the report's deltas are taken
    let screened = estimate_after_a_lost_line_and(
        r#"{"x":0.0,"y":0.0,"theta":1.0000,"drho":0.00000,"dtheta":-0.50000}"#,
    );
    assert!((screened.theta + 0.5).abs() < 1e-9, "{screened:?}");
}

#[test]
fn tilted_poses_from_the_servers_tilt_fault_are_refused_and_counted() {
    let mut config = RobotatConfig {
        greeting: false,
        ..RobotatConfig::default()
    };
    config.mocap.visibility = VisibilityMode::Everywhere;
    config.mocap.agents.push(AgentConfig {
        id: 125,
        ..AgentConfig::default()
    });
    config.faults.tilt_probability = 0.4;
    let mut robotat = Robotat::new(config, 7).expect("valid mocap config");
    let mut poses = ScriptedPoses::new();
    poses.insert(
        125,
        Motion::Static(PlanarPose {
            x: 0.5,
            y: 0.5,
            yaw: 1.0,
        }),
    );
    let mut session = robotat.session();
    let mut odometer = Odometer::default();
    let mut firmware = Firmware::new(FirmwareConfig::default());
    let mut io = MemoryIo::new();
    let mut replies = 0;
    for t in 0..=6_000 {
        if t % 100 == 50 {
            io.serial_to_firmware.extend(odometer.report(0.0));
        }
        firmware.poll(ms(t), &mut io);
        let request = io.take_robotat();
        if request.is_empty() {
            continue;
        }
        for outcome in session.receive(&mut robotat, &mut poses, ms(t), &request) {
            if let Outcome::Reply { bytes, .. } = outcome {
                io.robotat_to_firmware.extend(bytes);
                replies += 1;
            }
        }
    }
    let tilted = robotat.counters().tilted;
    let mocap = firmware.state().mocap;
    assert!(
        replies > 40 && tilted > 10,
        "{replies} replies, {tilted} tilted"
    );
    assert_eq!(
        mocap.malformed, tilted,
        "each tilted row refused: {mocap:?}"
    );
    assert_eq!(mocap.frozen + mocap.untracked, 0, "{mocap:?}");
    assert_eq!(mocap.corrections, mocap.replies - tilted, "{mocap:?}");
}
