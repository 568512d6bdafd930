//! The EKF against hand-computed steps: the Jacobians of predict, a correction
//! with tiny σ landing on the measurement, angles wrapping across ±π, and the
//! heading gate.

use robotat_firmware::control::Pose;
use robotat_firmware::ekf::{Correction, Ekf, EkfConfig};
use std::f64::consts::PI;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn assert_matrix(actual: [[f64; 3]; 3], expected: [[f64; 3]; 3], tol: f64) {
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                close(actual[i][j], expected[i][j], tol),
                "P[{i}][{j}] = {} expected {}\n{actual:?}",
                actual[i][j],
                expected[i][j]
            );
        }
    }
}

#[test]
fn predict_with_the_field_form_matches_the_hand_computed_step() {
    let config = EkfConfig {
        sigma_drho: 0.02,
        sigma_dtheta: 0.01,
        midpoint_heading: false,
        heading_drift_rad_per_m: 0.5,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(
        config,
        Pose {
            x: 1.0,
            y: 2.0,
            theta: 0.5,
        },
    );
    ekf.predict(0.1, 0.2);
    let p = ekf.pose();
    assert!(close(p.x, 1.0 + 0.1 * 0.5f64.cos(), 1e-12));
    assert!(close(p.y, 2.0 + 0.1 * 0.5f64.sin(), 1e-12));
    assert!(close(p.theta, 0.7, 1e-12));
    // A = [[1, 0, s], [0, 1, c], [0, 0, 1]] with s = −δρ sin θ, c = δρ cos θ; P = I:
    // A Aᵀ = [[1 + s², s c, s], [s c, 1 + c², c], [s, c, 1]].
    let (s, c) = (-0.1 * 0.5f64.sin(), 0.1 * 0.5f64.cos());
    // F = [[cos θ, 0], [sin θ, 0], [0, 1]]: F Qw Fᵀ puts σδρ² along the heading, σδθ² on θ,
    // and the heading's drift over the distance rolled, (0.5 rad/m · 0.1 m)², on θ too.
    let (q_rho, q_theta) = (0.02f64.powi(2), 0.01f64.powi(2) + (0.5f64 * 0.1).powi(2));
    let (cos, sin) = (0.5f64.cos(), 0.5f64.sin());
    let expected = [
        [
            1.0 + s * s + q_rho * cos * cos,
            s * c + q_rho * cos * sin,
            s,
        ],
        [
            s * c + q_rho * cos * sin,
            1.0 + c * c + q_rho * sin * sin,
            c,
        ],
        [s, c, 1.0 + q_theta],
    ];
    assert_matrix(ekf.covariance(), expected, 1e-12);
}

#[test]
fn predict_along_the_mid_step_heading_adds_the_turn_jacobian() {
    let config = EkfConfig {
        sigma_drho: 0.02,
        sigma_dtheta: 0.01,
        midpoint_heading: true,
        heading_drift_rad_per_m: 0.0,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(
        config,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        },
    );
    ekf.predict(0.1, 0.2);
    let p = ekf.pose();
    // φ = θ + δθ/2 = 0.1.
    assert!(close(p.x, 0.1 * 0.1f64.cos(), 1e-12) && close(p.y, 0.1 * 0.1f64.sin(), 1e-12));
    let (s, c) = (-0.1 * 0.1f64.sin(), 0.1 * 0.1f64.cos());
    let (q_rho, q_theta) = (0.02f64.powi(2), 0.01f64.powi(2));
    let (cos, sin) = (0.1f64.cos(), 0.1f64.sin());
    // F = [[cos φ, s/2], [sin φ, c/2], [0, 1]].
    let f = [[cos, s / 2.0], [sin, c / 2.0], [0.0, 1.0]];
    let fqf = |i: usize, j: usize| f[i][0] * q_rho * f[j][0] + f[i][1] * q_theta * f[j][1];
    let expected = [
        [1.0 + s * s + fqf(0, 0), s * c + fqf(0, 1), s + fqf(0, 2)],
        [s * c + fqf(1, 0), 1.0 + c * c + fqf(1, 1), c + fqf(1, 2)],
        [s + fqf(2, 0), c + fqf(2, 1), 1.0 + fqf(2, 2)],
    ];
    assert_matrix(ekf.covariance(), expected, 1e-12);
}

#[test]
fn a_correction_with_tiny_sigma_lands_on_the_measurement() {
    let config = EkfConfig {
        sigma_x: 1e-6,
        sigma_y: 1e-6,
        sigma_theta: 1e-6,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(
        config,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        },
    );
    ekf.predict(0.05, 0.01);
    let measured = Pose {
        x: 1.0,
        y: -2.0,
        theta: 0.3,
    };
    assert_eq!(ekf.correct(measured), Correction::Applied);
    let p = ekf.pose();
    assert!(
        close(p.x, 1.0, 1e-9) && close(p.y, -2.0, 1e-9) && close(p.theta, 0.3, 1e-9),
        "{p:?}"
    );
    let cov = ekf.covariance();
    assert!(
        cov[0][0] < 1e-11 && cov[1][1] < 1e-11 && cov[2][2] < 1e-11,
        "{cov:?}"
    );
}

#[test]
fn a_correction_with_the_field_sigmas_weighs_heading_by_its_variance() {
    // P = I, so K = I (I + Qv)⁻¹: diagonal, 1/(1 + σ²).
    let mut ekf = Ekf::new(EkfConfig::default(), Pose::default());
    assert_eq!(
        ekf.correct(Pose {
            x: 0.5,
            y: 0.25,
            theta: 1.0
        }),
        Correction::Applied
    );
    let p = ekf.pose();
    let sigma_theta = EkfConfig::default().sigma_theta;
    assert!(close(p.x, 0.5, 1e-12) && close(p.y, 0.25, 1e-12));
    assert!(
        close(p.theta, 1.0 / (1.0 + sigma_theta * sigma_theta), 1e-12),
        "{p:?}"
    );
}

#[test]
fn the_angle_innovation_wraps_across_pi() {
    let config = EkfConfig {
        sigma_theta: 1e-6,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(
        config,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 3.1,
        },
    );
    assert_eq!(
        ekf.correct(Pose {
            x: 0.0,
            y: 0.0,
            theta: -3.1
        }),
        Correction::Applied
    );
    // The short way round is +0.083 rad, not −6.2 rad.
    assert!(close(ekf.pose().theta, -3.1, 1e-6), "{:?}", ekf.pose());
    // Halfway: P = I, σθ = 1 gives K = ½ on the wrapped innovation.
    let config = EkfConfig {
        sigma_theta: 1.0,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(
        config,
        Pose {
            x: 0.0,
            y: 0.0,
            theta: PI - 0.1,
        },
    );
    assert_eq!(
        ekf.correct(Pose {
            x: 0.0,
            y: 0.0,
            theta: -PI + 0.1
        }),
        Correction::Applied
    );
    assert!(close(ekf.pose().theta.abs(), PI, 1e-9), "{:?}", ekf.pose());
}

#[test]
fn predict_wraps_the_heading() {
    let mut ekf = Ekf::new(
        EkfConfig::default(),
        Pose {
            x: 0.0,
            y: 0.0,
            theta: 3.1,
        },
    );
    ekf.predict(0.0, 0.1);
    assert!(
        close(ekf.pose().theta, 3.2 - 2.0 * PI, 1e-12),
        "{:?}",
        ekf.pose()
    );
}

#[test]
fn a_non_finite_measurement_changes_nothing() {
    let mut ekf = Ekf::new(
        EkfConfig::default(),
        Pose {
            x: 1.0,
            y: 1.0,
            theta: 0.0,
        },
    );
    let before = (ekf.pose(), ekf.covariance());
    assert_eq!(
        ekf.correct(Pose {
            x: f64::NAN,
            y: 0.0,
            theta: 0.0
        }),
        Correction::Refused
    );
    assert_eq!((ekf.pose(), ekf.covariance()), before);
}

/// The field filter after driving straight along +x for a while with exact
/// mocap fixes: position and heading variances tiny, as on the track.
fn converged(config: EkfConfig) -> Ekf {
    let mut ekf = Ekf::new(config, Pose::default());
    for step in 1..=50 {
        ekf.predict(0.07, 0.0);
        let fix = Pose {
            x: 0.07 * f64::from(step),
            y: 0.0,
            theta: 0.0,
        };
        assert_eq!(ekf.correct(fix), Correction::Applied, "step {step}");
    }
    ekf
}

/// One short step, then a fix 5 cm to the side of it with the heading unchanged
/// (the kind of misalignment a lost report or a late reply makes).
fn sideways_fix(ekf: &mut Ekf, side_m: f64) -> Correction {
    let x = ekf.pose().x + 0.02;
    ekf.predict(0.02, 0.0);
    ekf.correct(Pose {
        x,
        y: side_m,
        theta: 0.0,
    })
}

#[test]
fn without_the_gate_a_sideways_fix_turns_the_heading_by_radians() {
    let mut ekf = converged(EkfConfig {
        heading_gate_rad: 0.0,
        ..EkfConfig::default()
    });
    assert_eq!(sideways_fix(&mut ekf, 0.05), Correction::Applied);
    // the field tuning explains 5 cm sideways by the heading of a 2 cm step
    assert!(ekf.pose().theta.abs() > 1.0, "{:?}", ekf.pose());
}

#[test]
fn the_gate_sets_the_heading_to_the_mocap_heading_when_a_fix_would_turn_it_away() {
    let config = EkfConfig::default();
    let mut ekf = converged(config);
    assert_eq!(sideways_fix(&mut ekf, 0.05), Correction::HeadingReset);
    let pose = ekf.pose();
    assert_eq!(pose.theta, 0.0);
    assert!(close(pose.y, 0.05, 1e-4), "{pose:?}");
    let p = ekf.covariance();
    assert_eq!(p[2][2], config.sigma_theta * config.sigma_theta);
    assert_eq!([p[0][2], p[1][2], p[2][0], p[2][1]], [0.0; 4]);
}

#[test]
fn a_fix_within_the_gate_is_the_plain_kalman_update() {
    let mut gated = converged(EkfConfig::default());
    let mut plain = converged(EkfConfig {
        heading_gate_rad: 0.0,
        ..EkfConfig::default()
    });
    // 2 mm sideways over a 2 cm step: about 0.1 rad, inside the 0.3 rad gate
    assert_eq!(sideways_fix(&mut gated, 0.002), Correction::Applied);
    assert_eq!(sideways_fix(&mut plain, 0.002), Correction::Applied);
    assert_eq!(gated.pose(), plain.pose());
    assert_eq!(gated.covariance(), plain.covariance());
    assert!(gated.pose().theta.abs() > 0.01, "{:?}", gated.pose());
}

#[test]
fn a_correction_weighs_each_axis_by_its_variance() {
    // P = I and every σ = 1: K = ½ I, halfway to the measurement on each axis.
    let config = EkfConfig {
        sigma_x: 1.0,
        sigma_y: 1.0,
        sigma_theta: 1.0,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(config, Pose::default());
    let measured = Pose {
        x: 0.4,
        y: -0.2,
        theta: 0.1,
    };
    assert_eq!(ekf.correct(measured), Correction::Applied);
    let p = ekf.pose();
    assert!(
        close(p.x, 0.2, 1e-12) && close(p.y, -0.1, 1e-12) && close(p.theta, 0.05, 1e-12),
        "{p:?}"
    );
    let cov = ekf.covariance();
    assert_matrix(
        cov,
        [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]],
        1e-12,
    );
}

#[test]
fn a_correction_with_correlated_covariance_matches_the_matrix_formula() {
    // predict along a heading so x, y and θ are correlated, then check the update against
    // K = P (P + R)⁻¹ solved independently
    let config = EkfConfig {
        sigma_drho: 0.1,
        sigma_dtheta: 0.2,
        sigma_x: 0.3,
        sigma_y: 0.2,
        sigma_theta: 0.4,
        initial_p: 0.5,
        heading_gate_rad: 0.0,
        ..EkfConfig::default()
    };
    let start = Pose {
        x: 0.1,
        y: 0.2,
        theta: 0.7,
    };
    let mut ekf = Ekf::new(config, start);
    ekf.predict(0.3, 0.2);
    ekf.predict(0.2, -0.1);
    let p = nalgebra::Matrix3::from_fn(|i, j| ekf.covariance()[i][j]);
    assert!(p[(0, 2)].abs() > 0.01 && p[(1, 2)].abs() > 0.01, "{p}");
    let before = ekf.pose();
    let measured = Pose {
        x: before.x + 0.05,
        y: before.y - 0.03,
        theta: before.theta + 0.02,
    };
    let r = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.09, 0.04, 0.16));
    let k = p * (p + r).try_inverse().unwrap();
    let step = k * nalgebra::Vector3::new(0.05, -0.03, 0.02);
    let expected_p = (nalgebra::Matrix3::identity() - k) * p;
    assert_eq!(ekf.correct(measured), Correction::Applied);
    let after = ekf.pose();
    assert!(
        close(after.x, before.x + step[0], 1e-12)
            && close(after.y, before.y + step[1], 1e-12)
            && close(after.theta, before.theta + step[2], 1e-12),
        "{after:?} vs step {step}"
    );
    let expected: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|j| expected_p[(i, j)]));
    assert_matrix(ekf.covariance(), expected, 1e-12);
}

