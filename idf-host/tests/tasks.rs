//! FreeRTOS scheduling of host-built apps: priorities, run-before-return, tick counts, delays.

mod common;

use std::time::Duration;

#[test]
fn higher_priority_task_runs_before_create_returns_and_tasks_keep_time() {
    let _turn = realtime_turn::take();
    let exe = common::build("tasks");
    let mut app = common::spawn(&exe, &[]);
    let t = Duration::from_secs(10);
    assert_eq!(app.expect_line("high started", t), "high started with 7");
    assert_eq!(
        app.expect_line("after high create", t),
        "after high create local=99"
    );
    assert_eq!(app.expect_line("after low create", t), "after low create");
    assert_eq!(app.expect_line("low started", t), "low started");
    assert_eq!(app.expect_line("wake order", t), "wake order: 4 3 2 1");
    assert_eq!(app.expect_line("app_main returns", t), "app_main returns");
    // real time: a wake-up on a loaded host may come a tick or two late (never early)
    assert_eq!(
        common::ticks_about(&app.expect_line("delay 100 ms", t), "ticks", 10),
        "delay 100 ms = ~10 ticks"
    );
    // the wake times advance by exactly 5 ticks a period; the tick count read after the last
    // wake-up is never before it, and late by at most LATE_TICKS on a loaded host
    let until = app.expect_line("delay_until", t);
    let (took, advanced) = until
        .strip_prefix("delay_until 10 x 5 ticks = ")
        .and_then(|rest| rest.split_once(" ticks (last advanced "))
        .unwrap_or_else(|| panic!("{until:?}"));
    let took: u32 = took.parse().unwrap_or_else(|_| panic!("{until:?}"));
    assert!(took >= 50, "{until:?}: early, 50 ticks");
    assert!(
        took <= 50 + common::LATE_TICKS,
        "{until:?}: 50 ticks (+{} for load)",
        common::LATE_TICKS
    );
    assert_eq!(advanced, "50)", "{until:?}");
    assert_eq!(
        app.expect_line("tick period", t),
        "tick period 10 ms, pdMS_TO_TICKS(1000) = 100"
    );
    app.expect_line("done", t);
    let status = app.wait_exit(t);
    assert!(
        status.success(),
        "all tasks ended, so the app exits 0: {status:?}"
    );
}

/// Same-tick priority on the real clock: a UART reader (priority 10) and a socket reader
/// (priority 5) woken at once, 10 000 times, with two busy threads loading the machine (it has
/// two cores): the higher-priority task runs first every time, as on one ESP32 core.
#[test]
fn tasks_woken_at_once_run_in_priority_order_under_load() {
    let _turn = realtime_turn::take();
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let exe = common::build("same_tick");
    let stop = Arc::new(AtomicBool::new(false));
    let load: Vec<_> = (0..2)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            })
        })
        .collect();
    let mut app = common::spawn(&exe, &[]);
    let line = app.expect_line("same tick:", Duration::from_secs(120));
    stop.store(true, Ordering::Relaxed);
    for l in load {
        l.join().unwrap();
    }
    assert!(
        line.starts_with("same tick: 0 inversions in 10000 rounds"),
        "{line}"
    );
    assert!(app.wait_exit(Duration::from_secs(10)).success());
}
