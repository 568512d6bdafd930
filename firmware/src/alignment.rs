//! Alignment maths: bringing a mocap pose to the moment the estimate
//! describes, and the motion between two of the 32U4's own poses.

use std::time::Duration;

use crate::control::{wrap_angle, Pose, Twist};

/// A pose request: when it went out and the estimate then, to line its reply up with.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RequestAnchor {
    pub sent_at: Duration,
    pub estimate: Pose,
    /// The motion the commands sent stand for from the last report's moment
    /// (the moment the estimate describes) to the request (δs, δθ), over at
    /// most [`MAX_ALIGNMENT_S`].
    pub lead: (f64, f64),
}

/// Mocap and odometry further apart than this are not aligned further.
pub(crate) const MAX_ALIGNMENT_S: f64 = 0.25;

/// How many wheel commands [`CommandLog`] keeps: more than
/// [`MAX_ALIGNMENT_S`] of them at the shortest command period used (25 ms).
const LOGGED_COMMANDS: usize = 12;

/// The last wheel commands sent, each with its moment, as body velocities:
/// the motion the robot was told to make between two moments.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CommandLog {
    /// Oldest first; `len` of them are set.
    sent: [(Duration, Twist); LOGGED_COMMANDS],
    len: usize,
}

impl CommandLog {
    pub(crate) fn push(&mut self, at: Duration, twist: Twist) {
        if self.len == LOGGED_COMMANDS {
            self.sent.copy_within(1.., 0);
            self.len -= 1;
        }
        self.sent[self.len] = (at, twist);
        self.len += 1;
    }

    /// The motion (δs, δθ) the commands stand for over the `span_s` seconds
    /// before `now`: each command from its moment to the next one's. Before
    /// the first command sent the robot stood; before the oldest one kept, the
    /// oldest one is taken.
    pub(crate) fn motion_before(&self, now: Duration, span_s: f64) -> (f64, f64) {
        let now_s = now.as_secs_f64();
        let (mut ds, mut dtheta) = (0.0, 0.0);
        // the part of the span covered so far, newest command first
        let mut covered = 0.0;
        for (i, &(at, Twist { v, omega })) in self.sent[..self.len].iter().enumerate().rev() {
            let remaining = span_s - covered;
            if remaining <= 0.0 {
                break;
            }
            let in_force = if i == 0 && self.len == LOGGED_COMMANDS {
                remaining
            } else {
                (now_s - at.as_secs_f64()) - covered
            };
            let piece = remaining.min(in_force);
            ds += v * piece;
            dtheta += omega * piece;
            covered += piece;
        }
        (ds, dtheta)
    }
}

