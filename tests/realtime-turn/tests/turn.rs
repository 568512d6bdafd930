//! The turn excludes another thread of the same process and another process
//! (`flock(1)` from util-linux, as a second test binary would take it), and
//! is free again once dropped; a test that waits too long is told who holds it.

use std::path::PathBuf;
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

#[test]
fn another_process_cannot_take_a_held_turn() {
    let path = lock_file("process.lock");
    let try_lock = || {
        Command::new("flock")
            .args(["--nonblock", "--exclusive"])
            .arg(&path)
            .arg("true")
            .status()
            .expect("running flock(1) (util-linux)")
    };
    let turn = realtime_turn::take_at(&path);
    assert_eq!(
        try_lock().code(),
        Some(1),
        "held: another process is refused"
    );
    drop(turn);
    assert!(try_lock().success(), "dropped: another process gets it");
}

#[test]
fn the_lock_is_in_the_target_directory() {
    let path = realtime_turn::lock_path();
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    assert_eq!(path.file_name().unwrap(), realtime_turn::LOCK_FILE);
    assert_eq!(Some(path.parent().unwrap()), tmp.parent(), "{path:?}");
}
