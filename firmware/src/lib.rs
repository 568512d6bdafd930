//! The reference firmware of the Robotat 3pi+ robot: the field firmware's tasks
//! (SPEC §6) as one poll-driven, sans-IO state machine. [`Firmware::poll`] runs
//! every task that is due at the given time over the [`FirmwareIo`] links:
//!
//! - **uart_tx** every 100 ms: the last wheel command as CBOR float32, clamped;
//! - **uart_rx** on each complete odometry line: EKF predict, then the controller;
//! - **robotat** every 100 ms (right after an odometry report, so both describe
//!   the same moment): one pose request, the reply awaited up to 1 s, EKF
//!   correct with fresh poses; reconnect with backoff when the link drops;
//! - **waypoints**: every complete 8-byte record replaces the goal;
//! - **telemetry** every 100 ms: `{"x","y","thetaK","xg","yg"}` over UDP.
//!
//! All buffers are fixed: the loop does not touch the heap. The host binary
//! (`robotat-firmware`, [`host`]) runs it on sockets and a serial port; the
//! runner steps it in virtual time over [`memory::MemoryIo`].

pub mod control;
pub mod ekf;
pub mod host;
mod json;
pub mod memory;
pub mod robotat;
pub mod wire;

use control::{
    ExpPid, Geometry, Lookahead, LookaheadConfig, PidGains, Point, Pose, Twist, WheelSpeeds,
};
use ekf::{Correction, Ekf, EkfConfig};
use robotat::{parse_first_pose, MocapScreen, MocapVerdict, PoseReplyError, PoseRequest};
use serde::{Deserialize, Serialize};
use std::io;
use std::time::Duration;
use wire::{
    encode_telemetry, encode_wheel_command, OdometryReader, OdometryReport, Telemetry,
    WaypointDecoder,
};

/// Which controller drives the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// The field firmware's exponential-approach PID toward the latest waypoint.
    #[default]
    Pid,
    /// Pure pursuit along the received waypoints with curvature-limited speed.
    Lookahead,
}

/// Everything the firmware can be told. The default is the field firmware's
/// behaviour (agent 125, marker offset 3.2 rad, field gains and σ values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FirmwareConfig {
    /// The Robotat agent (rigid body) id asked for.
    pub agent: u32,
    /// Subtracted from the body yaw to get the robot heading.
    pub marker_offset_rad: f64,
    pub controller: ControllerKind,
    pub pid: PidGains,
    pub lookahead: LookaheadConfig,
    /// Top forward speed, m/s.
    pub v_max: f64,
    pub ekf: EkfConfig,
    pub geometry: Geometry,
    /// Wheel commands are clamped to ±this.
    pub clamp_rpm: f64,
    /// Driven to until the first waypoint arrives. Default: the platform centre (0, 0).
    pub first_goal: Point,
    pub command_period_ms: u64,
    pub robotat_period_ms: u64,
    /// A pose reply not complete this long after its request is given up.
    pub robotat_timeout_ms: u64,
    pub telemetry_period_ms: u64,
    /// First wait before reconnecting to the Robotat server; doubles per failure.
    pub reconnect_initial_ms: u64,
    pub reconnect_max_ms: u64,
    /// Serial line rate, used to estimate when a report line left the 32U4.
    pub serial_baud: u32,
    /// With no odometry report for this long, the controller runs at each
    /// command tick on the mocap-corrected estimate instead.
    pub odometry_timeout_ms: u64,
}

impl Default for FirmwareConfig {
    fn default() -> FirmwareConfig {
        FirmwareConfig {
            agent: 125,
            marker_offset_rad: 3.2,
            controller: ControllerKind::Pid,
            pid: PidGains::default(),
            lookahead: LookaheadConfig::default(),
            v_max: 0.5,
            ekf: EkfConfig::default(),
            geometry: Geometry::default(),
            clamp_rpm: 850.0,
            first_goal: Point { x: 0.0, y: 0.0 },
            command_period_ms: 100,
            robotat_period_ms: 100,
            robotat_timeout_ms: 1000,
            telemetry_period_ms: 100,
            reconnect_initial_ms: 500,
            reconnect_max_ms: 5000,
            serial_baud: 115_200,
            odometry_timeout_ms: 300,
        }
    }
}

