//! The pytest-embedded service `hil` (python/pytest-embedded-hil, issue 24 item 5) under CI: its
//! own pytest suite — Espressif-style `pytest_*.py` files against the package's test apps, the
//! service seen from outside (build errors, clean-up, `--target`), the `rig` fixture on route 1 —
//! run with the hil-runner built here. pytest's output is the failure message; a machine without
//! pytest-embedded (scripts/setup installs it) skips, which fails under CI.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rig_tests::{binaries, out_dir, root};
use test_support::{skipped, ChildGuard};

/// The interpreter scripts/setup installs into (and idf-host's kconfiglib runs on).
fn python() -> String {
    std::env::var("HIL_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The whole suite's bound: it took 15–25 s with the apps' builds cached and 48 s from an empty
/// idf-host cache (24 Dec 2026, load average 7 on two cores).
const SUITE_TIMEOUT: Duration = Duration::from_secs(300);

#[test]
fn the_packages_pytest_suite_passes_against_the_hil_runner_built_here() {
    let modules = "import pytest, pytest_embedded, pytest_embedded_idf, pytest_embedded_hil";
    let found = Command::new(python())
        .args(["-c", modules])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    if !found.is_ok_and(|status| status.success()) {
        skipped(
            "pytest_embedded",
            &format!(
                "{} cannot `{modules}`: run scripts/setup (pip installs pytest-embedded, pytest-embedded-idf and python/pytest-embedded-hil)",
                python()
            ),
        );
        return;
    }
    let runner = binaries().join("hil-runner");
    let dir = out_dir("pytest_embedded");
    let (stdout, stderr) = (dir.join("stdout"), dir.join("stderr"));
    let mut pytest = ChildGuard::spawn(
        Command::new(python())
            .current_dir(root())
            .args(["-m", "pytest", "python/pytest-embedded-hil/tests", "-q"])
            .env("HIL_RUNNER", &runner)
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&stdout).unwrap())
            .stderr(std::fs::File::create(&stderr).unwrap()),
    )
    .expect("starting pytest");
    let start = Instant::now();
    let status = pytest
        .wait_timeout(SUITE_TIMEOUT)
        .expect("waiting for pytest");
    let output = format!(
        "{}{}",
        std::fs::read_to_string(&stdout).unwrap_or_default(),
        std::fs::read_to_string(&stderr).unwrap_or_default()
    );
    let status =
        status.unwrap_or_else(|| panic!("pytest still running after {SUITE_TIMEOUT:?}:\n{output}"));
    assert!(status.success(), "pytest failed ({status}):\n{output}");
    assert!(
        output.contains(" passed") && !output.contains("skipped") && !output.contains("deselected"),
        "every test of the suite must run and pass:\n{output}"
    );
    eprintln!(
        "pytest suite: {:.1} s\n{output}",
        start.elapsed().as_secs_f64()
    );
}
