//! The safety stop near a stale pose (`stale_pose_stop_m`): the firmware
//! counts the distance it has driven on odometry alone since the last mocap
//! correction; past half the limit it slows down in proportion, at the limit
//! it stops and then retraces its steps — the wheel commands it sent (the
//! last [`RETRACE_CAPACITY`]), newest first, negated — back along its path to
//! where the mocap saw it, until a pose corrects it again. It retraces only after standing
//! [`RETRACE_AFTER_TICKS`] command ticks (1 s) without a pose: a stall or a
//! few dropped replies pass while it waits, and it loses no ground. A correction counts once it is
//! confirmed: the first reply after a marker is lost (`untracked = freeze`)
//! is its last pose, new to the firmware, and only the next, identical reply
//! shows it was frozen; then that correction is undone for the guard (the
//! distance before it counts again).
//!
//! Why distance: the odometry's heading drifts with the distance rolled (the
//! rig's default robot, ±0.3 % wheel scale error and canvas slip, drifts
//! about 0.08 rad per metre), and a heading error θ becomes θ·d of sideways
//! error after d metres; standing still, a stale pose costs nothing. So the
//! limit shrinks when the heading is in doubt: the heading doubt is the
//! largest recent heading innovation (a correction's mocap heading against
//! the predicted one, decaying by [`DOUBT_DECAY`] per correction), and the
//! heading error grows on with the distance rolled at the EKF's odometry
//! heading drift k (`ekf.heading_drift_rad_per_m`), so after d metres the
//! sideways error is up to doubt·d + k·d²/2: the robot stops where that
//! reaches [`SIDEWAYS_BUDGET_M`] — about 0.1 m of sideways error whatever the
//! doubt (measured: route 3, a 2.2 s stall begun in an S-bend with the
//! heading 0.1 rad off and the wheels slipping, 0.3 rad after 0.7 m; stopped
//! at 1.0 m the robot was at the edge, at the 0.85 m this gives it was not). Why
//! retrace: a robot that stops in a camera dead band never sees a pose again,
//! and the wheels undo their own motion far better than odometry can guide a
//! new one. 0 turns it off (the published firmware drives on odometry for as
//! long as the mocap is silent).

use crate::control::{Twist, WheelSpeeds};

/// The sideways error a doubtful heading may cost before the robot stops (m).
pub const SIDEWAYS_BUDGET_M: f64 = 0.1;
/// How much of the heading doubt is left after each further correction.
pub const DOUBT_DECAY: f64 = 0.7;

/// Command ticks the robot stands stopped before it retraces (1 s at 100 ms).
pub const RETRACE_AFTER_TICKS: u32 = 10;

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
    /// How fast the odometry's heading error grows with distance (rad/m).
    drift_rad_per_m: f64,
    dead_reckoned_m: f64,
    sent: [WheelSpeeds; RETRACE_CAPACITY],
    /// Next slot to write, and how many of the ring are filled.
    next: usize,
    len: usize,
    /// The latest correction, not yet confirmed by a different pose: the
    /// distance on odometry alone before it.
    unconfirmed: Option<f64>,
    /// The largest recent heading innovation, decaying (rad).
    heading_doubt_rad: f64,
    /// Command ticks stood stopped since the stop.
    stopped_ticks: u32,
}

impl StalePoseGuard {
    pub fn new(stop_m: f64, drift_rad_per_m: f64) -> StalePoseGuard {
        StalePoseGuard {
            stop_m,
            drift_rad_per_m,
            dead_reckoned_m: 0.0,
            sent: [WheelSpeeds::default(); RETRACE_CAPACITY],
            next: 0,
            len: 0,
            unconfirmed: None,
            heading_doubt_rad: 0.0,
            stopped_ticks: 0,
        }
    }

    /// How far the robot may drive on odometry alone before it stops: the
    /// configured limit, or less when the heading is in doubt — the distance d
    /// at which doubt·d + drift·d²/2 reaches [`SIDEWAYS_BUDGET_M`].
    pub fn stop_distance_m(&self) -> f64 {
        let doubt = self.heading_doubt_rad.max(f64::MIN_POSITIVE);
        let k = self.drift_rad_per_m;
        let sideways_limit = if k > 0.0 {
            // the positive root, written so it stays exact as k → 0
            2.0 * SIDEWAYS_BUDGET_M / (doubt + (doubt * doubt + 2.0 * k * SIDEWAYS_BUDGET_M).sqrt())
        } else {
            SIDEWAYS_BUDGET_M / doubt
        };
        self.stop_m.min(sideways_limit)
    }