/// A configuration value out of range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("firmware config: `{field}` {problem}")]
pub struct ConfigError {
    pub field: &'static str,
    pub problem: &'static str,
}

impl FirmwareConfig {
    /// Checks every value is usable (finite, positive where it must be).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |field, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    problem: "must be a positive number",
                })
            }
        };
        let non_negative = |field, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    problem: "must be a number ≥ 0",
                })
            }
        };
        let finite = |field, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    problem: "must be a finite number",
                })
            }
        };
        let period = |field, v: u64| {
            if v > 0 {
                Ok(())
            } else {
                Err(ConfigError {
                    field,
                    problem: "must be at least 1 ms",
                })
            }
        };
        finite("marker_offset_rad", self.marker_offset_rad)?;
        positive("v_max", self.v_max)?;
        positive("clamp_rpm", self.clamp_rpm)?;
        finite("pid.alpha", self.pid.alpha)?;
        finite("pid.kp_o", self.pid.kp_o)?;
        finite("pid.ki_o", self.pid.ki_o)?;
        finite("pid.kd_o", self.pid.kd_o)?;
        positive("lookahead.lookahead_m", self.lookahead.lookahead_m)?;
        positive(
            "lookahead.max_lateral_accel",
            self.lookahead.max_lateral_accel,
        )?;
        positive("lookahead.max_decel", self.lookahead.max_decel)?;
        non_negative("lookahead.preview_m", self.lookahead.preview_m)?;
        non_negative("lookahead.latency_ms", self.lookahead.latency_ms)?;
        positive("lookahead.turn_rate", self.lookahead.turn_rate)?;
        non_negative("ekf.sigma_drho", self.ekf.sigma_drho)?;
        non_negative("ekf.sigma_dtheta", self.ekf.sigma_dtheta)?;
        non_negative("ekf.sigma_x", self.ekf.sigma_x)?;
        non_negative("ekf.sigma_y", self.ekf.sigma_y)?;
        non_negative("ekf.sigma_theta", self.ekf.sigma_theta)?;
        positive("ekf.initial_p", self.ekf.initial_p)?;
        non_negative("ekf.heading_gate_rad", self.ekf.heading_gate_rad)?;
        positive("geometry.wheel_radius_mm", self.geometry.wheel_radius_mm)?;
        positive("geometry.half_axle_mm", self.geometry.half_axle_mm)?;
        finite("first_goal.x", self.first_goal.x)?;
        finite("first_goal.y", self.first_goal.y)?;
        period("command_period_ms", self.command_period_ms)?;
        period("robotat_period_ms", self.robotat_period_ms)?;
        period("robotat_timeout_ms", self.robotat_timeout_ms)?;
        period("telemetry_period_ms", self.telemetry_period_ms)?;
        period("reconnect_initial_ms", self.reconnect_initial_ms)?;
        period("odometry_timeout_ms", self.odometry_timeout_ms)?;
        if self.reconnect_max_ms < self.reconnect_initial_ms {
            return Err(ConfigError {
                field: "reconnect_max_ms",
                problem: "must be at least reconnect_initial_ms",
            });
        }
        if self.serial_baud == 0 {
            return Err(ConfigError {
                field: "serial_baud",
                problem: "must be positive",
            });
        }
        Ok(())
    }
}

/// Bytes to the 32U4 and back. Non-blocking: a read returns `Ok(0)` when
/// nothing is there; an error means the port failed (the adapter reopens it).
pub trait SerialLink {
    fn serial_write(&mut self, bytes: &[u8]) -> io::Result<()>;
    fn serial_read(&mut self, buf: &mut [u8]) -> io::Result<usize>;
}

/// The TCP connection to the Robotat server. Non-blocking: `robotat_recv`
/// returns `Ok(0)` when nothing is there and an error when the connection is
/// closed or broken (an adapter turns end-of-stream into an error).
pub trait RobotatLink {
    fn robotat_connect(&mut self) -> io::Result<()>;
    fn robotat_send(&mut self, bytes: &[u8]) -> io::Result<()>;
    fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize>;
    fn robotat_disconnect(&mut self);
}

