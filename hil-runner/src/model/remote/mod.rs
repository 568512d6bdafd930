//! The remote PC controller of the published simulation (SPEC §9): every
//! `loop_ms` it asks the Robotat for the robot's pose, runs the
//! exponential-approach PID toward the latest fed waypoint and sends the
//! wheel speeds as CBOR to the robot's agent port (no odometry reports). The
//! PC's timing is part of the model: it reads the reply only `pose_read_ms`
//! after the request (the toolboxes poll for it) and a command takes
//! `command_latency_ms` to reach the robot (agent port, WiFi, the robot's
//! serial link: [`crate::model::link::FixedDelay`]).
//!
//! [`PcController`] (reply bytes in, command bytes out) and [`PcSchedule`]
//! (when to ask and read) are sans-IO; [`RemotePc`] is the PC on either clock,
//! its two connections behind [`PcWires`]: [`in_process::InProcessWires`] (an
//! in-process Robotat session and fake-3pi, the virtual clock) or `crate::io::remote_tcp::TcpWires`
//! (real TCP to fake-robotat and to fake-3pi's agent port, the real clock).

pub mod in_process;

use std::time::Duration;

use robot_wire::{
    decode_waypoint, encode_pose_request, parse_first_pose, wrap_angle, yaw_from_quaternion,
    PoseReplyError, WheelCommand,
};
use robotat_firmware::control::{ExpPid, Geometry, Point, Pose};

use crate::model::link::{FixedDelay, InFlight};
use crate::model::scenario::RemoteSection;

/// Reply bytes the PC holds without a complete reply in them before it drops them.
const MAX_PENDING_BYTES: usize = 64 * 1024;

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

/// When the PC asks and reads.
pub struct PcSchedule {
    period: Duration,
    read_after: Duration,
    next_loop: Duration,
    read_at: Duration,
}

impl PcSchedule {
    pub fn new(config: &RemoteSection) -> PcSchedule {
        PcSchedule {
            period: Duration::from_millis(config.loop_ms.max(1)),
            read_after: Duration::from_millis(config.pose_read_ms),
            next_loop: Duration::ZERO,
            read_at: Duration::ZERO,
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

    /// When the next loop starts.
    pub fn next_loop(&self) -> Duration {
        self.next_loop
    }
}

/// Whether a connection to the Robotat still stands after a call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connection {
    Open,
    /// The Robotat ended it (reset, closed): the PC reconnects at its next request.
    Lost,
}

/// The PC's two connections: to the Robotat (requests out, replies in) and to the
/// robot's agent port (wheel commands out). Events go to the step's log.
pub trait PcWires {
    /// Sends a pose request at `now`. Replies known at once (an in-process session) go
    /// into `replies` with when they reach the PC.
    fn ask(
        &mut self,
        now: Duration,
        request: &[u8],
        replies: &mut InFlight<Vec<u8>>,
        events: &mut Vec<String>,
    ) -> Connection;

    /// Moves the bytes that reached the PC by `now` into `replies` (a socket's reads).
    fn receive(
        &mut self,
        now: Duration,
        replies: &mut InFlight<Vec<u8>>,
        events: &mut Vec<String>,
    ) -> Connection;

    /// A wheel command reaches the robot's agent port at `now`.
    fn command(&mut self, now: Duration, command: &[u8], events: &mut Vec<String>);
}

/// The PC on either clock: asks on schedule, reads the reply bytes (a stream: a reply
/// may come in pieces, several in one read) once `pose_read_ms` has passed, acts on every
/// complete reply and sends each command across its fixed-delay path to the robot.
pub struct RemotePc {
    pc: PcController,
    schedule: PcSchedule,
    /// The command path to the robot, and the commands on it.
    command_path: FixedDelay,
    commands: InFlight<[u8; 11]>,
    /// Reply bytes on their way to the PC, and those received but not yet a whole reply.
    replies: InFlight<Vec<u8>>,
    pending: Vec<u8>,
}

impl RemotePc {
    pub fn new(config: &RemoteSection, v_max: f64) -> RemotePc {
        RemotePc {
            pc: PcController::new(config, v_max),
            schedule: PcSchedule::new(config),
            command_path: FixedDelay(Duration::from_millis(config.command_latency_ms)),
            commands: InFlight::new(),
            replies: InFlight::new(),
            pending: Vec::new(),
        }
    }

    /// A new goal from the route feeder.
    pub fn waypoint(&mut self, bytes: [u8; 8]) {
        self.pc.waypoint(bytes);
    }

    /// When the PC next has something to do: a loop, a command landing, a reply to read.
    pub fn next_wakeup(&self) -> Duration {
        let reply = self
            .replies
            .next_arrival()
            .map(|t| t.max(self.schedule.read_at()));
        [self.commands.next_arrival(), reply]
            .into_iter()
            .flatten()
            .fold(self.schedule.next_loop(), Duration::min)
    }

    /// Runs what is due at `now`: commands land, the replies that arrived are acted on
    /// once it is time to read, a loop that is due sends the next pose request.
    pub fn poll(&mut self, now: Duration, wires: &mut impl PcWires, events: &mut Vec<String>) {
        while let Some(command) = self.commands.arrived(now) {
            wires.command(now, &command, events);
        }
        if wires.receive(now, &mut self.replies, events) == Connection::Lost {
            self.reconnect(events);
        }
        if now >= self.schedule.read_at() {
            while let Some(bytes) = self.replies.arrived(now) {
                self.pending.extend_from_slice(&bytes);
                self.act_on_replies(now, events);
            }
        }
        if self.schedule.loop_due(now) {
            let request = self.pc.request();
            if wires.ask(now, &request, &mut self.replies, events) == Connection::Lost {
                self.reconnect(events);
            }
        }
    }

