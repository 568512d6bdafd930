//! The extended Kalman filter of the field firmware (SPEC §6) on the state
//! (x, y, θ): predict with each odometry report's (δρ, δθ), correct with a mocap
//! pose measured directly (H = I), the angle innovation wrapped. Fixed 3×3
//! arithmetic, no allocation.

use crate::control::{wrap_angle, Pose};
use serde::{Deserialize, Serialize};

/// Noise of the filter. The default is the field firmware's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EkfConfig {
    pub sigma_drho: f64,
    pub sigma_dtheta: f64,
    pub sigma_x: f64,
    pub sigma_y: f64,
    pub sigma_theta: f64,
    /// Initial covariance, times the identity.
    pub initial_p: f64,
    /// Advance the position along the mid-step heading θ + δθ/2 (exact to
    /// second order on an arc) instead of the start heading θ as the field
    /// firmware does: at 0.7 m/s in a 0.3 m curve the field form puts each
    /// 100 ms step ~7 mm off to the side, and with the field's trust in the
    /// mocap position the filter turns that into a heading error.
    pub midpoint_heading: bool,
    /// A correction that leaves the heading farther than this (rad) from the
    /// mocap heading it was given is taken as a broken model, not a
    /// measurement: the heading is set to the mocap's and its covariance to
    /// σθ² with no cross terms. The field tuning trusts the mocap position to
    /// 10⁻⁸ m and the odometry heading to 10⁻⁵ rad, so a sideways position
    /// innovation can only be explained by the heading, with gain ≈ 1/δρ: a
    /// few centimetres of misalignment (a lost report, a late reply, a turn on
    /// the spot) become a radian. 0 turns the gate off (the field firmware has
    /// none).
    pub heading_gate_rad: f64,
    /// How far the odometry's heading may drift per metre rolled (rad/m, one
    /// σ), added to the heading's process noise in each predict as
    /// (k·|δρ|)². The field tuning's σδθ (10⁻⁵ rad a report) holds the
    /// odometry heading nearly exact, so after a few corrections the filter
    /// all but ignores the mocap heading and learns the heading only from
    /// sideways position innovations; a late reply, moved to the estimate's
    /// moment with the estimate's own motion, carries almost none of them,
    /// and the heading then drifts with the odometry (0.33 rad over 6 s,
    /// replies 0.17–0.35 s late). A 3pi+ on the canvas drifts about
    /// 0.08 rad/m (wheel scale error and slip). 0 is the field tuning.
    pub heading_drift_rad_per_m: f64,
}

impl Default for EkfConfig {
    fn default() -> EkfConfig {
        EkfConfig {
            sigma_drho: 0.018_937_577_0,
            sigma_dtheta: 0.000_010_589_1,
            sigma_x: 0.000_000_009_8,
            sigma_y: 0.000_000_002_6,
            sigma_theta: 0.016_285_3,
            initial_p: 1.0,
            midpoint_heading: true,
            heading_gate_rad: 0.3,
            heading_drift_rad_per_m: 0.1,
        }
    }
}

pub type Matrix3 = [[f64; 3]; 3];

fn mul(a: &Matrix3, b: &Matrix3) -> Matrix3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

fn transpose(a: &Matrix3) -> Matrix3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = a[j][i];
        }
    }
    out
}

fn inverse(a: &Matrix3) -> Option<Matrix3> {
    let cofactor =
        |r0: usize, r1: usize, c0: usize, c1: usize| a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0];
    let adjugate = [
        [
            cofactor(1, 2, 1, 2),
            -cofactor(0, 2, 1, 2),
            cofactor(0, 1, 1, 2),
        ],
        [
            -cofactor(1, 2, 0, 2),
            cofactor(0, 2, 0, 2),
            -cofactor(0, 1, 0, 2),
        ],
        [
            cofactor(1, 2, 0, 1),
            -cofactor(0, 2, 0, 1),
            cofactor(0, 1, 0, 1),
        ],
    ];
    let det = a[0][0] * adjugate[0][0] + a[0][1] * adjugate[1][0] + a[0][2] * adjugate[2][0];
    if !det.is_finite() || det.abs() < f64::MIN_POSITIVE {
        return None;
    }
    Some(adjugate.map(|row| row.map(|v| v / det)))
}

fn is_finite(m: &Matrix3) -> bool {
    m.iter().flatten().all(|v| v.is_finite())
}

/// The filter: estimate and covariance.
#[derive(Debug, Clone)]
pub struct Ekf {
    config: EkfConfig,
    state: Pose,
    covariance: Matrix3,
}

impl Ekf {
    pub fn new(config: EkfConfig, initial: Pose) -> Ekf {
        let p = config.initial_p;
        Ekf {
            config,
            state: initial,
            covariance: [[p, 0.0, 0.0], [0.0, p, 0.0], [0.0, 0.0, p]],
        }
    }

    pub fn pose(&self) -> Pose {
        self.state
    }

    pub fn covariance(&self) -> Matrix3 {
        self.covariance
    }

