//! Crashes of host-built apps: a segfault or abort ends the process with the signal, after a
//! panic line naming the task; ESP_ERROR_CHECK failures print ESP-IDF's message and abort.

mod common;

use std::time::Duration;

fn crash(mode: &str) -> (std::process::ExitStatus, Vec<String>) {
    let exe = common::build("crash");
    let mut app = common::spawn(&exe, &[("HIL_TEST_CRASH", mode.to_string())]);
    let status = app.wait_exit(Duration::from_secs(10));
    app.drain(Duration::from_millis(300));
    (status, app.seen.clone())
}

#[test]
fn a_segfault_is_reported_with_the_signal_and_the_task() {
    let (status, lines) = crash("segv");
    assert_eq!(
        idf_host::describe_exit(status),
        "killed by signal 11 (SIGSEGV, segmentation fault)"
    );
    assert!(
        lines.contains(&"about to crash: segv".to_string()),
        "{lines:?}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l == "Guru Meditation Error: host signal 11 (SEGV) in task \"crasher\""),
        "{lines:?}"
    );
}

#[test]
fn a_failed_esp_error_check_aborts_with_esp_idf_message() {
    let (status, lines) = crash("check");
    assert_eq!(
        idf_host::describe_exit(status),
        "killed by signal 6 (SIGABRT, aborted)"
    );
    assert!(lines.iter().any(|l| l.starts_with("ESP_ERROR_CHECK failed: esp_err_t 0x102 (ESP_ERR_INVALID_ARG)")), "{lines:?}");
    assert!(
        lines.iter().any(|l| l == "expression: ESP_ERR_INVALID_ARG"),
        "{lines:?}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.contains("(ABRT) in task \"crasher\"")),
        "{lines:?}"
    );
}
