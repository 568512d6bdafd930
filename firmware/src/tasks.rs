//! The firmware's tasks over its links (SPEC §6), as one poll-driven, sans-IO
//! state machine: [`Firmware::poll`] runs every task due at the given time.

use std::time::Duration;

use robot_wire::{
    encode_telemetry, OdometryReader, OdometryReport, PoseReplyError, Telemetry, WaypointDecoder,
    WheelCommand,
};
use serde::{Deserialize, Serialize};

use crate::alignment::{
    advanced, align_to_estimate, motion_between, CommandLog, RequestAnchor, MAX_ALIGNMENT_S,
};
use crate::config::{ControllerKind, FirmwareConfig};
use crate::control::{wrap_angle, ExpPid, Lookahead, Point, Pose, Twist, WheelSpeeds};
use crate::counters::{FollowingCounters, LinkCounters, MocapCounters, SerialCounters};
use crate::ekf::{Correction, Ekf};
use crate::following::{Follower, Hold, Neighbours};
use crate::links::FirmwareIo;
use crate::robotat_client::{RobotatClient, MAX_OUTSTANDING, MAX_READS, READ_CHUNK};
use crate::safety::{self, StalePoseGuard};
use crate::schedule::{ms, Periodic};
use crate::screening::{deltas_agree, line_transit, plausible, MocapScreen, MocapVerdict};

/// How a heading misfit weighs against a position one when a reply is matched
/// to its request (m per rad): a robot turning on the spot differs in heading only.
const HEADING_MISFIT_M_PER_RAD: f64 = 0.1;

/// How much better a newer request must fit a reply than the oldest outstanding
/// one to be taken as the one it answers (m): well above the mocap's noise and
/// the aligned estimate's error (millimetres), below the 5–7 cm a robot drives
/// in one request period.
const MATCH_MARGIN_M: f64 = 0.01;

/// The longest the controller carries the estimate on with the commands sent
/// ([`FirmwareConfig::predict_between_reports`]): a second of odometry lost.
const MAX_CARRY_S: f64 = 1.0;

/// Reports in a row whose pose disagrees with the reference before the
/// reference itself is taken for the corrupted one.
const MAX_UNANCHORED_REPORTS: u32 = 3;

/// Which request a reply answers ([`Firmware::answered_request`]).
enum Answer {
    /// The outstanding request at `index` (the older ones were dropped); its
    /// round trip is timed from `newest_fitting`.
    Request { index: usize, newest_fitting: usize },
    /// The request the previous reply was taken for.
    Again,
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
    /// Distance driven on odometry alone since the last mocap correction (m).
    pub dead_reckoned_m: f64,
    pub mocap: MocapCounters,
    pub serial: SerialCounters,
    pub links: LinkCounters,
    /// Whom the robot stands still for (car-following or a roundabout
    /// yield), and the gap to it; None while it may drive (always when off).
    pub holding_for: Option<Hold>,
    pub following: FollowingCounters,
}

