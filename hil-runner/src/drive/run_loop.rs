//! The run loop on the real clock: every [`TICK`] it moves every robot to now (their bodies
//! meet, [`Bodies`]), and for each robot reads what the Robotat server and its fake-3pi did,
//! feeds waypoints (to the firmware's waypoint port, or to the PC), runs the remote PC when it
//! drives, reads telemetry, watches the firmware and hands the step to the robot's
//! [`Recorder`], until every robot's run is over, the time is up or a signal comes. A robot
//! whose run is over (route done, a verdict, its firmware failed) is no longer recorded; a
//! firmware still alive goes on driving it. On a modelled Wi-Fi link
//! ([`crate::io::realtime::wifi`]) it holds each waypoint until the link says it arrives,
//! follows an ESP-IDF app's power-save reports and records each reply's link times. One robot
//! is the world of one.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::SharedFake3pi;
use fake_3pi::TruePose;
use fake_robotat::Robotat;

use crate::io::process::FirmwareProcess;
use crate::io::realtime::links::WaypointClient;
use crate::io::realtime::poses::SharedPoses;
use crate::io::realtime::servers::TelemetryStation;
use crate::io::realtime::watchdog::{Watch, Watchdog};
use crate::io::realtime::wifi::{PowerSaveSocket, SharedRealLink};
use crate::io::remote_tcp::TcpWires;
use crate::model::bodies::{Bodies, WorldFigures};
use crate::model::failure::{FailureKind, FirmwareFailure};
use crate::model::feeder::RouteFeeder;
use crate::model::link::{Direction, InFlight};
use crate::model::recorder::{Recorded, Recorder};
use crate::model::remote::RemotePc;
use crate::model::setup::Setup;
use crate::model::step_events::{
    asked_for_another_body, command_times, device_events, note_outcome, parked_event, replied_with,
    report_lines, robotat_events,
};
use crate::model::trace::{HiddenSight, TraceStep};

/// How often the runner looks at the world.
pub const TICK: Duration = Duration::from_millis(5);

/// Who drives a robot in a real-time run.
pub enum Driven<'a> {
    /// A firmware (a child process, or the bench ESP32) with its waypoint port.
    Firmware {
        waypoints: SocketAddr,
        child: Option<&'a mut FirmwareProcess>,
        watch: Watch,
    },
    /// The runner as the remote PC, over TCP.
    Pc(Box<RemotePc>, TcpWires),
    /// Nobody: a parked robot stands where it started (pushed, it slides).
    Parked,
}

/// One robot's parts the loop looks at.
pub struct Rig<'a> {
    pub core: &'a SharedFake3pi,
    /// The robot's telemetry monitor (none for a parked robot).
    pub monitor: Option<&'a TelemetryStation>,
    /// The Wi-Fi model between the firmware and the rig, if the run has one.
    pub wifi: Option<&'a SharedRealLink>,
    /// Where an ESP-IDF app reports `esp_wifi_set_ps`, if it can.
    pub power_save: Option<&'a PowerSaveSocket>,
    /// The tag of its sessions on the platform's Robotat.
    pub tag: u32,
}

/// One robot of the loop: its name (none for a one-robot run), set-up, parts and driver.
pub struct LoopRobot<'a> {
    pub name: Option<String>,
    pub setup: &'a Setup,
    pub rig: Rig<'a>,
    pub driven: Driven<'a>,
    /// The other robots' rigid bodies and names.
    pub others: Vec<(u32, String)>,
}

/// What every robot shares: the run's start, the poses, the Robotat, the bodies.
pub struct World<'a> {
    pub start: Instant,
    pub poses: &'a SharedPoses,
    pub robotat: &'a Arc<Mutex<Robotat>>,
    pub bodies: Bodies,
}

/// How a robot's run ended: its run time, what was recorded, the waypoints sent and the
/// failure.
pub struct Ended {
    pub duration: Duration,
    pub recorded: Recorded,
    pub waypoints_sent: usize,
    pub failure: Option<FirmwareFailure>,
    /// When its 32U4 took each wheel command (s, its own clock).
    pub command_times: Vec<f64>,
}

