//! The run loop on the real clock: every [`TICK`] it reads what the Robotat server and
//! fake-3pi did, feeds waypoints (to the firmware's waypoint port, or to the PC), runs
//! the remote PC when it drives, reads telemetry, watches the firmware and hands the
//! step to the [`Recorder`], until the route is done, the time is up or the firmware
//! fails. On a modelled Wi-Fi link ([`crate::io::realtime::wifi`]) it holds each waypoint until the link
//! says it arrives, follows an ESP-IDF app's power-save reports and records each reply's
//! link times.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::SharedFake3pi;
use fake_robotat::Robotat;

use crate::io::process::FirmwareProcess;
use crate::io::realtime::links::WaypointClient;
use crate::io::realtime::poses::SharedPoses;
use crate::io::realtime::servers::TelemetryMonitor;
use crate::io::realtime::watchdog::{Watch, Watchdog};
use crate::io::realtime::wifi::{PowerSaveSocket, SharedRealLink};
use crate::io::remote_tcp::TcpWires;
use crate::model::failure::{FailureKind, FirmwareFailure};
use crate::model::feeder::RouteFeeder;
use crate::model::link::{Direction, InFlight};
use crate::model::recorder::{Recorded, Recorder};
use crate::model::remote::RemotePc;
use crate::model::setup::Setup;
use crate::model::step_events::{device_events, note_outcome, report_lines, robotat_events};
use crate::model::trace::TraceStep;

/// How often the runner looks at the world.
pub const TICK: Duration = Duration::from_millis(5);

/// Who drives the robot in a real-time run.
pub enum Driven<'a> {
    /// A firmware (a child process, or the bench ESP32) with its waypoint port.
    Firmware {
        waypoints: SocketAddr,
        child: Option<&'a mut FirmwareProcess>,
        watch: Watch,
    },
    /// The runner as the remote PC, over TCP.
    Pc(Box<RemotePc>, TcpWires),
}

/// The rig's parts the loop looks at.
pub struct Rig<'a> {
    pub start: Instant,
    pub core: &'a SharedFake3pi,
    pub poses: &'a SharedPoses,
    pub robotat: &'a Arc<Mutex<Robotat>>,
    pub monitor: &'a TelemetryMonitor,
    /// The Wi-Fi model between the firmware and the rig, if the run has one.
    pub wifi: Option<&'a SharedRealLink>,
    /// Where an ESP-IDF app reports `esp_wifi_set_ps`, if it can.
    pub power_save: Option<&'a PowerSaveSocket>,
}

/// How a run ended: its run time, what was recorded, the waypoints sent and the failure.
pub struct Ended {
    pub duration: Duration,
    pub recorded: Recorded,
    pub waypoints_sent: usize,
    pub failure: Option<FirmwareFailure>,
}

