//! CI runs (issue 13, part 4): several scenarios and directories in one
//! `hil-runner run`, `--jobs`, one output directory per scenario, one JUnit
//! file for all, the exit code the worst of the runs (3 > 2 > 1 > 0), and
//! the JUnit file valid against `tests/data/junit.xsd` (checked with
//! Debian's `xmllint`, installed by scripts/setup).

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{hil_runner, root, scratch, BENCH_WITHOUT_SERIAL};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Validates `xml` against the shipped JUnit schema with xmllint.
fn assert_valid_junit(xml: &Path) {
    let xsd = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/junit.xsd");
    let o = Command::new("xmllint")
        .args(["--noout", "--schema"])
        .arg(&xsd)
        .arg(xml)
        .output()
        .expect("xmllint is installed (scripts/setup installs libxml2-utils)");
    assert!(
        o.status.success(),
        "{} does not validate against junit.xsd:\n{}\n{}",
        xml.display(),
        text(&o),
        std::fs::read_to_string(xml).unwrap_or_default()
    );
}

#[test]
fn a_directory_and_files_run_in_parallel_into_one_junit_file() {
    let out = scratch("ci-mixed");
    let dir = out.join("scenarios");
    std::fs::create_dir_all(&dir).unwrap();
    let route1 = std::fs::read_to_string(root().join("fixtures/scenarios/route1.toml")).unwrap();
    std::fs::write(
        dir.join("strict.toml"),
        route1.replace("max_cross_track_m = 0.10", "max_cross_track_m = 0.001"),
    )
    .unwrap();
    std::fs::write(dir.join("broken.toml"), "route = \"route1\"\nspeed = 9.0\n").unwrap();
    std::fs::write(dir.join("notes.txt"), "not a scenario").unwrap();
    let junit = out.join("junit.xml");
    let runs = out.join("runs");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "fixtures/scenarios/route2.toml",
        dir.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        runs.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "config error is the worst: {}",
        text(&o)
    );
    let all = text(&o);
    assert!(
        all.contains("broken.toml"),
        "the bad scenario is named: {all}"
    );
    assert!(
        all.contains("4 scenarios: 2 passed, 1 failed, 1 not run"),
        "{all}"
    );
    for name in ["route1", "route2", "strict"] {
        assert!(
            runs.join(name).join("summary.json").exists(),
            "{name} has its own output directory"
        );
    }
    assert!(!runs.join("broken").exists());
    assert_valid_junit(&junit);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("<testsuites name=\"hil-runner\" tests=\"13\" failures=\"1\" errors=\"1\" skipped=\"0\""),
        "{xml}"
    );
    assert_eq!(xml.matches("<testsuite ").count(), 4, "{xml}");
    assert!(xml.contains("type=\"run_error\""), "{xml}");
    assert!(
        xml.contains("<failure message=\"value ") && xml.contains("against limit 0.001\""),
        "{xml}"
    );
    assert!(
        xml.contains(&format!(
            "{}",
            runs.join("route2").join("trace.jsonl").display()
        )),
        "artefact paths in system-out: {xml}"
    );
    assert!(xml.contains("<system-out>route1: reference in "), "{xml}");
}

#[test]
fn a_failed_assertion_beside_passing_runs_exits_1() {
    let out = scratch("ci-fail");
    let strict = out.join("strict.toml");
    let route1 = std::fs::read_to_string(root().join("fixtures/scenarios/route1.toml")).unwrap();
    std::fs::write(
        &strict,
        route1.replace("mean_cross_track_m = 0.05", "mean_cross_track_m = 0.0001"),
    )
    .unwrap();
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route3.toml",
        strict.to_str().unwrap(),
        "-q",
        "--out",
        out.join("runs").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("FAIL mean_cross_track_m"), "{stdout}");
    assert!(
        !stdout.contains("ok   "),
        "-q prints only failures: {stdout}"
    );
}

#[test]
fn a_crashed_firmware_is_a_junit_error_and_exit_3() {
    let _turn = realtime_turn::take();
    let out = scratch("ci-crash");
    let junit = out.join("junit.xml");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "fixtures/scenarios/route2.toml",
        "--firmware",
        "exec:sh -c 'echo booting; kill -SEGV $$'",
        "--out",
        out.join("runs").to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert_valid_junit(&junit);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(xml.matches("type=\"firmware_failure\"").count(), 2, "{xml}");
    assert!(xml.contains("SIGSEGV"), "{xml}");
}

#[test]
fn an_unavailable_bench_is_skipped_in_junit() {
    let out = scratch("ci-bench");
    let junit = out.join("junit.xml");
    let o = hil_runner(
        &[
            &BENCH_WITHOUT_SERIAL[..],
            &[
                "--junit",
                junit.to_str().unwrap(),
                "--out",
                out.join("run").to_str().unwrap(),
            ],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_valid_junit(&junit);
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("<skipped message=\"serial device /nonexistent/ttyUSB9"),
        "{xml}"
    );
}

#[test]
fn an_empty_directory_is_a_usage_error() {
    let out = scratch("ci-empty");
    let o = hil_runner(&["run", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no *.toml scenario"), "{}", text(&o));
}