/// Runs the loop until every driven robot's run is over, the time is up or a signal comes;
/// each robot's end, in order, and the world's figures.
pub fn drive(
    robots: Vec<LoopRobot>,
    world: World,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> (Vec<Ended>, WorldFigures) {
    let World {
        start,
        poses,
        robotat,
        mut bodies,
    } = world;
    let end = robots.first().map_or(Duration::ZERO, |r| r.setup.duration);
    let mut fleet: Vec<RobotLoop> = robots.into_iter().map(RobotLoop::new).collect();
    let mut now = start.elapsed();
    while now <= end {
        let Some(mut at) = poses.lock().ok().and_then(|mut p| p.advance(now)) else {
            for r in fleet.iter_mut().filter(|r| r.over_at.is_none()) {
                r.failure = Some(FirmwareFailure::new(
                    FailureKind::Crashed,
                    "fake-3pi core poisoned",
                ));
                r.over_at = Some(now);
            }
            break;
        };
        if fleet.len() > 1 {
            meet(&mut bodies, &mut fleet, poses, now, &mut at);
        }
        for (r, pose) in fleet.iter_mut().zip(&at) {
            r.tick(now, *pose, (robotat, poses), start);
        }
        if fleet
            .iter()
            .filter(|r| !matches!(r.driven, Driven::Parked))
            .all(|r| r.over_at.is_some())
        {
            break;
        }
        if let Some(signal) = crate::io::signals::interrupted() {
            let event = format!("runner: {} received, ending the run", signal.name());
            for (r, pose) in fleet.iter_mut().zip(&at) {
                if r.over_at.is_none() {
                    r.recorder.event(now, *pose, event.clone());
                }
            }
            break;
        }
        let lead = &fleet[0];
        progress(&crate::io::progress::Status {
            t: now,
            waypoints_sent: lead.feeder.sent(),
            sample: lead.recorder.last_sample(),
        });
        let next = now + TICK;
        if let Some(wait) = next.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        now = start.elapsed();
    }
    let ended = fleet.into_iter().map(|r| r.finish(now)).collect();
    (ended, bodies.finish())
}

/// The bodies meet at `now`: those that overlap are pushed apart (their wheels slip; `at`
/// follows) and the contacts that began become events of both robots.
fn meet(
    bodies: &mut Bodies,
    fleet: &mut [RobotLoop],
    poses: &SharedPoses,
    now: Duration,
    at: &mut [TruePose],
) {
    let positions: Vec<(f64, f64)> = at.iter().map(|p| (p.x, p.y)).collect();
    let (moved, contacts, _) = bodies.step(now.as_secs_f64(), &positions);
    if let Ok(mut poses) = poses.lock() {
        for (i, (dx, dy)) in moved.into_iter().enumerate() {
            if dx != 0.0 || dy != 0.0 {
                if let Some(pose) = poses.displace(i, dx, dy) {
                    at[i] = pose;
                }
            }
        }
    }
    for c in contacts {
        for r in fleet.iter_mut() {
            if let Some(event) = r.name.as_deref().and_then(|name| c.event_for(name)) {
                r.contacts.push(event);
            }
        }
    }
}

/// One robot's part of the loop.
struct RobotLoop<'a> {
    name: Option<String>,
    setup: &'a Setup,
    rig: Rig<'a>,
    driven: Driven<'a>,
    feeder: RouteFeeder,
    recorder: Recorder,
    waypoints_on_air: InFlight<[u8; 8]>,
    waypoint_client: Option<WaypointClient>,
    watchdog: Option<Watchdog>,
    seen: fake_robotat::Counters,
    failure: Option<FirmwareFailure>,
    /// Its run is over at this time: no longer recorded.
    over_at: Option<Duration>,
    /// Contacts that began at this tick, as events.
    contacts: Vec<String>,
    others: Vec<(u32, String)>,
    /// Whether it was already seen asking for another robot's body instead of its own.
    asked_for_another: bool,
    /// A parked robot said where it stands.
    parked_said: bool,
    /// When its 32U4 took each wheel command (s).
    command_times: Vec<f64>,
}

