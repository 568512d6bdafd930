//! The adapter's thread under a real-time policy, alone in its test process: the policy is
//! read back from `/proc/self/task/*/sched` by the thread's name, which only one thread of
//! this process has (the adapters' other tests, run in parallel in their own binary, start
//! threads of the same name).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{Pty, SharedFake3pi};
use fake_3pi::{Fake3pi, Fake3piConfig, TruePose};

/// The scheduling policy of this process's thread named `name` (`/proc/self/task/*/sched`'s
/// `policy`: 0 normal, 1 `SCHED_FIFO`).
fn policy_of_thread(name: &str) -> Option<u32> {
    std::fs::read_dir("/proc/self/task")
        .ok()?
        .flatten()
        .find_map(|task| {
            let comm = std::fs::read_to_string(task.path().join("comm")).ok()?;
            if comm.trim() != name {
                return None;
            }
            let sched = std::fs::read_to_string(task.path().join("sched")).ok()?;
            sched
                .lines()
                .find(|l| l.starts_with("policy"))?
                .split(':')
                .nth(1)?
                .trim()
                .parse()
                .ok()
        })
}

/// The adapter's thread can run real-time: priority 0 is not a `SCHED_FIFO` priority and is
/// refused with the OS's error; with the right to (root, as CI runs), priority 10 puts the
/// thread under `SCHED_FIFO`, as the kernel reports it; without, the refusal is an error too and
/// the thread keeps its normal policy.
#[test]
fn the_adapter_thread_takes_a_realtime_priority_or_says_why_not() {
    let core: SharedFake3pi = Arc::new(Mutex::new(Fake3pi::new(
        Fake3piConfig::default(),
        TruePose::default(),
        1,
    )));
    let running = Pty::open(None)
        .expect("pty")
        .spawn(core, Instant::now())
        .expect("spawn");
    // the thread names itself once it runs
    test_support::wait_until(Duration::from_secs(5), || {
        policy_of_thread("fake-3pi-pty").is_some()
    })
    .expect("the adapter's thread is named fake-3pi-pty");
    let e = running.set_realtime_priority(0).unwrap_err();
    assert_eq!(e.raw_os_error(), Some(libc::EINVAL), "{e}");
    assert_eq!(policy_of_thread("fake-3pi-pty"), Some(0));
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    match running.set_realtime_priority(10) {
        Ok(()) => assert_eq!(policy_of_thread("fake-3pi-pty"), Some(1)),
        Err(e) => {
            assert!(!root, "root is refused SCHED_FIFO: {e}");
            assert_eq!(policy_of_thread("fake-3pi-pty"), Some(0));
        }
    }
    running.join().expect("clean stop");
}
