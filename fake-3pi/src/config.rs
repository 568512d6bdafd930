//! Configuration of the emulated 32U4 and the physics under it: the scenario's `[robot]`-style
//! section deserialises straight into [`Fake3piConfig`]; every default is the documented one.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Which 3pi+ 32U4 edition (motor gearing) is emulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Edition {
    /// 30:1 MP motors (exact ratio 29.86:1), ≈ 1.5 m/s top speed.
    #[default]
    Standard,
    /// 75:1 LP motors (exact ratio 75.81:1), ≈ 0.4 m/s top speed.
    Turtle,
    /// 15:1 HPCB motors (exact ratio 15.25:1), ≈ 4.0 m/s top speed.
    Hyper,
}

/// Counts per motor revolution of the 3pi+ magnetic quadrature encoders (all editions).
pub const ENCODER_COUNTS_PER_MOTOR_REV: f64 = 12.0;

impl Edition {
    /// Gearbox ratio (motor revolutions per wheel revolution), as Pololu states it.
    pub fn gear_ratio(self) -> f64 {
        match self {
            Edition::Standard => 29.86,
            Edition::Turtle => 75.81,
            Edition::Hyper => 15.25,
        }
    }

    /// Encoder counts per wheel revolution: 358.32 (Standard), 909.72 (Turtle), 183.0 (Hyper).
    pub fn counts_per_wheel_rev(self) -> f64 {
        ENCODER_COUNTS_PER_MOTOR_REV * self.gear_ratio()
    }

    /// Top ground speed of the motors in m/s (Pololu's figure for a 32 mm wheel).
    pub fn top_speed_mps(self) -> f64 {
        match self {
            Edition::Standard => 1.5,
            Edition::Turtle => 0.4,
            Edition::Hyper => 4.0,
        }
    }
}

impl FromStr for Edition {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "standard" => Ok(Edition::Standard),
            "turtle" => Ok(Edition::Turtle),
            "hyper" => Ok(Edition::Hyper),
            other => Err(format!(
                "unknown edition `{other}` (expected standard, turtle or hyper)"
            )),
        }
    }
}

/// Where the 32U4's dead reckoning starts.
///
/// Text form (scenario files): `"power_on"` (default), `"start_pose"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OdometryOrigin {
    /// At 0, 0, 0 wherever the robot stands at power-on (SPEC §4; what a 32U4 program does unless
    /// it is given a pose).
    #[default]
    PowerOn,
    /// At the robot's true start pose (a 32U4 program told where it starts).
    StartPose,
}

/// When the 32U4 sends odometry reports.
///
/// Text form (CLI and scenario files): `"reply"`, `"periodic:MS"`, `"off"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReportMode {
    /// One report right after each complete, accepted command (the field behaviour).
    #[default]
    Reply,
    /// One report every `ms` milliseconds from power-on, whether or not commands come.
    Periodic { ms: u64 },
    /// Never report (the TCP agent port: the toolboxes only send).
    Off,
}

impl FromStr for ReportMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "reply" => Ok(ReportMode::Reply),
            "off" => Ok(ReportMode::Off),
            _ => match s.strip_prefix("periodic:").map(str::parse::<u64>) {
                Some(Ok(ms)) if ms > 0 => Ok(ReportMode::Periodic { ms }),
                _ => Err(format!(
                    "unknown report mode `{s}` (expected reply, off or periodic:MS with MS > 0)"
                )),
            },
        }
    }
}

impl fmt::Display for ReportMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReportMode::Reply => f.write_str("reply"),
            ReportMode::Periodic { ms } => write!(f, "periodic:{ms}"),
            ReportMode::Off => f.write_str("off"),
        }
    }
}

impl Serialize for ReportMode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for ReportMode {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// Faults applied to the 32U4's output (its reports), each counted in [`crate::Counters`].
/// Probabilities are per report unless a name says per byte. All off by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SerialFaults {
    /// Each output byte is lost with this probability.
    pub byte_drop_probability: f64,
    /// Each output byte gets one random bit flipped with this probability.
    pub bit_flip_probability: f64,
    /// A report is split into two writes, the second `split_gap_ms` after the first.
    pub split_probability: f64,
    /// Gap between the two halves of a split report.
    pub split_gap_ms: f64,
    /// A report is held back and sent in one write together with the next one.
    pub concatenate_probability: f64,
    /// A report is sent `delay_ms` late (later writes queue behind it, as on a UART).
    pub delay_probability: f64,
    /// Extra latency of a delayed report.
    pub delay_ms: f64,
}

impl Default for SerialFaults {
    fn default() -> Self {
        SerialFaults {
            byte_drop_probability: 0.0,
            bit_flip_probability: 0.0,
            split_probability: 0.0,
            split_gap_ms: 150.0,
            concatenate_probability: 0.0,
            delay_probability: 0.0,
            delay_ms: 50.0,
        }
    }
}

