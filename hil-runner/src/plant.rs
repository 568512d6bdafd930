//! The in-process plant around a firmware on the virtual clock: fake-3pi on
//! the serial link, fake-robotat behind the Robotat link, the route feeder on
//! the waypoint link and the telemetry monitor on the telemetry link. Bytes
//! cross every link through the same codecs as on the real wires; only the
//! sockets and the pty are replaced by the firmware's in-memory links
//! ([`robotat_firmware::memory::MemoryIo`]).
//!
//! Every packet between the firmware and the rig — pose requests and replies, waypoints,
//! telemetry — crosses the Wi-Fi link ([`WifiLink`]) and waits in flight here until it
//! arrives; the serial line to the 32U4 is a wire and does not. Connects and closes are not
//! delayed (the handshake's own latency is not modelled).

use std::collections::VecDeque;
use std::time::Duration;

use fake_3pi::Fake3pi;
use fake_robotat::{Outcome, Robotat, Session};
use robotat_firmware::memory::MemoryIo;

use crate::link::{Direction, WifiLink};
use crate::trace::{MocapBody, MocapRecord, UntrackedSent};
use crate::world::PoseHistory;
use robot_wire::{decode_telemetry, Telemetry};

/// The world the firmware sees, at time `now`.
pub struct Plant {
    /// Run time of the current step.
    pub now: Duration,
    pub robot: Fake3pi,
    pub robotat: Robotat,
    pub poses: PoseHistory,
    /// The station's Wi-Fi link: when each packet arrives.
    pub link: WifiLink,
    /// The firmware's links.
    pub io: MemoryIo,
    /// The firmware's Robotat session, and the connects seen so far.
    session: Option<Session>,
    connects_seen: u64,
    /// Pose requests on their way to fake-robotat: arrival, send time, bytes.
    requests: VecDeque<(Duration, Duration, Vec<u8>)>,
    /// Replies (one write each) on their way to the firmware, and when they arrive.
    in_flight: VecDeque<(Duration, Vec<u8>)>,
    /// Waypoint writes on their way to the firmware.
    waypoints: VecDeque<(Duration, [u8; 8])>,
    /// Telemetry datagrams on their way to the monitor.
    telemetry: VecDeque<(Duration, Vec<u8>)>,
    /// What happened during the current step, for the trace.
    pub step: StepLog,
}

/// What the links carried during one step.
#[derive(Default)]
pub struct StepLog {
    pub mocap: Vec<MocapRecord>,
    pub telemetry: Option<Telemetry>,
    pub events: Vec<String>,
    /// Bytes reached the firmware: poll it again.
    pub delivered: bool,
}

impl Plant {
    pub fn new(robot: Fake3pi, robotat: Robotat, poses: PoseHistory, link: WifiLink) -> Plant {
        Plant {
            now: Duration::ZERO,
            robot,
            robotat,
            poses,
            link,
            io: MemoryIo::new(),
            session: None,
            connects_seen: 0,
            requests: VecDeque::new(),
            in_flight: VecDeque::new(),
            waypoints: VecDeque::new(),
            telemetry: VecDeque::new(),
            step: StepLog::default(),
        }
    }

