//! FreeRTOS scheduling of host-built apps: priorities, run-before-return, tick counts, delays.

mod common;

use std::time::Duration;

#[test]
fn higher_priority_task_runs_before_create_returns_and_tasks_keep_time() {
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
    assert_eq!(
        app.expect_line("delay 100 ms", t),
        "delay 100 ms = 10 ticks"
    );
    assert_eq!(
        app.expect_line("delay_until", t),
        "delay_until 10 x 5 ticks = 50 ticks (last advanced 50)"
    );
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
