//! The turn excludes another thread of the same process and another process
//! (`flock(1)` from util-linux, as a second test binary would take it), and
//! is free again once dropped; a test that waits too long is told who holds it;
//! `take()` locks the user's own file in the temp directory, or the one
//! `HIL_REALTIME_LOCK` names.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn lock_file(name: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&path);
    path
}

#[test]
fn another_thread_waits_until_the_turn_is_dropped() {
    let path = lock_file("thread.lock");
    let turn = realtime_turn::take_at(&path);
    let waiting = {
        let path = path.clone();
        std::thread::Builder::new()
            .name("the waiting test".into())
            .spawn(move || realtime_turn::wait_at(&path, Duration::from_millis(200)).map(drop))
            .unwrap()
    };
    let refused = waiting.join().unwrap().unwrap_err();
    let me = std::thread::current().name().unwrap().to_string();
    assert!(
        refused.contains("held by pid") && refused.contains(&me),
        "names the holder: {refused}"
    );
    drop(turn);
    let again = realtime_turn::wait_at(&path, Duration::from_secs(30));
    assert!(again.is_ok(), "free once dropped: {:?}", again.err());
}

/// `flock --nonblock --exclusive path true`'s exit code: 0 taken, 1 held elsewhere.
fn try_lock(path: &Path) -> Option<i32> {
    Command::new("flock")
        .args(["--nonblock", "--exclusive"])
        .arg(path)
        .arg("true")
        .status()
        .expect("running flock(1) (util-linux)")
        .code()
}

#[test]
fn another_process_cannot_take_a_held_turn() {
    let path = lock_file("process.lock");
    let turn = realtime_turn::take_at(&path);
    assert_eq!(try_lock(&path), Some(1), "held: another process is refused");
    drop(turn);
    assert_eq!(try_lock(&path), Some(0), "dropped: another process gets it");
}

/// One test for both, as it sets `HIL_REALTIME_LOCK` (no other test here reads it).
#[test]
fn take_locks_the_users_file_in_the_temp_directory_or_the_one_named() {
    if std::env::var_os(realtime_turn::LOCK_ENV).is_none() {
        let path = realtime_turn::lock_path();
        let id = Command::new("id")
            .arg("-u")
            .output()
            .expect("running id(1)");
        let uid = String::from_utf8(id.stdout).unwrap();
        assert_eq!(path.parent(), Some(std::env::temp_dir().as_path()));
        assert_eq!(
            path.file_name().and_then(|n| n.to_str()),
            Some(format!("hil-rig-real-time-{}.lock", uid.trim()).as_str())
        );
        let turn = realtime_turn::take();
        // Another checkout's test may take it the moment it is dropped: only "held" is certain.
        assert_eq!(try_lock(&path), Some(1), "held: another process is refused");
        drop(turn);
    }
    let named = lock_file("named.lock");
    std::env::set_var(realtime_turn::LOCK_ENV, &named);
    assert_eq!(realtime_turn::lock_path(), named);
    let turn = realtime_turn::take();
    assert_eq!(
        try_lock(&named),
        Some(1),
        "held: another process is refused"
    );
    drop(turn);
    assert_eq!(
        try_lock(&named),
        Some(0),
        "dropped: another process gets it"
    );
    std::env::remove_var(realtime_turn::LOCK_ENV);
}
