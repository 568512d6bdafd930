//! Real-clock runs put the firmware's process under `SCHED_FIFO` (`--realtime-priority`,
//! default 10): the firmware itself sees the policy (`chrt -p $$` in an `exec:` firmware), the
//! summary's `host_scheduling` says what was asked and granted, `off` leaves the host's normal
//! scheduling, and a runner without the right to it (its `CAP_SYS_NICE` dropped with
//! `setpriv`) runs all the same, with the refusal and the way out in its warnings.

mod common;
use common::{hil_runner, output, root, scratch};

use std::process::{Command, Output};

/// An `exec:` firmware that prints its scheduling policy and priority and exits 1 (a crash:
/// the run ends at once, its console kept).
const SAY_POLICY: &str = "exec:chrt -p $$; exit 1";

fn summary(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn run_args<'a>(dir: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "run",
        "fixtures/scenarios/route1.toml",
        "--firmware",
        SAY_POLICY,
        "--out",
        dir,
        "--quiet",
    ];
    args.extend_from_slice(extra);
    args
}

fn log_of(dir: &std::path::Path) -> String {
    std::fs::read_to_string(dir.join("firmware.log")).expect("firmware.log")
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn the_firmware_runs_under_sched_fifo_at_the_priority_asked_or_the_summary_says_why_not() {
    let dir = scratch("sched-default");
    let out = hil_runner(&run_args(dir.to_str().unwrap(), &[]));
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let s = summary(&dir);
    let host = &s["host_scheduling"];
    assert_eq!(host["realtime_priority"], 10, "{s}");
    let log = log_of(&dir);
    if is_root() {
        assert_eq!(host["applied"], true, "{s}");
        assert!(host.get("refused").is_none(), "{s}");
        assert!(
            log.contains("SCHED_FIFO") && log.contains("priority: 10"),
            "{log}"
        );
    } else {
        assert_eq!(host["applied"], false, "{s}");
        assert!(log.contains("SCHED_OTHER"), "{log}");
    }

    let dir = scratch("sched-23");
    let out = hil_runner(&run_args(
        dir.to_str().unwrap(),
        &["--realtime-priority", "23"],
    ));
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert_eq!(summary(&dir)["host_scheduling"]["realtime_priority"], 23);
    if is_root() {
        assert!(log_of(&dir).contains("priority: 23"), "{}", log_of(&dir));
    }
}

#[test]
fn off_leaves_the_hosts_normal_scheduling_without_a_warning() {
    let dir = scratch("sched-off");
    let out = hil_runner(&run_args(
        dir.to_str().unwrap(),
        &["--realtime-priority", "off"],
    ));
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let s = summary(&dir);
    assert_eq!(
        s["host_scheduling"]["realtime_priority"],
        serde_json::Value::Null,
        "{s}"
    );
    assert_eq!(s["host_scheduling"]["applied"], false, "{s}");
    assert!(log_of(&dir).contains("SCHED_OTHER"), "{}", log_of(&dir));
    let warnings = s["warnings"].to_string();
    assert!(!warnings.contains("real-time priority"), "{warnings}");
}

#[test]
fn a_runner_without_the_right_runs_all_the_same_and_warns_with_the_way_out() {
    let dir = scratch("sched-refused");
    let d = dir.to_str().unwrap();
    // root without CAP_SYS_NICE (and RLIMIT_RTPRIO 0): as a student's account is
    let out = output(
        Command::new("setpriv")
            .args(["--inh-caps=-sys_nice", "--bounding-set=-sys_nice", "--"])
            .arg(env!("CARGO_BIN_EXE_hil-runner"))
            .args(run_args(d, &[]))
            .current_dir(root()),
    );
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let s = summary(&dir);
    let host = &s["host_scheduling"];
    assert_eq!(host["realtime_priority"], 10, "{s}");
    assert_eq!(host["applied"], false, "{s}");
    let refused = host["refused"].as_str().unwrap_or_default();
    assert!(refused.contains("Operation not permitted"), "{s}");
    assert!(log_of(&dir).contains("SCHED_OTHER"), "{}", log_of(&dir));
    let warning = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|w| w.as_str())
        .find(|w| w.starts_with("real-time priority 10 (SCHED_FIFO) refused"))
        .unwrap_or_else(|| panic!("no refusal warning: {s}"));
    assert!(
        warning.contains("CAP_SYS_NICE") && warning.contains("--realtime-priority off"),
        "{warning}"
    );
}

#[test]
fn priorities_outside_1_to_99_are_usage_errors_naming_the_range() {
    for bad in ["0", "100", "-3", "high"] {
        let dir = scratch("sched-bad");
        let out = hil_runner(&run_args(
            dir.to_str().unwrap(),
            &["--realtime-priority", bad],
        ));
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains("--realtime-priority") && e.contains("from 1 to 99") && e.contains("or off"),
            "{bad}: {e}"
        );
    }
}
