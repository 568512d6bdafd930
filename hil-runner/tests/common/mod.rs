//! Shared by hil-runner's CLI tests: the repository root, a fresh scratch directory, and
//! running the built `hil-runner` binary from the root (under a [`ChildGuard`], so a failed
//! assertion leaves no runner behind); a pty standing in for the bench's USB–UART adapter;
//! [`browser`]: headless Chromium.
#![allow(dead_code)]

pub mod browser;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use test_support::ChildGuard;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn hil_runner(args: &[&str]) -> Output {
    output(
        Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args(args),
    )
}

/// A pty pair in raw mode: the master end stays with the test (the ESP32's side), the slave's
/// path is the "USB–UART adapter".
pub fn adapter() -> (std::fs::File, String) {
    let pair = nix::pty::openpty(None, None).unwrap();
    let mut t = nix::sys::termios::tcgetattr(&pair.slave).unwrap();
    nix::sys::termios::cfmakeraw(&mut t);
    nix::sys::termios::tcsetattr(&pair.slave, nix::sys::termios::SetArg::TCSANOW, &t).unwrap();
    let path = std::fs::read_link(format!(
        "/proc/self/fd/{}",
        std::os::fd::AsRawFd::as_raw_fd(&pair.slave)
    ))
    .unwrap()
    .display()
    .to_string();
    // the slave stays open in this process too, so the pty lives while the runner opens it
    std::mem::forget(pair.slave);
    (std::fs::File::from(pair.master), path)
}

/// Loopback for the bench's two listening addresses (the lab's 192.168.50.x are the defaults):
/// a bench test's outcome never depends on which check the runner makes first.
pub const LOOPBACK_BENCH: [&str; 4] = [
    "--set",
    "bench.robotat_bind=127.0.0.1:0",
    "--set",
    "bench.telemetry_bind=127.0.0.1:0",
];

/// `hil-runner run` of route 1 on a bench whose serial device does not exist, the lab's
/// binds on loopback ([`LOOPBACK_BENCH`]): the outcome does not depend on the order of the
/// checks.
pub const BENCH_WITHOUT_SERIAL: [&str; 10] = [
    "run",
    "fixtures/scenarios/route1.toml",
    "--firmware",
    "bench",
    "--set",
    "bench.serial=/nonexistent/ttyUSB9",
    LOOPBACK_BENCH[0],
    LOOPBACK_BENCH[1],
    LOOPBACK_BENCH[2],
    LOOPBACK_BENCH[3],
];

/// `command`'s output, as [`Command::output`] gives it, with the process (and its process
/// group) killed if the test panics while it runs.
pub fn output(command: &mut Command) -> Output {
    ChildGuard::spawn(command.stdout(Stdio::piped()).stderr(Stdio::piped()))
        .and_then(ChildGuard::wait_with_output)
        .unwrap_or_else(|e| panic!("running {command:?}: {e}"))
}

/// `base` made unique to this test process (`1001.0012345` for pid 12345), so the checks
/// here never see another test run's firmware. Fixed width, so no marker is part of
/// another; a number, so `sleep` takes it as its duration (about `base` s).
pub fn marker(base: u32) -> String {
    format!("{base}.{:07}", std::process::id())
}

/// Processes whose command line holds `marker` (zombies have none: they are not listed).
pub fn processes_with(marker: &str) -> Vec<(i32, String)> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<i32>().ok())
        else {
            continue;
        };
        if let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) {
            let cmdline = String::from_utf8_lossy(&cmdline).replace('\0', " ");
            if cmdline.contains(marker) {
                found.push((pid, cmdline));
            }
        }
    }
    found
}

/// Whether this machine lets a process make a child of its own cgroup v2 (what the runner
/// needs to give a firmware a cgroup): a probe directory made and removed.
pub fn cgroups_writable() -> bool {
    let own = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    let Some(path) = own.lines().find_map(|l| l.strip_prefix("0::")) else {
        return false;
    };
    let mounts = std::fs::read_to_string("/proc/self/mountinfo").unwrap_or_default();
    let Some((root, point)) = mounts.lines().find_map(|line| {
        let (before, after) = line.split_once(" - ")?;
        (after.split_whitespace().next()? == "cgroup2").then_some(())?;
        let mut fields = before.split_whitespace();
        Some((fields.nth(3)?.to_string(), fields.next()?.to_string()))
    }) else {
        return false;
    };
    let relative = path
        .trim()
        .strip_prefix(root.trim_end_matches('/'))
        .unwrap_or(path.trim())
        .trim_start_matches('/');
    let probe = Path::new(&point)
        .join(relative)
        .join(format!("hil-test-probe.{}", std::process::id()));
    let made = std::fs::create_dir(&probe).is_ok() && probe.join("cgroup.procs").exists();
    let _ = std::fs::remove_dir(&probe);
    made
}
