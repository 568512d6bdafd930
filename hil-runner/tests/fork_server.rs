//! ESP-IDF apps' runs forked from their fork server, through the CLI: a forked run is exactly
//! the fresh process it replaces (same traces and consoles, nothing a run changed seen by the
//! next), one server serves every run of an app in a runner, a crashing run leaves it serving,
//! and no server or run outlives the runner, however the runner ends. Each runner here carries a
//! marker in its environment ([`marker`]) that its servers and their runs inherit, so the
//! leftover checks see only this test process's.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use test_support::{wait_until, ChildGuard};

mod common;
use common::{marker, output, root, scratch};

/// The environment variable carrying a test's marker.
const OWNER: &str = "HIL_TEST_FORK_OWNER";
/// What `-v` says when a server starts.
const STARTED: &str = "runs forked from its fork server";

/// `hil-runner run SCENARIO --firmware idf:APP --seeds SEEDS -v` into `out`, its environment
/// given `env`, and HIL_FORK_SERVER=off when `fresh`.
fn run_seeds(
    app: &str,
    scenario: &str,
    seeds: &str,
    out: &Path,
    fresh: bool,
    env: &[(&str, &str)],
) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    cmd.current_dir(root())
        .args(["run", scenario, "--firmware", &format!("idf:{app}")])
        .args(["--seeds", seeds, "--set", "duration=1", "-v", "--out"])
        .arg(out)
        .envs(env.iter().copied())
        .env_remove("RUST_LOG");
    if fresh {
        cmd.env("HIL_FORK_SERVER", "off");
    } else {
        cmd.env_remove("HIL_FORK_SERVER");
    }
    output(&mut cmd)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Live processes whose environment holds `OWNER=owner` (a server and its runs inherit it).
fn owned_by(owner: &str) -> Vec<i32> {
    let want = format!("{OWNER}={owner}");
    std::fs::read_dir("/proc")
        .unwrap()
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<i32>().ok())
        .filter(|pid| {
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            // zombies are reaped by whoever is their parent; they hold nothing
            let state = stat
                .rsplit(')')
                .next()
                .and_then(|s| s.split_whitespace().next());
            state != Some("Z")
                && std::fs::read(format!("/proc/{pid}/environ"))
                    .unwrap_or_default()
                    .split(|b| *b == 0)
                    .any(|var| var == want.as_bytes())
        })
        .collect()
}

fn assert_none_left(owner: &str, when: &str) {
    let left = wait_until(Duration::from_secs(5), || owned_by(owner).is_empty());
    assert!(left.is_ok(), "{when}: left behind: {:?}", owned_by(owner));
}

#[test]
fn forked_runs_are_the_fresh_processes_they_replace() {
    let app = "idf-host/tests/apps/fork_state";
    let owner = marker(2001);
    let env = [(OWNER, owner.as_str())];
    let (forked, fresh) = (scratch("fork-state-forked"), scratch("fork-state-fresh"));
    let f = run_seeds(
        app,
        "fixtures/scenarios/idf-route1.toml",
        "1..3",
        &forked,
        false,
        &env,
    );
    assert_eq!(
        stderr(&f).matches(STARTED).count(),
        1,
        "one server for three runs: {}",
        stderr(&f)
    );
    let p = run_seeds(
        app,
        "fixtures/scenarios/idf-route1.toml",
        "1..3",
        &fresh,
        true,
        &env,
    );
    assert!(!stderr(&p).contains(STARTED), "off: {}", stderr(&p));
    for seed in 1..=3 {
        let dir = format!("idf-route1-seed-{seed}");
        let log = String::from_utf8(read(&forked.join(&dir).join("firmware.log"))).unwrap();
        // the constructor ran once for this run, the globals, heap and environment are the
        // build's, the first free descriptor follows the control channel, the random
        // sequences start over
        assert!(
            log.contains("constructed 1 counted 7 heap none mark unset fd 4 random 77ae0bf3"),
            "seed {seed}: {log}"
        );
        for file in ["firmware.log", "trace.jsonl", "events.json"] {
            assert!(
                read(&forked.join(&dir).join(file)) == read(&fresh.join(&dir).join(file)),
                "seed {seed}: {file} differs between a forked and a fresh run"
            );
        }
    }
    assert_none_left(&owner, "after the runner ended");
}

