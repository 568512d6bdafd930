//! Real-time scheduling on the real clock: the firmware's process and fake-3pi's serial thread
//! run under `SCHED_FIFO`, so a task's tick, a report's last byte and the serial thread's wire
//! deadline are met when due, whatever else the host runs (a build, a test suite). What was
//! asked and what was granted goes into the summary ([`crate::model::host::HostScheduling`]).

use std::io;

use crate::model::host::HostScheduling;

/// Puts the calling thread under `SCHED_FIFO` at `priority`.
pub fn set_current_thread(priority: u8) -> io::Result<()> {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: pthread_self() is the calling thread; param is a valid sched_param.
    let rc = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
    match rc {
        0 => Ok(()),
        e => Err(io::Error::from_raw_os_error(e)),
    }
}

/// Whether the runner may give `priority` to what it starts: tried on a short-lived thread of
/// its own (the check the kernel makes for the firmware's process is the same: `CAP_SYS_NICE`,
/// or `RLIMIT_RTPRIO` of at least `priority`).
pub fn allowed(priority: u8) -> io::Result<()> {
    std::thread::spawn(move || set_current_thread(priority))
        .join()
        .unwrap_or_else(|_| Err(io::Error::other("the priority probe panicked")))
}

/// In a forked child before exec: the process (and every thread it will start) under
/// `SCHED_FIFO` at `priority`. Only an async-signal-safe system call; a refusal is seen by
/// [`is_realtime`] in the parent.
pub fn set_process_in_child(priority: u8) {
    let param = libc::sched_param {
        sched_priority: i32::from(priority),
    };
    // SAFETY: sched_setscheduler is a plain system call on this process.
    unsafe {
        libc::sched_setscheduler(0, libc::SCHED_FIFO, &param);
    }
}

/// The process `pid` runs under `SCHED_FIFO`.
pub fn is_realtime(pid: u32) -> bool {
    // SAFETY: a plain system call on a pid.
    unsafe { libc::sched_getscheduler(pid as libc::pid_t) == libc::SCHED_FIFO }
}

/// What one robot got: `refusal` is the first part that could not have `priority` (the probe,
/// the firmware's process, the serial thread), `None` when every part did.
pub fn outcome(priority: Option<u8>, refusal: Option<String>) -> HostScheduling {
    match priority {
        None => HostScheduling::normal(),
        Some(p) => HostScheduling {
            realtime_priority: Some(p),
            applied: refusal.is_none(),
            refused: refusal,
        },
    }
}
