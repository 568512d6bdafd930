//! Real-time adapters around the sans-IO core: a pty pair ([`Pty`]), a serial device
//! ([`SerialDevice`]) and the Robotat TCP agent port ([`AgentPort`]).
//!
//! Each runs on its own thread and drives a shared `Arc<Mutex<Fake3pi>>` with
//! `now = start.elapsed()`: it waits for bytes (at most until the core's next deadline, and
//! never more than [`MAX_WAIT`] so a stop is seen quickly), then, holding the lock only for
//! that, feeds what came, advances the core and collects the writes due, and writes them out
//! after releasing the lock. The caller keeps the same `Arc` to read the true pose meanwhile
//! (`core.lock().unwrap().true_pose_at(start.elapsed())`) and stops the adapter with
//! [`Running::stop`] (or by dropping it).

mod agent;
mod pty;
mod serial;

use std::io;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

pub use agent::{AgentLinkFaults, AgentPort};
pub use pty::Pty;
pub use serial::SerialDevice;

use crate::{Fake3pi, WIRE_BACKLOG};

/// Longest wait for input before the adapter looks at its stop flag and the core again.
pub const MAX_WAIT: Duration = Duration::from_millis(10);

/// The core as adapters share it with the runner.
pub type SharedFake3pi = Arc<Mutex<Fake3pi>>;

/// What one wait for input gave.
pub(crate) enum Input {
    Bytes(usize),
    Nothing,
}

/// A byte link to the firmware side, as an adapter's thread uses it.
pub(crate) trait Link: Send {
    /// Waits up to `wait` for bytes.
    fn read_wait(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<Input>;
    /// Writes one write; returns how many bytes could not be delivered (full buffer, no peer).
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize>;
}

/// A running adapter: stop it, wait for it, see what it lost.
#[derive(Debug)]
pub struct Running {
    stop: Arc<AtomicBool>,
    lost: Arc<AtomicU64>,
    thread: Option<JoinHandle<io::Result<()>>>,
    location: String,
}

impl Running {
    /// Where the firmware side connects: a device path or a socket address.
    pub fn location(&self) -> &str {
        &self.location
    }

    /// Asks the adapter to stop (it does within about [`MAX_WAIT`]).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// A flag that stops the adapter when set (for signal handlers and shutdown futures).
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.stop)
    }

    /// True once the adapter's thread has ended (stopped or failed).
    pub fn is_finished(&self) -> bool {
        self.thread.as_ref().map_or(true, JoinHandle::is_finished)
    }

    /// Runs the adapter's thread under the real-time policy `SCHED_FIFO` at `priority` (1–99):
    /// its waits for the firmware's bytes and for the wire's next deadline end when they are
    /// due, whatever else the host runs (a normal thread's wake-up can be milliseconds late on
    /// a loaded machine). Refused without the right to (`CAP_SYS_NICE` or `ulimit -r`): the
    /// OS error is returned and the thread keeps its normal scheduling.
    pub fn set_realtime_priority(&self, priority: u8) -> io::Result<()> {
        use std::os::unix::thread::JoinHandleExt;
        let Some(thread) = &self.thread else {
            return Err(io::Error::other("the adapter has ended"));
        };
        let param = libc::sched_param {
            sched_priority: i32::from(priority),
        };
        // SAFETY: the handle names a thread that has not been joined (we hold it); param is
        // a valid sched_param.
        let rc =
            unsafe { libc::pthread_setschedparam(thread.as_pthread_t(), libc::SCHED_FIFO, &param) };
        if rc == 0 {
            Ok(())
        } else {
            Err(io::Error::from_raw_os_error(rc))
        }
    }

    /// Output bytes the link could not take (nobody reading, full buffers, no client).
    pub fn lost_output_bytes(&self) -> u64 {
        self.lost.load(Ordering::Relaxed)
    }

    /// Stops the adapter and waits for it; returns the error that ended it, if any.
    pub fn join(mut self) -> io::Result<()> {
        self.stop();
        self.wait()
    }

    fn wait(&mut self) -> io::Result<()> {
        match self.thread.take().map(JoinHandle::join) {
            None => Ok(()),
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(io::Error::other("fake-3pi adapter thread panicked")),
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop();
        if let Err(e) = self.wait() {
            tracing::warn!("fake-3pi adapter ended with: {e}");
        }
    }
}

