//! FreeRTOS synchronisation in host-built apps: event groups (atomic clear-on-exit, timeouts),
//! queues (FIFO, front, peek, full, blocking and wake-up order), semaphores, mutexes, notifications.

mod common;

use std::time::Duration;

#[test]
fn event_groups_queues_semaphores_and_mutexes_behave_like_freertos() {
    let _turn = realtime_turn::take();
    let exe = common::build("sync");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line("done", Duration::from_secs(10));
    let status = app.wait_exit(Duration::from_secs(5));
    assert!(status.success(), "{status:?}");
    let expected = [
        "set BIT0, bits 0x1",
        "waiter woke with 0x3",
        "set BIT1 returned 0x0",
        "wait BIT2 timed out with 0x0 after ~5 ticks",
        "low waiter saw 0x8",
        "send 1: 1",
        "send 2: 1",
        "send 3 to full queue: 0, waiting 2",
        "peek 1",
        "consumer got 9",
        "consumer got 2",
        "consumer got 4",
        "sent 4",
        "consumer got 5",
        "receive on empty: 0 after ~3 ticks",
        "take empty binary: 0",
        "giving",
        "taker got semaphore 1",
        "given",
        "counting give past max: 0, count 3",
        "contender waits for mutex",
        "holder is main: 1",
        "releasing mutex",
        "contender has mutex",
        "released mutex",
        "recursive take again: 1",
        "still held after one give: 1",
        "free after two gives: 1",
        "notified 2",
        "done",
    ];
    let seen: Vec<String> = common::after_start(app.seen.clone())
        .iter()
        .map(|l| common::ticks_about(l, "ticks", expected_ticks(l)))
        .collect();
    assert_eq!(seen, expected);
}

fn expected_ticks(line: &str) -> u32 {
    if line.contains("BIT2") {
        5
    } else {
        3
    }
}
