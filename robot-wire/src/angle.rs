//! Planar angle maths every part of the rig shares: wrapping a heading to
//! (−π, π], and the yaw the field firmware reads from a Robotat quaternion.

use core::f64::consts::{PI, TAU};

use crate::math;

/// `angle` wrapped into (−π, π]; an angle already in that range comes back
/// unchanged, to the bit.
pub fn wrap_angle(angle: f64) -> f64 {
    let mut a = angle % TAU;
    if a <= -PI {
        a += TAU;
    } else if a > PI {
        a -= TAU;
    }
    a
}

/// yaw = atan2(qz − qx, qw − qy) + atan2(qx + qz, qy + qw), wrapped to (−π, π]:
/// the field firmware's formula (for a pure z-rotation, the rotation angle).
pub fn yaw_from_quaternion(qw: f64, qx: f64, qy: f64, qz: f64) -> f64 {
    wrap_angle(math::atan2(qz - qx, qw - qy) + math::atan2(qx + qz, qy + qw))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_the_half_open_range() {
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
        for a in [0.0, 0.1, -0.1, 3.0, -3.0, PI - 1e-15] {
            assert_eq!(wrap_angle(a), a, "{a} is in range");
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}