    /// Distance driven on odometry alone since the last correction (m).
    pub fn dead_reckoned_m(&self) -> f64 {
        self.dead_reckoned_m
    }

    /// An odometry report's motion, predicted without a pose.
    pub fn drove(&mut self, drho: f64) {
        self.dead_reckoned_m += drho.abs();
    }

    /// A mocap pose corrected the estimate (and confirmed the previous
    /// correction); `heading_innovation_rad` is how far its heading was from
    /// the predicted one. What was sent before stays to be retraced: a robot
    /// that stops where the mocap cannot see it backs up as far as it must.
    pub fn corrected(&mut self, heading_innovation_rad: f64) {
        self.heading_doubt_rad = heading_innovation_rad
            .abs()
            .max(self.heading_doubt_rad * DOUBT_DECAY);
        self.unconfirmed = Some(self.dead_reckoned_m);
        self.dead_reckoned_m = 0.0;
        self.stopped_ticks = 0;
    }

    /// A reply repeated the previous pose: the correction that pose made, if
    /// not yet confirmed, was a frozen marker's last pose, and is undone.
    pub fn frozen(&mut self) {
        if let Some(before) = self.unconfirmed.take() {
            self.dead_reckoned_m += before;
        }
    }

    /// The share of the controller's command to keep now.
    pub fn speed_scale(&self) -> f64 {
        if self.stop_m <= 0.0 {
            return 1.0;
        }
        speed_scale(self.dead_reckoned_m, self.stop_distance_m())
    }

    /// Whether the robot has stopped and retraces its steps.
    pub fn retracing(&self) -> bool {
        self.stop_m > 0.0 && self.dead_reckoned_m >= self.stop_distance_m()
    }