impl<'a> RobotLoop<'a> {
    fn new(r: LoopRobot<'a>) -> RobotLoop<'a> {
        let mut feeder = RouteFeeder::new(&r.setup.route, r.setup.feed_speed);
        let (waypoint_client, watchdog) = match &r.driven {
            Driven::Firmware {
                waypoints, watch, ..
            } => (
                Some(WaypointClient::new(*waypoints)),
                Some(Watchdog::new(*watch)),
            ),
            Driven::Pc(..) => {
                // The PC is its own route sender.
                feeder.connected(Duration::ZERO);
                (None, None)
            }
            Driven::Parked => (None, None),
        };
        RobotLoop {
            name: r.name,
            setup: r.setup,
            rig: r.rig,
            driven: r.driven,
            feeder,
            recorder: Recorder::new(r.setup),
            waypoints_on_air: InFlight::new(),
            waypoint_client,
            watchdog,
            seen: fake_robotat::Counters::default(),
            failure: None,
            over_at: None,
            contacts: Vec::new(),
            others: r.others,
            asked_for_another: false,
            parked_said: false,
            command_times: Vec::new(),
        }
    }

    /// One tick at `now`, the robot at `pose`.
    fn tick(
        &mut self,
        now: Duration,
        pose: TruePose,
        (robotat, poses): (&Mutex<Robotat>, &SharedPoses),
        start: Instant,
    ) {
        let rig = &self.rig;
        // One lock at a time: the Robotat server locks the poses (and the robots) inside its own lock.
        let (counters, journal) = robotat
            .lock()
            .map(|mut r| (r.counters_of(rig.tag), r.take_journal_of(rig.tag)))
            .unwrap_or_default();
        if matches!(self.driven, Driven::Parked) && !self.parked_said {
            // where it stands, once: its body is in the trace from the start
            self.parked_said = true;
            let step = TraceStep {
                t: now.as_secs_f64(),
                robot: self.name.clone(),
                pose: [pose.x, pose.y, pose.theta],
                events: vec![parked_event(pose)],
                ..TraceStep::default()
            };
            self.end_step(now, step, pose);
            return;
        }
        if !self.contacts.is_empty() && matches!(self.driven, Driven::Parked) {
            // pushed: where it was pushed to
            let step = TraceStep {
                t: now.as_secs_f64(),
                robot: self.name.clone(),
                pose: [pose.x, pose.y, pose.theta],
                ..TraceStep::default()
            };
            self.end_step(now, step, pose);
            return;
        }
        if self.over_at.is_some() || matches!(self.driven, Driven::Parked) {
            // not recorded: what came is let go
            if let Some(monitor) = rig.monitor {
                monitor.receive(now, &mut TraceStep::default());
            }
            return;
        }
        let mut step = TraceStep {
            t: now.as_secs_f64(),
            robot: self.name.clone(),
            ..TraceStep::default()
        };
        if let Driven::Firmware { child: Some(c), .. } = &mut self.driven {
            if let Some(status) = c.exited() {
                self.failure = Some(c.exit_failure(status));
                step.events.push("firmware: process ended".into());
                self.end_step(now, step, pose);
                self.over_at = Some(now);
                return;
            }
        }
        let arrival = |sent: Duration, dir: Direction| {
            rig.wifi
                .and_then(|l| l.lock().ok().map(|mut l| l.arrival(sent, dir)))
                .unwrap_or(sent)
        };
        for (at, outcome) in &journal {
            let first = step.mocap.len();
            note_outcome(outcome, *at, &mut step.mocap, &mut step.events);
            if let (Some(link), fake_robotat::Outcome::Reply { .. }) = (rig.wifi, outcome) {
                if let Ok(mut link) = link.lock() {
                    link.annotate(*at, step.mocap.get_mut(first));
                }
            }
        }
        if let (Some(socket), Some(link)) = (rig.power_save, rig.wifi) {
            for mode in socket.receive(&mut step.events) {
                if let Ok(mut link) = link.lock() {
                    step.events.push(link.follow_app(mode));
                }
            }
        }
        let own = self.setup.agent;
        if !self.asked_for_another {
            if let Some(event) = asked_for_another_body(own, &self.others, &step.mocap) {
                self.asked_for_another = true;
                step.events.push(event);
            }
        }
        if !self.others.is_empty() && replied_with(own, &step.mocap) {
            // lock order: the Robotat, then the poses (as the servers take them)
            if let (Ok(mut robotat), Ok(mut poses)) = (robotat.lock(), poses.lock()) {
                let occlusions = robotat.occlusions(&mut *poses, now, own);
                step.hidden = HiddenSight::named(occlusions, &self.others);
            }
        }
        robotat_events(&self.seen, &counters, &mut step.events);
        let requests = counters.requests;
        self.seen = counters;
        let Some((events, serial_now)) = rig
            .core
            .lock()
            .ok()
            .map(|mut r| (r.drain_events(), r.counters()))
        else {
            self.failure = Some(FirmwareFailure::new(
                FailureKind::Crashed,
                "fake-3pi core poisoned",
            ));
            self.over_at = Some(now);
            return;
        };
        step.pose = [pose.x, pose.y, pose.theta];
        step.odometry = report_lines(&events);
        self.command_times.extend(command_times(&events));
        step.wheel = device_events(events, &mut step.events);
        if let Some(hung) = self
            .watchdog
            .as_mut()
            .and_then(|w| w.look(now, &serial_now, requests))
        {
            self.failure = Some(hung.failure);
            step.events.push(hung.event.into());
            self.end_step(now, step, pose);
            self.over_at = Some(now);
            return;
        }
        if let Some(client) = self.waypoint_client.as_mut() {
            if !self.feeder.all_sent() && client.connect_if_due(now, &mut step.events) {
                self.feeder.connected(start.elapsed());
            }
            if client.is_connected() {
                if let Some(bytes) = feed(&mut self.feeder, &mut self.recorder, now, &mut step) {
                    self.waypoints_on_air
                        .send(arrival(now, Direction::Downlink), bytes);
                }
            }
            while let Some(bytes) = self.waypoints_on_air.arrived(now) {
                client.send(bytes, &mut step.events);
            }
        }
        if let Driven::Pc(pc, wires) = &mut self.driven {
            if let Some(bytes) = feed(&mut self.feeder, &mut self.recorder, now, &mut step) {
                pc.waypoint(bytes);
            }
            pc.poll(now, wires, &mut step.events);
        }
        if let Some(monitor) = rig.monitor {
            monitor.receive(now, &mut step);
        }
        if self.end_step(now, step, pose) {
            self.over_at = Some(now);
        }
    }

    /// Hands the step (with the contacts that began) to the recorder; whether the run is over.
    fn end_step(&mut self, now: Duration, mut step: TraceStep, pose: TruePose) -> bool {
        step.events.append(&mut self.contacts);
        self.recorder
            .end_step(&self.setup.track, now, step, pose, &self.feeder)
    }

    /// Its end, the world's loop over at `now`.
    fn finish(self, now: Duration) -> Ended {
        Ended {
            duration: self.over_at.unwrap_or(now).min(self.setup.duration),
            recorded: self.recorder.finish(),
            waypoints_sent: self.feeder.sent(),
            failure: self.failure,
            command_times: self.command_times,
        }
    }
}

/// The next waypoint if due, recorded in the step.
fn feed(
    feeder: &mut RouteFeeder,
    recorder: &mut Recorder,
    now: Duration,
    step: &mut TraceStep,
) -> Option<[u8; 8]> {
    let bytes = feeder.poll(now)?;
    recorder.fed(bytes, step);
    Some(bytes)
}