#[test]
fn the_example_app_traces_the_same_forked_and_fresh() {
    let app = "idf-host/examples/robotat-idf-app";
    let (forked, fresh) = (
        scratch("fork-example-forked"),
        scratch("fork-example-fresh"),
    );
    let scenario = "fixtures/scenarios/idf-route1.toml";
    let mut codes = Vec::new();
    for (dir, off) in [(&forked, false), (&fresh, true)] {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
        cmd.current_dir(root())
            .args(["run", scenario, "--firmware", &format!("idf:{app}")])
            .args(["--seeds", "1,7", "-q", "--out"])
            .arg(dir);
        if off {
            cmd.env("HIL_FORK_SERVER", "off");
        }
        let o = output(&mut cmd);
        // a run may fail its assertions (exit 1); never the rig
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", stderr(&o));
        codes.push(o.status.code());
    }
    assert_eq!(codes[0], codes[1], "the same verdicts forked and fresh");
    for seed in [1, 7] {
        let dir = format!("idf-route1-seed-{seed}");
        let trace = read(&forked.join(&dir).join("trace.jsonl"));
        assert!(trace.len() > 10_000, "a real trace: {} bytes", trace.len());
        assert!(
            trace == read(&fresh.join(&dir).join("trace.jsonl")),
            "seed {seed}: trace.jsonl differs between a forked and a fresh run"
        );
    }
}

#[test]
fn a_crashing_run_leaves_its_server_serving() {
    let owner = marker(2002);
    let out = scratch("fork-crash");
    let o = run_seeds(
        "idf-host/tests/apps/crash",
        "fixtures/scenarios/idf-route1.toml",
        "1..3",
        &out,
        false,
        &[(OWNER, owner.as_str()), ("HIL_TEST_CRASH", "segv")],
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches(STARTED).count(), 1, "{}", stderr(&o));
    for seed in 1..=3 {
        let path = out.join(format!("idf-route1-seed-{seed}/summary.json"));
        let summary: serde_json::Value = serde_json::from_slice(&read(&path)).unwrap();
        let failure = summary["firmware_failure"].as_str().unwrap_or("");
        // the status its server reaped, passed on: the signal, and the task from the console
        assert!(
            failure.contains("SIGSEGV") && failure.contains("in task \"crasher\""),
            "seed {seed}: {failure}"
        );
    }
    assert_none_left(&owner, "after the runner ended");
}

#[test]
fn no_server_or_run_outlives_a_killed_runner() {
    let owner = marker(2003);
    let out = scratch("fork-killed");
    let exe = idf_host::build(&root().join("idf-host/tests/apps/fork_state")).unwrap();
    let of_the_app = || {
        owned_by(&owner)
            .into_iter()
            .filter(|pid| std::fs::read_link(format!("/proc/{pid}/exe")).is_ok_and(|e| e == exe))
            .count()
    };
    // a run whose task never blocks lasts the busy limit (2 s of wall time): killed within it
    let mut runner = ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args(["run", "fixtures/scenarios/idf-route1.toml"])
            .args(["--firmware", "idf:idf-host/tests/apps/fork_state", "-q"])
            .arg("--out")
            .arg(&out)
            .env(OWNER, &owner)
            .env("HIL_TEST_MODE", "spin")
            .env_remove("HIL_FORK_SERVER")
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    )
    .expect("running hil-runner");
    let both = wait_until(Duration::from_secs(20), || of_the_app() == 2);
    assert!(
        both.is_ok(),
        "the server and its run: {:?}",
        owned_by(&owner)
    );
    runner.signal(libc::SIGKILL).unwrap();
    runner.wait().unwrap();
    assert_none_left(&owner, "after the runner was killed");
}
