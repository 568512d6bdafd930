//! A firmware's descendants are tracked by the kernel, not by their environment (issue 26):
//! where the machine gives the runner cgroups, a `setsid -f env -i` daemon and a double fork
//! with an empty environment are stopped with the run; a SIGKILLed runner's firmware dies
//! with it (`PR_SET_PDEATHSIG`), and what that signal does not reach is swept by the next
//! run. Every firmware command carries a marker unique to this test process; each test ends
//! what it finds, so none leaves a process behind even when it fails.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{cgroups_writable, marker, processes_with, root, scratch};

/// Waits up to `limit` until no process holds `marker` but the runner itself (whose
/// command line holds it too); then ends any left, so the test leaves nothing behind, and
/// returns what was left.
fn left_after(marker: &str, limit: Duration) -> Vec<(i32, String)> {
    let firmware = |m: &str| -> Vec<(i32, String)> {
        processes_with(m)
            .into_iter()
            .filter(|(_, c)| !c.contains("hil-runner"))
            .collect()
    };
    let until = Instant::now() + limit;
    while Instant::now() < until && !firmware(marker).is_empty() {
        std::thread::sleep(Duration::from_millis(20));
    }
    let left = firmware(marker);
    for (pid, _) in &left {
        // SAFETY: kill(2) on a process this test started (its marker is unique to it).
        unsafe { libc::kill(*pid, libc::SIGKILL) };
    }
    left
}

/// Waits up to `limit` for a firmware process (not the runner) holding `marker`.
fn wait_started(marker: &str, limit: Duration) -> Option<i32> {
    let until = Instant::now() + limit;
    while Instant::now() < until {
        if let Some((pid, _)) = processes_with(marker)
            .into_iter()
            .find(|(_, c)| c.starts_with("/bin/sleep "))
        {
            return Some(pid);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Route 1 on the real clock with `exec:FIRMWARE` for at most 5 s: the runner's exit code.
fn run_exec(name: &str, firmware: &str) -> Option<i32> {
    let out = scratch(name);
    let o = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
        .current_dir(root())
        .args(["run", "fixtures/scenarios/route1.toml", "--firmware"])
        .arg(format!("exec:{firmware}"))
        .args(["--set", "duration=5", "--out", out.to_str().unwrap(), "-q"])
        .output()
        .expect("running hil-runner");
    o.status.code()
}

#[test]
fn a_daemon_that_clears_its_environment_is_stopped_with_the_run() {
    if !cgroups_writable() {
        eprintln!("no writable cgroup v2 here: the runner tracks descendants by environment");
        return;
    }
    let _turn = realtime_turn::take();
    // `setsid -f` forks a new session and its parent exits at once; `env -i` clears the
    // environment the old tag lived in: the sleep is re-parented and untagged by the time
    // the firmware exits
    let daemon = marker(1013);
    let code = run_exec(
        "setsid-env-i",
        &format!("setsid -f env -i /bin/sleep {daemon}; sleep 0.5"),
    );
    assert_eq!(code, Some(3), "the firmware exited: a failed run");
    let left = left_after(&daemon, Duration::from_secs(2));
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_double_fork_with_an_empty_environment_is_stopped_with_the_run() {
    if !cgroups_writable() {
        eprintln!("no writable cgroup v2 here: the runner tracks descendants by environment");
        return;
    }
    let _turn = realtime_turn::take();
    // the inner shell starts the sleep in the background and exits: the sleep is an
    // orphan with no environment, its parent chain broken
    let orphan = marker(1014);
    let code = run_exec(
        "double-fork",
        &format!("env -i /bin/sh -c '/bin/sleep {orphan} & exit 0'; sleep 0.2"),
    );
    assert_eq!(code, Some(3), "the firmware exited: a failed run");
    let left = left_after(&orphan, Duration::from_secs(2));
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn a_sigkilled_runners_firmware_dies_with_it_and_the_next_run_sweeps_the_rest() {
    let _turn = realtime_turn::take();
    let (child, grandchild) = (marker(1015), marker(1016));
    let out = scratch("runner-sigkilled");
    // the firmware's own process (the shell exec'd into the sleep) has the death signal; the
    // background sleep, a grandchild, does not
    let mut runner = test_support::ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args(["run", "fixtures/scenarios/route1.toml", "--firmware"])
            .arg(format!(
                "exec:setsid /bin/sleep {grandchild} & exec /bin/sleep {child}"
            ))
            .args(["--set", "duration=30", "--out", out.to_str().unwrap()])
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
    .expect("starting hil-runner");
    let started = wait_started(&child, Duration::from_secs(10));
    let grandchild_started = wait_started(&grandchild, Duration::from_secs(10));
    let _ = runner.kill();
    let _ = runner.wait();
    assert!(
        started.is_some() && grandchild_started.is_some(),
        "the firmware started"
    );
    let left = left_after(&child, Duration::from_secs(3));
    assert!(left.is_empty(), "the death signal: {left:?}");
    if !cgroups_writable() {
        eprintln!("no writable cgroup v2 here: a SIGKILLed runner's grandchildren live on");
        left_after(&grandchild, Duration::ZERO);
        return;
    }
    // the next run's first firmware sweeps the dead runner's cgroup
    assert_eq!(run_exec("runner-sweep", "exit 0"), Some(3));
    let left = left_after(&grandchild, Duration::from_secs(2));
    assert!(left.is_empty(), "swept by the next run: {left:?}");
}