/// Starts the thread that pumps bytes between `link` and `core` until stopped.
pub(crate) fn spawn(
    name: &str,
    location: String,
    mut link: impl Link + 'static,
    core: SharedFake3pi,
    start: Instant,
) -> io::Result<Running> {
    let stop = Arc::new(AtomicBool::new(false));
    let lost = Arc::new(AtomicU64::new(0));
    let (thread_stop, thread_lost) = (Arc::clone(&stop), Arc::clone(&lost));
    let thread = std::thread::Builder::new()
        .name(format!("fake-3pi-{name}"))
        .spawn(move || {
            let mut buf = [0u8; 1024];
            while !thread_stop.load(Ordering::Relaxed) {
                let lost = exchange(&mut link, &core, start, &mut buf)?;
                thread_lost.fetch_add(lost, Ordering::Relaxed);
            }
            Ok(())
        })?;
    Ok(Running {
        stop,
        lost,
        thread: Some(thread),
        location,
    })
}

fn lock(core: &Mutex<Fake3pi>) -> io::Result<std::sync::MutexGuard<'_, Fake3pi>> {
    core.lock()
        .map_err(|_| io::Error::other("fake-3pi core mutex poisoned"))
}

/// One round: wait for input (up to the next deadline), feed it, write what is due.
/// Returns the bytes the link could not deliver.
fn exchange(
    link: &mut impl Link,
    core: &Mutex<Fake3pi>,
    start: Instant,
    buf: &mut [u8],
) -> io::Result<u64> {
    let (wait, room) = {
        let core = lock(core)?;
        let now = start.elapsed();
        let wait = core
            .next_deadline()
            .map_or(MAX_WAIT, |deadline| deadline.saturating_sub(now))
            .min(MAX_WAIT);
        let room = core.input_room();
        // a full wire: nothing is read until half of it has arrived (the writer waits)
        let drained = core
            .input_drained_at(WIRE_BACKLOG / 2)
            .map(|at| at.saturating_sub(now).min(MAX_WAIT));
        (
            if room == 0 {
                drained.unwrap_or(wait)
            } else {
                wait
            },
            room,
        )
    };
    let input = if room == 0 {
        std::thread::sleep(wait);
        Input::Nothing
    } else {
        let n = room.min(buf.len());
        link.read_wait(&mut buf[..n], wait)?
    };
    let writes = {
        let mut core = lock(core)?;
        let now = start.elapsed();
        if let Input::Bytes(n) = input {
            core.receive(now, &buf[..n]);
        }
        std::iter::from_fn(|| core.poll_transmit(now)).collect::<Vec<_>>()
    };
    let mut lost = 0;
    for write in writes {
        lost += link.write(&write)? as u64;
    }
    Ok(lost)
}

/// Waits until `fd` is readable (or has hung up) or `wait` has passed, to the nanosecond
/// (ppoll(2): a wire deadline is met when due, not rounded up to the next millisecond).
/// `Ok(false)`: the wait ended with nothing to read (timed out, or a signal came).
pub(crate) fn wait_readable(fd: std::os::fd::BorrowedFd<'_>, wait: Duration) -> io::Result<bool> {
    use nix::poll::{ppoll, PollFd, PollFlags};
    let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
    match ppoll(
        &mut fds,
        Some(nix::sys::time::TimeSpec::from_duration(wait)),
        None,
    ) {
        Ok(0) | Err(nix::errno::Errno::EINTR) => Ok(false),
        Ok(_) => Ok(true),
        Err(e) => Err(io::Error::from(e)),
    }
}
