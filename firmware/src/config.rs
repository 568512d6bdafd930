//! What the firmware can be told ([`FirmwareConfig`], the keys of its TOML
//! file) and the check that every value is usable before it runs.

use serde::{Deserialize, Serialize};

use crate::control::{Geometry, LookaheadConfig, PidGains, Point};
use crate::ekf::EkfConfig;
use crate::following::{Roundabout, MAX_NEIGHBOURS};

/// Which controller drives the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
    /// A pose reply not complete this long after its request (or twice the
    /// slowest of the last eight round trips, when that is longer) is asked
    /// for again, the first request still awaited (a dropped reply then costs
    /// a retry, not the whole timeout). 0: the published firmware, one request
    /// at a time, each awaited for `robotat_timeout_ms`.
    pub robotat_retry_ms: u64,
    pub telemetry_period_ms: u64,
    /// First wait before reconnecting to the Robotat server; doubles per failure.
    pub reconnect_initial_ms: u64,
    pub reconnect_max_ms: u64,
    /// Serial line rate, used to estimate when a report line left the 32U4.
    pub serial_baud: u32,
    /// With no odometry report for this long, the controller runs at each
    /// command tick on the mocap-corrected estimate instead.
    pub odometry_timeout_ms: u64,
    /// The safety stop near a stale pose ([`crate::safety`]): after driving
    /// half this far (m) on odometry alone since the last mocap correction the
    /// robot slows down in proportion, and at this distance it stops and
    /// retraces its steps until a pose corrects it; with the heading in doubt
    /// (a large recent heading innovation θ) it stops after 0.1 m / θ
    /// already. Odometry's heading drifts with distance, not time (fake-3pi's
    /// ±0.3 % wheel scale error: 0.08 rad per metre), so the limit is a
    /// distance. 0: the published firmware, which drives on odometry for as
    /// long as the mocap is silent.
    pub stale_pose_stop_m: f64,
    /// After lost report lines, when the next line's 32U4 pose is implausible
    /// (a dropped digit in y), take its deltas but keep the last good pose as
    /// the reference, so that the next good line brings the lost lines' motion
    /// back (measured: two such lines in a turn lost 0.39 rad of heading).
    /// false: the published form, which takes the bad line's pose as the new
    /// reference and the lost lines' motion is lost.
    pub odometry_catch_up: bool,
    /// A mocap pose is taken back to the last report's moment (the moment the
    /// estimate describes) with each command sent in between, for as long as
    /// it was in force ([`crate::alignment::CommandLog`]). false: the form
    /// before this fix, the newest command alone for the whole gap (measured:
    /// with lines lost in a turn that swings, the heading reset 0.38 rad off).
    pub lead_by_commands: bool,
    /// At a command tick with no odometry report since the last one (reports
    /// slower than commands, or lost), the controller runs again on the
    /// estimate carried from its moment to now with the commands sent since,
    /// instead of the tick repeating a command computed on an older pose.
    /// false: the published form, one controller step per report (measured:
    /// route 3 with reports every 180 ms and replies 200 ms late, the robot
    /// weaving ±0.8 rad at the left corner and off the edge).
    pub predict_between_reports: bool,
    /// An odometry line whose pose keys are not all three there (nor none) is
    /// refused as corrupted (robot-wire's `parse_whole_odometry_report`: a
    /// flipped bit turning `"x"` into `"z"` read as x = 0 mm). false: the
    /// published form, which reads the keys unchecked (a missing one as 0).
    pub refuse_partial_pose: bool,
    /// Car-following ([`crate::following`]): the bumper-to-bumper gap (m)
    /// kept to a robot ahead; the robot slows from this gap and holds from
    /// 0.55 × it. 0: off, the published firmware (its own pose only).
    pub keep_distance_m: f64,
    /// The other robots' agent ids, asked for after the robot's own in one
    /// request while `keep_distance_m` > 0 (none: off). At most 19, no
    /// duplicates, not `agent`.
    pub neighbours: Vec<u32>,
    /// A counter-clockwise roundabout to yield at before entering (with
    /// `keep_distance_m` > 0). None: no yield.
    pub roundabout: Option<Roundabout>,
    /// Car-following: a neighbour seen before keeps its last pose through
    /// unknown rows (an untracked marker's zeros) until it is
    /// [`crate::following::NEIGHBOUR_STALE_MS`] old. false: the form before
    /// this fix, forgotten at its first unknown row and dropped after
    /// [`crate::following::NEIGHBOUR_STALE_BEFORE_MS`] (measured: a taxi
    /// holding behind a car whose marker was lost drove into it).
    pub keep_unseen_neighbours: bool,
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
            robotat_retry_ms: 150,
            telemetry_period_ms: 100,
            reconnect_initial_ms: 500,
            reconnect_max_ms: 5000,
            serial_baud: 115_200,
            odometry_timeout_ms: 300,
            stale_pose_stop_m: 1.0,
            odometry_catch_up: true,
            lead_by_commands: true,
            predict_between_reports: true,
            refuse_partial_pose: true,
            keep_distance_m: 0.0,
            neighbours: Vec::new(),
            roundabout: None,
            keep_unseen_neighbours: true,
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
    /// Whether car-following is on: a keep distance and someone to keep it to.
    pub fn car_following(&self) -> bool {
        self.keep_distance_m > 0.0 && !self.neighbours.is_empty()
    }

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
        non_negative(
            "ekf.heading_drift_rad_per_m",
            self.ekf.heading_drift_rad_per_m,
        )?;
        non_negative("stale_pose_stop_m", self.stale_pose_stop_m)?;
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
        non_negative("keep_distance_m", self.keep_distance_m)?;
        if let Some(ring) = &self.roundabout {
            finite("roundabout.x", ring.x)?;
            finite("roundabout.y", ring.y)?;
            positive("roundabout.radius_m", ring.radius_m)?;
            positive("roundabout.entry_margin_m", ring.entry_margin_m)?;
        }
        self.validate_neighbours()?;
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

    /// At most [`MAX_NEIGHBOURS`] ids, each once, the robot's own not among them.
    fn validate_neighbours(&self) -> Result<(), ConfigError> {
        let problem = |problem| {
            Err(ConfigError {
                field: "neighbours",
                problem,
            })
        };
        if self.neighbours.len() > MAX_NEIGHBOURS {
            return problem("must name at most 19 agents");
        }
        if self.neighbours.contains(&self.agent) {
            return problem("must not name the robot's own agent");
        }
        for (i, id) in self.neighbours.iter().enumerate() {
            if self.neighbours[..i].contains(id) {
                return problem("must name each agent once");
            }
        }
        Ok(())
    }
}
