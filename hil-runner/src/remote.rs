//! The remote PC controller of the published simulation (SPEC §9): every
//! `loop_ms` it asks the Robotat for the robot's pose, runs the
//! exponential-approach PID toward the latest fed waypoint and sends the
//! wheel speeds as CBOR to the robot's agent port (no odometry reports). The
//! PC's timing is part of the model: it reads the reply only `pose_read_ms`
//! after the request (the toolboxes poll for it) and a command takes
//! `command_latency_ms` to reach the robot (agent port, WiFi, the robot's
//! serial link).
//!
//! [`PcController`] (reply bytes in, command bytes out) and [`PcSchedule`]
//! (when to ask, read and send) are sans-IO; [`RemotePc`] runs them over an
//! in-process Robotat session on the virtual clock, the real-time runner
//! over TCP.

use std::collections::VecDeque;
use std::time::Duration;

use fake_robotat::Session;
use robot_wire::{
    decode_waypoint, encode_pose_request, parse_first_pose, wrap_angle, yaw_from_quaternion,
    WheelCommand,
};
use robotat_firmware::control::{ExpPid, Geometry, Point, Pose};

use crate::plant::{record_outcomes, Plant};
use crate::scenario::RemoteSection;

/// The PC's controller: the latest goal, pose replies in, wheel commands out.
pub struct PcController {
    agent: u32,
    marker_offset_rad: f64,
    controller: ExpPid,
    geometry: Geometry,
    clamp_rpm: f64,
    goal: Option<Point>,
}

impl PcController {
    pub fn new(config: &RemoteSection, v_max: f64) -> PcController {
        PcController {
            agent: config.agent,
            marker_offset_rad: config.marker_offset_rad,
            controller: ExpPid::new(config.pid, v_max),
            geometry: config.geometry,
            clamp_rpm: config.clamp_rpm,
            goal: None,
        }
    }

    /// The pose request the PC sends.
    pub fn request(&self) -> Vec<u8> {
        encode_pose_request(self.agent).as_bytes().to_vec()
    }

    /// A new goal from the route feeder (the waypoint's bytes; a record off
    /// any platform is ignored, as the firmware does).
    pub fn waypoint(&mut self, bytes: [u8; 8]) {
        if let Some(goal) = decode_waypoint(&bytes) {
            self.goal = Some(goal);
        }
    }

    /// One control step on a pose reply: the wheel command to send, if there
    /// is a goal (a reply always holds a body).
    pub fn command(&mut self, reply: &[u8]) -> Result<Option<[u8; 11]>, String> {
        let (q, _) = parse_first_pose(reply).map_err(|e| format!("bad pose reply: {e:?}"))?;
        let Some(goal) = self.goal else {
            return Ok(None);
        };
        let pose = Pose {
            x: q[0],
            y: q[1],
            theta: wrap_angle(yaw_from_quaternion(q[3], q[4], q[5], q[6]) - self.marker_offset_rad),
        };
        let twist = self.controller.step(pose, goal);
        let w = self.geometry.wheel_speeds(twist, self.clamp_rpm);
        Ok(Some(
            WheelCommand {
                left_rpm: w.left_rpm as f32,
                right_rpm: w.right_rpm as f32,
            }
            .encode(),
        ))
    }
}

/// When the PC asks, reads and sends.
pub struct PcSchedule {
    period: Duration,
    read_after: Duration,
    command_latency: Duration,
    next_loop: Duration,
    read_at: Duration,
    /// Wheel commands on their way to the robot, and when they land.
    commands: VecDeque<(Duration, [u8; 11])>,
}

impl PcSchedule {
    pub fn new(config: &RemoteSection) -> PcSchedule {
        PcSchedule {
            period: Duration::from_millis(config.loop_ms.max(1)),
            read_after: Duration::from_millis(config.pose_read_ms),
            command_latency: Duration::from_millis(config.command_latency_ms),
            next_loop: Duration::ZERO,
            read_at: Duration::ZERO,
            commands: VecDeque::new(),
        }
    }

    /// Whether a loop starts at `now` (then the PC sends its request).
    pub fn loop_due(&mut self, now: Duration) -> bool {
        if now < self.next_loop {
            return false;
        }
        self.next_loop = now + self.period;
        self.read_at = now + self.read_after;
        true
    }

    /// The PC reads the current request's reply no earlier than this.
    pub fn read_at(&self) -> Duration {
        self.read_at
    }

    /// A command computed at `now`, to land after the command latency.
    pub fn send(&mut self, now: Duration, command: [u8; 11]) {
        self.commands
            .push_back((now + self.command_latency, command));
    }

    /// The commands that land by `now`.
    pub fn landed(&mut self, now: Duration) -> Vec<[u8; 11]> {
        let n = self.commands.partition_point(|(at, _)| *at <= now);
        self.commands.drain(..n).map(|(_, c)| c).collect()
    }

    /// The next loop or landing.
    pub fn next_wakeup(&self) -> Duration {
        self.commands
            .front()
            .map_or(self.next_loop, |(at, _)| (*at).min(self.next_loop))
    }
}

/// The PC on the virtual clock: its Robotat session in-process, its
/// commands straight into fake-3pi (the agent port's bytes).
pub struct RemotePc {
    pc: PcController,
    schedule: PcSchedule,
    session: Option<Session>,
    /// Replies on their way to the PC (one write each).
    in_flight: VecDeque<(Duration, Vec<u8>)>,
}

impl RemotePc {
    pub fn new(config: &RemoteSection, v_max: f64) -> RemotePc {
        RemotePc {
            pc: PcController::new(config, v_max),
            schedule: PcSchedule::new(config),
            session: None,
            in_flight: VecDeque::new(),
        }
    }

    /// A new goal from the route feeder.
    pub fn waypoint(&mut self, bytes: [u8; 8]) {
        self.pc.waypoint(bytes);
    }

    /// When the PC next has something to do.
    pub fn next_wakeup(&self) -> Duration {
        let reply = self
            .in_flight
            .front()
            .map(|(t, _)| (*t).max(self.schedule.read_at()));
        reply.map_or(self.schedule.next_wakeup(), |r| {
            r.min(self.schedule.next_wakeup())
        })
    }

    /// Runs what is due at `plant.now`: commands land, a reply that arrived
    /// is acted on, a loop that is due sends the next pose request.
    pub fn poll(&mut self, plant: &mut Plant) {
        let now = plant.now;
        for command in self.schedule.landed(now) {
            plant.robot.receive(now, &command);
        }
        while let Some((at, _)) = self.in_flight.front() {
            if (*at).max(self.schedule.read_at()) > now {
                break;
            }
            let (_, reply) = self.in_flight.pop_front().expect("front exists");
            match self.pc.command(&reply) {
                Ok(Some(command)) => self.schedule.send(now, command),
                Ok(None) => {}
                Err(e) => plant.step.events.push(format!("remote: {e}")),
            }
        }
        if self.schedule.loop_due(now) {
            self.request_pose(plant);
        }
    }

    fn request_pose(&mut self, plant: &mut Plant) {
        let now = plant.now;
        let session = self.session.get_or_insert_with(|| plant.robotat.session());
        let request = self.pc.request();
        let outcomes = session.receive(&mut plant.robotat, &mut plant.poses, now, &request);
        if record_outcomes(outcomes, now, &mut self.in_flight, &mut plant.step) {
            plant
                .step
                .events
                .push("remote: PC reconnects to the Robotat".into());
            self.session = None;
            self.in_flight.clear();
        }
    }
}
