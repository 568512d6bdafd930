//! Task statistics (tests/apps/task_stats): uxTaskGetSystemState's fields, vTaskList and
//! vTaskGetRunTimeStats; run-time counters in µs of the app's clock — all 0 on the virtual clock
//! (code costs no time there), the computing task's CPU time on the real clock.

mod common;

use std::time::Duration;

use idf_host::vclock::TurnEnd;

fn run_virtual(app: &str) -> Vec<String> {
    let (mut link, child) = common::rig::spawn_virtual(app);
    let limit = Some(Duration::from_secs(20));
    let mut turn = link.until_idle(limit).unwrap();
    for _ in 0..10_000 {
        match turn.end {
            TurnEnd::Idle {
                next_timeout: Some(t),
            } => turn = link.resume(t, Vec::new(), limit).unwrap(),
            TurnEnd::Idle { next_timeout: None } | TurnEnd::Closed => break,
            TurnEnd::TimedOut(l) => panic!("the app kept the CPU for {l:?}"),
        }
    }
    drop(link);
    let out = child.wait_with_output().unwrap();
    let lines: Vec<String> = common::app_lines(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::to_string)
            .collect(),
    );
    assert!(out.status.success(), "{:?}: {lines:#?}", out.status);
    lines
}

#[test]
fn system_state_on_the_virtual_clock() {
    let lines = run_virtual("task_stats");
    let expected = [
        "tasks 4",
        "too small: 0",
        "task 1 main running prio 1/1 hwm 1024 runtime 0",
        "task 2 worker blocked prio 3/3 hwm 1024 runtime 0",
        "task 3 waiter blocked prio 4/4 hwm 1024 runtime 0",
        "task 4 sleeper blocked prio 2/2 hwm 1024 runtime 0",
        "total 500000",
        // vTaskList and vTaskGetRunTimeStats end lines with \r\n, as FreeRTOS (lines() drops it)
        "list:",
        "main           \tX\t1\t1024\t1\t0",
        "worker         \tB\t3\t1024\t2\t0",
        "waiter         \tB\t4\t1024\t3\t0",
        "sleeper        \tB\t2\t1024\t4\t0",
        "stats:",
        "main           \t0\t\t<1%",
        "worker         \t0\t\t<1%",
        "waiter         \t0\t\t<1%",
        "sleeper        \t0\t\t<1%",
        "done",
    ];
    assert_eq!(lines, expected);
}

#[test]
fn run_time_counters_count_cpu_time_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("task_stats");
    let mut app = common::spawn(&exe, &[]);
    let t = Duration::from_secs(20);
    app.expect_line("done", t);
    assert!(app.wait_exit(t).success());
    let field = |prefix: &str, key: &str| -> u64 {
        let line = app
            .seen
            .iter()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no {prefix:?}: {:#?}", app.seen));
        let words: Vec<&str> = line.split_whitespace().collect();
        let i = words.iter().position(|w| *w == key).unwrap();
        words[i + 1].parse().unwrap()
    };
    let total = field("total", "total");
    let worker = field("task 2 worker blocked", "runtime");
    let waiter = field("task 3 waiter blocked", "runtime");
    let main = field("task 1 main running", "runtime");
    // 60 M multiply-adds: tens of ms of CPU on any host; counted while the worker held the CPU
    assert!(worker > 5_000, "worker ran {worker} us");
    assert!(
        worker + waiter + main <= total,
        "{worker} + {waiter} + {main} > {total}"
    );
    // the tasks that only block used next to nothing
    assert!(waiter < 5_000, "waiter {waiter} us");
    // the total is the time since start-up: at least the 50 ticks main waited
    assert!(total >= 500_000, "total {total}");
    let stats_worker = app
        .seen
        .iter()
        .skip_while(|l| *l != "stats:")
        .find(|l| l.starts_with("worker"))
        .unwrap()
        .clone();
    assert!(
        stats_worker.contains(&format!("\t{worker}\t\t")),
        "{stats_worker:?} vs {worker}"
    );
}