/// The waypoint server's byte stream (one client at a time). Non-blocking:
/// `Ok(0)` when nothing is there; an error when the client went away (a
/// partial record is then dropped).
pub trait WaypointLink {
    fn waypoint_recv(&mut self, buf: &mut [u8]) -> io::Result<usize>;
}

/// Telemetry datagrams to the monitor.
pub trait TelemetryLink {
    fn telemetry_send(&mut self, bytes: &[u8]) -> io::Result<()>;
}

/// The whole outside world of the firmware.
pub trait FirmwareIo: SerialLink + RobotatLink + WaypointLink + TelemetryLink {}
impl<T: SerialLink + RobotatLink + WaypointLink + TelemetryLink> FirmwareIo for T {}

/// Counters of the Robotat link and the mocap samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MocapCounters {
    pub connects: u64,
    pub connect_failures: u64,
    pub disconnects: u64,
    pub requests: u64,
    pub replies: u64,
    /// Samples that corrected the estimate.
    pub corrections: u64,
    /// Corrections that left the heading beyond the EKF's heading gate, so
    /// the heading was set to the mocap's (counted in `corrections` too).
    pub heading_resets: u64,
    /// Samples identical to the previous one (skipped).
    pub frozen: u64,
    /// All-zero samples or replies without a body (skipped).
    pub untracked: u64,
    /// Requests with no complete reply within the timeout (skipped).
    pub timeouts: u64,
    /// Replies that were not a pose (skipped).
    pub malformed: u64,
}

/// Counters of the serial link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SerialCounters {
    pub commands_sent: u64,
    pub write_errors: u64,
    pub read_errors: u64,
    pub reports: u64,
    pub bad_reports: u64,
    /// Command ticks at which the controller ran without a fresh report.
    pub stale_odometry_steps: u64,
}

/// Counters of the waypoint and telemetry links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LinkCounters {
    pub waypoints: u64,
    pub bad_waypoints: u64,
    pub waypoint_client_drops: u64,
    pub telemetry_sent: u64,
    pub telemetry_errors: u64,
}

/// A snapshot of the firmware: estimate, goal, last command, link status.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirmwareState {
    pub estimate: Pose,
    /// Whether a mocap pose has corrected the estimate yet (the robot holds still until then).
    pub localised: bool,
    /// The latest waypoint, or the first goal before any.
    pub goal: Point,
    pub twist: Twist,
    /// The wheel command sent every period.
    pub wheels: WheelSpeeds,
    pub robotat_connected: bool,
    pub mocap: MocapCounters,
    pub serial: SerialCounters,
    pub links: LinkCounters,
}

/// The active controller, held inline (a fixed size, no heap).
#[allow(clippy::large_enum_variant)]
enum Controller {
    Pid(ExpPid),
    Lookahead(Lookahead),
}

/// A pose request: when it went out and the estimate then, to line its reply up with.
struct RequestAnchor {
    sent_at: Duration,
    estimate: Pose,
    /// Request time minus the last report's moment.
    lead_s: f64,
    /// Body velocity of the command in force then.
    applied: Twist,
}

/// Where the Robotat client stands.
enum RobotatStatus {
    Disconnected { retry_at: Duration },
    Idle,
    Awaiting { deadline: Duration },
}

/// Receive buffer of the Robotat reply (a one-agent reply is well under 256 bytes).
const REPLY_CAPACITY: usize = 512;
/// Mocap and odometry further apart than this are not aligned further.
const MAX_ALIGNMENT_S: f64 = 0.25;
/// Chunk size for draining a link in one poll.
const READ_CHUNK: usize = 256;
/// Reads per link per poll, so one poll stays bounded whatever arrives.
const MAX_READS: usize = 64;

