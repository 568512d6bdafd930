//! End-to-end tests across the rig's crates live in tests/tests/; this
//! library holds what they share: where the fixtures are, fresh output
//! directories, loading a scenario with overrides, the built binaries (the
//! host-built reference firmware among them) and the real-time runs' turn.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use hil_runner::Scenario;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `fixtures/scenarios/<name>.toml`.
pub fn scenario_path(name: &str) -> PathBuf {
    root()
        .join("fixtures/scenarios")
        .join(format!("{name}.toml"))
}

/// Loads `fixtures/scenarios/<name>.toml` with `--set` overrides.
pub fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(scenario_path(name), &overrides)
        .unwrap_or_else(|e| panic!("loading {name}: {e}"))
}

/// A fresh, empty directory under the target directory for one test's outputs.
pub fn out_dir(test: &str) -> PathBuf {
    let dir = target_dir().join("rig-tests").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating the test output directory");
    dir
}

/// The profile directory these tests were built into (`<target>/debug`
/// for the dev profile), found from the test executable's own path:
/// `<target>/<profile>/deps/<test>-<hash>`. CARGO_TARGET_DIR is honoured
/// that way without reading it.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    exe.parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root().join("target/debug"))
}

/// The cargo target directory (the profile directory's parent).
pub fn target_dir() -> PathBuf {
    profile_dir()
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root().join("target"))
}

/// The host-built reference firmware (`robotat-firmware`), built once per
/// test process with `cargo build -p robotat-firmware` into the same target
/// directory and profile as the tests (so nothing is built twice).
pub fn reference_firmware() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        cargo_build(&["-p", "robotat-firmware", "--bin", "robotat-firmware"]);
        let exe = profile_dir().join("robotat-firmware");
        assert!(exe.exists(), "{} missing after the build", exe.display());
        exe
    })
}

/// The directory holding the rig's binaries (`hil-runner`, `fake-robotat`,
/// `fake-3pi`, `robotat-firmware`), built once per test process into this
/// profile like [`reference_firmware`].
pub fn binaries() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        cargo_build(&[
            "--bins",
            "-p",
            "hil-runner",
            "-p",
            "fake-robotat",
            "-p",
            "fake-3pi",
            "-p",
            "robotat-firmware",
        ]);
        profile_dir()
    })
}

/// `cargo build -q ARGS…` with the tests' own profile and target directory.
fn cargo_build(args: &[&str]) {
    let profile = match profile_dir().file_name().and_then(|n| n.to_str()) {
        Some("debug") | None => "dev".to_string(),
        Some(name) => name.to_string(),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root())
        .args(["build", "-q", "--profile", &profile])
        .args(args)
        .env("CARGO_TARGET_DIR", target_dir())
        .status()
        .expect("running cargo build");
    assert!(status.success(), "cargo build {} failed", args.join(" "));
}

/// Held by each real-time run for its whole length: runs on the real clock
/// measure how well a firmware keeps time, so they take turns instead of
/// sharing the machine's cores with each other.
pub fn real_time_turn() -> std::sync::MutexGuard<'static, ()> {
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    TURN.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
