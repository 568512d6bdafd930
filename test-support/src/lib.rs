//! What every test that spawns a process or makes files needs, so a failed assertion never
//! leaves anything behind: [`ChildGuard`] (a child in its own process group, the group ended
//! with SIGTERM, then SIGKILL, and the child reaped on drop), [`TempDir`] (removed on drop),
//! [`wait_until`] (poll a condition with a deadline, instead of sleeping and hoping), and
//! [`skipped`] (a test whose prerequisite is missing says so, and fails under CI).

use std::io;
use std::ops::{Deref, DerefMut};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, ExitStatus, Output};
use std::time::{Duration, Instant};

pub use tempfile::TempDir;

/// A temp dir removed (with everything in it) when dropped, also when the test panics.
pub fn temp_dir(prefix: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(prefix)
        .tempdir()
        .expect("making a temp dir")
}

/// A spawned child in a process group of its own: dropping the guard while the child runs, or
/// while the test panics, ends the whole group (the child and whatever it started): SIGTERM,
/// then after at most [`TERM_GRACE`] SIGKILL, and reaps the child, so a failed assertion leaves no process running. A child that
/// was waited for and a test that goes on leave the group alone: what the child left behind
/// is then the test's to check (a runner's leaked firmware is not hidden by its guard).
/// Derefs to the [`Child`] for its pipes and pid.
#[derive(Debug)]
pub struct ChildGuard {
    child: Child,
    reaped: bool,
}

impl ChildGuard {
    /// Spawns `command` as the leader of a new process group.
    pub fn spawn(command: &mut Command) -> io::Result<ChildGuard> {
        let child = command.process_group(0).spawn()?;
        Ok(ChildGuard {
            child,
            reaped: false,
        })
    }

    /// The child's pid (also its process group's id).
    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// Waits for the child to exit (its group is still killed on drop).
    pub fn wait(&mut self) -> io::Result<ExitStatus> {
        let status = self.child.wait()?;
        self.reaped = true;
        Ok(status)
    }

    /// Waits at most `timeout` for the child to exit: `None` when it is still running.
    pub fn wait_timeout(&mut self, timeout: Duration) -> io::Result<Option<ExitStatus>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait()? {
                self.reaped = true;
                return Ok(Some(status));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Collects the child's piped stdout and stderr and its exit status, as
    /// [`Child::wait_with_output`] does, while still killing the group afterwards.
    pub fn wait_with_output(mut self) -> io::Result<Output> {
        let mut stdout = Vec::new();
        let mut stderr = Vec::new();
        let out = self.child.stdout.take();
        let err = self.child.stderr.take();
        let reader = std::thread::spawn(move || {
            let mut stderr = Vec::new();
            if let Some(mut err) = err {
                io::Read::read_to_end(&mut err, &mut stderr).ok();
            }
            stderr
        });
        if let Some(mut out) = out {
            io::Read::read_to_end(&mut out, &mut stdout)?;
        }
        stderr.extend(reader.join().expect("the stderr reader"));
        let status = self.wait()?;
        Ok(Output {
            status,
            stdout,
            stderr,
        })
    }

    /// Sends `signal` to the child alone (not its group).
    pub fn signal(&self, signal: i32) -> io::Result<()> {
        // SAFETY: kill(2) with a pid we spawned and have not reaped yet.
        if unsafe { libc::kill(self.pid(), signal) } == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    }
}

impl Deref for ChildGuard {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.child
    }
}

impl DerefMut for ChildGuard {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.child
    }
}

/// How long a dropped guard's group has to end after SIGTERM before SIGKILL: a runner stops its
/// firmware on SIGTERM (500 ms grace), where SIGKILL would leave the firmware's descendants.
pub const TERM_GRACE: Duration = Duration::from_secs(3);

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let reaped = self.reaped || matches!(self.child.try_wait(), Ok(Some(_)));
        if reaped && !std::thread::panicking() {
            return;
        }
        // SAFETY: killpg(2) on the group this child leads: an unreaped child keeps the id
        // ours; after a reap the id is reused only once the whole pid space has cycled, and
        // an empty group only gives ESRCH.
        unsafe { libc::killpg(self.pid(), libc::SIGTERM) };
        if !reaped {
            let _ = self.wait_timeout(TERM_GRACE);
        }
        // SAFETY: as above.
        unsafe { libc::killpg(self.pid(), libc::SIGKILL) };
        let _ = self.child.wait();
    }
}

/// A condition that did not hold within its timeout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TimedOut {
    pub waited: Duration,
}

impl std::fmt::Display for TimedOut {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "condition not met within {:?}", self.waited)
    }
}

