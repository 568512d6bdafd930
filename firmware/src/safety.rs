//! The safety stop near a stale pose (`stale_pose_stop_m`): the firmware
//! counts the distance it has driven on odometry alone since the last mocap
//! correction; past half the limit it slows down in proportion, at the limit
//! it stops and then retraces its steps — the wheel commands it sent since the
//! last correction, newest first, negated — back toward where the mocap last
//! saw it, until a pose corrects it again.
//!
//! Why distance: the odometry's heading drifts with the distance rolled (the
//! rig's default robot, ±0.3 % wheel scale error and canvas slip, drifts
//! about 0.08 rad per metre), and a heading error θ becomes θ·d of sideways
//! error after d metres; standing still, a stale pose costs nothing. Why
//! retrace: a robot that stops in a camera dead band never sees a pose again,
//! and the wheels undo their own motion far better than odometry can guide a
//! new one. 0 turns it off (the published firmware drives on odometry for as
//! long as the mocap is silent).

use crate::control::{Twist, WheelSpeeds};

/// Wheel commands remembered for retracing (6.4 s at the 100 ms command period).
pub const RETRACE_CAPACITY: usize = 64;

/// The share of the controller's command kept after `dead_reckoned_m` driven on
/// odometry alone: all of it up to half of `stop_m`, then less in proportion,
/// none from `stop_m` on (0 turns the stop off).
pub fn speed_scale(dead_reckoned_m: f64, stop_m: f64) -> f64 {
    if stop_m <= 0.0 {
        return 1.0;
    }
    let slow_from = stop_m / 2.0;
    (1.0 - (dead_reckoned_m - slow_from) / (stop_m - slow_from)).clamp(0.0, 1.0)
}

/// Both speeds scaled alike, so the robot keeps its path's curvature as it slows.
pub fn scaled(twist: Twist, scale: f64) -> Twist {
    Twist {
        v: twist.v * scale,
        omega: twist.omega * scale,
    }
}

/// The guard's state: distance on odometry alone and the commands to retrace.
#[derive(Debug, Clone)]
pub struct StalePoseGuard {
    stop_m: f64,
    dead_reckoned_m: f64,
    sent: [WheelSpeeds; RETRACE_CAPACITY],
    /// Next slot to write, and how many of the ring are filled.
    next: usize,
    len: usize,
}

impl StalePoseGuard {
    pub fn new(stop_m: f64) -> StalePoseGuard {
        StalePoseGuard {
            stop_m,
            dead_reckoned_m: 0.0,
            sent: [WheelSpeeds::default(); RETRACE_CAPACITY],
            next: 0,
            len: 0,
        }
    }

    /// Distance driven on odometry alone since the last correction (m).
    pub fn dead_reckoned_m(&self) -> f64 {
        self.dead_reckoned_m
    }

    /// An odometry report's motion, predicted without a pose.
    pub fn drove(&mut self, drho: f64) {
        self.dead_reckoned_m += drho.abs();
    }

    /// A mocap pose corrected the estimate: nothing to retrace to any more.
    pub fn corrected(&mut self) {
        self.dead_reckoned_m = 0.0;
        self.len = 0;
    }

    /// The share of the controller's command to keep now.
    pub fn speed_scale(&self) -> f64 {
        speed_scale(self.dead_reckoned_m, self.stop_m)
    }

    /// Whether the robot has stopped and retraces its steps.
    pub fn retracing(&self) -> bool {
        self.stop_m > 0.0 && self.dead_reckoned_m >= self.stop_m
    }

    /// The command to send at a command tick, given the controller's: while
    /// driving, the controller's (remembered, to retrace); once stopped, the
    /// newest remembered one negated (or none when all are undone).
    pub fn command(&mut self, controller: WheelSpeeds) -> WheelSpeeds {
        if self.stop_m <= 0.0 {
            return controller;
        }
        if !self.retracing() {
            self.sent[self.next] = controller;
            self.next = (self.next + 1) % RETRACE_CAPACITY;
            self.len = (self.len + 1).min(RETRACE_CAPACITY);
            return controller;
        }
        if self.len == 0 {
            return WheelSpeeds::default();
        }
        self.next = (self.next + RETRACE_CAPACITY - 1) % RETRACE_CAPACITY;
        self.len -= 1;
        let undo = self.sent[self.next];
        WheelSpeeds {
            left_rpm: -undo.left_rpm,
            right_rpm: -undo.right_rpm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_falls_from_half_the_limit_to_none_at_it() {
        assert_eq!(speed_scale(0.0, 1.0), 1.0);
        assert_eq!(speed_scale(0.5, 1.0), 1.0);
        assert!((speed_scale(0.75, 1.0) - 0.5).abs() < 1e-12);
        assert_eq!(speed_scale(1.0, 1.0), 0.0);
        assert_eq!(speed_scale(3.0, 1.0), 0.0);
        assert_eq!(speed_scale(3.0, 0.0), 1.0, "0 turns it off");
    }

    fn w(left_rpm: f64, right_rpm: f64) -> WheelSpeeds {
        WheelSpeeds {
            left_rpm,
            right_rpm,
        }
    }

    #[test]
    fn once_stopped_the_commands_are_undone_newest_first() {
        let mut guard = StalePoseGuard::new(0.2);
        assert_eq!(guard.command(w(100.0, 120.0)), w(100.0, 120.0));
        guard.drove(0.05);
        assert_eq!(guard.command(w(110.0, 90.0)), w(110.0, 90.0));
        guard.drove(0.16);
        assert!(guard.retracing());
        assert_eq!(guard.command(w(0.0, 0.0)), w(-110.0, -90.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(-100.0, -120.0));
        assert_eq!(guard.command(w(5.0, 5.0)), w(0.0, 0.0), "all undone");
        guard.corrected();
        assert!(!guard.retracing() && guard.dead_reckoned_m() == 0.0);
        assert_eq!(guard.command(w(7.0, 8.0)), w(7.0, 8.0));
    }

    #[test]
    fn a_correction_forgets_what_came_before() {
        let mut guard = StalePoseGuard::new(0.2);
        guard.command(w(100.0, 100.0));
        guard.corrected();
        guard.command(w(50.0, 60.0));
        guard.drove(-0.25);
        assert!(guard.retracing(), "backwards counts too");
        assert_eq!(guard.command(w(0.0, 0.0)), w(-50.0, -60.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(0.0, 0.0));
    }

    #[test]
    fn the_ring_keeps_the_newest_commands() {
        let mut guard = StalePoseGuard::new(0.1);
        for i in 0..(RETRACE_CAPACITY + 5) {
            guard.command(w(i as f64, 0.0));
        }
        guard.drove(0.1);
        let undone: Vec<f64> = (0..RETRACE_CAPACITY + 2)
            .map(|_| -guard.command(w(0.0, 0.0)).left_rpm)
            .collect();
        let newest = (RETRACE_CAPACITY + 4) as f64;
        assert_eq!(undone[0], newest);
        assert_eq!(
            undone[RETRACE_CAPACITY - 1],
            newest - (RETRACE_CAPACITY - 1) as f64
        );
        assert_eq!(undone[RETRACE_CAPACITY], 0.0);
    }

    #[test]
    fn off_it_never_interferes() {
        let mut guard = StalePoseGuard::new(0.0);
        guard.drove(100.0);
        assert!(!guard.retracing());
        assert_eq!(guard.speed_scale(), 1.0);
        assert_eq!(guard.command(w(1.0, 2.0)), w(1.0, 2.0));
    }
}
