//! The one bounded line reader of firmware output, for a process's pipes
//! ([`crate::io::process`]) and the bench ESP32's USB console ([`crate::io::serial_console`]):
//! a thread reads a [`ByteSource`] into the model's [`LineSplitter`] and keeps the lines in a
//! shared [`ConsoleLog`] (whose limits hold whatever the firmware prints), each timed by a
//! [`LineClock`]. It never blocks longer than one poll of its source, so it stops when told.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::model::console::{ConsoleLog, LineSplitter};

/// What time a console line is given when a reader gets it.
#[derive(Clone, Debug)]
pub enum LineClock {
    /// Wall time since this instant (the run's start): real-clock runs.
    Wall(Instant),
    /// The run time the virtual-clock loop last set (µs): the instant of the app's current
    /// turn ([`crate::io::idf_app`]).
    Turn(Arc<AtomicU64>),
}

impl LineClock {
    /// Run time now, s.
    pub fn now_s(&self) -> f64 {
        match self {
            LineClock::Wall(start) => start.elapsed().as_secs_f64(),
            LineClock::Turn(micros) => micros.load(Ordering::SeqCst) as f64 / 1e6,
        }
    }
}

/// What a [`ByteSource`] gave.
pub enum Read {
    /// Bytes are there to read ([`ByteSource::wait`]), or this many were read
    /// ([`ByteSource::read`]).
    Ready(usize),
    /// Nothing this time (a poll passed, a read was interrupted); look again.
    Again,
    /// The source has ended (closed, or failed for good).
    Closed,
}

/// Where a reader's bytes come from: a pipe, a serial port.
pub trait ByteSource {
    /// Waits at most one poll for bytes to read.
    fn wait(&mut self) -> Read;
    /// Reads what is there into `buf`.
    fn read(&mut self, buf: &mut [u8]) -> Read;
}

/// A reader's shared state: the console it fills and the flags its owner watches.
#[derive(Clone)]
pub struct LineReader {
    pub console: Arc<Mutex<ConsoleLog>>,
    /// Bytes read in all, kept or not.
    pub printed: Arc<AtomicU64>,
    /// Set by the owner to stop the reader.
    pub stop: Arc<AtomicBool>,
    pub clock: LineClock,
    /// Set from before a read until its lines are pushed.
    pub busy: Arc<AtomicBool>,
    /// Cleared when the reader ends.
    pub running: Arc<AtomicBool>,
}

impl LineReader {
    /// A reader filling `console`, lines timed by `clock`, stopped by `stop`.
    pub fn new(console: Arc<Mutex<ConsoleLog>>, stop: Arc<AtomicBool>, clock: LineClock) -> Self {
        LineReader {
            console,
            printed: Arc::new(AtomicU64::new(0)),
            stop,
            clock,
            busy: Arc::new(AtomicBool::new(false)),
            running: Arc::new(AtomicBool::new(true)),
        }
    }

    /// Reads `source` until it ends or the reader is told to stop; the last unterminated line
    /// is kept too.
    pub fn run(self, mut source: impl ByteSource) {
        let mut buf = [0u8; 8192];
        let mut lines = LineSplitter::default();
        while !self.stop.load(Ordering::Relaxed) {
            match source.wait() {
                Read::Ready(_) => {}
                Read::Again => continue,
                Read::Closed => break,
            }
            // busy from before the read until its lines are kept: "nothing unread and not
            // busy" means every byte written so far is in the console
            self.busy.store(true, Ordering::SeqCst);
            let n = match source.read(&mut buf) {
                Read::Ready(n) => n,
                Read::Again => {
                    self.busy.store(false, Ordering::SeqCst);
                    continue;
                }
                Read::Closed => break,
            };
            self.printed.fetch_add(n as u64, Ordering::Relaxed);
            lines.push(&buf[..n], |text| self.keep(text));
            self.busy.store(false, Ordering::SeqCst);
        }
        if let Some(text) = lines.finish() {
            self.keep(text);
        }
        self.busy.store(false, Ordering::SeqCst);
        self.running.store(false, Ordering::SeqCst);
    }

    fn keep(&self, text: String) {
        tracing::debug!(target: "firmware", "{text}");
        let t = self.clock.now_s();
        if let Ok(mut c) = self.console.lock() {
            c.push(t, text);
        }
    }
}
