//! The hostile corpus, as data: each case is a command line (a scenario, a firmware, its
//! `--set`s) with what the runner must do about it — the exit code, words its message or
//! failure must hold, the wall time it may take, whether the run's outputs are kept — and,
//! for every case, that no process the case started is left behind. Cheap enough for CI:
//! every case ends within seconds. The `{marker}` in a case's firmware becomes a number
//! unique to the case and this test process (a `sleep`'s duration), so leftovers are found
//! by it and ended, the test leaving nothing behind even when it fails.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{cgroups_writable, marker, processes_with, root, scratch};

/// One hostile input and what the runner must do with it.
struct Case {
    name: &'static str,
    /// The scenario, relative to the repository's root.
    scenario: &'static str,
    /// `--firmware`, if any (`{marker}` filled in, `{serial}` left to the runner).
    firmware: Option<&'static str>,
    /// `--set` overrides.
    sets: &'static [&'static str],
    /// The runner's exit code.
    code: i32,
    /// Words that must be in its stderr, stdout or `summary.json`'s `firmware_failure`.
    says: &'static str,
    /// The wall time the run may take.
    within: Duration,
    /// `summary.json` and `trace.jsonl` written (a run), or not (refused before running).
    outputs: bool,
}

const fn secs(s: u64) -> Duration {
    Duration::from_secs(s)
}

const ROUTE1: &str = "fixtures/scenarios/route1.toml";

