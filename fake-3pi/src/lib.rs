//! The Pololu 3pi+ 32U4 emulated, with the physics under it.
//!
//! [`Fake3pi`] is sans-IO: bytes from the ESP32 (or the TCP agent port) go in with
//! [`Fake3pi::receive`], time goes in as a `Duration` since the run's start, and the writes
//! towards the ESP32 come out of [`Fake3pi::poll_transmit`] when they are due, faults applied.
//! The true pose it integrates is for the world ([`Fake3pi::true_pose`]); the 32U4 itself only
//! ever sees its encoder counts. [`adapters`] run it in real time on a pty, a serial device or
//! the TCP agent port.

pub mod adapters;
pub mod config;
pub mod drive;
pub mod motion;
pub mod odometry;
pub mod transmit;

use std::collections::VecDeque;
use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use config::{ConfigError, Edition, Fake3piConfig, OdometryOrigin, ReportMode, SerialFaults};
pub use drive::Drive;
pub use motion::TruePose;
pub use odometry::DeadReckoning;
/// The wire formats of the 32U4's serial link.
pub use robot_wire::{Decoded, OdometryReport, RejectReason, WheelCommand, WheelCommandDecoder};
pub use transmit::{FaultCounters, FaultKind, Transmitter, TX_BUFFER_BYTES};

/// Received bytes waiting for their time on the wire (wire timing), at most this many.
pub const MAX_PENDING_INPUT: usize = 4096;
/// Bytes an adapter lets onto the timed wire at most before it waits for them to arrive (the
/// ESP32's 128-byte UART TX FIFO's worth).
pub const WIRE_BACKLOG: usize = 128;
/// Undrained events kept, at most this many (the oldest go first).
pub const MAX_PENDING_EVENTS: usize = 65_536;

/// Something the 32U4 did, for traces and tests.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum DeviceEvent {
    /// A valid command arrived; `setpoint_rpm` is what the wheels now aim for (clamped).
    CommandAccepted {
        at: Duration,
        command: WheelCommand,
        setpoint_rpm: [f64; 2],
    },
    /// A well-formed command with unusable values; the last good one stays.
    CommandRejected { at: Duration, reason: RejectReason },
    /// Bytes skipped while resynchronising.
    GarbageSkipped { at: Duration, bytes: usize },
    /// A report was sent (before faults; `line` is the JSON line).
    Report {
        at: Duration,
        report: OdometryReport,
        line: String,
    },
    /// A serial fault hit the output.
    Fault { at: Duration, fault: FaultKind },
    /// The command watchdog stopped the wheels.
    WatchdogStop { at: Duration },
}

/// What the 32U4 counted since power-on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Commands accepted.
    pub commands: u64,
    /// Well-formed commands rejected (NaN, infinity, absurd).
    pub rejected_commands: u64,
    /// Decode errors: rejected commands plus runs of skipped garbage.
    pub decode_errors: u64,
    /// Bytes skipped as garbage.
    pub garbage_bytes: u64,
    /// Reports sent (before faults).
    pub reports: u64,
    /// Bytes handed out by `poll_transmit`.
    pub bytes_sent: u64,
    /// Times the watchdog stopped the wheels.
    pub watchdog_stops: u64,
    /// Received bytes lost because more than [`MAX_PENDING_INPUT`] waited for the wire.
    pub input_overflow_bytes: u64,
    /// Periodic reports written after their time because the sketch was still held writing
    /// earlier ones (a delay, a split's gap, or more than [`TX_BUFFER_BYTES`] bytes waiting
    /// for the wire): each is sampled when written, the next one a period later, so reports
    /// never queue up behind a line slower than the reports.
    #[serde(default)]
    pub late_reports: u64,
    /// Serial faults applied to the output.
    pub faults: FaultCounters,
}

/// The 32U4 and the physics under it (sans-IO).
#[derive(Debug, Clone)]
pub struct Fake3pi {
    config: Fake3piConfig,
    drive: Drive,
    odometry: DeadReckoning,
    decoder: WheelCommandDecoder,
    transmitter: Transmitter,
    byte_time: Option<Duration>,
    /// Time processed up to.
    clock: Duration,
    /// Received bytes and when their last bit arrives.
    input: VecDeque<(Duration, u8)>,
    input_line_free: Duration,
    next_periodic: Option<Duration>,
    last_command_at: Duration,
    events: VecDeque<DeviceEvent>,
    counters: Counters,
}

