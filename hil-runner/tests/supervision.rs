//! Misbehaving firmware processes (issue 12's table): each run ends with a
//! clear exit code within seconds of the cause, keeps its outputs, leaves no
//! process behind, and holds the runner's memory and summary bounded
//! whatever the firmware prints. Every firmware command carries markers unique
//! to this test process, so the checks for leftovers see only its own children. Every runner
//! runs under a [`ChildGuard`]: a failed assertion leaves none behind.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use test_support::ChildGuard;

mod common;
use common::{marker, processes_with, root, scratch};

/// Runs route 1 with `firmware` for at most `duration` s; the output, the
/// wall time and the summary.
fn run(name: &str, firmware: &str, duration: f64) -> (Output, Duration, serde_json::Value) {
    let (o, took, _, summary) = run_with_text(name, firmware, duration);
    (o, took, summary)
}

/// [`run`], also giving summary.json's text as the run wrote it.
fn run_with_text(
    name: &str,
    firmware: &str,
    duration: f64,
) -> (Output, Duration, String, serde_json::Value) {
    let out = scratch(name);
    let started = Instant::now();
    let runner = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "--firmware",
                firmware,
                "--set",
                &format!("duration={duration}"),
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .expect("running hil-runner");
    let o = runner.wait_with_output().expect("running hil-runner");
    let took = started.elapsed();
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap_or_else(|e| {
        panic!(
            "{name}: no summary.json ({e}); stderr {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    let summary = serde_json::from_str(&text).expect("summary.json parses");
    assert!(out.join("trace.jsonl").exists(), "{name}: trace.jsonl kept");
    (o, took, text, summary)
}

/// A path to `device` (`/dev/zero`) whose name holds [`marker`]`(base)`, so the `cat` that
/// reads it carries the marker in its command line; in a temp dir removed with the guard,
/// however the test ends (before, a failed assertion left the link behind, one per test run).
fn device_alias(device: &str, base: u32) -> (test_support::TempDir, String) {
    let name = Path::new(device).file_name().unwrap().to_string_lossy();
    let dir = test_support::temp_dir("device-alias-");
    let path = dir.path().join(format!("{name}-{}", marker(base)));
    std::os::unix::fs::symlink(device, &path).unwrap();
    (dir, path.display().to_string())
}

fn failure(summary: &serde_json::Value) -> String {
    summary["firmware_failure"]
        .as_str()
        .unwrap_or("")
        .to_string()
}

#[test]
fn a_firmware_that_exits_leaving_a_background_child_ends_at_once() {
    let _turn = realtime_turn::take();
    let sleeper = marker(1001);
    let (o, took, summary) = run(
        "bg-child",
        &format!("exec:sh -c 'sleep {sleeper} & exit 0'"),
        20.0,
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(took < Duration::from_secs(3), "took {took:?}");
    assert!(failure(&summary).contains("exited"), "{summary}");
    assert!(
        processes_with(&sleeper).is_empty(),
        "{:?}",
        processes_with(&sleeper)
    );
}

#[test]
fn setsid_descendants_and_children_that_outlive_their_parent_are_stopped() {
    let _turn = realtime_turn::take();
    let (setsid, outliving) = (marker(1002), marker(1003));
    let (o, took, _) = run(
        "setsid",
        &format!("exec:sh -c 'setsid sleep {setsid} & (sleep {outliving}; true) & exit 1'"),
        20.0,
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(took < Duration::from_secs(3), "took {took:?}");
    for marker in [&setsid, &outliving] {
        assert!(
            processes_with(marker).is_empty(),
            "{marker}: {:?}",
            processes_with(marker)
        );
    }
}

/// The hung verdict's other path (`model/liveness.rs`): a firmware silent from the start has
/// "never started" once the start-up grace (10 s) has passed — exit 3, that cause, and a run
/// that ends there.
#[test]
fn a_firmware_silent_from_the_start_never_started() {
    let _turn = realtime_turn::take();
    let sleeper = marker(1013);
    let (o, took, summary) = run("never-started", &format!("exec:sleep {sleeper}"), 30.0);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(summary["verdict"], "hung", "{summary}");
    assert!(
        failure(&summary)
            .starts_with("firmware never started: no wheel command or pose request within 10 s"),
        "{summary}"
    );
    assert_eq!(summary["cause"], summary["firmware_failure"], "{summary}");
    let duration = summary["duration_s"].as_f64().expect("duration_s");
    assert!(
        (10.0..10.5).contains(&duration),
        "ends at the 10 s grace: {duration}"
    );
    assert!(took < Duration::from_secs(15), "took {took:?}");
    assert!(
        processes_with(&sleeper).is_empty(),
        "{:?}",
        processes_with(&sleeper)
    );
}

#[test]
fn a_firmware_that_floods_its_output_keeps_memory_and_summary_bounded() {
    let _turn = realtime_turn::take();
    // Never a wheel command while it floods (`cat` keeps it up after the 50 MB): the run
    // ends as never started at the 10 s grace, exit 3 (a 12 s run, so the grace ends first).
    let ((_zero_dir, zero), flood) = (
        device_alias("/dev/zero", 1004),
        format!("flood-{}", marker(1004)),
    );
    let (o, took, text, summary) = run_with_text(
        "flood",
        &format!("exec:sh -c 'cat {zero} & yes {flood} | head -c 50000000; wait'"),
        12.0,
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(summary["verdict"], "hung", "{summary}");
    assert!(
        failure(&summary).starts_with("firmware never started"),
        "{summary}"
    );
    assert!(took < Duration::from_secs(14), "took {took:?}");
    // summary.json as written on disk (pretty-printed), not a re-serialisation of it
    assert!(
        text.len() < 64 * 1024,
        "summary.json is {} bytes",
        text.len()
    );
    // SAFETY: getrusage fills the struct we pass.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    let max_rss_mb = usage.ru_maxrss as f64 / 1024.0;
    assert!(
        max_rss_mb < 300.0,
        "a child's peak memory was {max_rss_mb:.0} MB"
    );
    assert!(
        processes_with(&flood).is_empty(),
        "{:?}",
        processes_with(&flood)
    );
    assert!(
        processes_with(&zero).is_empty(),
        "{:?}",
        processes_with(&zero)
    );
}

/// Waits up to `limit` for a process whose command line holds `marker`.
fn wait_for_process(marker: &str, limit: Duration) -> bool {
    let until = Instant::now() + limit;
    while Instant::now() < until {
        // The runner's own command line holds the marker too: wait for the sleep itself.
        if processes_with(marker)
            .iter()
            .any(|(_, c)| c.starts_with("sleep "))
        {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Waits up to `limit` for `child` to exit.
fn wait_exit(child: &mut ChildGuard, limit: Duration) -> Option<std::process::ExitStatus> {
    child.wait_timeout(limit).expect("waiting for the runner")
}

/// A 30 s real-clock run of route 1 with `exec:FIRMWARE_CMD`, its output discarded.
fn spawn_route1(firmware_cmd: &str, out: &Path) -> ChildGuard {
    ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "--firmware",
                &format!("exec:{firmware_cmd}"),
                "--set",
                "duration=30",
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
    .unwrap()
}

/// A real-clock run signalled once the firmware runs (`signals` sent in a
/// row): the exit code, the summary (if written) and the marker's survivors.
fn signalled(
    name: &str,
    firmware_cmd: &str,
    marker: &str,
    signals: &[i32],
) -> (Option<i32>, Option<serde_json::Value>, Duration) {
    let out = scratch(name);
    let mut child = spawn_route1(firmware_cmd, &out);
    assert!(
        wait_for_process(marker, Duration::from_secs(10)),
        "{name}: the firmware started"
    );
    let sent = Instant::now();
    for &s in signals {
        child.signal(s).expect("signalling the runner");
    }
    let status = wait_exit(&mut child, Duration::from_secs(5)).expect("the runner exits");
    let took = sent.elapsed();
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .map(|t| serde_json::from_str(&t).expect("summary.json parses"));
    (status.code(), summary, took)
}

#[test]
fn sigint_sigterm_and_sighup_end_the_run_cleanly() {
    let _turn = realtime_turn::take();
    for (signal, code, marker) in [
        (libc::SIGINT, 130, marker(1005)),
        (libc::SIGTERM, 143, marker(1006)),
        (libc::SIGHUP, 129, marker(1007)),
    ] {
        let cmd = format!("sh -c 'setsid sleep {marker} & sleep {marker}'");
        let (got, summary, took) = signalled(&format!("signal-{signal}"), &cmd, &marker, &[signal]);
        assert_eq!(got, Some(code), "signal {signal}");
        assert!(
            took < Duration::from_secs(3),
            "signal {signal}: took {took:?}"
        );
        let summary = summary.expect("summary.json written");
        assert_eq!(summary["interrupted"], true, "{summary}");
        assert!(
            processes_with(&marker).is_empty(),
            "signal {signal}: {:?}",
            processes_with(&marker)
        );
    }
}

#[test]
fn a_second_ctrl_c_exits_at_once_leaving_nothing() {
    let _turn = realtime_turn::take();
    // The firmware ignores SIGTERM, so a clean stop would take the whole grace.
    let marker = marker(1008);
    let cmd = format!("sh -c 'trap \"\" TERM; setsid sleep {marker} & sleep {marker}'");
    let (got, _, took) = signalled(
        "double-ctrl-c",
        &cmd,
        &marker,
        &[libc::SIGINT, libc::SIGINT],
    );
    assert_eq!(got, Some(130));
    assert!(took < Duration::from_secs(2), "took {took:?}");
    assert!(
        processes_with(&marker).is_empty(),
        "{:?}",
        processes_with(&marker)
    );
}

#[test]
fn random_bytes_on_the_serial_line_are_a_hang_not_a_live_firmware() {
    let _turn = realtime_turn::take();
    let (_urandom_dir, urandom) = device_alias("/dev/urandom", 1009);
    let (o, took, summary) = run(
        "urandom",
        &format!("exec:sh -c 'cat {urandom} > {{serial}}'"),
        30.0,
    );
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let f = failure(&summary);
    assert!(f.contains("garbage on the serial line"), "{f}");
    assert!(took < Duration::from_secs(5), "took {took:?}");
    assert!(
        processes_with(&urandom).is_empty(),
        "{:?}",
        processes_with(&urandom)
    );
}

#[test]
fn exec_runs_its_command_as_sh_c_and_reports_its_status() {
    // (the command, the status it must be reported with); before, `exec CMD` ran the first
    // word only: 127 for the assignment and the `cd`, 0 for the list
    let cases = [
        ("exec:FOO=9 sh -c 'exit $FOO'", "status 9"),
        ("exec:cd / && sh -c 'exit 8'", "status 8"),
        ("exec:echo x; exit 7", "status 7"),
    ];
    for (i, (firmware, status)) in cases.iter().enumerate() {
        let (o, _, summary) = run(&format!("exec-sh-{i}"), firmware, 5.0);
        assert_eq!(o.status.code(), Some(3), "{firmware}: {summary}");
        let failure = summary["firmware_failure"].as_str().unwrap_or_default();
        assert!(
            failure.contains(&format!("exited with {status}")),
            "{firmware}: {failure}"
        );
    }
}

#[test]
fn the_verdict_comes_from_how_the_firmware_ended_not_from_its_words() {
    // it exits after printing "hung" (and "never started"): crashed, not hung; before, the
    // verdict was found by words in the failure's text, its last output included
    let firmware = "exec:echo 'wifi hung up: the AP never started'; exit 1";
    let (o, _, summary) = run("words-not-verdict", firmware, 5.0);
    assert_eq!(o.status.code(), Some(3), "{summary}");
    assert_eq!(summary["verdict"], "crashed", "{summary}");
    assert!(failure(&summary).contains("hung up"), "{summary}");
    assert_eq!(
        summary["cause"], "firmware exited with status 1",
        "{summary}"
    );
}

#[test]
fn out_and_junit_are_checked_before_anything_runs() {
    let dir = scratch("out-checks");
    // a directory with someone else's file in it is refused, the file untouched
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let refused = |args: &[&str], what: &str| {
        let o = common::output(
            Command::new(env!("CARGO_BIN_EXE_hil-runner"))
                .current_dir(root())
                .args(args),
        );
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(what), "{args:?}: {err}");
    };
    let route1 = "fixtures/scenarios/route1.toml";
    refused(
        &["run", route1, "--out", other.to_str().unwrap()],
        "notes.txt",
    );
    assert_eq!(
        std::fs::read_to_string(other.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(!other.join("summary.json").exists(), "nothing written");
    refused(&["run", route1, "--out", "/"], "--out /");
    refused(
        &[
            "search",
            "fixtures/demos/search-route1.toml",
            "--out",
            other.to_str().unwrap(),
        ],
        "notes.txt",
    );
    // an unwritable --junit is found at once, saying it is the --junit file
    let junit = dir.join("no-such-dir/junit.xml");
    let run_dir = dir.join("never");
    refused(
        &[
            "run",
            route1,
            "--out",
            run_dir.to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
        ],
        "--junit",
    );
    assert!(!run_dir.exists(), "no run started");
    // a previous run's directory is taken again (one scenario, then several)
    let again = dir.join("again");
    for _ in 0..2 {
        let o = common::output(
            Command::new(env!("CARGO_BIN_EXE_hil-runner"))
                .current_dir(root())
                .args(["run", route1, "--out", again.to_str().unwrap(), "-q"]),
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn an_interrupted_run_of_several_scenarios_accounts_for_each_in_junit() {
    let _turn = realtime_turn::take();
    let dir = scratch("interrupted-junit");
    let marker = marker(1010);
    let junit = dir.join("junit.xml");
    let mut child = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "fixtures/scenarios/route2.toml",
                "--firmware",
                &format!("exec:sleep {marker}"),
                "--set",
                "duration=30",
                "--out",
                dir.join("runs").to_str().unwrap(),
                "--junit",
                junit.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
    .unwrap();
    assert!(
        wait_for_process(&marker, Duration::from_secs(10)),
        "the first run started"
    );
    child.signal(libc::SIGINT).expect("signalling the runner");
    let status = wait_exit(&mut child, Duration::from_secs(5)).expect("the runner exits");
    assert_eq!(status.code(), Some(130));
    let xml = std::fs::read_to_string(&junit).expect("junit.xml written");
    assert!(xml.contains("route1") && xml.contains("route2"), "{xml}");
    assert!(
        xml.contains("interrupted: not run"),
        "the scenario never started is a skipped testcase: {xml}"
    );
    assert!(
        processes_with(&marker).is_empty(),
        "{:?}",
        processes_with(&marker)
    );
}

/// The firmware config directories of runner `pid` under the temp dir.
fn config_dirs_of(pid: u32) -> Vec<String> {
    std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!("hil-runner-{pid}-")))
        .collect()
}

#[test]
fn no_firmware_config_is_left_by_a_forced_exit_or_a_killed_runner() {
    let _turn = realtime_turn::take();
    let out = scratch("config-left");
    let start =
        |marker: &str| spawn_route1(&format!("sh -c 'trap \"\" TERM; sleep {marker}'"), &out);
    // a second Ctrl-C: the forced exit removes it
    let marker_a = marker(1011);
    let mut child = start(&marker_a);
    assert!(wait_for_process(&marker_a, Duration::from_secs(10)));
    let pid = child.id();
    assert_eq!(config_dirs_of(pid).len(), 1, "the run wrote its config");
    for _ in 0..2 {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(pid as i32, libc::SIGINT) };
    }
    wait_exit(&mut child, Duration::from_secs(5)).expect("the runner exits");
    assert!(config_dirs_of(pid).is_empty(), "{:?}", config_dirs_of(pid));
    // SIGKILL: nothing runs in the runner, the next run sweeps what it left
    let marker_b = marker(1012);
    let mut child = start(&marker_b);
    assert!(wait_for_process(&marker_b, Duration::from_secs(10)));
    let pid = child.id();
    let _ = child.kill();
    let _ = child.wait();
    assert_eq!(config_dirs_of(pid).len(), 1, "left by the killed runner");
    let (o, _, _) = run("config-sweep", "exec:exit 0", 5.0);
    assert_eq!(o.status.code(), Some(3));
    assert!(config_dirs_of(pid).is_empty(), "{:?}", config_dirs_of(pid));
    // what a SIGKILLed runner's firmware left (a grandchild outside the death signal's
    // reach: issue 26's cgroup work) is not this test's subject; end it here
    for (pid, _) in processes_with(&marker_b) {
        // SAFETY: kill(2) on a process this test started (its marker is unique to it).
        unsafe { libc::kill(pid, libc::SIGKILL) };
    }
}
