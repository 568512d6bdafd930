//! The physics under the 32U4: wheel-speed setpoints, the closed-loop speed response (a
//! first-order lag saturating at the motors' top speed), wheels rolling on the canvas with
//! per-wheel scale error and slip noise, the true pose, and the quadrature encoders.
//!
//! Time advances on a fixed grid of `physics_step_us` sub-steps from t = 0, so the result
//! does not depend on how often the caller advances it. Within a sub-step each wheel's speed
//! is the exact mean of the exponential response over that step (wheel angles are therefore
//! exact), and the pose change is an exact arc.

use std::f64::consts::TAU;
use std::time::Duration;

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::config::Fake3piConfig;
use crate::motion::TruePose;

/// Wheel radius behind Pololu's top-speed figures (32 mm wheels).
const NOMINAL_WHEEL_RADIUS_M: f64 = 0.016;

/// Rpm to rad/s.
const RPM: f64 = TAU / 60.0;

/// Motors, wheels and encoders.
#[derive(Debug, Clone)]
pub struct Drive {
    step: Duration,
    steps: u64,
    /// Fraction of the speed error left after one step, e^(−dt/τ).
    decay: f64,
    /// Mean over one step of the remaining speed error, as a fraction of its initial value.
    mean_error: f64,
    clamp_rpm: f64,
    top_rad_s: f64,
    wheel_radius: f64,
    half_separation: f64,
    scale: [f64; 2],
    slip_sigma: f64,
    counts_per_rad: f64,
    /// Wheel speed setpoints, rad/s, after clamp and saturation.
    setpoint: [f64; 2],
    /// Wheel speeds, rad/s.
    speed: [f64; 2],
    /// Wheel rotation since power-on, rad.
    angle: [f64; 2],
    pose: TruePose,
    rng: ChaCha8Rng,
}

impl Drive {
    /// A robot at rest at `start`; slip noise drawn from `rng`.
    pub fn new(config: &Fake3piConfig, start: TruePose, rng: ChaCha8Rng) -> Drive {
        let step = Duration::from_micros(config.physics_step_us.max(1));
        let dt = step.as_secs_f64();
        let tau = config.time_constant_ms.max(0.0) / 1000.0;
        let (decay, mean_error) = if tau > 0.0 {
            let decay = (-dt / tau).exp();
            (decay, tau / dt * (1.0 - decay))
        } else {
            (0.0, 0.0)
        };
        Drive {
            step,
            steps: 0,
            decay,
            mean_error,
            clamp_rpm: config.clamp_rpm,
            top_rad_s: config.edition.top_speed_mps() / NOMINAL_WHEEL_RADIUS_M,
            wheel_radius: config.wheel_radius_m,
            half_separation: config.half_separation_m,
            scale: config.wheel_scale_error.map(|e| 1.0 + e),
            slip_sigma: config.slip_sigma,
            counts_per_rad: config.edition.counts_per_wheel_rev() / TAU,
            setpoint: [0.0; 2],
            speed: [0.0; 2],
            angle: [0.0; 2],
            pose: start,
            rng,
        }
    }

    /// New setpoints in rpm, clamped to ±`clamp_rpm` and to the motors' top speed.
    pub fn set_rpm(&mut self, left_rpm: f64, right_rpm: f64) {
        let limit = |rpm: f64| {
            (rpm.clamp(-self.clamp_rpm, self.clamp_rpm) * RPM)
                .clamp(-self.top_rad_s, self.top_rad_s)
        };
        self.setpoint = [limit(left_rpm), limit(right_rpm)];
    }

    /// Setpoints in rpm after clamp and saturation.
    pub fn setpoint_rpm(&self) -> [f64; 2] {
        self.setpoint.map(|w| w / RPM)
    }

    /// Wheel speeds now, rpm.
    pub fn speed_rpm(&self) -> [f64; 2] {
        self.speed.map(|w| w / RPM)
    }

    /// Time the physics has reached (a multiple of the sub-step).
    pub fn time(&self) -> Duration {
        Duration::from_nanos(self.steps * self.step.as_nanos() as u64)
    }

    /// True pose at [`Drive::time`].
    pub fn pose(&self) -> TruePose {
        self.pose
    }

    /// Moves the body by (dx, dy) without turning the wheels: another body pushed it, or it
    /// pushed against one (the wheels slip).
    pub fn displace(&mut self, dx: f64, dy: f64) {
        self.pose.x += dx;
        self.pose.y += dy;
    }

    /// Encoder counts since power-on [left, right].
    pub fn encoder_counts(&self) -> [i64; 2] {
        self.angle.map(|a| (a * self.counts_per_rad).floor() as i64)
    }

    /// Runs whole sub-steps up to `t`, calling `on_step` with the encoder counts after each.
    pub fn advance_to(&mut self, t: Duration, mut on_step: impl FnMut([i64; 2])) {
        let target_steps = (t.as_nanos() / self.step.as_nanos()) as u64;
        let dt = self.step.as_secs_f64();
        while self.steps < target_steps {
            self.steps += 1;
            let at_rest = self.speed == [0.0; 2] && self.setpoint == [0.0; 2];
            if at_rest {
                continue;
            }
            let ground = [self.roll(0, dt), self.roll(1, dt)];
            self.pose = self.pose.rolled(ground[0], ground[1], self.half_separation);
            on_step(self.encoder_counts());
        }
    }

    /// One sub-step of one wheel: updates its speed and angle, returns the ground distance.
    fn roll(&mut self, wheel: usize, dt: f64) -> f64 {
        let error = self.speed[wheel] - self.setpoint[wheel];
        let mean = self.setpoint[wheel] + error * self.mean_error;
        self.speed[wheel] = self.setpoint[wheel] + error * self.decay;
        if (self.speed[wheel] - self.setpoint[wheel]).abs() < 1e-9 {
            self.speed[wheel] = self.setpoint[wheel];
        }
        let turned = mean * dt;
        self.angle[wheel] += turned;
        let rolled = turned * self.wheel_radius * self.scale[wheel];
        let slip = if self.slip_sigma > 0.0 {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            self.slip_sigma * rolled.abs().sqrt() * n
        } else {
            0.0
        };
        rolled + slip
    }
}
