//! Snapshot regression: the rounded summaries of the three validation routes
//! with the reference firmware, and the event log of a faulted run. A change
//! in any component that moves these figures shows up as a snapshot diff to
//! review (`cargo insta review`).

use rig_tests::{assert_clean_completed_run, scenario};

#[test]
fn route_summaries() {
    for n in 1..=3 {
        let summary = scenario(&format!("route{n}"), &[]).run().unwrap();
        insta::assert_json_snapshot!(format!("route{n}_summary"), summary.rounded(3));
        assert_clean_completed_run(&summary, &track::Route::builtin(n).unwrap());
        // the reference firmware reports the pose at its last odometry report, one command
        // period (100 ms) old: allowed for, what is left of the estimate's error is small
        let lag = summary.estimate_lag_s.expect("telemetry came");
        assert!((0.05..=0.15).contains(&lag), "estimate age {lag} s");
        let (now, at_lag) = (
            summary.estimate_error_m.unwrap(),
            summary.estimate_error_at_lag_m.unwrap(),
        );
        assert!(
            at_lag.mean < now.mean / 3.0 && at_lag.max < 0.02,
            "at its age {at_lag:?}, at the same instant {now:?}"
        );
    }
}

/// The run's events as (time, text).
fn events(log: &[String]) -> Vec<(f64, &str)> {
    log.iter()
        .map(|line| {
            let (t, text) = line.trim_start().split_once(' ').expect("`t event`");
            (t.parse().expect("the event's time"), text)
        })
        .collect()
}

/// The times of the events that start with `what`.
fn times_of(events: &[(f64, &str)], what: &str) -> Vec<f64> {
    events
        .iter()
        .filter(|(_, e)| e.starts_with(what))
        .map(|(t, _)| *t)
        .collect()
}

/// The published Robotat client (one request at a time, its reply awaited for 1 s), no
/// safety stop, no odometry catch-up, the field EKF's heading noise, a mocap pose taken back
/// with the newest command alone, one controller step per report, a partial pose read as
/// zeros: the event log is the one of the firmware before those settings, unchanged.
const PUBLISHED: [&str; 7] = [
    "firmware.robotat_retry_ms=0",
    "firmware.stale_pose_stop_m=0",
    "firmware.odometry_catch_up=false",
    "firmware.ekf.heading_drift_rad_per_m=0",
    "firmware.lead_by_commands=false",
    "firmware.predict_between_reports=false",
    "firmware.refuse_partial_pose=false",
];

#[test]
fn faulted_run_event_log() {
    let run = scenario("faulted-route1", &PUBLISHED).run_full().unwrap();
    let log = run.event_log();
    insta::assert_snapshot!("faulted_route1_events", log.join("\n"));
    let s = &run.summary;
    assert!(s.mocap.dropped > 0, "drops were injected: {s:?}");
    assert!(
        s.serial.decode_errors == 0,
        "bit flips hit reports, not commands: {s:?}"
    );
    // independent of the snapshot: what the faults did, as the log shows it
    let events = events(&log);
    let at = |what: &str| times_of(&events, what);
    let near = |times: &[f64], t: f64| times.iter().any(|u| (u - t).abs() < 0.05);
    let timeouts = at("firmware: pose reply timed out");
    // a dropped reply, or the stall (3–4 s), times out 1 s after the request
    let drops = at("robotat: reply dropped");
    assert_eq!(drops.len() as u64, s.mocap.dropped);
    for t in drops.iter().filter(|t| **t + 1.0 < s.duration_s) {
        assert!(
            near(&timeouts, t + 1.0),
            "drop at {t} s: timeouts {timeouts:?}"
        );
    }
    // the first request inside the stall (3–4 s): the firmware asks once a report is in, a
    // command's and a report's wire time (6.6 ms) after its 100 ms tick — or, when it was
    // waiting out a dropped reply as the stall began, when that wait ends (1 s after the drop)
    let stalled = at("robotat: stalled");
    assert!(
        stalled.len() == 1
            && ((3.0..3.05).contains(&stalled[0])
                || (stalled[0] < 4.0 && near(&drops, stalled[0] - 1.0))),
        "{stalled:?}, drops {drops:?}"
    );
    assert!(near(&timeouts, stalled[0] + 1.0), "{timeouts:?}");
    assert_eq!(timeouts.len(), drops.len() + 1, "nothing else timed out");
    // the reset is followed by the firmware's reconnect within a second
    let [reset] = at("robotat: connection reset")[..] else {
        panic!("one reset: {log:#?}");
    };
    assert!(
        at("robotat: firmware connected")
            .iter()
            .any(|t| *t > reset && *t < reset + 1.0),
        "{log:#?}"
    );
    // the firmware refuses only damaged odometry: each bad report within 0.3 s of a serial fault
    let faults = at("3pi: Fault");
    let bad = at("firmware: bad odometry report");
    assert!(!bad.is_empty() && faults.len() >= 7, "{log:#?}");
    for t in bad {
        assert!(
            faults.iter().any(|f| *f <= t + 1e-9 && t - f < 0.3),
            "bad report at {t} s with no fault before it: {faults:?}"
        );
    }
}

/// The same faulted run with the reference firmware's defaults: a dropped reply is asked for
/// again after 150 ms, so each drop is given up (the retry's reply answers, the dropped
/// request is done with) a retry later, not a second later.
#[test]
fn faulted_run_event_log_with_retries() {
    let run = scenario("faulted-route1", &[]).run_full().unwrap();
    let log = run.event_log();
    insta::assert_snapshot!("faulted_route1_events_retries", log.join("\n"));
    let s = &run.summary;
    assert_eq!(
        s.verdict,
        hil_runner::verdict::Verdict::Passed,
        "{}",
        s.cause
    );
    let events = events(&log);
    let at = |what: &str| times_of(&events, what);
    let timeouts = at("firmware: pose reply timed out");
    let drops = at("robotat: reply dropped");
    assert!(drops.len() >= 5, "{log:#?}");
    for &d in drops.iter().filter(|d| **d + 0.5 < s.duration_s) {
        let given_up = timeouts.iter().any(|t| *t > d && *t <= d + 0.35);
        let dropped_again = drops.iter().any(|t| *t > d && *t <= d + 0.35);
        assert!(
            given_up || dropped_again,
            "drop at {d} s: timeouts {timeouts:?}"
        );
    }
    // and nothing else is given up but the requests that met the stall (3–4 s), a second on
    for &t in &timeouts {
        let after_a_drop = drops.iter().any(|d| t > *d && t <= d + 0.35);
        let the_stall = (4.0..4.6).contains(&t);
        assert!(
            after_a_drop || the_stall,
            "timeout at {t} s: drops {drops:?}"
        );
    }
    // during the stall (3–4 s) the firmware keeps asking: more than one request met it
    assert!(at("robotat: stalled").len() > 1, "{log:#?}");
}
