//! The robot's true pose on the real clock. fake-3pi's core is shared: its adapter's
//! thread and the run loop advance it, and fake-robotat's server asks for the pose at
//! each mocap frame's time, which lies a little in the past (up to a frame period).
//! [`LivePoses`] keeps the poses the core went through — the run loop records one every
//! tick — in the same bounded, interpolating [`PoseHistory`] the virtual clock uses, so
//! a frame is the pose at its time on both clocks.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use fake_3pi::adapters::SharedFake3pi;
use fake_3pi::TruePose;
use fake_robotat::{PlanarPose, PoseSource};

use crate::model::world::PoseHistory;

/// The shared core and the poses it went through.
pub struct LivePoses {
    core: SharedFake3pi,
    history: PoseHistory,
}

/// [`LivePoses`] as the run loop and the Robotat server share it. Lock order: the
/// server holds its own lock, then this one, then the core's; never the core's first.
pub type SharedPoses = Arc<Mutex<LivePoses>>;

impl LivePoses {
    pub fn new(core: SharedFake3pi, agent: u32, start: TruePose) -> LivePoses {
        LivePoses {
            core,
            history: PoseHistory::new(agent, Duration::ZERO, start),
        }
    }

    /// Advances the robot to `now` (a core already past it stays where it is) and records
    /// its pose at the core's time; `None` if the core's lock is poisoned.
    pub fn advance(&mut self, now: Duration) -> Option<TruePose> {
        let (at, pose) = {
            let mut core = self.core.lock().ok()?;
            core.advance(now);
            (core.now(), core.true_pose())
        };
        self.history.record(at, pose);
        Some(pose)
    }
}

impl PoseSource for LivePoses {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        self.advance(t)?;
        self.history.pose(id, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fake_3pi::{Fake3pi, Fake3piConfig};

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    const START: TruePose = TruePose {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// Drives `robot` straight ahead: a wheel command every 100 ms up to `until`.
    fn drive(robot: &mut Fake3pi, at: Duration) {
        if at.as_millis() % 100 == 0 {
            let command = robot_wire::WheelCommand {
                left_rpm: 120.0,
                right_rpm: 120.0,
            }
            .encode();
            robot.receive(at, &command);
        }
    }

    #[test]
    fn a_frame_in_the_past_is_the_pose_at_its_time() {
        let core: SharedFake3pi =
            Arc::new(Mutex::new(Fake3pi::new(Fake3piConfig::default(), START, 1)));
        let mut live = LivePoses::new(core.clone(), 7, START);
        // the run loop's ticks, every 5 ms up to 1 s
        for k in 0..=200 {
            drive(&mut core.lock().unwrap(), ms(5 * k));
            live.advance(ms(5 * k));
        }
        // the same robot driven only up to the frame's time, 502 ms
        let mut reference = Fake3pi::new(Fake3piConfig::default(), START, 1);
        for k in 0..=100 {
            drive(&mut reference, ms(5 * k));
        }
        let then = reference.true_pose_at(ms(502));
        let frame = live.pose(7, ms(502)).unwrap();
        let now = core.lock().unwrap().true_pose();
        assert!(
            now.x - then.x > 0.02,
            "the robot moved on since: {now:?} {then:?}"
        );
        assert!(
            (frame.x - then.x).abs() < 1e-4 && (frame.y - then.y).abs() < 1e-4,
            "frame {frame:?}, pose then {then:?}"
        );
        // the heading wobbles with the wheels' noise within a tick: close, not exact
        assert!(
            (frame.yaw - then.theta).abs() < 2e-3,
            "frame {frame:?}, pose then {then:?}"
        );
        assert!(live.pose(8, ms(502)).is_none(), "only the robot's agent id");
    }

    #[test]
    fn a_frame_ahead_of_the_core_advances_it() {
        let core: SharedFake3pi =
            Arc::new(Mutex::new(Fake3pi::new(Fake3piConfig::default(), START, 1)));
        let mut live = LivePoses::new(core.clone(), 7, START);
        drive(&mut core.lock().unwrap(), ms(0));
        let frame = live.pose(7, ms(300)).unwrap();
        assert_eq!(core.lock().unwrap().now(), ms(300));
        let mut reference = Fake3pi::new(Fake3piConfig::default(), START, 1);
        drive(&mut reference, ms(0));
        assert_eq!(frame.x, reference.true_pose_at(ms(300)).x);
        assert!(frame.x > 0.0);
    }
}
