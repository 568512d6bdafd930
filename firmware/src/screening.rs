//! What the firmware trusts of its inputs: mocap samples screened for frozen,
//! untracked or invalid poses (the lab server's never-tracked row, its garbage while the
//! motion capture is down, poses tilted more than 30°: SPEC §3a) before they reach the
//! EKF, and odometry reports
//! screened for motion the robot cannot have made or deltas that disagree with
//! the 32U4's own pose.

use std::time::Duration;

use robot_wire::{wrap_angle, yaw_from_quaternion, OdometryReport};

use crate::alignment::motion_between;
use crate::control::{Pose, Twist};

/// What a mocap sample is worth to the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MocapVerdict {
    /// A new pose of the robot (heading = body yaw − marker offset).
    Fresh(Pose),
    /// Identical to the previous sample: the server is repeating a lost body.
    Frozen,
    /// All zeros, or the identity at the origin (`[0,-0,0,1,0,-0,0]`, the lab server's
    /// never-tracked body): the server's untracked body.
    Untracked,
    /// Not a usable pose: not finite, a quaternion far from unit length, a position far off
    /// any platform (the server's garbage), or tilted more than [`MAX_TILT_DEG`].
    Invalid,
}

/// Screens samples: remembers the previous one to spot frozen poses.
#[derive(Debug, Clone)]
pub struct MocapScreen {
    marker_offset_rad: f64,
    previous: Option<[f64; 7]>,
}

impl MocapScreen {
    pub fn new(marker_offset_rad: f64) -> MocapScreen {
        MocapScreen {
            marker_offset_rad,
            previous: None,
        }
    }

    pub fn judge(&mut self, sample: [f64; 7]) -> MocapVerdict {
        let previous = self.previous.replace(sample);
        if sample.iter().all(|&v| v == 0.0) || sample == NEVER_TRACKED {
            return MocapVerdict::Untracked;
        }
        if previous == Some(sample) {
            return MocapVerdict::Frozen;
        }
        let [x, y, z, qw, qx, qy, qz] = sample;
        let on_a_platform = [x, y, z].iter().all(|v| v.abs() <= MAX_POSITION_M);
        if !on_a_platform || !near_unit_quaternion(qw, qx, qy, qz) || tilted(qw, qx, qy, qz) {
            return MocapVerdict::Invalid;
        }
        MocapVerdict::Fresh(Pose {
            x,
            y,
            theta: wrap_angle(yaw_from_quaternion(qw, qx, qy, qz) - self.marker_offset_rad),
        })
    }
}

/// The lab server's row for a body it never tracked (SPEC §3a).
const NEVER_TRACKED: [f64; 7] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
/// Farther than this from the origin on any axis (m) is no pose on a platform of a few
/// metres: the garbage the server answers while the motion capture is down (9.083e+223).
const MAX_POSITION_M: f64 = 100.0;
/// The 2026 swarm client rejects poses tilted more than this (SPEC §3a).
pub const MAX_TILT_DEG: f64 = 30.0;

/// Whether the body's z axis leans more than [`MAX_TILT_DEG`] from the vertical (its
/// vertical component, 1 − 2(qx² + qy²) of the normalised quaternion, below cos 30°).
fn tilted(qw: f64, qx: f64, qy: f64, qz: f64) -> bool {
    let norm2 = qw * qw + qx * qx + qy * qy + qz * qz;
    let up = 1.0 - 2.0 * (qx * qx + qy * qy) / norm2;
    up < MAX_TILT_DEG.to_radians().cos()
}

/// Whether a quaternion is near enough unit length (0.5–1.5) to be a rotation.
pub(crate) fn near_unit_quaternion(qw: f64, qx: f64, qy: f64, qz: f64) -> bool {
    let norm = (qw * qw + qx * qx + qy * qy + qz * qz).sqrt();
    (0.5..=1.5).contains(&norm)
}

/// How much faster than commanded the wheels may turn between two reports (the 32U4's speed
/// loop lags a change of command; the canvas makes the encoders slip): m/s and rad/s.
const REPORT_SLACK_M_S: f64 = 0.5;
const REPORT_SLACK_RAD_S: f64 = 5.0;

/// Whether a motion (δρ, δθ) is one the robot can have made in `elapsed` since the previous
/// report, driven by the last command `applied` (with slack for the speed loop and slip).
pub(crate) fn plausible((drho, dtheta): (f64, f64), elapsed: Duration, applied: Twist) -> bool {
    let dt = elapsed.as_secs_f64().min(1.0);
    drho.abs() <= (applied.v.abs() + REPORT_SLACK_M_S) * dt + 0.02
        && dtheta.abs() <= (applied.omega.abs() + REPORT_SLACK_RAD_S) * dt + 0.1
}

/// Whether a report's (δρ, δθ) is the step between the 32U4 poses of `previous` and `report`:
/// the position moved the chord of the arc δρ long turning δθ (to 1 mm + 1 % for the printed
/// decimals and the 32U4's integration), the heading δθ (to 0.005 rad).
pub(crate) fn deltas_agree(previous: &OdometryReport, report: &OdometryReport) -> bool {
    let (distance, turn) = motion_between(previous, report);
    let half_turn = report.dtheta / 2.0;
    let chord_per_arc = if half_turn.abs() < 1e-6 {
        1.0
    } else {
        half_turn.sin() / half_turn
    };
    let chord = report.drho.abs() * chord_per_arc;
    (distance.abs() - chord).abs() <= 0.001 + 0.01 * report.drho.abs()
        && wrap_angle(turn - report.dtheta).abs() <= 0.005
}

/// How long a report line of `len` bytes takes on the wire at `baud` (10 bits a byte).
pub(crate) fn line_transit(len: usize, baud: u32) -> Duration {
    let baud = u64::from(baud.max(1));
    Duration::from_micros(len as u64 * 10 * 1_000_000 / baud)
}
