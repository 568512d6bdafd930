//! The robots' true poses on the real clock. Each robot's fake-3pi core is shared: its
//! adapter's thread and the run loop advance it, and fake-robotat's server asks for a pose
//! at each mocap frame's time, which lies a little in the past (up to a frame period).
//! [`LivePoses`] keeps the poses every core went through — the run loop records them every
//! tick — in the same bounded, interpolating [`PoseHistory`]s the virtual clock uses
//! ([`Poses`]), so a frame is the pose at its time on both clocks, for any robot's body.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use fake_3pi::adapters::SharedFake3pi;
use fake_3pi::TruePose;
use fake_robotat::{PlanarPose, PoseSource};

use crate::model::world::{PoseHistory, Poses};

/// The shared cores (one a robot, in the world's order) and the poses they went through.
pub struct LivePoses {
    cores: Vec<SharedFake3pi>,
    poses: Poses,
}

/// [`LivePoses`] as the run loop and the Robotat server share it. Lock order: the
/// server holds its own lock, then this one, then a core's; never a core's first.
pub type SharedPoses = Arc<Mutex<LivePoses>>;

impl LivePoses {
    /// One robot: its core, rigid body and start.
    pub fn new(core: SharedFake3pi, agent: u32, start: TruePose) -> LivePoses {
        LivePoses::of(vec![(core, agent, start)])
    }

    /// Every robot of a world: its core, rigid body and start.
    pub fn of(robots: Vec<(SharedFake3pi, u32, TruePose)>) -> LivePoses {
        let histories = robots
            .iter()
            .map(|(_, agent, start)| PoseHistory::new(*agent, Duration::ZERO, *start))
            .collect();
        LivePoses {
            cores: robots.into_iter().map(|(core, _, _)| core).collect(),
            poses: Poses::new(histories),
        }
    }

    /// Advances every robot to `now` (a core already past it stays where it is) and records
    /// each pose at its core's time; `None` if a core's lock is poisoned.
    pub fn advance(&mut self, now: Duration) -> Option<Vec<TruePose>> {
        (0..self.cores.len())
            .map(|i| self.advance_one(i, now))
            .collect()
    }

    /// Advances robot `index` to `now` and records its pose.
    fn advance_one(&mut self, index: usize, now: Duration) -> Option<TruePose> {
        let (at, pose) = {
            let mut core = self.cores[index].lock().ok()?;
            core.advance(now);
            (core.now(), core.true_pose())
        };
        self.poses.record(index, at, pose);
        Some(pose)
    }

    /// Moves robot `index` by (`dx`, `dy`) — pushed by another body, its wheels slipping —
    /// and records where it is now.
    pub fn displace(&mut self, index: usize, dx: f64, dy: f64) -> Option<TruePose> {
        let (at, pose) = {
            let mut core = self.cores[index].lock().ok()?;
            core.displace(dx, dy);
            (core.now(), core.true_pose())
        };
        self.poses.record(index, at, pose);
        Some(pose)
    }
}

impl PoseSource for LivePoses {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        self.advance(t)?;
        self.poses.pose(id, t)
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
            live.advance(ms(5 * k)).unwrap();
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
