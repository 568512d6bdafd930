//! Planar angle maths every part of the rig shares: wrapping a heading to
//! (−π, π], and the yaw the field firmware reads from a Robotat quaternion.

use core::f64::consts::{PI, TAU};

use crate::math;

/// `angle` wrapped into (−π, π]: (angle + π) mod 2π − π, with −π taken to π
/// (the field firmware's form; `core` only, bit for bit what `f64::rem_euclid`
/// gives on std).
pub fn wrap_angle(angle: f64) -> f64 {
    let shifted = angle + PI;
    let mut rem = shifted % TAU;
    if rem < 0.0 {
        rem += TAU;
    }
    let wrapped = rem - PI;
    if wrapped == -PI {
        PI
    } else {
        wrapped
    }
}

/// yaw = atan2(qz − qx, qw − qy) + atan2(qx + qz, qy + qw), wrapped to (−π, π]:
/// the field firmware's formula (for a pure z-rotation, the rotation angle).
pub fn yaw_from_quaternion(qw: f64, qx: f64, qy: f64, qz: f64) -> f64 {
    wrap_angle(math::atan2(qz - qx, qw - qy) + math::atan2(qx + qz, qy + qw))
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;

    #[test]
    fn wraps_into_the_half_open_range() {
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5 - 4.0 * PI) + 0.5).abs() < 1e-12);
        for a in [
            0.0,
            0.1,
            -0.1,
            3.0,
            -3.0,
            PI - 1e-15,
            7.5,
            -7.5,
            1e6,
            -1e-300,
        ] {
            let wrapped = wrap_angle(a);
            assert!(wrapped > -PI && wrapped <= PI, "{a} → {wrapped}");
            assert_eq!(
                wrapped.to_bits(),
                {
                    let w = (a + PI).rem_euclid(TAU) - PI;
                    if w == -PI {
                        PI
                    } else {
                        w
                    }
                }
                .to_bits(),
                "{a}: the std form"
            );
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}