    /// When the next packet in flight arrives (at the firmware or at the rig).
    pub fn next_arrival(&self) -> Option<Duration> {
        [
            self.requests.front().map(|(t, _, _)| *t),
            self.in_flight.front().map(|(t, _)| *t),
            self.waypoints.front().map(|(t, _)| *t),
            self.telemetry.front().map(|(t, _)| *t),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    /// Bytes fake-3pi wrote to the serial line.
    pub fn serial_from_robot(&mut self, bytes: &[u8]) {
        self.io.serial_to_firmware.extend(bytes);
        self.step.delivered = true;
    }

    /// One waypoint write from the feeder: it crosses the link.
    pub fn waypoint_from_feeder(&mut self, bytes: [u8; 8]) {
        let at = self.link.arrival(self.now, Direction::Downlink);
        self.waypoints.push_back((at, bytes));
        self.deliver_waypoints();
    }

    /// Hands on what arrived by `now`: requests to fake-robotat, replies and waypoints to the
    /// firmware, telemetry to the monitor.
    pub fn deliver_replies(&mut self) {
        self.serve_requests();
        self.deliver_waypoints();
        self.receive_telemetry();
        while let Some((at, _)) = self.in_flight.front() {
            if *at > self.now {
                break;
            }
            let (_, bytes) = self.in_flight.pop_front().expect("front exists");
            if self.io.robotat_connected {
                self.io.robotat_to_firmware.extend(bytes);
                self.step.delivered = true;
            }
        }
    }

    fn deliver_waypoints(&mut self) {
        while let Some((at, _)) = self.waypoints.front() {
            if *at > self.now {
                break;
            }
            let (_, bytes) = self.waypoints.pop_front().expect("front exists");
            self.io.waypoints_to_firmware.extend(bytes);
            self.step.delivered = true;
        }
    }

    /// Carries what the firmware wrote during a poll: wheel commands to
    /// fake-3pi at once; pose requests and telemetry onto the link.
    pub fn carry(&mut self) {
        let serial = self.io.take_serial();
        if !serial.is_empty() {
            self.robot.receive(self.now, &serial);
        }
        if self.io.robotat_connects > self.connects_seen {
            self.connects_seen = self.io.robotat_connects;
            self.session = Some(self.robotat.session());
            self.requests.clear();
            self.in_flight.clear();
            self.step.events.push("robotat: firmware connected".into());
        }
        if !self.io.robotat_connected && self.session.take().is_some() {
            self.requests.clear();
            self.in_flight.clear();
            self.step
                .events
                .push("robotat: firmware disconnected".into());
        }
        let request = self.io.take_robotat();
        if !request.is_empty() && self.session.is_some() {
            let at = self.link.arrival(self.now, Direction::Uplink);
            self.requests.push_back((at, self.now, request));
        }
        for datagram in self.io.take_telemetry() {
            let at = self.link.arrival(self.now, Direction::Uplink);
            self.telemetry.push_back((at, datagram));
        }
        self.serve_requests();
        self.receive_telemetry();
    }

    /// fake-robotat answers the requests that reached it by `now`; the replies go onto the link.
    fn serve_requests(&mut self) {
        while let Some((at, _, _)) = self.requests.front() {
            if *at > self.now {
                break;
            }
            let (_, sent, request) = self.requests.pop_front().expect("front exists");
            let Some(session) = self.session.as_mut() else {
                return;
            };
            let outcomes = session.receive(&mut self.robotat, &mut self.poses, self.now, &request);
            let modelled = self.link.power_save().is_some();
            let mut lost = false;
            for outcome in outcomes {
                let first = self.step.mocap.len();
                note_outcome(
                    &outcome,
                    self.now,
                    &mut self.step.mocap,
                    &mut self.step.events,
                );
                match outcome {
                    Outcome::Reply { send_at, bytes, .. } => {
                        let send_at = send_at.max(self.now);
                        let arrival = self.link.arrival(send_at, Direction::Downlink);
                        self.in_flight.push_back((arrival, bytes));
                        if modelled {
                            if let Some(MocapRecord::Reply {
                                request_link_s,
                                reply_link_s,
                                ..
                            }) = self.step.mocap.get_mut(first)
                            {
                                *request_link_s = Some((self.now - sent).as_secs_f64());
                                *reply_link_s = Some((arrival - send_at).as_secs_f64());
                            }
                        }
                    }
                    Outcome::Reset | Outcome::Close { .. } => lost = true,
                    _ => {}
                }
            }
            if lost {
                self.io.close_robotat();
                self.session = None;
                self.requests.clear();
                self.in_flight.clear();
                return;
            }
        }
    }

    /// The monitor decodes the datagrams that reached it by `now`.
    fn receive_telemetry(&mut self) {
        while let Some((at, _)) = self.telemetry.front() {
            if *at > self.now {
                break;
            }
            let (_, datagram) = self.telemetry.pop_front().expect("front exists");
            match decode_telemetry(&datagram) {
                Some(t) => self.step.telemetry = Some(t),
                None => self.step.events.push(format!(
                    "telemetry: undecodable datagram ({} bytes)",
                    datagram.len()
                )),
            }
        }
    }

    /// Takes the current step's log.
    pub fn take_step(&mut self) -> StepLog {
        std::mem::take(&mut self.step)
    }
}

/// Queues a session's replies in `in_flight`, logs every outcome in `step`
/// and returns whether the server ended the connection.
pub fn record_outcomes(
    outcomes: Vec<Outcome>,
    now: Duration,
    in_flight: &mut VecDeque<(Duration, Vec<u8>)>,
    step: &mut StepLog,
) -> bool {
    let mut lost = false;
    for outcome in outcomes {
        note_outcome(&outcome, now, &mut step.mocap, &mut step.events);
        match outcome {
            Outcome::Reply { send_at, bytes, .. } => in_flight.push_back((send_at.max(now), bytes)),
            Outcome::Reset | Outcome::Close { .. } => lost = true,
            _ => {}
        }
    }
    lost
}

/// What became of one pose request that arrived at `at`, as the trace records it on either
/// clock: a mocap record (reply with its latency, dropped, stalled, untracked) and events.
pub fn note_outcome(
    outcome: &Outcome,
    at: Duration,
    mocap: &mut Vec<MocapRecord>,
    events: &mut Vec<String>,
) {
    match outcome {
        Outcome::Reply {
            send_at, samples, ..
        } => {
            let bodies = samples
                .iter()
                .map(|s| MocapBody {
                    id: s.id,
                    tracked: s.tracked,
                    pose: s.pose,
                    untracked_sent: (!s.tracked).then(|| {
                        if s.pose.iter().all(|v| *v == 0.0) {
                            UntrackedSent::Zeros
                        } else {
                            UntrackedSent::Frozen
                        }
                    }),
                })
                .collect();
            mocap.push(MocapRecord::Reply {
                bodies,
                latency_s: send_at.saturating_sub(at).as_secs_f64(),
                request_link_s: None,
                reply_link_s: None,
            });
        }
        Outcome::Dropped { ids } => {
            events.push(format!("robotat: reply dropped {ids:?}"));
            mocap.push(MocapRecord::Dropped { ids: ids.clone() });
        }
        Outcome::Stalled { ids } => {
            events.push(format!("robotat: stalled, no reply {ids:?}"));
            mocap.push(MocapRecord::Stalled { ids: ids.clone() });
        }
        Outcome::Ignored { dst, cmd } => {
            events.push(format!("robotat: ignored dst {dst} cmd {cmd}"));
        }
        Outcome::Silent { ids } => {
            events.push(format!("robotat: untracked, no reply {ids:?}"));
            mocap.push(MocapRecord::Untracked { ids: ids.clone() });
        }
        Outcome::Reset => events.push("robotat: connection reset".into()),
        Outcome::Close { reason } => {
            events.push(format!("robotat: connection closed ({reason:?})"))
        }
    }
}
