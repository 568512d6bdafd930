//! The 32U4's output side (sans-IO): reports become timed writes, with the scenario's serial
//! faults applied (byte drops, bit flips, splits with a gap, concatenation, delays) and,
//! optionally, the line's transfer time at the baud rate. Writes leave in order, as on a UART,
//! and the writer is held as the 32U4's sketch is in `Serial1.print`: until all but
//! [`TX_BUFFER_BYTES`] of what it wrote are on the wire ([`Transmitter::writer_free_at`]).

use std::collections::VecDeque;
use std::time::Duration;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::SerialFaults;

/// The 32U4's serial transmit buffer (the Arduino core's `SERIAL_TX_BUFFER_SIZE` for
/// `Serial1`): a write returns once its last byte is in the buffer, so the sketch is held
/// while more than this many bytes wait for the wire.
pub const TX_BUFFER_BYTES: u32 = 64;

/// A fault applied to the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// One byte lost.
    ByteDropped,
    /// One bit flipped in a byte.
    BitFlipped,
    /// A report sent as two writes, `split_gap_ms` apart; `at` is the byte offset of the cut.
    Split { at: usize },
    /// A report held back, to go out in one write with the next one.
    Concatenated,
    /// A report sent `delay_ms` late.
    Delayed,
}

/// Faults applied so far, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultCounters {
    pub dropped_bytes: u64,
    pub flipped_bits: u64,
    pub splits: u64,
    pub concatenations: u64,
    pub delays: u64,
}

impl FaultCounters {
    /// All faults together.
    pub fn total(&self) -> u64 {
        self.dropped_bytes + self.flipped_bits + self.splits + self.concatenations + self.delays
    }

    fn count(&mut self, fault: FaultKind) {
        match fault {
            FaultKind::ByteDropped => self.dropped_bytes += 1,
            FaultKind::BitFlipped => self.flipped_bits += 1,
            FaultKind::Split { .. } => self.splits += 1,
            FaultKind::Concatenated => self.concatenations += 1,
            FaultKind::Delayed => self.delays += 1,
        }
    }
}

#[derive(Debug, Clone)]
struct Write {
    at: Duration,
    bytes: Vec<u8>,
}

/// Queue of writes towards the ESP32.
#[derive(Debug, Clone)]
pub struct Transmitter {
    faults: SerialFaults,
    byte_time: Option<Duration>,
    rng: ChaCha8Rng,
    held: Option<Vec<u8>>,
    queue: VecDeque<Write>,
    /// When the last queued write has fully left (writes never overtake each other).
    line_free: Duration,
    /// When the writer has handed its last byte to the transmit buffer.
    writer_free: Duration,
    counters: FaultCounters,
}

impl Transmitter {
    /// `byte_time`: transfer time of one byte on the wire, `None` for instant writes.
    pub fn new(faults: SerialFaults, byte_time: Option<Duration>, rng: ChaCha8Rng) -> Self {
        Transmitter {
            faults,
            byte_time,
            rng,
            held: None,
            queue: VecDeque::new(),
            line_free: Duration::ZERO,
            writer_free: Duration::ZERO,
            counters: FaultCounters::default(),
        }
    }

    /// Faults applied so far.
    pub fn counters(&self) -> FaultCounters {
        self.counters
    }

    /// Sends one report at `now`; every fault applied is passed to `on_fault`.
    pub fn send(&mut self, now: Duration, report: &[u8], mut on_fault: impl FnMut(FaultKind)) {
        let mut fault = |kind, counters: &mut FaultCounters| {
            counters.count(kind);
            on_fault(kind);
        };
        let f = self.faults.clone();
        if self.held.is_none() && self.rng.random_bool(f.concatenate_probability) {
            self.held = Some(report.to_vec());
            fault(FaultKind::Concatenated, &mut self.counters);
            return;
        }
        let mut bytes = self.held.take().unwrap_or_default();
        bytes.extend_from_slice(report);

        let mut kept = Vec::with_capacity(bytes.len());
        for mut byte in bytes {
            if self.rng.random_bool(f.byte_drop_probability) {
                fault(FaultKind::ByteDropped, &mut self.counters);
                continue;
            }
            if self.rng.random_bool(f.bit_flip_probability) {
                byte ^= 1 << self.rng.random_range(0..8);
                fault(FaultKind::BitFlipped, &mut self.counters);
            }
            kept.push(byte);
        }
        if kept.is_empty() {
            return;
        }

        let mut at = now;
        if self.rng.random_bool(f.delay_probability) {
            at += Duration::from_secs_f64(f.delay_ms / 1000.0);
            fault(FaultKind::Delayed, &mut self.counters);
        }
        if kept.len() >= 2 && self.rng.random_bool(f.split_probability) {
            let cut = self.rng.random_range(1..kept.len());
            let second = kept.split_off(cut);
            fault(FaultKind::Split { at: cut }, &mut self.counters);
            let first_at = self.enqueue(at, kept);
            self.enqueue(
                first_at + Duration::from_secs_f64(f.split_gap_ms / 1000.0),
                second,
            );
        } else {
            self.enqueue(at, kept);
        }
    }

    /// When the writer is free for the next report: it is held through a delay or a split's
    /// gap (the sketch itself pauses), and while more than [`TX_BUFFER_BYTES`] bytes of its
    /// writes wait for the wire. A report due earlier is written (and sampled) then.
    pub fn writer_free_at(&self) -> Duration {
        self.writer_free
    }

    /// Queues a write starting at `at`; returns when it will have arrived.
    fn enqueue(&mut self, at: Duration, bytes: Vec<u8>) -> Duration {
        let start = at.max(self.line_free);
        let (done, buffered) = match self.byte_time {
            Some(byte_time) => {
                let done = start + byte_time * bytes.len() as u32;
                (done, done.saturating_sub(byte_time * TX_BUFFER_BYTES))
            }
            None => (start, start),
        };
        self.writer_free = self.writer_free.max(at).max(buffered);
        self.line_free = done;
        self.queue.push_back(Write { at: done, bytes });
        done
    }

    /// The next write that has arrived by `now`.
    pub fn poll(&mut self, now: Duration) -> Option<Vec<u8>> {
        if self.queue.front()?.at <= now {
            self.queue.pop_front().map(|w| w.bytes)
        } else {
            None
        }
    }

    /// When the next queued write is due.
    pub fn next_deadline(&self) -> Option<Duration> {
        self.queue.front().map(|w| w.at)
    }
}