/// Runs the loop until the route is done, the time is up or the firmware fails.
pub fn drive(
    setup: &Setup,
    rig: Rig,
    driven: Driven,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Ended {
    let Rig {
        start,
        core,
        poses,
        robotat,
        monitor,
        wifi,
        power_save,
    } = rig;
    let arrival = |sent: Duration, dir: Direction| {
        wifi.and_then(|l| l.lock().ok().map(|mut l| l.arrival(sent, dir)))
            .unwrap_or(sent)
    };
    let mut waypoints_on_air: InFlight<[u8; 8]> = InFlight::new();
    let mut feeder = RouteFeeder::new(&setup.route, setup.feed_speed);
    let mut recorder = Recorder::new(setup);
    let mut seen = fake_robotat::Counters::default();
    let mut failure = None;
    let (mut child, mut waypoint_client, mut watchdog, mut pc) = match driven {
        Driven::Firmware {
            waypoints,
            child,
            watch,
        } => (
            child,
            Some(WaypointClient::new(waypoints)),
            Some(Watchdog::new(watch)),
            None,
        ),
        Driven::Pc(pc, wires) => {
            // The PC is its own route sender.
            feeder.connected(Duration::ZERO);
            (None, None, None, Some((pc, wires)))
        }
    };
    let advance = |now: Duration| poses.lock().ok().and_then(|mut p| p.advance(now));
    let mut now = start.elapsed();
    while now <= setup.duration {
        let mut step = TraceStep {
            t: now.as_secs_f64(),
            ..TraceStep::default()
        };
        if let Some(c) = child.as_mut() {
            if let Some(status) = c.exited() {
                failure = Some(c.exit_failure(status));
                step.events.push("firmware: process ended".into());
                let pose = advance(now).unwrap_or(setup.start);
                recorder.end_step(&setup.track, now, step, pose, &feeder);
                break;
            }
        }
        // One lock at a time: the Robotat server locks the poses (and the robot) inside its own lock.
        let (counters, journal) = robotat
            .lock()
            .map(|mut r| (r.counters(), r.take_journal()))
            .unwrap_or_default();
        for (at, outcome) in &journal {
            let first = step.mocap.len();
            note_outcome(outcome, *at, &mut step.mocap, &mut step.events);
            if let (Some(link), fake_robotat::Outcome::Reply { .. }) = (wifi, outcome) {
                if let Ok(mut link) = link.lock() {
                    link.annotate(*at, step.mocap.get_mut(first));
                }
            }
        }
        if let (Some(socket), Some(link)) = (power_save, wifi) {
            for mode in socket.receive(&mut step.events) {
                if let Ok(mut link) = link.lock() {
                    step.events.push(link.follow_app(mode));
                }
            }
        }
        robotat_events(&seen, &counters, &mut step.events);
        let requests = counters.requests;
        seen = counters;
        let Some(pose) = advance(now) else {
            failure = Some(FirmwareFailure::new(
                FailureKind::Crashed,
                "fake-3pi core poisoned",
            ));
            break;
        };
        let Some((events, serial_now)) = core
            .lock()
            .ok()
            .map(|mut r| (r.drain_events(), r.counters()))
        else {
            failure = Some(FirmwareFailure::new(
                FailureKind::Crashed,
                "fake-3pi core poisoned",
            ));
            break;
        };
        step.pose = [pose.x, pose.y, pose.theta];
        step.odometry = report_lines(&events);
        step.wheel = device_events(events, &mut step.events);
        if let Some(hung) = watchdog
            .as_mut()
            .and_then(|w| w.look(now, &serial_now, requests))
        {
            failure = Some(hung.failure);
            step.events.push(hung.event.into());
            recorder.end_step(&setup.track, now, step, pose, &feeder);
            break;
        }
        if let Some(client) = waypoint_client.as_mut() {
            if !feeder.all_sent() && client.connect_if_due(now, &mut step.events) {
                feeder.connected(start.elapsed());
            }
            if client.is_connected() {
                if let Some(bytes) = feed(&mut feeder, &mut recorder, now, &mut step) {
                    waypoints_on_air.send(arrival(now, Direction::Downlink), bytes);
                }
            }
            while let Some(bytes) = waypoints_on_air.arrived(now) {
                client.send(bytes, &mut step.events);
            }
        }
        if let Some((pc, wires)) = pc.as_mut() {
            if let Some(bytes) = feed(&mut feeder, &mut recorder, now, &mut step) {
                pc.waypoint(bytes);
            }
            pc.poll(now, wires, &mut step.events);
        }
        monitor.receive(now, &mut step);
        if recorder.end_step(&setup.track, now, step, pose, &feeder) {
            break;
        }
        if let Some(signal) = crate::io::signals::interrupted() {
            let event = format!("runner: {} received, ending the run", signal.name());
            recorder.event(now, pose, event);
            break;
        }
        progress(&crate::io::progress::Status {
            t: now,
            waypoints_sent: feeder.sent(),
            sample: recorder.last_sample(),
        });
        let next = now + TICK;
        if let Some(wait) = next.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        now = start.elapsed();
    }
    Ended {
        duration: now.min(setup.duration),
        recorded: recorder.finish(),
        waypoints_sent: feeder.sent(),
        failure,
    }
}

/// The next waypoint if due, recorded in the step and the goal series.
fn feed(
    feeder: &mut RouteFeeder,
    recorder: &mut Recorder,
    now: Duration,
    step: &mut TraceStep,
) -> Option<[u8; 8]> {
    let bytes = feeder.poll(now)?;
    recorder.fed(now, bytes, step);
    Some(bytes)
}
