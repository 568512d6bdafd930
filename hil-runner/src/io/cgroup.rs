//! Each firmware process in a cgroup v2 of its own, where the machine lets the runner make
//! one: the kernel then knows every descendant, whatever it does to its environment, its
//! session or its parent (`setsid -f env -i …`, a double fork). The cgroup is a child of the
//! runner's own cgroup (`/proc/self/cgroup`, on the cgroup2 mount from
//! `/proc/self/mountinfo`), named `hil-runner.PID.START.N` (the runner's pid, its start
//! time in clock ticks, a counter); the child moves itself in between fork and exec, so
//! nothing it starts is outside. At the end of the run every process in it is stopped
//! (`cgroup.kill`, or SIGKILL to each pid where that file is missing), what is left is
//! counted and the directory removed. A runner that was SIGKILLed leaves its cgroups
//! behind, with whatever the death signal did not reach still inside: the next runner's
//! first firmware sweeps every `hil-runner.*` cgroup beside its own whose runner is gone.
//!
//! Where cgroups are not writable (no cgroup2 mount, a read-only one, no permission)
//! [`FirmwareCgroup::create`] says so with `None` and the supervisor falls back to its
//! subreaper and environment tag (`io/process.rs`).

use std::ffi::{CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;

/// The prefix of a firmware cgroup's name.
const PREFIX: &str = "hil-runner.";

/// A firmware's cgroup: its directory and its `cgroup.procs` as a C string, for the child
/// to write itself into before exec (no allocation after fork).
#[derive(Debug)]
pub struct FirmwareCgroup {
    dir: PathBuf,
    procs: CString,
}

/// The directory the runner makes firmware cgroups in, if it can: found (and the stale
/// cgroups of dead runners swept) once per process.
fn base() -> Option<&'static Path> {
    static BASE: OnceLock<Option<PathBuf>> = OnceLock::new();
    BASE.get_or_init(|| {
        let base = own_cgroup_dir()?;
        // writable: a probe directory made and removed
        let probe = base.join(format!("{PREFIX}probe.{}", std::process::id()));
        std::fs::create_dir(&probe).ok()?;
        let usable = probe.join("cgroup.procs").exists();
        let _ = std::fs::remove_dir(&probe);
        if !usable {
            return None;
        }
        sweep_stale(&base);
        Some(base)
    })
    .as_deref()
}

/// Whether firmware processes get cgroups of their own on this machine.
pub fn available() -> bool {
    base().is_some()
}

impl FirmwareCgroup {
    /// A new, empty cgroup for one firmware, or `None` where cgroups are not writable.
    pub fn create() -> Option<FirmwareCgroup> {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let base = base()?;
        let name = format!(
            "{PREFIX}{}.{}.{}",
            std::process::id(),
            start_ticks(std::process::id() as i32)?,
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let dir = base.join(name);
        std::fs::create_dir(&dir).ok()?;
        let procs = CString::new(dir.join("cgroup.procs").as_os_str().as_bytes()).ok()?;
        Some(FirmwareCgroup { dir, procs })
    }

    /// Its directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Its `cgroup.procs`, for [`enter`] in the child.
    pub fn procs(&self) -> CString {
        self.procs.clone()
    }

    /// The processes in it now (not its zombies: the kernel lists only the living).
    pub fn pids(&self) -> Vec<i32> {
        pids_in(&self.dir)
    }

    /// Whether any process is left in it or in a cgroup below it.
    pub fn populated(&self) -> bool {
        populated(&self.dir)
    }

    /// Sends `signal` to every process in it (not below it).
    pub fn signal(&self, signal: Signal) {
        for pid in self.pids() {
            let _ = kill(Pid::from_raw(pid), signal);
        }
    }

    /// Kills everything in it and below it at once.
    pub fn kill_all(&self) {
        kill_dir(&self.dir);
    }

    /// Waits up to `limit` until nothing is left in it, calling `between` (a reap) while it
    /// waits; then removes it. Returns how many processes were still in it.
    pub fn remove(&self, limit: Duration, mut between: impl FnMut()) -> usize {
        let deadline = Instant::now() + limit;
        while self.populated() && Instant::now() < deadline {
            between();
            std::thread::sleep(Duration::from_millis(2));
        }
        let left = count_below(&self.dir);
        remove_tree(&self.dir);
        left
    }
}

/// Moves the calling process into the cgroup whose `cgroup.procs` is `procs` (writes "0",
/// the writer itself). Only async-signal-safe calls: for the child between fork and exec.
pub fn enter(procs: &CStr) -> std::io::Result<()> {
    // SAFETY: open, write and close with a path and a buffer we own: async-signal-safe.
    unsafe {
        let fd = libc::open(procs.as_ptr(), libc::O_WRONLY | libc::O_CLOEXEC);
        if fd < 0 {
            return Err(std::io::Error::last_os_error());
        }
        let wrote = libc::write(fd, b"0".as_ptr().cast(), 1);
        let err = std::io::Error::last_os_error();
        libc::close(fd);
        if wrote != 1 {
            return Err(err);
        }
    }
    Ok(())
}

/// Kills every process in the cgroup at `dir` and below, without waiting: the forced exit.
pub fn kill_now(dir: &Path) {
    kill_dir(dir);
}

/// Kills every process in the cgroup at `dir` and below: `cgroup.kill` where the kernel has
/// it (5.14 and later), else SIGKILL to each listed pid, depth first.
fn kill_dir(dir: &Path) {
    if std::fs::write(dir.join("cgroup.kill"), "1").is_ok() {
        return;
    }
    for sub in subdirs(dir) {
        kill_dir(&sub);
    }
    for pid in pids_in(dir) {
        let _ = kill(Pid::from_raw(pid), Signal::SIGKILL);
    }
}

fn pids_in(dir: &Path) -> Vec<i32> {
    std::fs::read_to_string(dir.join("cgroup.procs"))
        .map(|t| t.lines().filter_map(|l| l.trim().parse().ok()).collect())
        .unwrap_or_default()
}

/// Processes in `dir` and every cgroup below it.
fn count_below(dir: &Path) -> usize {
    pids_in(dir).len() + subdirs(dir).iter().map(|d| count_below(d)).sum::<usize>()
}

fn populated(dir: &Path) -> bool {
    match std::fs::read_to_string(dir.join("cgroup.events")) {
        Ok(events) => events.lines().any(|l| l.trim() == "populated 1"),
        Err(_) => count_below(dir) > 0,
    }
}

fn subdirs(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
                .map(|e| e.path())
                .collect()
        })
        .unwrap_or_default()
}