/// The firmware.
pub struct Firmware {
    config: FirmwareConfig,
    ekf: Ekf,
    controller: Controller,
    localised: bool,
    goal: Point,
    waypoint_seen: bool,
    twist: Twist,
    wheels: WheelSpeeds,
    odometry: OdometryReader,
    last_report_at: Duration,
    /// The last good report, and how many report lines were lost (refused or
    /// unreadable) since.
    last_odometry: Option<OdometryReport>,
    lost_reports: u32,
    /// When the last report line started on the wire: the moment the estimate describes.
    report_generated_at: Duration,
    /// Body velocity of the last command sent: the motion since that moment.
    applied: Twist,
    waypoints: WaypointDecoder,
    screen: MocapScreen,
    robotat: RobotatStatus,
    backoff: Duration,
    reply: [u8; REPLY_CAPACITY],
    reply_len: usize,
    next_command: Duration,
    /// The last pose request: when it went out and where the estimate stood.
    last_request: Option<RequestAnchor>,
    /// An odometry report arrived in this poll.
    fresh_report: bool,
    next_telemetry: Duration,
    mocap: MocapCounters,
    serial: SerialCounters,
    links: LinkCounters,
}

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

/// The next deadline of a fixed-period task: one period on, or one period from
/// now when it fell more than a period behind.
fn next_period(deadline: Duration, period: Duration, now: Duration) -> Duration {
    let next = deadline + period;
    if next <= now {
        now + period
    } else {
        next
    }
}

impl Firmware {
    pub fn new(config: FirmwareConfig) -> Firmware {
        let mut controller = match config.controller {
            ControllerKind::Pid => Controller::Pid(ExpPid::new(config.pid, config.v_max)),
            ControllerKind::Lookahead => {
                Controller::Lookahead(Lookahead::new(config.lookahead, config.v_max))
            }
        };
        if let Controller::Lookahead(lookahead) = &mut controller {
            lookahead.push_waypoint(config.first_goal);
        }
        Firmware {
            ekf: Ekf::new(config.ekf, Pose::default()),
            controller,
            localised: false,
            goal: config.first_goal,
            waypoint_seen: false,
            twist: Twist::default(),
            wheels: WheelSpeeds::default(),
            odometry: OdometryReader::default(),
            last_report_at: Duration::ZERO,
            report_generated_at: Duration::ZERO,
            applied: Twist::default(),
            last_odometry: None,
            lost_reports: 0,
            waypoints: WaypointDecoder::default(),
            screen: MocapScreen::new(config.marker_offset_rad),
            robotat: RobotatStatus::Disconnected {
                retry_at: Duration::ZERO,
            },
            backoff: ms(config.reconnect_initial_ms),
            reply: [0; REPLY_CAPACITY],
            reply_len: 0,
            next_command: Duration::ZERO,
            last_request: None,
            fresh_report: false,
            next_telemetry: Duration::ZERO,
            mocap: MocapCounters::default(),
            serial: SerialCounters::default(),
            links: LinkCounters::default(),
            config,
        }
    }

    pub fn config(&self) -> &FirmwareConfig {
        &self.config
    }

    /// Runs every task due at `now`; call it at [`Firmware::next_wakeup`] and
    /// whenever bytes arrive.
    pub fn poll(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        self.fresh_report = false;
        self.receive_serial(now, io);
        self.receive_waypoints(io);
        self.robotat_task(now, io);
        if now >= self.next_command {
            self.command_task(now, io);
            self.next_command =
                next_period(self.next_command, ms(self.config.command_period_ms), now);
        }
        if now >= self.next_telemetry {
            self.telemetry_task(io);
            self.next_telemetry = next_period(
                self.next_telemetry,
                ms(self.config.telemetry_period_ms),
                now,
            );
        }
    }

    /// The earliest time a task falls due.
    pub fn next_wakeup(&self) -> Duration {
        let robotat = match self.robotat {
            RobotatStatus::Disconnected { retry_at } => retry_at,
            RobotatStatus::Idle => self.request_fallback_at(),
            RobotatStatus::Awaiting { deadline } => deadline,
        };
        robotat.min(self.next_command).min(self.next_telemetry)
    }

