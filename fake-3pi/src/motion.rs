//! Differential-drive motion: the exact arc for one step of constant wheel speeds, used both
//! for the true pose (what the world sees) and for the 32U4's dead reckoning.

use serde::{Deserialize, Serialize};

/// The robot's true pose in the world frame: metres and radians (θ unwrapped).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TruePose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// Pose change of a differential drive whose wheels roll `left` and `right` metres on the
/// ground at constant speed, wheels `2 · half_separation` apart: an exact circular arc
/// (a straight line when the wheels roll alike). Returns (dx, dy, dθ) in the frame where
/// the heading before the step is `theta`.
pub fn arc(theta: f64, left: f64, right: f64, half_separation: f64) -> (f64, f64, f64) {
    let ds = (left + right) / 2.0;
    let dtheta = (right - left) / (2.0 * half_separation);
    // Chord of the arc: length ds · sinc(dθ/2), direction θ + dθ/2.
    let half = dtheta / 2.0;
    let sinc = if half.abs() < 1e-6 {
        1.0 - half * half / 6.0
    } else {
        half.sin() / half
    };
    let chord = ds * sinc;
    let heading = theta + half;
    (chord * heading.cos(), chord * heading.sin(), dtheta)
}

impl TruePose {
    /// The pose after an arc step (see [`arc`]).
    pub fn rolled(self, left: f64, right: f64, half_separation: f64) -> TruePose {
        let (dx, dy, dtheta) = arc(self.theta, left, right, half_separation);
        TruePose {
            x: self.x + dx,
            y: self.y + dy,
            theta: self.theta + dtheta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn half_circle_in_one_step_is_exact() {
        // Outer wheel rolls π(R+ℓ), inner π(R−ℓ): a half circle of radius R to the left.
        let (r, l) = (0.5, 0.0395);
        let pose = TruePose::default().rolled(PI * (r - l), PI * (r + l), l);
        assert!(pose.x.abs() < 1e-12, "{pose:?}");
        assert!((pose.y - 2.0 * r).abs() < 1e-12, "{pose:?}");
        assert!((pose.theta - PI).abs() < 1e-12);
    }

    #[test]
    fn many_small_steps_equal_one_big_step() {
        let l = 0.0395;
        let one = TruePose::default().rolled(0.3, 0.5, l);
        let mut many = TruePose::default();
        for _ in 0..1000 {
            many = many.rolled(0.0003, 0.0005, l);
        }
        assert!((one.x - many.x).abs() < 1e-12 && (one.y - many.y).abs() < 1e-12);
        assert!((one.theta - many.theta).abs() < 1e-12);
    }
}
