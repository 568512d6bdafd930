//! The task watchdog (tests/apps/task_wdt) on the virtual clock, to the millisecond: ESP-IDF 5.x's
//! rules for init, reconfigure, add, add_user, reset, delete and deinit, the trigger's log every
//! timeout while a user has not reset, the app's ISR handler, and `CONFIG_ESP_TASK_WDT_PANIC`
//! aborting at the start-up timeout (5 s); and the same app on the real clock (never early).

mod common;

use std::time::Duration;

use idf_host::vclock::TurnEnd;

/// `E (1300) tag: f(123): x` becomes `E (1300) tag: f(L): x` (C source lines are the host's).
fn without_source_lines(line: &str) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(open) = rest.find('(') {
        let (head, tail) = rest.split_at(open);
        out.push_str(head);
        match tail[1..].find("):") {
            Some(close)
                if close > 0
                    && tail[1..1 + close].bytes().all(|b| b.is_ascii_digit())
                    && !head.ends_with(' ') =>
            {
                out.push_str("(L):");
                rest = &tail[close + 3..];
            }
            _ => {
                out.push('(');
                rest = &tail[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

const TRIGGER: [&str; 4] = [
    "task_wdt: Task watchdog got triggered. The following tasks/users did not reset the watchdog in time:",
    "task_wdt:  - sensor_loop (CPU 0)",
    "task_wdt: Tasks currently running:",
    "task_wdt: CPU 0: IDLE",
];

fn expected() -> Vec<String> {
    let mut lines: Vec<String> = [
        "E (0) task_wdt: esp_task_wdt_init(L): TWDT already initialized",
        "0 init again: ESP_ERR_INVALID_STATE",
        "0 reconfigure 300 ms: ESP_OK",
        "E (0) task_wdt: esp_task_wdt_reset(L): task not found",
        "0 reset unsubscribed: ESP_ERR_NOT_FOUND",
        "0 add main: ESP_OK",
        "E (0) task_wdt: add_entry(L): task is already subscribed",
        "0 add main twice: ESP_ERR_INVALID_ARG",
        "0 status main: ESP_OK",
        "0 add user: ESP_OK",
        "1000000 both reset for 1 s: ESP_OK",
    ]
    .map(String::from)
    .to_vec();
    // the user last reset at 1000 ms: the watchdog fires at 1300 and, fed by its interrupt, at 1600
    for (n, ms) in [(1, 1300), (2, 1600)] {
        lines.extend(TRIGGER.iter().map(|l| format!("E ({ms}) {l}")));
        lines.push(format!("{ms}000 isr user handler {n}"));
        lines.push(format!(
            "E ({ms}) task_wdt: Print CPU 0 (current core) backtrace"
        ));
        lines.extend(
            [
                "",
                "",
                "Backtrace: (not available in the host build: gdb -p PID)",
                "",
            ]
            .map(String::from),
        );
    }
    lines.extend(
        [
            "1800000 user stopped for 800 ms: ESP_OK",
            "1800000 delete user: ESP_OK",
            "E (1800) task_wdt: esp_task_wdt_deinit(L): Tasks/users still subscribed",
            "1800000 deinit with main subscribed: ESP_ERR_INVALID_STATE",
            "1800000 delete main: ESP_OK",
            "E (2800) task_wdt: delete_entry(L): task not found",
            "2800000 delete main again: ESP_ERR_NOT_FOUND",
            "2800000 deinit: ESP_OK",
            "2800000 triggers: 2",
            "I (2800) main_task: Returned from app_main()",
        ]
        .map(String::from),
    );
    lines
}

#[test]
fn the_task_watchdog_follows_esp_idf_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("task_wdt", Vec::new());
    let (lines, _) = rig.run_to_exit();
    let lines: Vec<String> = common::after_start(lines)
        .iter()
        .map(|l| without_source_lines(l))
        .collect();
    assert_eq!(lines, expected());
}

#[test]
fn config_esp_task_wdt_panic_aborts_at_the_start_up_timeout() {
    let exe = idf_host::build_with(
        &common::app_dir("task_wdt"),
        &idf_host::BuildOptions {
            config: vec![("CONFIG_ESP_TASK_WDT_PANIC".into(), "y".into())],
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (link, app_end) = idf_host::vclock::ControlLink::pair().unwrap();
    let mut link = link;
    let mut cmd = std::process::Command::new(exe);
    cmd.stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .stdin(std::process::Stdio::null());
    idf_host::vclock::attach(&mut cmd, app_end);
    let child = test_support::ChildGuard::spawn(&mut cmd).unwrap();
    drop(cmd);
    let mut turn = link.until_idle(common::rig::WALL_LIMIT).unwrap();
    while let TurnEnd::Idle {
        next_timeout: Some(t),
    } = turn.end
    {
        turn = link.resume(t, Vec::new(), common::rig::WALL_LIMIT).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        idf_host::describe_exit(out.status),
        "killed by signal 6 (SIGABRT, aborted)",
        "{stdout}"
    );
    let lines = common::after_start(stdout.lines().map(str::to_string).collect());
    let mut want: Vec<String> = vec!["0 add main: ESP_OK".into()];
    want.extend(TRIGGER[..1].iter().map(|l| format!("E (5000) {l}")));
    want.push("E (5000) task_wdt:  - main (CPU 0)".into());
    want.extend(TRIGGER[2..].iter().map(|l| format!("E (5000) {l}")));
    want.push("5000000 isr user handler 1".into());
    want.push("E (5000) task_wdt: Aborting.".into());
    assert_eq!(lines, want);
}

#[test]
fn the_task_watchdog_runs_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("task_wdt");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    // the interrupt's lines, each at or after its due time and at most LATE_TICKS late
    let slack = u64::from(common::LATE_TICKS) * 10;
    let fired: Vec<u64> = app
        .seen
        .iter()
        .filter(|l| l.contains("isr user handler"))
        .map(|l| l.split(' ').next().unwrap().parse::<u64>().unwrap() / 1000)
        .collect();
    let stopped: u64 = app
        .seen
        .iter()
        .find(|l| l.ends_with("both reset for 1 s: ESP_OK"))
        .map(|l| l.split(' ').next().unwrap().parse::<u64>().unwrap() / 1000)
        .unwrap();
    assert!(!fired.is_empty(), "{:#?}", app.seen);
    for (k, ms) in fired.iter().enumerate() {
        let due = stopped + 300 * (k as u64 + 1);
        assert!(
            (due..=due + slack * (k as u64 + 1)).contains(ms),
            "trigger {k} at {ms} ms, due {due}: {:#?}",
            app.seen
        );
    }
    assert!(app
        .seen
        .iter()
        .any(|l| l.ends_with(" - sensor_loop (CPU 0)")));
    let last = app.seen.iter().find(|l| l.contains("triggers: ")).unwrap();
    assert!(
        last.ends_with(&format!("triggers: {}", fired.len())),
        "{last}"
    );
}