    pub fn state(&self) -> FirmwareState {
        FirmwareState {
            estimate: self.ekf.pose(),
            localised: self.localised,
            goal: self.goal,
            twist: self.twist,
            wheels: self.wheels,
            robotat_connected: !matches!(self.robotat, RobotatStatus::Disconnected { .. }),
            mocap: self.mocap,
            serial: self.serial,
            links: self.links,
        }
    }

    fn receive_serial(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        let mut buf = [0u8; READ_CHUNK];
        for _ in 0..MAX_READS {
            match io.serial_read(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    let mut odometry = core::mem::take(&mut self.odometry);
                    odometry.feed(&buf[..n.min(READ_CHUNK)], |line, len| match line {
                        Ok(report) => {
                            if let Some((drho, dtheta)) = self.judge_report(&report, now) {
                                self.serial.reports += 1;
                                self.last_report_at = now;
                                self.report_generated_at =
                                    now.saturating_sub(self.line_transit(len));
                                self.fresh_report = true;
                                self.lost_reports = 0;
                                self.last_odometry = Some(report);
                                self.ekf.predict(drho, dtheta);
                                self.run_controller();
                            } else {
                                self.serial.bad_reports += 1;
                                self.lost_reports = self.lost_reports.saturating_add(1);
                            }
                        }
                        Err(_) => {
                            self.serial.bad_reports += 1;
                            self.lost_reports = self.lost_reports.saturating_add(1);
                        }
                    });
                    self.odometry = odometry;
                }
                Err(_) => {
                    self.serial.read_errors += 1;
                    self.odometry.reset();
                    return;
                }
            }
        }
    }

    fn receive_waypoints(&mut self, io: &mut impl FirmwareIo) {
        let mut buf = [0u8; READ_CHUNK];
        for _ in 0..MAX_READS {
            match io.waypoint_recv(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    let mut decoder = core::mem::take(&mut self.waypoints);
                    decoder.feed(&buf[..n.min(READ_CHUNK)], |record| match record {
                        Some(point) => self.accept_waypoint(point),
                        None => self.links.bad_waypoints += 1,
                    });
                    self.waypoints = decoder;
                }
                Err(_) => {
                    self.links.waypoint_client_drops += 1;
                    self.waypoints.reset();
                    return;
                }
            }
        }
    }

    fn accept_waypoint(&mut self, point: Point) {
        self.links.waypoints += 1;
        self.goal = point;
        if let Controller::Lookahead(lookahead) = &mut self.controller {
            if !self.waypoint_seen {
                lookahead.clear();
            }
            lookahead.push_waypoint(point);
        }
        self.waypoint_seen = true;
    }

    /// The controller's command for the current estimate (zero until localised).
    /// With a configuration that fails [`FirmwareConfig::validate`] the
    /// numbers may not be finite: the wheels then stay stopped.
    fn run_controller(&mut self) {
        let pose = self.ekf.pose();
        let twist = match (&mut self.controller, self.localised) {
            (_, false) => Twist::default(),
            (Controller::Pid(pid), true) => pid.step(pose, self.goal),
            (Controller::Lookahead(lookahead), true) => lookahead.step(pose),
        };
        let wheels = self
            .config
            .geometry
            .wheel_speeds(twist, self.config.clamp_rpm);
        let finite = [twist.v, twist.omega, wheels.left_rpm, wheels.right_rpm]
            .iter()
            .all(|v| v.is_finite());
        (self.twist, self.wheels) = if finite {
            (twist, wheels)
        } else {
            (Twist::default(), WheelSpeeds::default())
        };
    }

    fn command_task(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        if now.saturating_sub(self.last_report_at) >= ms(self.config.odometry_timeout_ms) {
            self.serial.stale_odometry_steps += 1;
            self.run_controller();
        }
        let bytes = encode_wheel_command(self.wheels.left_rpm as f32, self.wheels.right_rpm as f32);
        self.applied = self.config.geometry.twist(self.wheels);
        match io.serial_write(&bytes) {
            Ok(()) => self.serial.commands_sent += 1,
            Err(_) => self.serial.write_errors += 1,
        }
    }

    fn telemetry_task(&mut self, io: &mut impl FirmwareIo) {
        let pose = self.ekf.pose();
        let packet = encode_telemetry(&Telemetry {
            x: pose.x,
            y: pose.y,
            theta_k: pose.theta,
            xg: self.goal.x,
            yg: self.goal.y,
        });
        match io.telemetry_send(packet.as_bytes()) {
            Ok(()) => self.links.telemetry_sent += 1,
            Err(_) => self.links.telemetry_errors += 1,
        }
    }

    /// The motion (δρ, δθ) a report stands for, or None when it is refused. A
    /// corrupted digit can still make valid JSON (`"drho":8.04`), and one such
    /// report throws the estimate metres or radians off, which the field EKF's
    /// tiny odometry noise then keeps: a report must be a motion the robot can
    /// have made, and its deltas must agree with the 32U4's own pose since the
    /// last good report (a flipped bit changes one field, not both).
    fn judge_report(&self, report: &OdometryReport, now: Duration) -> Option<(f64, f64)> {
        // lines that queued up arrive in one read, but the 32U4 wrote them a
        // report period apart (or more): a line is at least one command period,
        // plus one per line lost since the last good one, later
        let elapsed = now
            .saturating_sub(self.last_report_at)
            .max(ms(self.config.command_period_ms) * (self.lost_reports + 1));
        let deltas = (report.drho, report.dtheta);
        let motion = match self.last_odometry {
            Some(previous) if self.lost_reports == 0 => {
                deltas_agree(&previous, report).then_some(deltas)?
            }
            // after a lost report, the motion since the last good one comes from
            // the 32U4's own pose: the deltas alone would lose it; but when that
            // pose was itself corrupted (a flipped bit in x that left the deltas
            // intact) the span is implausible, and the deltas are all there is
            Some(previous) => Some(motion_between(&previous, report))
                .filter(|&span| plausible(span, elapsed, self.applied))
                .unwrap_or(deltas),
            None => deltas,
        };
        plausible(motion, elapsed, self.applied).then_some(motion)
    }

    fn robotat_task(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        if let RobotatStatus::Disconnected { retry_at } = self.robotat {
            if now < retry_at {
                return;
            }
            match io.robotat_connect() {
                Ok(()) => {
                    self.mocap.connects += 1;
                    self.backoff = ms(self.config.reconnect_initial_ms);
                    self.robotat = RobotatStatus::Idle;
                }
                Err(_) => {
                    self.mocap.connect_failures += 1;
                    self.schedule_reconnect(now);
                    return;
                }
            }
        }
        if let RobotatStatus::Awaiting { deadline } = self.robotat {
            if self.receive_reply(io).is_err() {
                self.drop_robotat(now, io);
                return;
            }
            if matches!(self.robotat, RobotatStatus::Awaiting { .. }) && now >= deadline {
                self.mocap.timeouts += 1;
                self.robotat = RobotatStatus::Idle;
            }
        }
        if matches!(self.robotat, RobotatStatus::Idle) && self.discard_unsolicited(io).is_err() {
            self.drop_robotat(now, io);
            return;
        }
        if matches!(self.robotat, RobotatStatus::Idle)
            && self.request_due(now)
            && self.send_request(now, io).is_err()
        {
            self.drop_robotat(now, io);
        }
    }

    /// A pose request is due once per period, sent in the poll that handles an
    /// odometry report so the mocap pose and the odometry-predicted estimate describe the
    /// same moment (the field firmware's free-running tasks compare poses up to a
    /// period apart, and the EKF then double-counts that motion). Without
    /// reports it goes out on a slightly longer fallback period.
    fn request_due(&self, now: Duration) -> bool {
        let Some(last) = self.last_request.as_ref().map(|r| r.sent_at) else {
            return true;
        };
        let period = ms(self.config.robotat_period_ms);
        (self.fresh_report && now >= last + period * 4 / 5) || now >= self.request_fallback_at()
    }

    /// When a request goes out without a report: 1.2 periods after the last
    /// request, and only once reports have stopped for a period (while they
    /// flow, the next one is waited for).
    fn request_fallback_at(&self) -> Duration {
        let period = ms(self.config.robotat_period_ms);
        self.last_request.as_ref().map_or(Duration::ZERO, |last| {
            (last.sent_at + period * 6 / 5).max(self.last_report_at + period)
        })
    }

    fn schedule_reconnect(&mut self, now: Duration) {
        self.robotat = RobotatStatus::Disconnected {
            retry_at: now + self.backoff,
        };
        self.backoff = (self.backoff * 2).min(ms(self.config.reconnect_max_ms));
    }

    fn drop_robotat(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        io.robotat_disconnect();
        self.mocap.disconnects += 1;
        self.reply_len = 0;
        self.schedule_reconnect(now);
    }

    /// Sends one pose request.
    fn send_request(&mut self, now: Duration, io: &mut impl FirmwareIo) -> io::Result<()> {
        self.reply_len = 0;
        io.robotat_send(PoseRequest::new(self.config.agent).as_bytes())?;
        self.mocap.requests += 1;
        self.last_request = Some(RequestAnchor {
            sent_at: now,
            estimate: self.ekf.pose(),
            lead_s: (now.as_secs_f64() - self.report_generated_at.as_secs_f64())
                .clamp(-MAX_ALIGNMENT_S, MAX_ALIGNMENT_S),
            applied: self.applied,
        });
        self.robotat = RobotatStatus::Awaiting {
            deadline: now + ms(self.config.robotat_timeout_ms),
        };
        Ok(())
    }

    /// Drops bytes that arrive with no request outstanding (a late reply after a
    /// timeout, or noise), so the next reply starts clean.
    fn discard_unsolicited(&mut self, io: &mut impl FirmwareIo) -> io::Result<()> {
        let mut sink = [0u8; READ_CHUNK];
        for _ in 0..MAX_READS {
            if io.robotat_recv(&mut sink)? == 0 {
                break;
            }
        }
        Ok(())
    }

    /// Reads what has arrived of the reply and handles it once complete.
    fn receive_reply(&mut self, io: &mut impl FirmwareIo) -> io::Result<()> {
        for _ in 0..MAX_READS {
            if self.reply_len == REPLY_CAPACITY {
                self.mocap.malformed += 1;
                self.reply_len = 0;
                self.robotat = RobotatStatus::Idle;
                return Ok(());
            }
            let n = io.robotat_recv(&mut self.reply[self.reply_len..])?;
            if n == 0 {
                return Ok(());
            }
            self.reply_len = (self.reply_len + n).min(REPLY_CAPACITY);
            match parse_first_pose(&self.reply[..self.reply_len]) {
                Err(PoseReplyError::Incomplete) => continue,
                outcome => {
                    self.reply_len = 0;
                    self.robotat = RobotatStatus::Idle;
                    self.handle_reply(outcome.map(|(pose, _)| pose));
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    /// How long a report line of `len` bytes takes on the wire (10 bits a byte).
    fn line_transit(&self, len: usize) -> Duration {
        let baud = u64::from(self.config.serial_baud.max(1));
        Duration::from_micros(len as u64 * 10 * 1_000_000 / baud)
    }

    /// The mocap pose moved to the moment the estimate describes. The server
    /// answers with its latest frame when the request arrives (a slow reply is
    /// late, not newer); the estimate then held odometry up to the last report,
    /// and the robot moved with the last command in between: that gap is taken
    /// back with the command's velocity. Whatever the estimate moved since the
    /// request (reports that arrived while the reply was on its way) is added
    /// on, as a displacement in the robot's frame. Without this the EKF
    /// (trusting the mocap position to 10⁻⁸ m) reads the gaps as heading errors.
    fn align_to_estimate(&self, measured: Pose) -> Pose {
        let Some(anchor) = &self.last_request else {
            return measured;
        };
        let Twist { v, omega } = anchor.applied;
        let lead = anchor.lead_s;
        let heading = measured.theta - omega * lead / 2.0;
        let at_anchor = Pose {
            x: measured.x - v * lead * heading.cos(),
            y: measured.y - v * lead * heading.sin(),
            theta: measured.theta - omega * lead,
        };
        let now = self.ekf.pose();
        let (sin_a, cos_a) = anchor.estimate.theta.sin_cos();
        let (dx, dy) = (now.x - anchor.estimate.x, now.y - anchor.estimate.y);
        let forward = cos_a * dx + sin_a * dy;
        let left = -sin_a * dx + cos_a * dy;
        let (sin_m, cos_m) = at_anchor.theta.sin_cos();
        Pose {
            x: at_anchor.x + cos_m * forward - sin_m * left,
            y: at_anchor.y + sin_m * forward + cos_m * left,
            theta: control::wrap_angle(
                at_anchor.theta + control::wrap_angle(now.theta - anchor.estimate.theta),
            ),
        }
    }

    fn handle_reply(&mut self, reply: Result<[f64; 7], PoseReplyError>) {
        self.mocap.replies += 1;
        let sample = match reply {
            Ok(sample) => sample,
            Err(PoseReplyError::WrongLength) => {
                self.mocap.untracked += 1;
                return;
            }
            Err(_) => {
                self.mocap.malformed += 1;
                return;
            }
        };
        match self.screen.judge(sample) {
            MocapVerdict::Fresh(pose) => {
                let aligned = self.align_to_estimate(pose);
                match self.ekf.correct(aligned) {
                    Correction::Applied => {
                        self.mocap.corrections += 1;
                        self.localised = true;
                    }
                    Correction::HeadingReset => {
                        self.mocap.corrections += 1;
                        self.mocap.heading_resets += 1;
                        self.localised = true;
                    }
                    Correction::Refused => self.mocap.malformed += 1,
                }
            }
            MocapVerdict::Frozen => self.mocap.frozen += 1,
            MocapVerdict::Untracked => self.mocap.untracked += 1,
            MocapVerdict::Invalid => self.mocap.malformed += 1,
        }
    }
}

/// The distance and heading change from one report's 32U4 pose to another's (the 32U4 dead
/// reckons since power-on, so this holds across lost reports): backwards when the motion points
/// against the mean heading.
fn motion_between(from: &OdometryReport, to: &OdometryReport) -> (f64, f64) {
    let (dx, dy) = (
        (to.x_mm - from.x_mm) / 1000.0,
        (to.y_mm - from.y_mm) / 1000.0,
    );
    let dtheta = control::wrap_angle(to.theta - from.theta);
    let mid = from.theta + dtheta / 2.0;
    let distance = dx.hypot(dy);
    let forward = dx * mid.cos() + dy * mid.sin() >= 0.0;
    (if forward { distance } else { -distance }, dtheta)
}

/// Whether a report's (δρ, δθ) is the step between the 32U4 poses of `previous` and `report`:
/// the position moved the chord of the arc δρ long turning δθ (to 1 mm + 1 % for the printed
/// decimals and the 32U4's integration), the heading δθ (to 0.005 rad).
fn deltas_agree(previous: &OdometryReport, report: &OdometryReport) -> bool {
    let (distance, turn) = motion_between(previous, report);
    let half_turn = report.dtheta / 2.0;
    let chord_per_arc = if half_turn.abs() < 1e-6 {
        1.0
    } else {
        half_turn.sin() / half_turn
    };
    let chord = report.drho.abs() * chord_per_arc;
    (distance.abs() - chord).abs() <= 0.001 + 0.01 * report.drho.abs()
        && control::wrap_angle(turn - report.dtheta).abs() <= 0.005
}

/// How much faster than commanded the wheels may turn between two reports (the 32U4's speed
/// loop lags a change of command; the canvas makes the encoders slip): m/s and rad/s.
const REPORT_SLACK_M_S: f64 = 0.5;
const REPORT_SLACK_RAD_S: f64 = 5.0;

/// Whether a motion (δρ, δθ) is one the robot can have made in `elapsed` since the previous
/// report, driven by the last command `applied` (with slack for the speed loop and slip).
fn plausible((drho, dtheta): (f64, f64), elapsed: Duration, applied: Twist) -> bool {
    let dt = elapsed.as_secs_f64().min(1.0);
    drho.abs() <= (applied.v.abs() + REPORT_SLACK_M_S) * dt + 0.02
        && dtheta.abs() <= (applied.omega.abs() + REPORT_SLACK_RAD_S) * dt + 0.1
}