impl std::error::Error for TimedOut {}

/// Polls `condition` every few milliseconds until it holds (`Ok`) or `timeout` has passed
/// (`Err`): how a test waits on an event instead of sleeping for a guessed time.
pub fn wait_until(timeout: Duration, mut condition: impl FnMut() -> bool) -> Result<(), TimedOut> {
    let start = Instant::now();
    loop {
        if condition() {
            return Ok(());
        }
        if start.elapsed() >= timeout {
            return Err(TimedOut {
                waited: start.elapsed(),
            });
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A test that cannot run here (`why`: the missing prerequisite) says so on stderr and
/// returns, except under CI (`CI` set), where the missing prerequisite fails the test: a
/// skip that passes is never silent where nobody reads the captured output.
#[track_caller]
pub fn skipped(test: &str, why: &str) {
    assert!(
        std::env::var_os("CI").is_none(),
        "{test} cannot run under CI: {why}"
    );
    eprintln!("SKIPPED: {test}: {why}");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn alive(pid: i32) -> bool {
        // A zombie is not alive: read its state.
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| {
                !s.rsplit(')')
                    .next()
                    .unwrap_or("")
                    .trim_start()
                    .starts_with('Z')
            })
            .unwrap_or(false)
    }

    #[test]
    fn dropping_the_guard_kills_the_child_and_its_grandchildren() {
        let dir = temp_dir("guard");
        let pidfile = dir.path().join("grandchild");
        let mut command = Command::new("sh");
        command
            .arg("-c")
            .arg(format!("sleep 300 & echo $! > {}; wait", pidfile.display()));
        let guard = ChildGuard::spawn(&mut command).unwrap();
        let child = guard.pid();
        wait_until(Duration::from_secs(5), || {
            std::fs::read_to_string(&pidfile).is_ok_and(|s| s.ends_with('\n'))
        })
        .unwrap();
        let grandchild: i32 = std::fs::read_to_string(&pidfile)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!(alive(child) && alive(grandchild));
        drop(guard);
        assert!(!alive(child), "the child {child} outlived its guard");
        wait_until(Duration::from_secs(5), || !alive(grandchild))
            .expect("the grandchild outlived the guard");
    }

    #[test]
    fn a_panicking_test_still_kills_its_child_and_removes_its_dir() {
        let (pid_tx, pid_rx) = std::sync::mpsc::channel();
        let outcome = std::thread::spawn(move || {
            let dir = temp_dir("panic");
            let guard = ChildGuard::spawn(Command::new("sleep").arg("300")).unwrap();
            pid_tx
                .send((guard.pid(), dir.path().to_path_buf()))
                .unwrap();
            panic!("a forced assertion failure");
        })
        .join();
        assert!(outcome.is_err());
        let (pid, path) = pid_rx.recv().unwrap();
        assert!(!alive(pid), "sleep {pid} outlived the panic");
        assert!(!path.exists(), "{} outlived the panic", path.display());
    }

    #[test]
    fn a_child_waited_for_leaves_its_group_to_the_test() {
        let dir = temp_dir("waited");
        let pidfile = dir.path().join("left");
        let mut guard = ChildGuard::spawn(
            Command::new("sh")
                .arg("-c")
                .arg(format!("sleep 300 & echo $! > {}", pidfile.display())),
        )
        .unwrap();
        assert!(guard.wait().unwrap().success());
        drop(guard);
        let left: i32 = std::fs::read_to_string(&pidfile)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!(alive(left), "the guard hid what its child left");
        // SAFETY: kill(2) on the sleep this test started.
        unsafe { libc::kill(left, libc::SIGKILL) };
    }

    #[test]
    fn wait_until_reports_success_and_timeout() {
        let start = Instant::now();
        let mut calls = 0;
        assert_eq!(
            wait_until(Duration::from_secs(5), || {
                calls += 1;
                calls == 3
            }),
            Ok(())
        );
        assert_eq!(calls, 3);
        let err = wait_until(Duration::from_millis(30), || false).unwrap_err();
        assert!(err.waited >= Duration::from_millis(30));
        assert!(start.elapsed() < Duration::from_secs(5));
    }

    #[test]
    fn wait_with_output_collects_both_pipes() {
        let guard = ChildGuard::spawn(
            Command::new("sh")
                .args(["-c", "echo out; echo err >&2; exit 3"])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped()),
        )
        .unwrap();
        let output = guard.wait_with_output().unwrap();
        assert_eq!(output.status.code(), Some(3));
        assert_eq!(output.stdout, b"out\n");
        assert_eq!(output.stderr, b"err\n");
    }
}