    /// Acts on each complete reply in the bytes received; keeps a partial one for later.
    fn act_on_replies(&mut self, now: Duration, events: &mut Vec<String>) {
        while !self.pending.is_empty() {
            let used = match parse_first_pose(&self.pending) {
                Ok((_, used)) => used,
                Err(PoseReplyError::Incomplete) if self.pending.len() <= MAX_PENDING_BYTES => {
                    return;
                }
                Err(e) => {
                    events.push(format!("remote: bad pose reply: {e:?}"));
                    self.pending.clear();
                    return;
                }
            };
            let reply: Vec<u8> = self.pending.drain(..used).collect();
            match self.pc.command(&reply) {
                Ok(Some(command)) => self.commands.send(self.command_path.arrival(now), command),
                Ok(None) => {}
                Err(e) => events.push(format!("remote: {e}")),
            }
        }
    }

    /// The Robotat ended the connection: what was on its way is gone.
    fn reconnect(&mut self, events: &mut Vec<String>) {
        events.push("remote: PC reconnects to the Robotat".into());
        self.replies.clear();
        self.pending.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wires that record what the PC did and hand it the replies the test gives.
    #[derive(Default)]
    struct Recorded {
        asked: Vec<Duration>,
        commands: Vec<(Duration, Vec<u8>)>,
        incoming: Vec<(Duration, Vec<u8>)>,
        lose_next_ask: bool,
    }

    impl PcWires for Recorded {
        fn ask(
            &mut self,
            now: Duration,
            _request: &[u8],
            _replies: &mut InFlight<Vec<u8>>,
            _events: &mut Vec<String>,
        ) -> Connection {
            self.asked.push(now);
            match std::mem::take(&mut self.lose_next_ask) {
                true => Connection::Lost,
                false => Connection::Open,
            }
        }

        fn receive(
            &mut self,
            now: Duration,
            replies: &mut InFlight<Vec<u8>>,
            _events: &mut Vec<String>,
        ) -> Connection {
            for (at, bytes) in std::mem::take(&mut self.incoming) {
                replies.send(at.max(now), bytes);
            }
            Connection::Open
        }

        fn command(&mut self, now: Duration, command: &[u8], _events: &mut Vec<String>) {
            self.commands.push((now, command.to_vec()));
        }
    }

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    fn pc() -> RemotePc {
        let mut pc = RemotePc::new(&RemoteSection::default(), 0.7);
        pc.waypoint(robot_wire::encode_waypoint(Point { x: 1.0, y: 0.0 }));
        pc
    }

    const REPLY: &[u8] = b"[0.1,0.0,0.0,1.0,0.0,0.0,0.0]";

    #[test]
    fn a_reply_in_pieces_is_read_after_the_read_delay_and_commanded_after_the_latency() {
        let mut pc = pc();
        let mut wires = Recorded::default();
        let mut events = Vec::new();
        pc.poll(ms(0), &mut wires, &mut events);
        assert_eq!(wires.asked, [ms(0)]);
        // the reply comes at 10 ms in two pieces; the PC reads at 60 ms (pose_read_ms)
        wires.incoming = vec![(ms(10), REPLY[..9].to_vec()), (ms(12), REPLY[9..].to_vec())];
        pc.poll(ms(12), &mut wires, &mut events);
        assert_eq!(pc.next_wakeup(), ms(60));
        pc.poll(ms(60), &mut wires, &mut events);
        assert!(wires.commands.is_empty());
        // the command lands command_latency_ms (50) later
        assert_eq!(pc.next_wakeup(), ms(110));
        pc.poll(ms(110), &mut wires, &mut events);
        assert_eq!(wires.commands.len(), 1, "{events:?}");
        assert_eq!(wires.commands[0].0, ms(110));
        assert_eq!(wires.commands[0].1.len(), 11);
        assert!(events.is_empty(), "{events:?}");
    }

    #[test]
    fn two_replies_in_one_read_give_two_commands_and_garbage_is_reported() {
        let mut pc = pc();
        let mut wires = Recorded::default();
        let mut events = Vec::new();
        pc.poll(ms(0), &mut wires, &mut events);
        wires.incoming = vec![(ms(5), [REPLY, REPLY].concat())];
        pc.poll(ms(60), &mut wires, &mut events);
        pc.poll(ms(110), &mut wires, &mut events);
        assert_eq!(wires.commands.len(), 2);
        wires.incoming = vec![(ms(120), b"<html>".to_vec())];
        pc.poll(ms(120), &mut wires, &mut events);
        assert_eq!(events, ["remote: bad pose reply: Malformed"]);
    }

    #[test]
    fn a_lost_connection_drops_what_was_on_its_way() {
        let mut pc = pc();
        let mut wires = Recorded::default();
        let mut events = Vec::new();
        pc.poll(ms(0), &mut wires, &mut events);
        wires.incoming = vec![(ms(5), REPLY[..9].to_vec())];
        pc.poll(ms(100), &mut wires, &mut events);
        wires.lose_next_ask = true;
        pc.poll(ms(300), &mut wires, &mut events);
        assert_eq!(events, ["remote: PC reconnects to the Robotat"]);
        // the rest of the old reply no longer completes anything
        wires.incoming = vec![(ms(310), REPLY[9..].to_vec())];
        pc.poll(ms(400), &mut wires, &mut events);
        assert_eq!(events.len(), 2, "{events:?}");
        assert!(wires.commands.is_empty());
    }
}