/// The active controller, held inline (a fixed size, no heap).
#[allow(clippy::large_enum_variant)]
enum Controller {
    Pid(ExpPid),
    Lookahead(Lookahead),
}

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
    /// When the reference report (`last_odometry`) came, and the motion taken
    /// since from reports whose own pose was not trusted (δρ, δθ, how many).
    reference_at: Duration,
    since_reference: (f64, f64, u32),
    /// When the last report line started on the wire: the moment the estimate describes.
    report_generated_at: Duration,
    /// Body velocity of the last command sent: the motion since that moment.
    applied: Twist,
    /// The last commands sent, to take a mocap pose back to the last report's moment.
    commands: CommandLog,
    /// The safety stop near a stale pose.
    guard: StalePoseGuard,
    /// Car-following and the roundabout yield (off by default).
    follower: Follower,
    waypoints: WaypointDecoder,
    screen: MocapScreen,
    robotat: RobotatClient,
    command: Periodic,
    /// An odometry report arrived in this poll.
    fresh_report: bool,
    /// An odometry report was taken since the last command tick.
    report_since_tick: bool,
    telemetry: Periodic,
    mocap: MocapCounters,
    serial: SerialCounters,
    links: LinkCounters,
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
            odometry: OdometryReader::default().requiring_whole_pose(config.refuse_partial_pose),
            last_report_at: Duration::ZERO,
            reference_at: Duration::ZERO,
            since_reference: (0.0, 0.0, 0),
            report_generated_at: Duration::ZERO,
            applied: Twist::default(),
            commands: CommandLog::default(),
            guard: StalePoseGuard::new(
                config.stale_pose_stop_m,
                config.ekf.heading_drift_rad_per_m,
            ),
            follower: Follower::new(&config),
            last_odometry: None,
            lost_reports: 0,
            waypoints: WaypointDecoder::default(),
            screen: MocapScreen::new(config.marker_offset_rad),
            robotat: RobotatClient::new(&config),
            command: Periodic::new(ms(config.command_period_ms)),
            fresh_report: false,
            report_since_tick: false,
            telemetry: Periodic::new(ms(config.telemetry_period_ms)),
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
        if self.command.take(now) {
            self.command_task(now, io);
        }
        if self.telemetry.take(now) {
            self.telemetry_task(io);
        }
    }

    /// The earliest time a task falls due.
    pub fn next_wakeup(&self) -> Duration {
        self.robotat
            .next_wakeup(self.last_report_at)
            .min(self.command.next())
            .min(self.telemetry.next())
    }

    pub fn state(&self) -> FirmwareState {
        FirmwareState {
            estimate: self.ekf.pose(),
            localised: self.localised,
            goal: self.goal,
            twist: self.twist,
            wheels: self.wheels,
            robotat_connected: self.robotat.connected(),
            dead_reckoned_m: self.guard.dead_reckoned_m(),
            mocap: self.mocap,
            serial: self.serial,
            links: self.links,
            holding_for: self.follower.hold(),
            following: self.follower.counters(),
        }
    }

    /// The other robots' latest poses (car-following; none when off).
    pub fn neighbours(&self) -> &Neighbours {
        self.follower.neighbours()
    }

    /// uart_rx: each complete odometry line predicts the estimate and runs the controller.
    fn receive_serial(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        let mut buf = [0u8; READ_CHUNK];
        for _ in 0..MAX_READS {
            match io.serial_read(&mut buf) {
                Ok(0) => return,
                Ok(n) => {
                    let mut odometry = core::mem::take(&mut self.odometry);
                    odometry.feed(&buf[..n.min(READ_CHUNK)], |line, len| match line {
                        Ok(report) => self.accept_report(now, report, len),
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

    fn accept_report(&mut self, now: Duration, report: OdometryReport, len: usize) {
        if let Some(((drho, dtheta), adopt)) = self.judge_report(&report, now) {
            self.serial.reports += 1;
            self.last_report_at = now;
            self.report_generated_at =
                now.saturating_sub(line_transit(len, self.config.serial_baud));
            self.fresh_report = true;
            self.report_since_tick = true;
            self.lost_reports = 0;
            if adopt {
                self.last_odometry = Some(report);
                self.reference_at = now;
                self.since_reference = (0.0, 0.0, 0);
            } else {
                let (d, a, n) = self.since_reference;
                self.since_reference = (d + drho, a + dtheta, n + 1);
            }
            self.ekf.predict(drho, dtheta);
            self.guard.drove(drho);
            self.run_controller(now);
        } else {
            self.serial.bad_reports += 1;
            self.lost_reports = self.lost_reports.saturating_add(1);
        }
    }

    /// The motion (δρ, δθ) a report stands for, and whether its 32U4 pose
    /// becomes the reference the next reports are checked against; None when
    /// it is refused. A corrupted digit can still make valid JSON
    /// (`"drho":8.04`), and one such report throws the estimate metres or
    /// radians off, which the field EKF's tiny odometry noise then keeps: a
    /// report must be a motion the robot can have made, and its deltas must
    /// agree with the 32U4's own pose since the last good report (a flipped bit
    /// changes one field, not both).
    fn judge_report(&self, report: &OdometryReport, now: Duration) -> Option<((f64, f64), bool)> {
        // lines that queued up arrive in one read, but the 32U4 wrote them a
        // report period apart (or more): a line is at least one command period,
        // plus one per line lost since the last good one, later
        let period = ms(self.config.command_period_ms);
        let elapsed = now
            .saturating_sub(self.last_report_at)
            .max(period * (self.lost_reports + 1));
        let deltas = (report.drho, report.dtheta);
        let Some(previous) = self.last_odometry else {
            return plausible(deltas, elapsed, self.applied).then_some((deltas, true));
        };
        let (applied_d, applied_a, unanchored) = self.since_reference;
        if self.lost_reports == 0 && unanchored == 0 {
            return (deltas_agree(&previous, report) && plausible(deltas, elapsed, self.applied))
                .then_some((deltas, true));
        }
        let span = motion_between(&previous, report);
        if !self.config.odometry_catch_up {
            // the published form: after a lost report the span from the last good
            // one, or, when that is implausible, the report's own deltas (the lost
            // lines' motion is lost), the report's pose the new reference
            let motion = Some(span)
                .filter(|&span| plausible(span, elapsed, self.applied))
                .unwrap_or(deltas);
            return plausible(motion, elapsed, self.applied).then_some((motion, true));
        }
        // after lost lines the motion since the reference comes from the 32U4's own
        // pose, less what lines whose pose was not trusted already gave
        let since_reference = now
            .saturating_sub(self.reference_at)
            .max(period * (self.lost_reports + 1 + unanchored));
        let catch_up = (span.0 - applied_d, wrap_angle(span.1 - applied_a));
        // the span is the lost lines' motion and this report's own: the lost part
        // must be one the robot can have made while they were lost (a dropped '.' in
        // the 32U4's theta, "-26252", wraps to any angle the whole span allows)
        let lost_part = (span.0 - deltas.0, wrap_angle(span.1 - deltas.1));
        if plausible(span, since_reference, self.applied)
            && plausible(catch_up, since_reference, self.applied)
            && plausible(
                lost_part,
                since_reference.saturating_sub(period),
                self.applied,
            )
        {
            return Some((catch_up, true));
        }
        // the span is implausible: this report's pose or the reference is corrupted
        // (a dropped digit in y, a flipped bit in x). Its deltas are taken and the
        // reference kept, so that a later good report still brings back the lost
        // lines' motion; after a few such reports the reference itself is doubted.
        let adopt = unanchored + 1 >= MAX_UNANCHORED_REPORTS;
        plausible(deltas, elapsed, self.applied).then_some((deltas, adopt))
    }

    /// waypoints: every complete 8-byte record replaces the goal.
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

    /// The controller's command for the current estimate (zero until
    /// localised), slowed for a robot ahead (car-following), then for a stale
    /// pose (the safety stop, which also has the last word at the command
    /// tick). With a configuration that fails [`FirmwareConfig::validate`]
    /// the numbers may not be finite: the wheels then stay stopped.
    fn run_controller(&mut self, now: Duration) {
        self.run_controller_at(now, self.ekf.pose());
    }

    /// The controller on the estimate carried from its moment (the last report's) to `now`
    /// with the commands sent since, over at most [`MAX_CARRY_S`].
    fn run_controller_carried(&mut self, now: Duration) {
        let age = self.estimate_age_s(now).min(MAX_CARRY_S);
        let mut carried = advanced(self.ekf.pose(), self.commands.motion_before(now, age));
        carried.theta = wrap_angle(carried.theta);
        self.run_controller_at(now, carried);
    }

    /// How long ago the moment the estimate describes (the last report's) was (s, ≥ 0).
    fn estimate_age_s(&self, now: Duration) -> f64 {
        (now.as_secs_f64() - self.report_generated_at.as_secs_f64()).max(0.0)
    }

    /// The controller on `pose` (the estimate, or the estimate carried to now).
    fn run_controller_at(&mut self, now: Duration, pose: Pose) {
        let mut twist = match (&mut self.controller, self.localised) {
            (_, false) => Twist::default(),
            (Controller::Pid(pid), true) => pid.step(pose, self.goal),
            (Controller::Lookahead(lookahead), true) => lookahead.step(pose),
        };
        if self.localised {
            let follow = self.follower.speed_scale(now, pose, twist);
            if follow < 1.0 {
                twist = safety::scaled(twist, follow);
                if let Controller::Lookahead(lookahead) = &mut self.controller {
                    lookahead.sent_slower(twist);
                }
            }
        }
        let scale = self.guard.speed_scale();
        if scale < 1.0 {
            self.mocap.stale_pose_slowdowns += 1;
            twist = safety::scaled(twist, scale);
        }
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

    /// uart_tx: the last wheel command as CBOR float32 (the controller runs
    /// here on the mocap-corrected estimate when reports have stopped).
    fn command_task(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        let carry = self.config.predict_between_reports && self.localised;
        if now.saturating_sub(self.last_report_at) >= ms(self.config.odometry_timeout_ms) {
            self.serial.stale_odometry_steps += 1;
            if carry {
                self.run_controller_carried(now);
            } else {
                self.run_controller(now);
            }
        } else if carry && !self.report_since_tick {
            self.run_controller_carried(now);
        }
        self.report_since_tick = false;
        if self.guard.retracing() {
            self.mocap.retrace_steps += 1;
        }
        let wheels = self.guard.command(self.wheels);
        let bytes = WheelCommand {
            left_rpm: wheels.left_rpm as f32,
            right_rpm: wheels.right_rpm as f32,
        }
        .encode();
        self.applied = self.config.geometry.twist(wheels);
        self.commands.push(now, self.applied);
        match io.serial_write(&bytes) {
            Ok(()) => self.serial.commands_sent += 1,
            Err(_) => self.serial.write_errors += 1,
        }
    }

    /// telemetry: the estimate and the goal as the field JSON.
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

    /// robotat: the client's connection and reply handling, then a request when one is due.
    fn robotat_task(&mut self, now: Duration, io: &mut impl FirmwareIo) {
        let serviced = self.robotat.service(now, io, &mut self.mocap);
        if let Some(reply) = serviced.reply {
            self.handle_reply(now, reply);
        }
        let ready = self.robotat.settle(now, io, &mut self.mocap);
        if ready
            && self
                .robotat
                .request_due(now, self.fresh_report, self.last_report_at)
        {
            let lead_s = self.estimate_age_s(now).min(MAX_ALIGNMENT_S);
            let lead = if self.config.lead_by_commands {
                self.commands.motion_before(now, lead_s)
            } else {
                (self.applied.v * lead_s, self.applied.omega * lead_s)
            };
            let anchor = RequestAnchor {
                sent_at: now,
                estimate: self.ekf.pose(),
                lead,
            };
            self.robotat.send_request(anchor, io, &mut self.mocap);
        }
    }

    /// Which request a fresh pose answers: the oldest outstanding one (the
    /// server answers in order), unless the pose, lined up with a newer
    /// request's moment, fits the estimate better by more than
    /// [`MATCH_MARGIN_M`] — then the older ones were dropped (a reply taken for
    /// the wrong request is off by the motion between the two; at rest they all
    /// fit alike). When the pose fits several requests within that margin of
    /// the best, it does not tell them apart (the robot stands, or the estimate
    /// has drifted as far as the robot drove between them): the one whose round
    /// trip would be the most like the recent ones is taken
    /// ([`RobotatClient::most_typical`]). Also the newest request it fits
    /// within the margin: the reply's round trip is timed from there
    /// ([`RobotatClient::resolve`]).
    ///
    /// With requests pipelined, [`Answer::Again`] when the pose fits the
    /// request the previous reply was taken for (within the margin) and no
    /// outstanding one within twice it: the previous reply answered an older
    /// request, taken for dropped. (Only so clear a fit counts: with the
    /// estimate itself off, misfits of a few centimetres tell nothing, and
    /// taken for "again" a reply leaves its own request outstanding.) Unless caught, one such slip lasts as long as replies take
    /// longer than requests come: every later reply is taken for the request
    /// after its own, and the estimate is corrected with poses a request period
    /// old (measured: route 3 with 173 ms reports and 250 ms replies, the
    /// heading corrected 0.35 rad the wrong way in turns, and the robot weaved
    /// off the platform).
    fn answered_request(&self, now: Duration, pose: Pose) -> Answer {
        let estimate = self.ekf.pose();
        let misfit = |anchor: &RequestAnchor| {
            let aligned = align_to_estimate(anchor, pose, estimate);
            let turn = wrap_angle(aligned.theta - estimate.theta) * HEADING_MISFIT_M_PER_RAD;
            ((aligned.x - estimate.x).powi(2) + (aligned.y - estimate.y).powi(2) + turn.powi(2))
                .sqrt()
        };
        let mut misfits = [f64::INFINITY; MAX_OUTSTANDING];
        let mut count = 0;
        for (slot, anchor) in misfits.iter_mut().zip(self.robotat.outstanding()) {
            *slot = misfit(anchor);
            count += 1;
        }
        let misfits = &misfits[..count];
        let mut best = (0, f64::INFINITY);
        for (i, &m) in misfits.iter().enumerate() {
            if i == 0 || m < best.1 - MATCH_MARGIN_M {
                best = (i, m);
            }
        }
        if let Some(previous) = self.robotat.answered_recently(now) {
            let m = misfit(previous);
            if m <= MATCH_MARGIN_M && best.1 > 2.0 * MATCH_MARGIN_M {
                return Answer::Again;
            }
        }
        let mut fitting = [false; MAX_OUTSTANDING];
        for (fits, &m) in fitting.iter_mut().zip(misfits) {
            *fits = m <= best.1 + MATCH_MARGIN_M;
        }
        let index = self
            .robotat
            .most_typical(now, &fitting[..count])
            .unwrap_or(best.0);
        let newest_fitting = fitting[..count]
            .iter()
            .rposition(|&fits| fits)
            .map_or(index, |i| i.max(index));
        Answer::Request {
            index,
            newest_fitting,
        }
    }

    fn handle_reply(&mut self, now: Duration, reply: Result<[f64; 7], PoseReplyError>) {
        self.mocap.replies += 1;
        let sample = match reply {
            Ok(sample) => {
                self.follower.take_rows(now, self.robotat.neighbour_rows());
                sample
            }
            Err(PoseReplyError::WrongLength) => {
                self.robotat.resolve(now, 0, usize::MAX, &mut self.mocap);
                self.mocap.untracked += 1;
                return;
            }
            Err(_) => {
                self.robotat.resolve(now, 0, usize::MAX, &mut self.mocap);
                self.mocap.malformed += 1;
                return;
            }
        };
        let verdict = self.screen.judge(sample);
        // with no pose to tell by, the oldest (the server answers in order),
        // timed from the newest
        let answer = match verdict {
            MocapVerdict::Fresh(pose) => self.answered_request(now, pose),
            _ => Answer::Request {
                index: 0,
                newest_fitting: usize::MAX,
            },
        };
        match answer {
            Answer::Request {
                index,
                newest_fitting,
            } => self
                .robotat
                .resolve(now, index, newest_fitting, &mut self.mocap),
            Answer::Again => self.robotat.answered_again(now, &mut self.mocap),
        }
        match verdict {
            MocapVerdict::Fresh(pose) => {
                let aligned = match self.robotat.answered() {
                    Some(anchor) => align_to_estimate(anchor, pose, self.ekf.pose()),
                    None => pose,
                };
                let before = self.ekf.pose();
                let heading_innovation = wrap_angle(aligned.theta - before.theta);
                let correction = self.ekf.correct(aligned);
                self.robotat.shift_outstanding(before, self.ekf.pose());
                match correction {
                    Correction::Applied => {
                        self.mocap.corrections += 1;
                        self.localised = true;
                        self.guard.corrected(heading_innovation);
                    }
                    Correction::HeadingReset => {
                        self.mocap.corrections += 1;
                        self.mocap.heading_resets += 1;
                        self.localised = true;
                        self.guard.corrected(heading_innovation);
                    }
                    Correction::Refused => self.mocap.malformed += 1,
                }
            }
            MocapVerdict::Frozen => {
                self.mocap.frozen += 1;
                self.guard.frozen();
            }
            MocapVerdict::Untracked => self.mocap.untracked += 1,
            MocapVerdict::Invalid => self.mocap.malformed += 1,
        }
    }
}
