//! User event loops (tests/apps/event_loops) as ESP-IDF 5.x's esp_event on both clocks: a loop
//! with its own task and one run by app_main, handlers in ESP-IDF's order, instances, copied
//! data, a full queue, and esp_event_loop_run's ticks (each wait may take the whole of them).

mod common;

use std::time::Duration;

const EXPECTED: &[&str] = &[
    "I (0) main_task: Started on CPU0",
    "I (0) main_task: Calling app_main()",
    "0 create with a task: ESP_OK",
    "0 create without: ESP_OK",
    "E (0) event: event_loop_args was NULL",
    "0 create NULL args: ESP_ERR_INVALID_ARG",
    "E (0) event: registering to any event base with specific id unsupported",
    "0 any base, one id: ESP_ERR_INVALID_ARG",
    "0 post ANY_ID: ESP_ERR_INVALID_ARG",
    // registered id, base, any, instance: each level after the first starts a node, so the
    // order of registration holds; the loop's task (5) outranks app_main (1) and runs at once
    "0 id handler in loop_task: SENSOR_EVENTS:0 data 7",
    "0 base handler in loop_task: SENSOR_EVENTS:0 data 7",
    "0 any handler in loop_task: SENSOR_EVENTS:0 data 7",
    "0 instance in loop_task: SENSOR_EVENTS:0 data 7",
    "0 post reading 7: ESP_OK",
    "0 base handler in loop_task: SENSOR_EVENTS:1 data -1",
    "0 any handler in loop_task: SENSOR_EVENTS:1 data -1",
    "0 post fault: ESP_OK",
    "0 any handler in loop_task: TIMER_EVENTS:1 data 8",
    "0 post timer: ESP_OK",
    "0 unregister instance: ESP_OK",
    "0 unregister base handler: ESP_OK",
    "0 id handler in loop_task: SENSOR_EVENTS:0 data 8",
    "0 any handler in loop_task: SENSOR_EVENTS:0 data 8",
    "0 post reading 7 again: ESP_OK",
    "0 post to the plain loop: ESP_OK",
    "0 post to the plain loop: ESP_OK",
    "0 post to the plain loop: ESP_ERR_TIMEOUT",
    // the loop without a task: its queue of 2 held the first two posts (their data copied)
    "0 plain handler in main: TIMER_EVENTS:1 data 1",
    "0 plain handler in main: TIMER_EVENTS:2 data 2",
    "5 post from a task: ESP_OK",
    "5 plain handler in main: TIMER_EVENTS:9 data 55",
    // the wait after the post at tick 5 took the whole 20 ticks again (as ESP-IDF)
    "25 run 20 ticks: ESP_OK",
    "25 run 0 ticks (empty): ESP_OK",
    "25 delete plain: ESP_OK",
    "25 delete tasked: ESP_OK",
    "I (250) main_task: Returned from app_main()",
];

#[test]
fn user_event_loops_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("event_loops", Vec::new());
    let (lines, _) = rig.run_to_exit();
    assert_eq!(lines, EXPECTED);
}

#[test]
fn user_event_loops_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("event_loops");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    // the same lines in the same order; each tick at or after the virtual clock's, late by at most
    // LATE_TICKS
    assert_eq!(app.seen.len(), EXPECTED.len(), "{:#?}", app.seen);
    for (seen, want) in app.seen.iter().zip(EXPECTED) {
        let split = |l: &str| -> (Option<u32>, String) {
            match l.split_once(' ') {
                Some((n, rest)) if n.parse::<u32>().is_ok() => (n.parse().ok(), rest.to_string()),
                _ => (
                    None,
                    l.split_once(") ")
                        .map_or(l.to_string(), |(_, r)| r.to_string()),
                ),
            }
        };
        let ((got_tick, got), (want_tick, wanted)) = (split(seen), split(want));
        assert_eq!(got, wanted);
        if let (Some(g), Some(w)) = (got_tick, want_tick) {
            assert!(
                (w..=w + common::LATE_TICKS).contains(&g),
                "{seen:?}: tick {w} expected"
            );
        }
    }
}