/// Removes the (empty) cgroup at `dir` and any the firmware made below it, deepest first.
fn remove_tree(dir: &Path) {
    for sub in subdirs(dir) {
        remove_tree(&sub);
    }
    let _ = std::fs::remove_dir(dir);
}

/// The runner's own cgroup v2 directory: the cgroup2 mount point joined with the `0::PATH`
/// line of `/proc/self/cgroup`.
fn own_cgroup_dir() -> Option<PathBuf> {
    let own = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = own.lines().find_map(|l| l.strip_prefix("0::"))?.trim();
    let mounts = std::fs::read_to_string("/proc/self/mountinfo").ok()?;
    // "ID PARENT MAJ:MIN ROOT MOUNT_POINT OPTIONS… - FSTYPE SOURCE SUPER_OPTIONS"
    let mount = mounts.lines().find_map(|line| {
        let (before, after) = line.split_once(" - ")?;
        if after.split_whitespace().next()? != "cgroup2" {
            return None;
        }
        let mut fields = before.split_whitespace();
        let root = fields.nth(3)?;
        let point = fields.next()?;
        Some((root.to_string(), point.replace("\\040", " ")))
    })?;
    // a mount of a subtree (a container's namespace) shows paths relative to its root
    let (root, point) = mount;
    let relative = path
        .strip_prefix(root.trim_end_matches('/'))
        .unwrap_or(path)
        .trim_start_matches('/');
    let dir = Path::new(&point).join(relative);
    dir.is_dir().then_some(dir)
}

/// The start time of process `pid` in clock ticks since boot (`/proc/PID/stat` field 22):
/// with the pid, it names one process for good.
fn start_ticks(pid: i32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &text[text.rfind(')')? + 1..];
    // fields after the name start at field 3 (state): field 22 is the 20th of them
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// The runner a firmware cgroup's name belongs to: `hil-runner.PID.START.N`.
fn owner(name: &str) -> Option<(i32, u64)> {
    let mut parts = name.strip_prefix(PREFIX)?.split('.');
    let pid = parts.next()?.parse().ok()?;
    let start = parts.next()?.parse().ok()?;
    parts.next()?.parse::<u64>().ok()?;
    parts.next().is_none().then_some((pid, start))
}

/// Kills what is left in the firmware cgroups under `base` whose runner no longer runs (a
/// pid gone, or taken by a process started at another time) and removes them.
fn sweep_stale(base: &Path) {
    let Ok(entries) = std::fs::read_dir(base) else {
        return;
    };
    let mut stale = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some((pid, start)) = owner(&name) else {
            continue;
        };
        if start_ticks(pid) != Some(start) {
            stale.push(entry.path());
        }
    }
    for dir in &stale {
        kill_dir(dir);
    }
    let deadline = Instant::now() + Duration::from_secs(1);
    for dir in &stale {
        while populated(dir) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(2));
        }
        let left = count_below(dir);
        if left > 0 {
            tracing::warn!("{}: {left} processes would not die", dir.display());
        }
        remove_tree(dir);
    }
}

#[cfg(test)]
mod tests {
    use super::owner;

    #[test]
    fn a_cgroup_name_says_its_runner() {
        assert_eq!(owner("hil-runner.123.456.7"), Some((123, 456)));
        assert_eq!(owner("hil-runner.123.456"), None);
        assert_eq!(owner("hil-runner.probe.123"), None);
        assert_eq!(owner("hil-runner.1.2.3.4"), None);
        assert_eq!(owner("other.1.2.3"), None);
    }
}
