//! One real-time run at a time, across every test on the machine.
//!
//! Runs on the real clock measure how well a firmware (or an ESP-IDF app, or
//! the rig itself) keeps time, so two of them sharing the machine's cores skew
//! each other. Cargo runs the tests of one binary in parallel threads, nextest
//! runs every test in a process of its own, and two checkouts (two target
//! directories) may run their suites at once, so the turn is a file lock
//! (`flock(2)`) on one file per user per machine: `hil-rig-real-time-<uid>.lock`
//! in the system temp directory ([`lock_path`]; `HIL_REALTIME_LOCK` names
//! another). The user id in its name keeps a file another user made from
//! blocking or breaking the turn. An exclusive lock on an open file description
//! excludes other threads and other processes alike. Every real-time test
//! takes it first:
//!
//! ```no_run
//! let _turn = realtime_turn::take();
//! // … the real-time run …
//! ```
//!
//! Dropping the [`Turn`] lets the next one go. A test that waits longer than
//! [`MAX_WAIT`] fails, naming the test that holds the turn.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use nix::fcntl::{Flock, FlockArg};
use nix::unistd::getuid;

/// The environment variable that names the lock file instead of [`lock_path`]'s default.
pub const LOCK_ENV: &str = "HIL_REALTIME_LOCK";

/// Longest wait for a turn: far above the real-time tests of one binary
/// together (the suite stays well under 15 minutes).
pub const MAX_WAIT: Duration = Duration::from_secs(20 * 60);

/// A held turn; the next real-time test goes when it is dropped.
#[must_use = "the turn ends when the guard is dropped"]
pub struct Turn {
    _lock: Flock<File>,
}

/// Waits for the turn at [`lock_path`]: every real-time test calls this first.
pub fn take() -> Turn {
    take_at(&lock_path())
}

/// Waits (at most [`MAX_WAIT`]) for the turn kept at `path`.
pub fn take_at(path: &Path) -> Turn {
    match wait_at(path, MAX_WAIT) {
        Ok(turn) => turn,
        Err(e) => panic!("{e}"),
    }
}

/// Waits at most `limit` for the turn kept at `path`; the error says why
/// there is none (the file cannot be opened, or who held it all along).
pub fn wait_at(path: &Path, limit: Duration) -> Result<Turn, String> {
    let open = || {
        OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| format!("real-time turn: cannot open {}: {e}", path.display()))
    };
    let file = open()?;
    // A thread blocks in flock(2); the caller waits on its answer with a limit. A lock taken
    // after the caller gave up is dropped at once: the send fails and returns it.
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let locked = Flock::lock(file, FlockArg::LockExclusive).map_err(|(_, e)| e);
        let _ = tx.send(locked);
    });
    match rx.recv_timeout(limit) {
        Ok(Ok(lock)) => {
            let holder = format!(
                "pid {} test {}\n",
                std::process::id(),
                std::thread::current().name().unwrap_or("(unnamed)")
            );
            // Who holds the turn, for the message of a test that waits too long.
            let mut file: &File = &lock;
            let _ = file.set_len(0).and_then(|()| {
                file.rewind()?;
                file.write_all(holder.as_bytes())
            });
            Ok(Turn { _lock: lock })
        }
        Ok(Err(errno)) => Err(format!("real-time turn: flock {}: {errno}", path.display())),
        Err(_) => {
            let mut holder = String::new();
            let _ = open().map(|mut f| f.read_to_string(&mut holder));
            Err(format!(
                "real-time turn: waited {:?} for {}; held by {}",
                limit,
                path.display(),
                holder.trim()
            ))
        }
    }
}

/// The turn's lock file: the path [`LOCK_ENV`] names if it is set (and not
/// empty), else `hil-rig-real-time-<uid>.lock` in the system temp directory
/// (`std::env::temp_dir()`), one for every test of this user on the machine,
/// whichever checkout or target directory it was built in.
pub fn lock_path() -> PathBuf {
    match std::env::var_os(LOCK_ENV) {
        Some(path) if !path.is_empty() => PathBuf::from(path),
        _ => std::env::temp_dir().join(format!("hil-rig-real-time-{}.lock", getuid())),
    }
}
