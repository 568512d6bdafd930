//! FreeRTOS queue sets (tests/apps/queue_sets) as FreeRTOS 10.5.1's queue.c on both clocks: each
//! item a member gets puts its handle in the set, select waits for one (or times out with NULL),
//! and adding or removing a member that holds items, or is another set's, fails.

mod common;

use std::time::Duration;

const EXPECTED: &[&str] = &[
    "0 add non-empty queue: 0",
    "0 add queue: 1, semaphore: 1",
    "0 add to a second set: 0",
    "5 selected readings: 1",
    "10 selected button, take 1",
    "12 selected readings: 2",
    "16 select with nothing: NULL after 4 ticks",
    "16 remove non-empty: 0",
    "16 remove from another set: 0, from its own: 1",
    // FreeRTOS leaves the handle of an item taken without a select in the set
    "16 left in the set: readings",
];

#[test]
fn queue_sets_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("queue_sets", Vec::new());
    let (lines, _) = rig.run_to_exit();
    assert_eq!(common::app_lines(lines), EXPECTED);
}

#[test]
fn queue_sets_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("queue_sets");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    let lines = common::app_lines(app.seen.clone());
    assert_eq!(lines.len(), EXPECTED.len(), "{lines:#?}");
    // the same lines; each tick at or after the virtual clock's, at most LATE_TICKS late
    for (seen, want) in lines.iter().zip(EXPECTED) {
        let (got_tick, got) = seen.split_once(' ').unwrap();
        let (want_tick, wanted) = want.split_once(' ').unwrap();
        let (g, w): (u32, u32) = (got_tick.parse().unwrap(), want_tick.parse().unwrap());
        // the timed-out select's own count of ticks: never early, late by at most LATE_TICKS
        match got.strip_prefix("select with nothing: NULL after ") {
            Some(rest) => {
                let ticks: u32 = rest.trim_end_matches(" ticks").parse().unwrap();
                assert!((4..=4 + common::LATE_TICKS).contains(&ticks), "{seen}");
            }
            None => assert_eq!(got, wanted),
        }
        assert!(
            (w..=w + 4 * common::LATE_TICKS).contains(&g),
            "{seen:?}: tick {w} expected"
        );
    }
}
