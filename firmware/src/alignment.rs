//! Alignment maths: bringing a mocap pose to the moment the estimate
//! describes, and the motion between two of the 32U4's own poses.

use std::time::Duration;

use crate::control::{wrap_angle, Pose, Twist};

/// A pose request: when it went out and the estimate then, to line its reply up with.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RequestAnchor {
    pub sent_at: Duration,
    pub estimate: Pose,
    /// Request time minus the last report's moment.
    pub lead_s: f64,
    /// Body velocity of the command in force then.
    pub applied: Twist,
}

/// Mocap and odometry further apart than this are not aligned further.
pub(crate) const MAX_ALIGNMENT_S: f64 = 0.25;

/// The mocap pose `measured` moved to the moment the estimate `now` describes.
/// The server answers with its latest frame when the request arrives (a slow
/// reply is late, not newer); the estimate then held odometry up to the last
/// report, and the robot moved with the last command in between: that gap is
/// taken back with the command's velocity. Whatever the estimate moved since
/// the request (reports that arrived while the reply was on its way) is added
/// on, as a displacement in the robot's frame. Without this the EKF (trusting
/// the mocap position to 10⁻⁸ m) reads the gaps as heading errors.
pub(crate) fn align_to_estimate(anchor: &RequestAnchor, measured: Pose, now: Pose) -> Pose {
    let Twist { v, omega } = anchor.applied;
    let lead = anchor.lead_s;
    let heading = measured.theta - omega * lead / 2.0;
    let at_anchor = Pose {
        x: measured.x - v * lead * heading.cos(),
        y: measured.y - v * lead * heading.sin(),
        theta: measured.theta - omega * lead,
    };
    let (sin_a, cos_a) = anchor.estimate.theta.sin_cos();
    let (dx, dy) = (now.x - anchor.estimate.x, now.y - anchor.estimate.y);
    let forward = cos_a * dx + sin_a * dy;
    let left = -sin_a * dx + cos_a * dy;
    let (sin_m, cos_m) = at_anchor.theta.sin_cos();
    Pose {
        x: at_anchor.x + cos_m * forward - sin_m * left,
        y: at_anchor.y + sin_m * forward + cos_m * left,
        theta: wrap_angle(at_anchor.theta + wrap_angle(now.theta - anchor.estimate.theta)),
    }
}

/// The distance and heading change from one report's 32U4 pose to another's (the 32U4 dead
/// reckons since power-on, so this holds across lost reports): backwards when the motion points
/// against the mean heading.
pub(crate) fn motion_between(
    from: &robot_wire::OdometryReport,
    to: &robot_wire::OdometryReport,
) -> (f64, f64) {
    let (dx, dy) = (
        (to.x_mm - from.x_mm) / 1000.0,
        (to.y_mm - from.y_mm) / 1000.0,
    );
    let dtheta = wrap_angle(to.theta - from.theta);
    let mid = from.theta + dtheta / 2.0;
    let distance = dx.hypot(dy);
    let forward = dx * mid.cos() + dy * mid.sin() >= 0.0;
    (if forward { distance } else { -distance }, dtheta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot_wire::OdometryReport;

    #[test]
    fn a_still_robot_keeps_its_mocap_pose() {
        let anchor = RequestAnchor {
            sent_at: Duration::ZERO,
            estimate: Pose {
                x: 1.0,
                y: 2.0,
                theta: 0.5,
            },
            lead_s: 0.1,
            applied: Twist::default(),
        };
        let measured = Pose {
            x: 1.01,
            y: 1.99,
            theta: 0.49,
        };
        assert_eq!(
            align_to_estimate(&anchor, measured, anchor.estimate),
            measured
        );
    }

    #[test]
    fn motion_since_the_request_is_added_in_the_robot_frame() {
        // The estimate moved 0.1 m forward since the request; the mocap says the robot
        // faces +y: the aligned pose is 0.1 m further along +y.
        let anchor = RequestAnchor {
            sent_at: Duration::ZERO,
            estimate: Pose::default(),
            lead_s: 0.0,
            applied: Twist::default(),
        };
        let now = Pose {
            x: 0.1,
            y: 0.0,
            theta: 0.0,
        };
        let measured = Pose {
            x: 0.0,
            y: 0.0,
            theta: std::f64::consts::FRAC_PI_2,
        };
        let aligned = align_to_estimate(&anchor, measured, now);
        assert!(
            aligned.x.abs() < 1e-12 && (aligned.y - 0.1).abs() < 1e-12,
            "{aligned:?}"
        );
    }

    #[test]
    fn backwards_motion_is_negative() {
        let at = |x_mm, theta| OdometryReport {
            x_mm,
            theta,
            ..OdometryReport::default()
        };
        let (d, dtheta) = motion_between(&at(0.0, 0.0), &at(-50.0, 0.0));
        assert!((d + 0.05).abs() < 1e-12 && dtheta == 0.0);
        let (d, _) = motion_between(&at(0.0, 3.1), &at(-50.0, -3.1));
        assert!(
            (d - 0.05).abs() < 1e-12,
            "facing −x across the wrap: forward"
        );
    }
}