/// The corpus. Config errors refuse at once and write nothing; a misbehaving firmware is a
/// failed run (exit 3) with its outputs kept, noticed within seconds.
const CASES: &[Case] = &[
    Case {
        name: "absurd duration",
        scenario: ROUTE1,
        firmware: None,
        sets: &["duration=1e300"],
        code: 2,
        says: "duration",
        within: secs(5),
        outputs: false,
    },
    Case {
        name: "unknown key",
        scenario: ROUTE1,
        firmware: None,
        sets: &["firmware.contoller=pid"],
        code: 2,
        says: "contoller",
        within: secs(5),
        outputs: false,
    },
    Case {
        name: "route is a device",
        scenario: ROUTE1,
        firmware: None,
        sets: &["route=\"/dev/zero\""],
        code: 2,
        says: "not a regular file",
        within: secs(5),
        outputs: false,
    },
    Case {
        name: "exits at once with status 0",
        scenario: ROUTE1,
        firmware: Some("exec:exit 0"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 0",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "a list that exits 7",
        scenario: ROUTE1,
        firmware: Some("exec:echo starting; exit 7"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 7",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "segmentation fault",
        scenario: ROUTE1,
        firmware: Some("exec:sh -c 'kill -SEGV $$'"),
        sets: &["duration=10"],
        code: 3,
        says: "SIGSEGV",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "background child left behind",
        scenario: ROUTE1,
        firmware: Some("exec:sleep {marker} & exit 1"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 1",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "setsid daemon with an empty environment",
        scenario: ROUTE1,
        firmware: Some("exec:setsid -f env -i /bin/sleep {marker}; sleep 0.3"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 0",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "double fork with an empty environment",
        scenario: ROUTE1,
        firmware: Some("exec:env -i /bin/sh -c '/bin/sleep {marker} & exit 0'; sleep 0.3"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 0",
        within: secs(3),
        outputs: true,
    },
    Case {
        name: "ignores SIGTERM and exits 1",
        scenario: ROUTE1,
        firmware: Some("exec:trap '' TERM; sleep {marker} & exit 1"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 1",
        within: secs(4),
        outputs: true,
    },
    Case {
        name: "garbage on the serial line",
        scenario: ROUTE1,
        firmware: Some("exec:head -c 100000000 /dev/urandom > {serial}"),
        sets: &["duration=30"],
        code: 3,
        says: "garbage on the serial line",
        within: secs(6),
        outputs: true,
    },
    Case {
        name: "output flood",
        scenario: ROUTE1,
        firmware: Some("exec:yes flood-{marker} | head -c 20000000; exit 1"),
        sets: &["duration=10"],
        code: 3,
        says: "exited with status 1",
        within: secs(8),
        outputs: true,
    },
];

/// Runs `case`, checks what the runner did; returns the failures in words.
fn check(i: usize, case: &Case) -> Vec<String> {
    let mark = marker(2000 + i as u32);
    let out = scratch(&format!("hostile-{i}"));
    let run_dir = out.join("run");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    cmd.current_dir(root())
        .args([
            "run",
            case.scenario,
            "--out",
            run_dir.to_str().unwrap(),
            "-q",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if let Some(firmware) = case.firmware {
        cmd.arg("--firmware")
            .arg(firmware.replace("{marker}", &mark));
    }
    for set in case.sets {
        cmd.args(["--set", set]);
    }
    let started = Instant::now();
    let mut child = test_support::ChildGuard::spawn(&mut cmd).expect("starting hil-runner");
    // the pipes drained on threads: a full pipe must not hold the runner up
    let (stdout, stderr) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = r.read_to_string(&mut text);
            text
        })
    };
    let (stdout, stderr) = (read(Box::new(stdout)), read(Box::new(stderr)));
    let limit = case.within + secs(5);
    let status = child.wait_timeout(limit).unwrap();
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let took = started.elapsed();
    let said = format!(
        "{}{}",
        stdout.join().unwrap_or_default(),
        stderr.join().unwrap_or_default()
    );
    let mut wrong = Vec::new();
    match status.and_then(|s| s.code()) {
        Some(code) if code == case.code => {}
        other => wrong.push(format!("exit {other:?}, not {}", case.code)),
    }
    if took > case.within {
        wrong.push(format!("took {took:?}, more than {:?}", case.within));
    }
    let summary = std::fs::read_to_string(run_dir.join("summary.json")).ok();
    let failure = summary
        .as_deref()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(t).ok())
        .and_then(|s| s["firmware_failure"].as_str().map(str::to_string))
        .unwrap_or_default();
    if !said.contains(case.says) && !failure.contains(case.says) {
        wrong.push(format!("never says {:?}: {said}{failure}", case.says));
    }
    let kept = summary.is_some() && Path::new(&run_dir.join("trace.jsonl")).exists();
    if kept != case.outputs {
        wrong.push(format!("outputs kept: {kept}, not {}", case.outputs));
    }
    if let Some(len) = summary.as_ref().map(String::len).filter(|l| *l > 64 * 1024) {
        wrong.push(format!("summary.json is {len} bytes"));
    }
    let left = left_behind(&mark);
    if !left.is_empty() {
        wrong.push(format!("left behind: {left:?}"));
    }
    wrong
        .into_iter()
        .map(|w| format!("{} (case {i}): {w}", case.name))
        .collect()
}

/// The processes holding `marker` but the runner, after waiting up to a second for them to
/// go; each is ended, so the test leaves nothing behind.
fn left_behind(marker: &str) -> Vec<(i32, String)> {
    let firmware = || -> Vec<(i32, String)> {
        processes_with(marker)
            .into_iter()
            .filter(|(_, c)| !c.contains("hil-runner"))
            .collect()
    };
    let until = Instant::now() + secs(1);
    while Instant::now() < until && !firmware().is_empty() {
        std::thread::sleep(Duration::from_millis(20));
    }
    let left = firmware();
    for (pid, _) in &left {
        // SAFETY: kill(2) on a process this test started (its marker is unique to it).
        unsafe { libc::kill(*pid, libc::SIGKILL) };
    }
    left
}

#[test]
fn every_hostile_input_gets_its_exit_code_its_words_and_leaves_nothing() {
    let _turn = realtime_turn::take();
    let cgroups = cgroups_writable();
    let wrong: Vec<String> = CASES
        .iter()
        .enumerate()
        // without cgroups a process that clears its environment escapes: said in the README
        .filter(|(_, c)| cgroups || !c.name.contains("empty environment"))
        .flat_map(|(i, case)| check(i, case))
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