    /// The command to send at a command tick, given the controller's: while
    /// driving, the controller's (remembered, to retrace); once stopped, none
    /// for [`RETRACE_AFTER_TICKS`] ticks, then the newest remembered one
    /// negated (or none when all are undone).
    pub fn command(&mut self, controller: WheelSpeeds) -> WheelSpeeds {
        if self.stop_m <= 0.0 {
            return controller;
        }
        if self.retracing() && self.stopped_ticks < RETRACE_AFTER_TICKS {
            self.stopped_ticks += 1;
            return WheelSpeeds::default();
        }
        if !self.retracing() {
            self.stopped_ticks = 0;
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

    #[test]
    fn slowing_keeps_the_curvature() {
        let slowed = scaled(Twist { v: 0.4, omega: 2.0 }, 0.25);
        assert!((slowed.v - 0.1).abs() < 1e-12 && (slowed.omega - 0.5).abs() < 1e-12);
        assert_eq!(slowed.omega / slowed.v, 2.0 / 0.4, "the same path");
    }

    fn w(left_rpm: f64, right_rpm: f64) -> WheelSpeeds {
        WheelSpeeds {
            left_rpm,
            right_rpm,
        }
    }

    /// The ticks a stopped robot stands before it retraces: no command.
    fn wait(guard: &mut StalePoseGuard) {
        for _ in 0..RETRACE_AFTER_TICKS {
            assert_eq!(guard.command(w(30.0, 30.0)), w(0.0, 0.0));
        }
    }

    #[test]
    fn once_stopped_the_commands_are_undone_newest_first() {
        let mut guard = StalePoseGuard::new(0.2, 0.0);
        assert_eq!(guard.command(w(100.0, 120.0)), w(100.0, 120.0));
        guard.drove(0.05);
        assert_eq!(guard.command(w(110.0, 90.0)), w(110.0, 90.0));
        guard.drove(0.16);
        assert!(guard.retracing());
        wait(&mut guard);
        assert_eq!(guard.command(w(0.0, 0.0)), w(-110.0, -90.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(-100.0, -120.0));
        assert_eq!(guard.command(w(5.0, 5.0)), w(0.0, 0.0), "all undone");
        guard.corrected(0.0);
        assert!(!guard.retracing() && guard.dead_reckoned_m() == 0.0);
        assert_eq!(guard.command(w(7.0, 8.0)), w(7.0, 8.0));
    }

    #[test]
    fn a_frozen_pose_undoes_the_correction_it_made() {
        let mut guard = StalePoseGuard::new(0.3, 0.0);
        guard.corrected(0.0);
        guard.command(w(100.0, 100.0));
        guard.drove(0.2);
        // the marker is lost: its last pose corrects once, then repeats
        guard.corrected(0.0);
        guard.command(w(90.0, 90.0));
        guard.drove(0.05);
        guard.frozen();
        assert!((guard.dead_reckoned_m() - 0.25).abs() < 1e-12);
        guard.drove(0.05);
        assert!(guard.retracing());
        wait(&mut guard);
        assert_eq!(guard.command(w(0.0, 0.0)), w(-90.0, -90.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(-100.0, -100.0), "past it");
        assert_eq!(guard.command(w(0.0, 0.0)), w(0.0, 0.0));
    }

    #[test]
    fn the_retrace_goes_back_past_corrections() {
        let mut guard = StalePoseGuard::new(0.2, 0.0);
        guard.command(w(100.0, 100.0));
        guard.corrected(0.0);
        guard.command(w(50.0, 60.0));
        guard.corrected(0.0);
        guard.drove(-0.25);
        assert!(guard.retracing(), "backwards counts too");
        wait(&mut guard);
        assert_eq!(guard.command(w(0.0, 0.0)), w(-50.0, -60.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(-100.0, -100.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(0.0, 0.0));
        // a pose: the undone commands are gone, driving on is remembered anew
        guard.corrected(0.0);
        guard.command(w(10.0, 10.0));
        guard.drove(0.2);
        wait(&mut guard);
        assert_eq!(guard.command(w(0.0, 0.0)), w(-10.0, -10.0));
        assert_eq!(guard.command(w(0.0, 0.0)), w(0.0, 0.0));
    }

    #[test]
    fn the_ring_keeps_the_newest_commands() {
        let mut guard = StalePoseGuard::new(0.1, 0.0);
        for i in 0..(RETRACE_CAPACITY + 5) {
            guard.command(w(i as f64, 0.0));
        }
        guard.drove(0.1);
        wait(&mut guard);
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
    fn a_doubtful_heading_stops_the_robot_sooner() {
        let mut guard = StalePoseGuard::new(1.0, 0.0);
        guard.corrected(0.05);
        assert_eq!(guard.stop_distance_m(), 1.0);
        guard.corrected(0.4);
        assert!((guard.stop_distance_m() - 0.25).abs() < 1e-12);
        guard.drove(0.25);
        assert!(guard.retracing());
        // later corrections that agree let the doubt fade
        guard.corrected(0.0);
        assert!((guard.stop_distance_m() - 0.1 / 0.28).abs() < 1e-9);
        for _ in 0..5 {
            guard.corrected(0.01);
        }
        assert_eq!(guard.stop_distance_m(), 1.0);
    }

    #[test]
    fn the_heading_drift_shortens_the_stop_to_the_same_sideways_error() {
        let budget = |guard: &StalePoseGuard, doubt: f64| {
            let d = guard.stop_distance_m();
            doubt * d + 0.1 * d * d / 2.0
        };
        let mut guard = StalePoseGuard::new(1.0, 0.1);
        // no doubt: the drift alone reaches 0.1 m after 1.41 m, beyond the limit
        guard.corrected(0.0);
        assert_eq!(guard.stop_distance_m(), 1.0);
        // the route-3 stall: 0.076 rad of doubt stops it after 0.845 m, not 1.0
        guard.corrected(0.076);
        assert!(
            (guard.stop_distance_m() - 0.8449).abs() < 1e-3,
            "{}",
            guard.stop_distance_m()
        );
        assert!((budget(&guard, 0.076) - SIDEWAYS_BUDGET_M).abs() < 1e-12);
        // more doubt, shorter than the doubt alone gives (0.1 / 0.4 = 0.25 m)
        guard.corrected(0.4);
        assert!(guard.stop_distance_m() < 0.25);
        assert!((budget(&guard, 0.4) - SIDEWAYS_BUDGET_M).abs() < 1e-12);
        guard.drove(0.24);
        assert!(!guard.retracing(), "0.24 m of 0.2426");
        guard.drove(0.003);
        assert!(guard.retracing());
    }

    #[test]
    fn off_it_never_interferes() {
        let mut guard = StalePoseGuard::new(0.0, 0.1);
        guard.drove(100.0);
        assert!(!guard.retracing());
        assert_eq!(guard.speed_scale(), 1.0);
        assert_eq!(guard.command(w(1.0, 2.0)), w(1.0, 2.0));
    }
}