/// The mocap pose `measured` moved to the moment the estimate `now` describes.
/// The server answers with its latest frame when the request arrives (a slow
/// reply is late, not newer); the estimate then held odometry up to the last
/// report, and the robot moved as commanded in between: that gap is taken
/// back with the commands' motion, each command for as long as it was in
/// force (measured: with report lines lost the gap spans commands, and
/// taking it back with the newest one alone, turning the other way, set the
/// heading 0.38 rad off at a route-3 corner 0.2 m from the edge). Whatever the estimate moved since
/// the request (reports that arrived while the reply was on its way) is added
/// on, as a displacement in the robot's frame. Without this the EKF (trusting
/// the mocap position to 10⁻⁸ m) reads the gaps as heading errors.
pub(crate) fn align_to_estimate(anchor: &RequestAnchor, measured: Pose, now: Pose) -> Pose {
    let (ds, dtheta) = anchor.lead;
    let at_anchor = advanced(measured, (-ds, -dtheta));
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

/// `pose` moved by `(δs, δθ)` along the mid-step heading (the heading not wrapped).
pub(crate) fn advanced(pose: Pose, (ds, dtheta): (f64, f64)) -> Pose {
    let heading = pose.theta + dtheta / 2.0;
    Pose {
        x: pose.x + ds * heading.cos(),
        y: pose.y + ds * heading.sin(),
        theta: pose.theta + dtheta,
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
            lead: (0.0, 0.0),
        };
        let measured = Pose {
            x: 1.01,
            y: 1.99,
            theta: 0.49,
        };
        let aligned = align_to_estimate(&anchor, measured, anchor.estimate);
        assert_eq!((aligned.x, aligned.y), (measured.x, measured.y));
        assert!(
            (aligned.theta - measured.theta).abs() < 1e-12,
            "{aligned:?}"
        );
    }

    #[test]
    fn motion_since_the_request_is_added_in_the_robot_frame() {
        // The estimate moved 0.1 m forward since the request; the mocap says the robot
        // faces +y: the aligned pose is 0.1 m further along +y.
        let anchor = RequestAnchor {
            sent_at: Duration::ZERO,
            estimate: Pose::default(),
            lead: (0.0, 0.0),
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

    fn twist(v: f64, omega: f64) -> Twist {
        Twist { v, omega }
    }

    fn secs(s: f64) -> Duration {
        Duration::from_secs_f64(s)
    }

    #[test]
    fn one_command_in_force_stands_for_its_velocity_times_the_span() {
        let mut log = CommandLog::default();
        assert_eq!(
            log.motion_before(secs(1.0), 0.2),
            (0.0, 0.0),
            "no command yet: standing"
        );
        log.push(secs(1.0), twist(0.5, 1.5));
        let (ds, dtheta) = log.motion_before(secs(1.3), 0.2);
        assert_eq!((ds, dtheta), (0.5 * 0.2, 1.5 * 0.2));
    }

    #[test]
    fn a_span_across_commands_takes_each_for_as_long_as_it_was_in_force() {
        // turning left until 9.5 s, right after it: the 0.2 s before 9.6 s are 0.1 s of each
        let mut log = CommandLog::default();
        log.push(secs(9.3), twist(0.6, 1.9));
        log.push(secs(9.5), twist(0.6, -2.0));
        let (ds, dtheta) = log.motion_before(secs(9.6), 0.2);
        assert!((ds - 0.12).abs() < 1e-9, "{ds}");
        assert!((dtheta - (0.19 - 0.2)).abs() < 1e-9, "{dtheta}");
        // a span reaching before the first command: the robot stood before it
        let (ds, dtheta) = log.motion_before(secs(9.6), 0.5);
        assert!((ds - 0.18).abs() < 1e-9 && (dtheta - (0.38 - 0.2)).abs() < 1e-9);
        // a span of nothing
        assert_eq!(log.motion_before(secs(9.6), 0.0), (0.0, 0.0));
    }

    #[test]
    fn past_the_oldest_command_kept_the_oldest_is_taken() {
        // 15 commands 10 ms apart: the first three (10 rad/s) fell out; the newest turns at
        // 2 rad/s, the rest at 1
        let mut log = CommandLog::default();
        for i in 0..LOGGED_COMMANDS + 3 {
            let omega = match i {
                0..=2 => 10.0,
                i if i == LOGGED_COMMANDS + 2 => 2.0,
                _ => 1.0,
            };
            log.push(secs(i as f64 * 0.01), twist(0.0, omega));
        }
        // a second before 0.15 s: the newest for 10 ms, ten more for 10 ms each, and the
        // oldest kept (from 0.03 s) for the remaining 0.89 s
        let now = secs((LOGGED_COMMANDS + 3) as f64 * 0.01);
        let (_, dtheta) = log.motion_before(now, 1.0);
        assert!((dtheta - (0.02 + 0.10 + 0.89)).abs() < 1e-9, "{dtheta}");
    }

    #[test]
    fn a_gap_across_commands_is_taken_back_with_each() {
        // The estimate describes the last report's moment, 0.2 s before the request; the robot
        // turned left at 2 rad/s for 0.1 s and then right at 2 rad/s: it faces as it did then.
        let mut log = CommandLog::default();
        log.push(secs(0.9), twist(0.0, 2.0));
        log.push(secs(1.1), twist(0.0, -2.0));
        let anchor = RequestAnchor {
            sent_at: secs(1.2),
            estimate: Pose::default(),
            lead: log.motion_before(secs(1.2), 0.2),
        };
        let measured = Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.3,
        };
        let aligned = align_to_estimate(&anchor, measured, anchor.estimate);
        assert!((aligned.theta - 0.3).abs() < 1e-9, "{aligned:?}");
        // the newest command alone would have put it 0.4 rad further left
        let newest_only = RequestAnchor {
            lead: (0.0, -2.0 * 0.2),
            ..anchor
        };
        let wrong = align_to_estimate(&newest_only, measured, anchor.estimate);
        assert!((wrong.theta - 0.7).abs() < 1e-9, "{wrong:?}");
    }

    #[test]
    fn advanced_moves_along_the_mid_step_heading() {
        // half a metre while turning a quarter turn: along π/4, facing π/2
        let start = Pose {
            x: 1.0,
            y: 2.0,
            theta: 0.0,
        };
        let moved = advanced(start, (0.5, std::f64::consts::FRAC_PI_2));
        let along = 0.5 * std::f64::consts::FRAC_1_SQRT_2;
        assert!((moved.x - (1.0 + along)).abs() < 1e-12, "{moved:?}");
        assert!((moved.y - (2.0 + along)).abs() < 1e-12, "{moved:?}");
        assert!((moved.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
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
