//! SIGINT, SIGTERM and SIGHUP end a run through the same path as any other
//! end: the run loops ask [`interrupted`] and stop, the firmware's processes
//! are stopped, `trace.jsonl` and `summary.json` (with `interrupted: true`)
//! are written, and the CLI exits 130, 143 or 129. A second signal forces an
//! immediate exit: every firmware process the runner started (its group and
//! any descendant that left it) is killed first, so nothing is orphaned.
//!
//! Only the CLI installs the handlers ([`install`]); a library user's
//! process keeps its own signal handling and [`interrupted`] stays `None`.

use std::os::fd::{AsRawFd, OwnedFd};
use std::sync::atomic::{AtomicI32, AtomicU32, Ordering};
use std::sync::Once;

use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet};

/// A signal that ends a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT (Ctrl-C): exit 130.
    Interrupt,
    /// SIGTERM: exit 143.
    Terminate,
    /// SIGHUP (terminal closed): exit 129.
    Hangup,
}

impl Signal {
    fn from_raw(n: i32) -> Option<Signal> {
        match n {
            libc::SIGINT => Some(Signal::Interrupt),
            libc::SIGTERM => Some(Signal::Terminate),
            libc::SIGHUP => Some(Signal::Hangup),
            _ => None,
        }
    }

    /// The process exit code: 128 + the signal number.
    pub fn exit_code(self) -> i32 {
        128 + match self {
            Signal::Interrupt => libc::SIGINT,
            Signal::Terminate => libc::SIGTERM,
            Signal::Hangup => libc::SIGHUP,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Signal::Interrupt => "SIGINT",
            Signal::Terminate => "SIGTERM",
            Signal::Hangup => "SIGHUP",
        }
    }
}

/// The first signal received (0: none).
static FIRST: AtomicI32 = AtomicI32::new(0);
/// Signals received.
static COUNT: AtomicU32 = AtomicU32::new(0);
/// Write end of the self-pipe the handler wakes the watcher thread through.
static WAKE: AtomicI32 = AtomicI32::new(-1);

extern "C" fn on_signal(n: libc::c_int) {
    let _ = FIRST.compare_exchange(0, n, Ordering::SeqCst, Ordering::SeqCst);
    COUNT.fetch_add(1, Ordering::SeqCst);
    let fd = WAKE.load(Ordering::SeqCst);
    if fd >= 0 {
        let byte = 1u8;
        // SAFETY: write(2) is async-signal-safe; a full pipe just drops the byte.
        unsafe {
            libc::write(fd, (&byte as *const u8).cast(), 1);
        }
    }
}

/// The signal that asked the run to end, if one did.
pub fn interrupted() -> Option<Signal> {
    Signal::from_raw(FIRST.load(Ordering::SeqCst))
}

/// Installs the handlers (once): the first signal asks the run to end; a
/// second one kills every firmware process and exits at once.
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let Ok((read, write)) =
            nix::unistd::pipe2(nix::fcntl::OFlag::O_CLOEXEC | nix::fcntl::OFlag::O_NONBLOCK)
        else {
            tracing::warn!("signals: no self-pipe; Ctrl-C ends the process at once");
            return;
        };
        WAKE.store(write.as_raw_fd(), Ordering::SeqCst);
        std::mem::forget(write);
        let spawned = std::thread::Builder::new()
            .name("hil-signals".into())
            .spawn(move || watch(read));
        if spawned.is_err() {
            return;
        }
        let action = SigAction::new(
            SigHandler::Handler(on_signal),
            SaFlags::SA_RESTART,
            SigSet::empty(),
        );
        for s in [
            nix::sys::signal::Signal::SIGINT,
            nix::sys::signal::Signal::SIGTERM,
            nix::sys::signal::Signal::SIGHUP,
        ] {
            // SAFETY: the handler only touches atomics and write(2).
            let _ = unsafe { sigaction(s, &action) };
        }
    });
}

/// The watcher: on the second signal, kill the firmware processes and exit.
fn watch(read: OwnedFd) {
    let fd = read.as_raw_fd();
    loop {
        let mut pfd = libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd for the call.
        let ready = unsafe { libc::poll(&mut pfd, 1, 1000) };
        if ready > 0 {
            let mut buf = [0u8; 64];
            // SAFETY: reads into our buffer, at most its length.
            unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
        }
        if COUNT.load(Ordering::SeqCst) >= 2 {
            let signal = interrupted().unwrap_or(Signal::Interrupt);
            eprintln!(
                "hil-runner: second {}: stopping the firmware and exiting now",
                signal.name()
            );
            crate::io::process::kill_all_now();
            crate::io::realtime::wiring::remove_config_files_now();
            std::process::exit(signal.exit_code());
        }
    }
}
