//! The in-process plant around one robot's firmware on the virtual clock: its fake-3pi on
//! the serial link, the platform's fake-robotat (shared by every robot, [`Platform`]) behind
//! its Robotat link, the route feeder on the waypoint link and the telemetry monitor on the
//! telemetry link. Bytes
//! cross every link through the same codecs as on the real wires; only the
//! sockets and the pty are replaced by the firmware's in-memory links
//! ([`robotat_firmware::memory::MemoryIo`]).
//!
//! Every packet between the firmware and the rig — pose requests and replies, waypoints,
//! telemetry — crosses the Wi-Fi link ([`WifiLink`]) and waits in flight here until it
//! arrives; the serial line to the 32U4 is a wire and does not. Connects and closes are not
//! delayed (the handshake's own latency is not modelled).

use std::time::Duration;

use fake_3pi::Fake3pi;
use fake_robotat::{Outcome, Robotat, Session};
use robotat_firmware::memory::MemoryIo;

use crate::model::summary::MocapCounts;
use crate::model::world::Platform;

use crate::model::link::{Direction, InFlight, WifiLink};
use crate::model::step_events::note_outcome;
use crate::model::trace::MocapRecord;
use robot_wire::{decode_telemetry, Telemetry};

/// The world one robot's firmware sees, at time `now` (the platform's Robotat aside).
pub struct Plant {
    /// Run time of the current step.
    pub now: Duration,
    pub robot: Fake3pi,
    /// What the Robotat did with this robot's requests.
    pub mocap_counts: MocapCounts,
    /// The station's Wi-Fi link: when each packet arrives.
    pub link: WifiLink,
    /// The firmware's links.
    pub io: MemoryIo,
    /// The firmware's Robotat session, and the connects seen so far.
    session: Option<Session>,
    connects_seen: u64,
    /// Pose requests on their way to fake-robotat: send time, bytes.
    requests: InFlight<(Duration, Vec<u8>)>,
    /// Replies (one write each) on their way to the firmware.
    in_flight: InFlight<Vec<u8>>,
    /// Waypoint writes on their way to the firmware.
    waypoints: InFlight<[u8; 8]>,
    /// Telemetry datagrams on their way to the monitor.
    telemetry: InFlight<Vec<u8>>,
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
    pub fn new(robot: Fake3pi, link: WifiLink) -> Plant {
        Plant {
            now: Duration::ZERO,
            robot,
            mocap_counts: MocapCounts::default(),
            link,
            io: MemoryIo::new(),
            session: None,
            connects_seen: 0,
            requests: InFlight::new(),
            in_flight: InFlight::new(),
            waypoints: InFlight::new(),
            telemetry: InFlight::new(),
            step: StepLog::default(),
        }
    }

    /// When the next packet in flight arrives (at the firmware or at the rig).
    pub fn next_arrival(&self) -> Option<Duration> {
        [
            self.requests.next_arrival(),
            self.in_flight.next_arrival(),
            self.waypoints.next_arrival(),
            self.telemetry.next_arrival(),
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
        self.waypoints.send(at, bytes);
        self.deliver_waypoints();
    }

    /// Hands on what arrived by `now`: requests to fake-robotat, replies and waypoints to the
    /// firmware, telemetry to the monitor.
    pub fn deliver_replies(&mut self, platform: &mut Platform) {
        self.serve_requests(platform);
        self.deliver_waypoints();
        self.receive_telemetry();
        while let Some(bytes) = self.in_flight.arrived(self.now) {
            if self.io.robotat_connected {
                self.io.robotat_to_firmware.extend(bytes);
                self.step.delivered = true;
            }
        }
    }

    fn deliver_waypoints(&mut self) {
        while let Some(bytes) = self.waypoints.arrived(self.now) {
            self.io.waypoints_to_firmware.extend(bytes);
            self.step.delivered = true;
        }
    }

    /// Carries what the firmware wrote during a poll: wheel commands to
    /// fake-3pi at once; pose requests and telemetry onto the link.
    pub fn carry(&mut self, platform: &mut Platform) {
        let serial = self.io.take_serial();
        if !serial.is_empty() {
            self.robot.receive(self.now, &serial);
        }
        if self.io.robotat_connects > self.connects_seen {
            self.connects_seen = self.io.robotat_connects;
            let session = platform.robotat.session();
            self.requests.clear();
            self.in_flight.clear();
            if let Some(greeting) = session.greeting() {
                // the server greets on accept; the bytes cross the link like a reply
                let at = self.link.arrival(self.now, Direction::Downlink);
                self.in_flight.send(at, greeting.to_vec());
            }
            self.session = Some(session);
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
            self.requests.send(at, (self.now, request));
        }
        for datagram in self.io.take_telemetry() {
            let at = self.link.arrival(self.now, Direction::Uplink);
            self.telemetry.send(at, datagram);
        }
        self.serve_requests(platform);
        self.receive_telemetry();
    }

    /// fake-robotat answers the requests that reached it by `now`; the replies go onto the link.
    fn serve_requests(&mut self, platform: &mut Platform) {
        while let Some((sent, request)) = self.requests.arrived(self.now) {
            let Some(session) = self.session.as_mut() else {
                return;
            };
            let outcomes = counted(&mut platform.robotat, &mut self.mocap_counts, |robotat| {
                session.receive(robotat, &mut platform.poses, self.now, &request)
            });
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
                        self.in_flight.send(arrival, bytes);
                        if let (true, Some(record)) = (modelled, self.step.mocap.get_mut(first)) {
                            record.set_link_times(self.now - sent, arrival - send_at);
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
        while let Some(datagram) = self.telemetry.arrived(self.now) {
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

/// Runs `serve` on the platform's Robotat and adds what it did (requests, replies, drops,
/// untracked answers) to one robot's `counts`: the Robotat's own counters are the platform's.
pub fn counted<R>(
    robotat: &mut Robotat,
    counts: &mut MocapCounts,
    serve: impl FnOnce(&mut Robotat) -> R,
) -> R {
    let before = robotat.counters();
    let result = serve(robotat);
    let after = robotat.counters();
    counts.requests += after.requests - before.requests;
    counts.replies += after.replies - before.replies;
    counts.dropped += after.dropped - before.dropped;
    counts.untracked += after.untracked - before.untracked;
    result
}
