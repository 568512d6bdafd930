//! The 32U4's dead reckoning (from its own encoder counts only, with the geometry it assumes),
//! which makes the odometry report it sends (robot-wire's [`OdometryReport`], SPEC §4's line).

use std::f64::consts::TAU;

use robot_wire::{wrap_angle, OdometryReport};

use crate::motion::arc;

/// Dead reckoning on the 32U4.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    metres_per_count: f64,
    half_separation: f64,
    counts: [i64; 2],
    x: f64,
    y: f64,
    theta: f64,
    drho: f64,
    dtheta: f64,
}

impl DeadReckoning {
    /// `wheel_radius` and `half_separation` are what the 32U4 assumes, not the truth.
    pub fn new(counts_per_wheel_rev: f64, wheel_radius: f64, half_separation: f64) -> Self {
        DeadReckoning {
            metres_per_count: TAU * wheel_radius / counts_per_wheel_rev,
            half_separation,
            counts: [0; 2],
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            drho: 0.0,
            dtheta: 0.0,
        }
    }

    /// The same, with the dead-reckoned pose starting at (`x`, `y`) m, `theta` rad instead of
    /// 0, 0, 0 (the counts still start at 0).
    pub fn starting_at(mut self, x: f64, y: f64, theta: f64) -> Self {
        self.x = x;
        self.y = y;
        self.theta = theta;
        self
    }

    /// Takes new encoder counts [left, right] and integrates the step between them as an arc.
    pub fn update(&mut self, counts: [i64; 2]) {
        if counts == self.counts {
            return;
        }
        let left = (counts[0] - self.counts[0]) as f64 * self.metres_per_count;
        let right = (counts[1] - self.counts[1]) as f64 * self.metres_per_count;
        self.counts = counts;
        let (dx, dy, dtheta) = arc(self.theta, left, right, self.half_separation);
        self.x += dx;
        self.y += dy;
        self.theta += dtheta;
        self.drho += (left + right) / 2.0;
        self.dtheta += dtheta;
    }

    /// The report due now; starts the next drho/dtheta interval.
    pub fn take_report(&mut self) -> OdometryReport {
        let report = OdometryReport {
            x_mm: self.x * 1000.0,
            y_mm: self.y * 1000.0,
            theta: wrap_angle(self.theta),
            drho: self.drho,
            dtheta: self.dtheta,
        };
        self.drho = 0.0;
        self.dtheta = 0.0;
        report
    }
}