/// The emulated 32U4, its motors, encoders and the floor under it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fake3piConfig {
    /// Motor gearing: encoder resolution and top speed.
    pub edition: Edition,
    /// When odometry reports are sent.
    pub report: ReportMode,
    /// Where the dead-reckoned pose of the reports starts.
    pub odometry_origin: OdometryOrigin,
    /// Setpoints are clamped to ±this (rpm), as the firmware on the 32U4 does.
    pub clamp_rpm: f64,
    /// A command with a wheel speed beyond ±this (rpm) is absurd and rejected (last good one stays).
    pub max_command_rpm: f64,
    /// Time constant of the closed-loop wheel speed response (first-order lag), ms. 0 = instant.
    pub time_constant_ms: f64,
    /// Physics sub-step, µs: wheel speed is constant within one and each is integrated as an exact arc.
    pub physics_step_us: u64,
    /// True wheel radius (m).
    pub wheel_radius_m: f64,
    /// True half of the wheel separation (m).
    pub half_separation_m: f64,
    /// Wheel radius the 32U4's dead reckoning assumes (m).
    pub odometry_wheel_radius_m: f64,
    /// Half separation the 32U4's dead reckoning assumes (m).
    pub odometry_half_separation_m: f64,
    /// Per-wheel scale error [left, right]: ground distance = wheel rotation · r · (1 + error).
    pub wheel_scale_error: [f64; 2],
    /// Slip noise on the wrinkled canvas, m^½: each wheel's ground distance gets a random walk
    /// error with standard deviation `slip_sigma · √(distance rolled)`.
    pub slip_sigma: f64,
    /// Stop the wheels when no command was accepted for this long (ms). None = off (field).
    pub watchdog_ms: Option<u64>,
    /// A partial command older than this (ms) when more bytes arrive is discarded as garbage.
    pub frame_timeout_ms: f64,
    /// Serial baud rate (8N1: 10 bits per byte), used when `wire_timing` is on.
    pub baud: u32,
    /// Model the serial line's transfer time in both directions (on by default: a 66-byte
    /// report takes 5.7 ms at 115200 baud, as on the robot). Off on a real serial device,
    /// whose wire is real.
    pub wire_timing: bool,
    /// Faults on the reports.
    pub faults: SerialFaults,
}

impl Default for Fake3piConfig {
    fn default() -> Self {
        Fake3piConfig {
            edition: Edition::Standard,
            report: ReportMode::Reply,
            odometry_origin: OdometryOrigin::PowerOn,
            clamp_rpm: 850.0,
            max_command_rpm: 10_000.0,
            time_constant_ms: 50.0,
            physics_step_us: 1000,
            wheel_radius_m: 0.016,
            half_separation_m: 0.0395,
            odometry_wheel_radius_m: 0.016,
            odometry_half_separation_m: 0.0395,
            wheel_scale_error: [0.003, -0.003],
            slip_sigma: 0.002,
            watchdog_ms: None,
            frame_timeout_ms: 50.0,
            baud: 115_200,
            wire_timing: true,
            faults: SerialFaults::default(),
        }
    }
}

/// A configuration value out of its meaningful range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fake-3pi config: `{field}` {problem}")]
pub struct ConfigError {
    pub field: &'static str,
    pub problem: &'static str,
}

impl Fake3piConfig {
    /// An ideal robot: no scale error, no slip (odometry matches the truth to quantisation)
    /// and an instant serial line (a reply is there the moment the command is): the kinematics
    /// and the protocol alone.
    pub fn ideal() -> Self {
        Fake3piConfig {
            wheel_scale_error: [0.0, 0.0],
            slip_sigma: 0.0,
            wire_timing: false,
            ..Fake3piConfig::default()
        }
    }

    /// Checks every value; [`crate::Fake3pi::new`] assumes a validated config.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, problem| Err(ConfigError { field, problem });
        let positive = [
            ("clamp_rpm", self.clamp_rpm),
            ("max_command_rpm", self.max_command_rpm),
            ("wheel_radius_m", self.wheel_radius_m),
            ("half_separation_m", self.half_separation_m),
            ("odometry_wheel_radius_m", self.odometry_wheel_radius_m),
            (
                "odometry_half_separation_m",
                self.odometry_half_separation_m,
            ),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return err(field, "must be a positive number");
            }
        }
        let non_negative = [
            ("time_constant_ms", self.time_constant_ms),
            ("slip_sigma", self.slip_sigma),
            ("frame_timeout_ms", self.frame_timeout_ms),
            ("faults.split_gap_ms", self.faults.split_gap_ms),
            ("faults.delay_ms", self.faults.delay_ms),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return err(field, "must be a number ≥ 0");
            }
        }
        let f = &self.faults;
        let probabilities = [
            ("faults.byte_drop_probability", f.byte_drop_probability),
            ("faults.bit_flip_probability", f.bit_flip_probability),
            ("faults.split_probability", f.split_probability),
            ("faults.concatenate_probability", f.concatenate_probability),
            ("faults.delay_probability", f.delay_probability),
        ];
        for (field, value) in probabilities {
            if !(0.0..=1.0).contains(&value) {
                return err(field, "must be a probability in [0, 1]");
            }
        }
        if self
            .wheel_scale_error
            .iter()
            .any(|e| e.is_nan() || e.abs() >= 0.5)
        {
            return err("wheel_scale_error", "must be within ±0.5");
        }
        if self.physics_step_us == 0 || self.physics_step_us > 100_000 {
            return err("physics_step_us", "must be in 1..=100000");
        }
        if self.baud == 0 {
            return err("baud", "must be positive");
        }
        if self.watchdog_ms == Some(0) {
            return err(
                "watchdog_ms",
                "must be positive (omit it to turn the watchdog off)",
            );
        }
        Ok(())
    }
}