    /// x += δρ cos φ, y += δρ sin φ, θ += δθ with φ the heading the step is
    /// taken along (θ, or θ + δθ/2 with `midpoint_heading`); P = A P Aᵀ + F Qw Fᵀ
    /// with A = ∂F/∂ξ = [[1, 0, −δρ sin φ], [0, 1, δρ cos φ], [0, 0, 1]] and
    /// F = ∂F/∂w = [[cos φ, −c δρ sin φ], [sin φ, c δρ cos φ], [0, 1]], c = ∂φ/∂δθ
    /// (0 or ½).
    pub fn predict(&mut self, drho: f64, dtheta: f64) {
        let c = if self.config.midpoint_heading {
            0.5
        } else {
            0.0
        };
        let (sin, cos) = (self.state.theta + c * dtheta).sin_cos();
        let a = [
            [1.0, 0.0, -drho * sin],
            [0.0, 1.0, drho * cos],
            [0.0, 0.0, 1.0],
        ];
        let f = [[cos, -c * drho * sin], [sin, c * drho * cos], [0.0, 1.0]];
        let q = [
            self.config.sigma_drho * self.config.sigma_drho,
            self.config.sigma_dtheta * self.config.sigma_dtheta,
        ];
        // F Qw Fᵀ with Qw diagonal.
        let mut noise = [[0.0; 3]; 3];
        for (i, row) in noise.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = f[i][0] * q[0] * f[j][0] + f[i][1] * q[1] * f[j][1];
            }
        }
        noise[2][2] += (self.config.heading_drift_rad_per_m * drho).powi(2);
        let propagated = mul(&mul(&a, &self.covariance), &transpose(&a));
        let mut covariance = propagated;
        for (row, noise_row) in covariance.iter_mut().zip(noise) {
            for (cell, q) in row.iter_mut().zip(noise_row) {
                *cell += q;
            }
        }
        self.state = Pose {
            x: self.state.x + drho * cos,
            y: self.state.y + drho * sin,
            theta: wrap_angle(self.state.theta + dtheta),
        };
        self.covariance = covariance;
    }

    /// Corrects with a measured pose: K = P (P + Qv)⁻¹, ξ += K (z − ξ) with the
    /// angle difference wrapped, P = (I − K) P; then the heading gate (see
    /// [`EkfConfig::heading_gate_rad`]). Changes nothing when the numbers would
    /// not stay finite.
    pub fn correct(&mut self, measured: Pose) -> Correction {
        let c = &self.config;
        let mut innovation_cov = self.covariance;
        innovation_cov[0][0] += c.sigma_x * c.sigma_x;
        innovation_cov[1][1] += c.sigma_y * c.sigma_y;
        innovation_cov[2][2] += c.sigma_theta * c.sigma_theta;
        let Some(inverse) = inverse(&innovation_cov) else {
            return Correction::Refused;
        };
        let gain = mul(&self.covariance, &inverse);
        let innovation = [
            measured.x - self.state.x,
            measured.y - self.state.y,
            wrap_angle(measured.theta - self.state.theta),
        ];
        let step: [f64; 3] = gain.map(|row| row.iter().zip(innovation).map(|(k, e)| k * e).sum());
        let mut i_minus_k = gain.map(|row| row.map(|v| -v));
        for (i, row) in i_minus_k.iter_mut().enumerate() {
            row[i] += 1.0;
        }
        // Joseph form, (I − K) P (I − K)ᵀ + K Qv Kᵀ: equal to (I − K) P in exact
        // arithmetic, but stays symmetric and positive with the field's 10⁻¹⁶
        // position variances next to 10⁻⁴ heading variances.
        let kept = mul(&mul(&i_minus_k, &self.covariance), &transpose(&i_minus_k));
        let measurement_noise = [
            [c.sigma_x * c.sigma_x, 0.0, 0.0],
            [0.0, c.sigma_y * c.sigma_y, 0.0],
            [0.0, 0.0, c.sigma_theta * c.sigma_theta],
        ];
        let added = mul(&mul(&gain, &measurement_noise), &transpose(&gain));
        let mut covariance = kept;
        for (row, added_row) in covariance.iter_mut().zip(added) {
            for (cell, a) in row.iter_mut().zip(added_row) {
                *cell += a;
            }
        }
        let mut state = Pose {
            x: self.state.x + step[0],
            y: self.state.y + step[1],
            theta: wrap_angle(self.state.theta + step[2]),
        };
        if !(is_finite(&covariance)
            && state.x.is_finite()
            && state.y.is_finite()
            && state.theta.is_finite())
        {
            return Correction::Refused;
        }
        let gate = c.heading_gate_rad;
        let outcome = if gate > 0.0 && wrap_angle(state.theta - measured.theta).abs() > gate {
            state.theta = wrap_angle(measured.theta);
            for row in covariance.iter_mut() {
                row[2] = 0.0;
            }
            covariance[2] = [0.0, 0.0, c.sigma_theta * c.sigma_theta];
            Correction::HeadingReset
        } else {
            Correction::Applied
        };
        self.state = state;
        self.covariance = covariance;
        outcome
    }
}

/// What a correction did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Correction {
    /// The Kalman update.
    Applied,
    /// The Kalman update, then the heading set to the mocap's (the gate).
    HeadingReset,
    /// Nothing: the numbers would not have stayed finite.
    Refused,
}
