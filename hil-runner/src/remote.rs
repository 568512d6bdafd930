//! The remote PC controller of the published simulation (SPEC §9): every
//! `loop_ms` it asks the fake Robotat for the robot's pose (request and reply
//! bytes through a Robotat session), runs the exponential-approach PID toward
//! the latest fed waypoint and sends the wheel speeds as CBOR to fake-3pi
//! (the agent port: no odometry reports). The PC's timing is part of the
//! model: it reads the reply only `pose_read_ms` after the request (the
//! toolboxes poll for it) and a command takes `command_latency_ms` to reach
//! the robot (agent port, WiFi, the robot's serial link).

use std::collections::VecDeque;
use std::time::Duration;

use fake_robotat::Session;
use robotat_firmware::control::{wrap_angle, ExpPid, Geometry, Point, Pose};
use robotat_firmware::robotat::{encode_pose_request, parse_pose_reply, yaw_from_quaternion};
use robotat_firmware::wire::encode_wheel_command;

use crate::feeder::decode_waypoint;
use crate::plant::{record_outcomes, Plant};
use crate::scenario::RemoteSection;

/// The PC: its Robotat session, controller and goal.
pub struct RemotePc {
    agent: u32,
    marker_offset_rad: f64,
    controller: ExpPid,
    geometry: Geometry,
    clamp_rpm: f64,
    period: Duration,
    next_loop: Duration,
    session: Option<Session>,
    /// Replies on their way to the PC (one write each).
    in_flight: VecDeque<(Duration, Vec<u8>)>,
    /// The toolbox looks for the reply this long after sending the request.
    read_after: Duration,
    /// When the current request's reply is read, at the earliest.
    read_at: Duration,
    /// Wheel commands on their way to the robot, and when they land.
    commands: VecDeque<(Duration, [u8; 11])>,
    command_latency: Duration,
    goal: Option<Point>,
}

impl RemotePc {
    pub fn new(config: &RemoteSection, v_max: f64) -> RemotePc {
        RemotePc {
            agent: config.agent,
            marker_offset_rad: config.marker_offset_rad,
            controller: ExpPid::new(config.pid, v_max),
            geometry: config.geometry,
            clamp_rpm: config.clamp_rpm,
            period: Duration::from_millis(config.loop_ms.max(1)),
            next_loop: Duration::ZERO,
            session: None,
            in_flight: VecDeque::new(),
            read_after: Duration::from_millis(config.pose_read_ms),
            read_at: Duration::ZERO,
            commands: VecDeque::new(),
            command_latency: Duration::from_millis(config.command_latency_ms),
            goal: None,
        }
    }

    /// A new goal from the route feeder (the waypoint's bytes).
    pub fn waypoint(&mut self, bytes: [u8; 8]) {
        let p = decode_waypoint(bytes);
        self.goal = Some(Point { x: p.x, y: p.y });
    }

    /// When the PC next has something to do.
    pub fn next_wakeup(&self) -> Duration {
        let reply = self.in_flight.front().map(|(t, _)| (*t).max(self.read_at));
        let command = self.commands.front().map(|(t, _)| *t);
        [Some(self.next_loop), reply, command]
            .into_iter()
            .flatten()
            .min()
            .expect("the loop always has a next time")
    }

    /// Runs what is due at `plant.now`: a reply that arrived is acted on; a
    /// loop that is due sends the next pose request.
    pub fn poll(&mut self, plant: &mut Plant) {
        let now = plant.now;
        while let Some((at, bytes)) = self.commands.front() {
            if *at > now {
                break;
            }
            plant.robot.receive(now, bytes);
            self.commands.pop_front();
        }
        while let Some((at, _)) = self.in_flight.front() {
            if (*at).max(self.read_at) > now {
                break;
            }
            let (_, bytes) = self.in_flight.pop_front().expect("front exists");
            self.act(plant, &bytes);
        }
        if now >= self.next_loop {
            self.next_loop = now + self.period;
            self.read_at = now + self.read_after;
            self.request_pose(plant);
        }
    }

    fn request_pose(&mut self, plant: &mut Plant) {
        let now = plant.now;
        let session = self.session.get_or_insert_with(|| plant.robotat.session());
        let request = encode_pose_request(self.agent);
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

    /// One control step on a pose reply.
    fn act(&mut self, plant: &mut Plant, reply: &[u8]) {
        let bodies = match parse_pose_reply(reply) {
            Ok(b) => b,
            Err(e) => {
                plant
                    .step
                    .events
                    .push(format!("remote: bad pose reply: {e:?}"));
                return;
            }
        };
        let (Some(q), Some(goal)) = (bodies.first(), self.goal) else {
            return;
        };
        let pose = Pose {
            x: q[0],
            y: q[1],
            theta: wrap_angle(yaw_from_quaternion(q[3], q[4], q[5], q[6]) - self.marker_offset_rad),
        };
        let twist = self.controller.step(pose, goal);
        let w = self.geometry.wheel_speeds(twist, self.clamp_rpm);
        let bytes = encode_wheel_command(w.left_rpm as f32, w.right_rpm as f32);
        self.commands
            .push_back((plant.now + self.command_latency, bytes));
    }
}