impl Fake3pi {
    /// A 32U4 powered on at t = 0, standing at `start` (its own odometry starts at 0, 0, 0, or at
    /// `start` with [`OdometryOrigin::StartPose`]).
    /// `config` should have passed [`Fake3piConfig::validate`].
    pub fn new(config: Fake3piConfig, start: TruePose, seed: u64) -> Fake3pi {
        let rng = |stream| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream);
            rng
        };
        let byte_time = config
            .wire_timing
            .then(|| Duration::from_secs_f64(10.0 / f64::from(config.baud.max(1))));
        let next_periodic = match config.report {
            ReportMode::Periodic { ms } => Some(Duration::from_millis(ms.max(1))),
            ReportMode::Reply | ReportMode::Off => None,
        };
        Fake3pi {
            drive: Drive::new(&config, start, rng(0)),
            odometry: {
                let dead_reckoning = DeadReckoning::new(
                    config.edition.counts_per_wheel_rev(),
                    config.odometry_wheel_radius_m,
                    config.odometry_half_separation_m,
                );
                match config.odometry_origin {
                    OdometryOrigin::PowerOn => dead_reckoning,
                    OdometryOrigin::StartPose => {
                        dead_reckoning.starting_at(start.x, start.y, start.theta)
                    }
                }
            },
            decoder: WheelCommandDecoder::new(
                config.max_command_rpm,
                Duration::from_secs_f64(config.frame_timeout_ms.max(0.0) / 1000.0),
            ),
            transmitter: Transmitter::new(config.faults.clone(), byte_time, rng(1)),
            byte_time,
            clock: Duration::ZERO,
            input: VecDeque::new(),
            input_line_free: Duration::ZERO,
            next_periodic,
            last_command_at: Duration::ZERO,
            events: VecDeque::new(),
            counters: Counters::default(),
            config,
        }
    }

    /// The configuration it runs with.
    pub fn config(&self) -> &Fake3piConfig {
        &self.config
    }

    /// Bytes from the ESP32 (or the agent port) received at `now`.
    pub fn receive(&mut self, now: Duration, bytes: &[u8]) {
        self.advance(now);
        let now = self.clock;
        match self.byte_time {
            None => self.decode(now, bytes),
            Some(byte_time) => {
                let mut arrival = now.max(self.input_line_free);
                for &byte in bytes {
                    if self.input.len() >= MAX_PENDING_INPUT {
                        self.counters.input_overflow_bytes += 1;
                        continue;
                    }
                    arrival += byte_time;
                    self.input.push_back((arrival, byte));
                }
                self.input_line_free = arrival;
            }
        }
    }

    /// How many more bytes the wire takes now: with wire timing, what is left of
    /// [`WIRE_BACKLOG`] bytes on their way (an adapter reads no more, so a writer faster than
    /// the baud rate waits as on a real UART); without it, any number.
    pub fn input_room(&self) -> usize {
        match self.byte_time {
            Some(_) => WIRE_BACKLOG.saturating_sub(self.input.len()),
            None => usize::MAX,
        }
    }

    /// When the wire will have taken in all but `left` of the bytes on their way (`None`:
    /// no more than that are on their way).
    pub fn input_drained_at(&self, left: usize) -> Option<Duration> {
        let n = self.input.len().checked_sub(left)?.checked_sub(1)?;
        self.input.get(n).map(|&(at, _)| at)
    }

    /// Runs everything due up to `now`: bytes arriving off the wire, periodic reports, the
    /// watchdog, and the physics. Time never goes back: an earlier `now` is ignored.
    pub fn advance(&mut self, now: Duration) {
        while let Some(t) = self.next_internal_deadline().filter(|&t| t <= now) {
            self.step_physics(t);
            if self.input.front().is_some_and(|&(at, _)| at == t) {
                let mut bytes = Vec::new();
                while let Some(&(_, byte)) = self.input.front().filter(|&&(at, _)| at == t) {
                    bytes.push(byte);
                    self.input.pop_front();
                }
                self.decode(t, &bytes);
            } else if self.next_periodic == Some(t) {
                let writer_free = self.transmitter.writer_free_at();
                if writer_free > t {
                    self.next_periodic = Some(writer_free);
                    self.counters.late_reports += 1;
                    continue;
                }
                if let ReportMode::Periodic { ms } = self.config.report {
                    self.next_periodic = Some(t + Duration::from_millis(ms.max(1)));
                }
                self.report(t);
            } else {
                self.drive.set_rpm(0.0, 0.0);
                self.counters.watchdog_stops += 1;
                self.push_event(DeviceEvent::WatchdogStop { at: t });
            }
        }
        self.step_physics(now);
    }

    /// The next write towards the ESP32 that is due by `now` (faults applied), if any.
    /// Call it until it returns `None`.
    pub fn poll_transmit(&mut self, now: Duration) -> Option<Vec<u8>> {
        self.advance(now);
        let bytes = self.transmitter.poll(self.clock)?;
        self.counters.bytes_sent += bytes.len() as u64;
        Some(bytes)
    }

    /// When it next has something to do (a write due, a byte arriving, a periodic report, the
    /// watchdog). `None`: nothing until more bytes come. Physics needs no deadline.
    pub fn next_deadline(&self) -> Option<Duration> {
        [
            self.next_internal_deadline(),
            self.transmitter.next_deadline(),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    /// The true pose (world frame) at the time processed so far.
    pub fn true_pose(&self) -> TruePose {
        self.drive.pose()
    }

    /// Advances to `now` and returns the true pose then.
    pub fn true_pose_at(&mut self, now: Duration) -> TruePose {
        self.advance(now);
        self.true_pose()
    }

    /// Moves the robot by (dx, dy) at the time processed so far, the wheels slipping: a
    /// contact with another body (the rig's world decides it). The encoders, and so the
    /// odometry, count only what the wheels turned.
    pub fn displace(&mut self, dx: f64, dy: f64) {
        self.drive.displace(dx, dy);
    }

    /// Wheel speeds now (rpm) [left, right].
    pub fn wheel_speeds_rpm(&self) -> [f64; 2] {
        self.drive.speed_rpm()
    }

    /// Time processed up to.
    pub fn now(&self) -> Duration {
        self.clock
    }

    /// Events since the last call, in order.
    pub fn drain_events(&mut self) -> Vec<DeviceEvent> {
        self.events.drain(..).collect()
    }

    /// Counters since power-on.
    pub fn counters(&self) -> Counters {
        Counters {
            faults: self.transmitter.counters(),
            ..self.counters
        }
    }

    fn next_internal_deadline(&self) -> Option<Duration> {
        let watchdog = self.config.watchdog_ms.and_then(|ms| {
            (self.drive.setpoint_rpm() != [0.0; 2])
                .then(|| self.last_command_at + Duration::from_millis(ms))
        });
        [
            self.input.front().map(|&(at, _)| at),
            self.next_periodic,
            watchdog,
        ]
        .into_iter()
        .flatten()
        .min()
    }

    fn step_physics(&mut self, t: Duration) {
        if t <= self.clock {
            return;
        }
        let odometry = &mut self.odometry;
        self.drive.advance_to(t, |counts| odometry.update(counts));
        self.clock = t;
    }

    fn decode(&mut self, now: Duration, bytes: &[u8]) {
        let mut decisions = Vec::new();
        self.decoder
            .feed(now, bytes, |decision| decisions.push(decision));
        for decision in decisions {
            match decision {
                Decoded::Command(command) => {
                    self.drive
                        .set_rpm(f64::from(command.left_rpm), f64::from(command.right_rpm));
                    self.counters.commands += 1;
                    self.last_command_at = now;
                    self.push_event(DeviceEvent::CommandAccepted {
                        at: now,
                        command,
                        setpoint_rpm: self.drive.setpoint_rpm(),
                    });
                    if self.config.report == ReportMode::Reply {
                        self.report(now);
                    }
                }
                Decoded::Rejected(reason) => {
                    self.counters.rejected_commands += 1;
                    self.counters.decode_errors += 1;
                    self.push_event(DeviceEvent::CommandRejected { at: now, reason });
                }
                Decoded::Garbage { bytes, new_run } => {
                    self.counters.garbage_bytes += bytes as u64;
                    self.counters.decode_errors += u64::from(new_run);
                    self.push_event(DeviceEvent::GarbageSkipped { at: now, bytes });
                }
            }
        }
    }

    fn report(&mut self, now: Duration) {
        let report = self.odometry.take_report();
        let line = report.encode().as_str().to_string();
        let mut faults = Vec::new();
        self.transmitter
            .send(now, line.as_bytes(), |fault| faults.push(fault));
        self.counters.reports += 1;
        self.push_event(DeviceEvent::Report {
            at: now,
            report,
            line,
        });
        for fault in faults {
            self.push_event(DeviceEvent::Fault { at: now, fault });
        }
    }

    fn push_event(&mut self, event: DeviceEvent) {
        if self.events.len() >= MAX_PENDING_EVENTS {
            self.events.pop_front();
        }
        self.events.push_back(event);
    }
}
