//! Snapshot regression: the rounded summaries of the three validation routes
//! with the reference firmware, and the event log of a faulted run. A change
//! in any component that moves these figures shows up as a snapshot diff to
//! review (`cargo insta review`).

use rig_tests::scenario;

#[test]
fn route_summaries() {
    for n in 1..=3 {
        let summary = scenario(&format!("route{n}"), &[]).run().unwrap();
        insta::assert_json_snapshot!(format!("route{n}_summary"), summary.rounded(3));
    }
}

#[test]
fn faulted_run_event_log() {
    let run = scenario("faulted-route1", &[]).run_full().unwrap();
    insta::assert_snapshot!("faulted_route1_events", run.event_log().join("\n"));
    let s = &run.summary;
    assert!(s.mocap.dropped > 0, "drops were injected: {s:?}");
    assert!(
        s.serial.decode_errors == 0,
        "bit flips hit reports, not commands: {s:?}"
    );
}