#[test]
fn a_covariance_too_large_to_invert_is_refused() {
    // the determinant of P + R overflows: no update, nothing changes
    let config = EkfConfig {
        initial_p: 1e120,
        ..EkfConfig::default()
    };
    let mut ekf = Ekf::new(config, Pose::default());
    let before = (ekf.pose(), ekf.covariance());
    let outcome = ekf.correct(Pose {
        x: 1.0,
        y: 1.0,
        theta: 0.5,
    });
    assert_eq!(outcome, Correction::Refused);
    assert_eq!((ekf.pose(), ekf.covariance()), before);
}

/// A converged filter, then cycles of 0.18 m rolled (three reports) and a
/// mocap pose that agrees on the position but says the heading is 0.1 rad
/// off: a late reply's case, where the estimate's own motion since the
/// request has been moved onto the measurement, so no sideways innovation is
/// left to learn the heading from, only the mocap heading. The heading after
/// `cycles` corrections.
fn heading_after_late_fixes(config: EkfConfig, cycles: usize) -> f64 {
    let mut ekf = converged(config);
    for _ in 0..cycles {
        for _ in 0..3 {
            ekf.predict(0.06, 0.0);
        }
        let at = ekf.pose();
        let fix = Pose { theta: 0.1, ..at };
        assert_eq!(ekf.correct(fix), Correction::Applied);
    }
    ekf.pose().theta
}

#[test]
fn the_heading_drift_lets_mocap_headings_correct_the_heading() {
    let field = EkfConfig {
        heading_drift_rad_per_m: 0.0,
        ..EkfConfig::default()
    };
    // the field tuning holds the odometry heading to 10⁻⁵ rad and takes
    // nothing of the mocap heading: after ten fixes it has moved 3·10⁻⁷ rad
    assert!(heading_after_late_fixes(field, 10).abs() < 1e-6);
    // 0.1 rad/m of drift over 0.18 m (σ ≈ 0.018 rad against σθ = 0.016):
    // a sixth of it at the first fix, most of it after ten
    let first = heading_after_late_fixes(EkfConfig::default(), 1);
    let tenth = heading_after_late_fixes(EkfConfig::default(), 10);
    assert!((0.01..0.03).contains(&first), "{first}");
    assert!((0.075..0.1).contains(&tenth), "{tenth}");
}
