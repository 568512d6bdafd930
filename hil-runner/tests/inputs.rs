//! Every input file is read one way: a regular file (after links) within its kind's limit, or
//! an error naming it — at once, never a hang or a memory blow-up. Hostile cases: devices,
//! FIFOs, oversized files, links and directories where scenarios are expected.

use std::process::{Command, Output, Stdio};
use std::time::Duration;

mod common;
use common::{root, scratch};

/// Runs hil-runner with `args`, killed after `limit` (then the test fails).
fn within(limit: Duration, args: &[&str]) -> Output {
    let mut child = test_support::ChildGuard::spawn(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap();
    // the output is small (refusals): the pipes do not fill while the runner is awaited
    if child.wait_timeout(limit).unwrap().is_none() {
        panic!("{args:?}: still running after {limit:?}");
    }
    child.wait_with_output().unwrap()
}

fn scenario_with(dir: &std::path::Path, name: &str, line: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, format!("{line}\nduration = 5.0\n")).unwrap();
    path.display().to_string()
}

#[test]
fn special_and_oversized_input_files_are_refused_at_once() {
    let dir = scratch("inputs");
    let fifo = dir.join("route.csv");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo with a valid path and mode.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let big = dir.join("big.csv");
    let mut text = String::from("x,y\n");
    while text.len() <= 4 << 20 {
        text.push_str("0.100000,0.200000\n");
    }
    std::fs::write(&big, &text).unwrap();
    let cases = [
        ("route = \"/dev/zero\"", "route", "not a regular file"),
        (
            "route = \"route1\"\ntrack = \"/dev/zero\"",
            "track",
            "not a regular file",
        ),
        ("route = \"route.csv\"", "route", "not a regular file"),
        ("route = \"big.csv\"", "route", "read up to 4 MiB"),
        ("route = \"/\"", "route", "a directory"),
    ];
    for (i, (line, key, what)) in cases.iter().enumerate() {
        let path = scenario_with(&dir, &format!("s{i}.toml"), line);
        let o = within(
            Duration::from_secs(20),
            &[
                "run",
                &path,
                "--out",
                dir.join(format!("o{i}")).to_str().unwrap(),
            ],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert!(err.contains(what) && err.contains(key), "{line}: {err}");
    }
    // a scenario file that is a device
    let o = within(Duration::from_secs(20), &["run", "/dev/zero"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a regular file"));
}

#[test]
fn view_refuses_a_recorded_run_whose_files_are_devices() {
    let dir = scratch("inputs-view");
    let run = dir.join("run");
    let o = within(
        Duration::from_secs(60),
        &[
            "run",
            "fixtures/scenarios/route1.toml",
            "--out",
            run.to_str().unwrap(),
            "-q",
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    std::fs::remove_file(run.join("trace.jsonl")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", run.join("trace.jsonl")).unwrap();
    let o = within(
        Duration::from_secs(20),
        &["view", run.to_str().unwrap(), "--bind", "127.0.0.1:0"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("trace.jsonl") && err.contains("not a regular file"),
        "{err}"
    );
}

#[test]
fn every_toml_entry_of_a_directory_is_run_or_reported() {
    let dir = scratch("inputs-dir");
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(scenarios.join("b-is-a-dir.toml")).unwrap();
    std::os::unix::fs::symlink("nowhere.toml", scenarios.join("a-dangling.toml")).unwrap();
    std::os::unix::fs::symlink("c-loop.toml", scenarios.join("c-loop.toml")).unwrap();
    std::fs::copy(
        root().join("fixtures/scenarios/route1.toml"),
        scenarios.join("d-good.toml"),
    )
    .unwrap();
    let junit = dir.join("junit.xml");
    let o = within(
        Duration::from_secs(60),
        &[
            "run",
            scenarios.to_str().unwrap(),
            "--out",
            dir.join("runs").to_str().unwrap(),
            "--junit",
            junit.to_str().unwrap(),
            "-q",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(
        out.contains("4 scenarios: 1 passed, 0 failed, 3 not run"),
        "{out}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    for name in ["a-dangling", "b-is-a-dir", "c-loop"] {
        assert!(xml.contains(name), "{name} in JUnit: {xml}");
    }
    assert_eq!(xml.matches("<error").count(), 3, "{xml}");
}

#[test]
fn a_route_denser_than_the_feeder_sends_is_warned_of_and_drawn_in_bounded_files() {
    // 60 001 points 0.005 mm apart along a straight 0.3 m of the Obelisco lane: it asks for
    // 140 000 waypoints/s at 0.7 m/s, the feeder sends 700; a 3 s run cannot complete it
    let dir = scratch("inputs-dense-route");
    let mut csv = String::from("x,y\n");
    for i in 0..=60_000 {
        csv.push_str(&format!(
            "{:.6},-1.1555\n",
            -1.46 + i as f64 * 0.3 / 60_000.0
        ));
    }
    std::fs::write(dir.join("dense.csv"), csv).unwrap();
    let route1 = std::fs::read_to_string(root().join("fixtures/scenarios/route1.toml")).unwrap();
    let scenario = route1
        .replace("route = \"route1\"", "route = \"dense.csv\"")
        .replace("duration = 120.0", "duration = 3.0");
    assert!(
        scenario.contains("dense.csv"),
        "route1.toml names its route"
    );
    std::fs::write(dir.join("dense.toml"), scenario).unwrap();
    let out = dir.join("out");
    let o = within(
        Duration::from_secs(60),
        &[
            "run",
            dir.join("dense.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let warning = "feeder sends at most 700 waypoints/s";
    assert!(stdout.contains("warning: route: 60001 points"), "{stdout}");
    assert!(
        stdout.contains(warning) && stdout.contains("cannot be completed"),
        "{stdout}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["warnings"][0].as_str().unwrap().contains(warning),
        "{summary}"
    );
    // the trace is whole; the drawings are thinned (60 001 planned points would be ~1 MB)
    for (file, limit) in [("route.svg", 400_000), ("report.html", 1_000_000)] {
        let size = std::fs::metadata(out.join(file)).unwrap().len();
        assert!(size < limit, "{file} is {size} bytes");
    }
}
