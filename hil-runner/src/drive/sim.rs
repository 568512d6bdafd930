//! The run on the virtual clock: event-driven and deterministic. The
//! firmware is the reference firmware in-process or an ESP-IDF app built for
//! the host ([`IdfApp`], a child process on the rig's clock); either way it
//! sees the same plant. Each step jumps to the earliest of the firmware's
//! next wakeup, the next Robotat reply's arrival, fake-3pi's next deadline,
//! the feeder's next waypoint and the next metrics sample; moves the physics
//! there; carries the bytes across the links; and polls whoever has work. The
//! same loop paces itself to the wall clock for `--clock real` (reference
//! firmware only).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use fake_3pi::Fake3pi;
use fake_robotat::Robotat;
use robotat_firmware::Firmware;

use crate::error::RunError;
use crate::io::idf_app::IdfApp;
use crate::model::feeder::RouteFeeder;
use crate::model::link::WifiLink;
use crate::model::plant::Plant;
use crate::model::record::Record;
use crate::model::recorder::Recorder;
use crate::model::remote::in_process::InProcessSession;
use crate::model::remote::RemotePc;
use crate::model::scenario::Control;
use crate::model::setup::Setup;
use crate::model::step_events::{device_events, firmware_events};
use crate::model::target::ClockKind;
use crate::model::trace::TraceStep;
use crate::model::world::PoseHistory;

/// Polls of the firmware within one step while bytes keep arriving.
const MAX_POLLS_PER_STEP: usize = 8;
/// Steps in a row at the same instant before the run is declared stalled.
const MAX_STEPS_AT_ONE_INSTANT: usize = 10_000;

/// The firmware on board, for onboard-control scenarios.
pub enum OnboardFirmware {
    /// The reference firmware, in-process.
    Reference,
    /// An ESP-IDF app's host build; `gdb` starts it waiting for a debugger.
    Idf { exe: PathBuf, gdb: bool },
}

/// Who drives the robot.
enum Driver {
    Onboard(Box<Firmware>),
    Idf(Box<IdfApp>),
    Remote(Box<RemotePc>, InProcessSession),
}

impl Driver {
    /// When it next wants to run by itself.
    fn next_wakeup(&self) -> Option<Duration> {
        match self {
            Driver::Onboard(fw) => Some(fw.next_wakeup()),
            Driver::Idf(app) => app.next_wakeup(),
            Driver::Remote(pc, _) => Some(pc.next_wakeup()),
        }
    }

    /// Whether the waypoint port takes the feeder's connection.
    fn waypoint_port_open(&self) -> bool {
        match self {
            Driver::Idf(app) => app.waypoint_port_open(),
            Driver::Onboard(_) | Driver::Remote(..) => true,
        }
    }
}

/// Runs `setup` on the virtual clock; `progress` is told where the run is at each step.
/// On the real clock each step waits for its wall time.
pub fn run(
    setup: &Setup,
    onboard: OnboardFirmware,
    clock: ClockKind,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Result<Record, RunError> {
    let wall_start = Instant::now();
    let robot = Fake3pi::new(setup.robot.clone(), setup.start, setup.seeds.robot);
    let robotat = Robotat::new(setup.robotat.clone(), setup.seeds.robotat)
        .map_err(|e| RunError::Config(format!("mocap: {e}")))?;
    let poses = PoseHistory::new(setup.agent, Duration::ZERO, setup.start);
    let link = WifiLink::new(setup.link, setup.seeds.link);
    let mut plant = Plant::new(robot, robotat, poses, link);
    let mut feeder = RouteFeeder::new(&setup.route, setup.feed_speed);
    let mut driver = match (setup.control, onboard) {
        (Control::Remote, _) => Driver::Remote(
            Box::new(RemotePc::new(&setup.remote, setup.speed)),
            InProcessSession::default(),
        ),
        (Control::Onboard, OnboardFirmware::Reference) => {
            Driver::Onboard(Box::new(Firmware::new(setup.firmware.clone())))
        }
        (Control::Onboard, OnboardFirmware::Idf { exe, gdb }) => {
            Driver::Idf(Box::new(IdfApp::start(&exe, gdb)?))
        }
    };
    // The reference firmware and the PC read their waypoint port from the
    // first instant; an app's port takes the feeder once it listens.
    let mut feeder_connected = false;
    let mut failure: Option<String> = None;
    let end = setup.duration;
    let mut recorder = Recorder::new(setup);
    let mut t = Duration::ZERO;
    let mut steps_here = 0;
    loop {
        if clock == ClockKind::Real {
            if let Some(wait) = t.checked_sub(wall_start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        plant.now = t;
        plant.robot.advance(t);
        let pose = plant.robot.true_pose();
        plant.poses.record(t, pose);
        let mut odometry = drain_serial(&mut plant, !matches!(driver, Driver::Remote(..)));
        if !feeder_connected && driver.waypoint_port_open() {
            feeder.connected(t);
            feeder_connected = true;
        }
        let mut record = TraceStep {
            t: t.as_secs_f64(),
            pose: [pose.x, pose.y, pose.theta],
            ..TraceStep::default()
        };
        if let Some(bytes) = feeder.poll(t) {
            recorder.fed(t, bytes, &mut record);
            match &mut driver {
                Driver::Onboard(_) | Driver::Idf(_) => plant.waypoint_from_feeder(bytes),
                Driver::Remote(pc, _) => pc.waypoint(bytes),
            }
        }
        match &mut driver {
            Driver::Onboard(fw) => {
                plant.deliver_replies();
                let before = fw.state();
                for _ in 0..MAX_POLLS_PER_STEP {
                    plant.step.delivered = false;
                    fw.poll(t, &mut plant.io);
                    plant.carry();
                    odometry = odometry.or(drain_serial(&mut plant, true));
                    if !plant.step.delivered {
                        break;
                    }
                }
                firmware_events(&before, &fw.state(), &mut plant.step.events);
            }
            Driver::Idf(app) => {
                plant.deliver_replies();
                for _ in 0..MAX_POLLS_PER_STEP {
                    plant.step.delivered = false;
                    if let Err(f) = app.poll(t, &mut plant.io) {
                        failure = Some(f);
                    }
                    if let Some(mode) = app.take_power_save() {
                        let event = plant.link.follow_app(mode);
                        plant.step.events.push(event);
                    }
                    plant.carry();
                    odometry = odometry.or(drain_serial(&mut plant, true));
                    if failure.is_some() || !plant.step.delivered {
                        break;
                    }
                }
                plant.step.events.extend(app.take_events());
            }
            Driver::Remote(pc, session) => {
                let (mut wires, events) = session.wires(&mut plant);
                pc.poll(t, &mut wires, events);
            }
        }
        let mut step = plant.take_step();
        record.wheel = device_events(plant.robot.drain_events(), &mut step.events);
        record.mocap = step.mocap;
        record.odometry = odometry;
        record.telemetry = step.telemetry;
        record.events = step.events;
        let over = recorder.end_step(&setup.track, t, record, pose, &feeder);
        if over || failure.is_some() || crate::io::signals::interrupted().is_some() {
            break;
        }
        let next = [
            driver.next_wakeup(),
            plant.next_arrival(),
            plant.robot.next_deadline(),
            feeder.next_due(),
            recorder.next_sample(),
        ]
        .into_iter()
        .flatten()
        .min();
        let Some(next) = next.filter(|n| *n <= end) else {
            break;
        };
        if next <= t {
            steps_here += 1;
            if steps_here > MAX_STEPS_AT_ONE_INSTANT {
                return Err(RunError::Stalled(format!(
                    "no progress past t = {:.6} s",
                    t.as_secs_f64()
                )));
            }
        } else {
            steps_here = 0;
            t = next;
            progress(&crate::io::progress::Status {
                t,
                waypoints_sent: feeder.sent(),
                sample: recorder.last_sample(),
            });
        }
    }
    let mut console = None;
    let mut console_lines = None;
    if let Driver::Idf(app) = driver {
        let (late, output, log, lines) = app.finish();
        failure = failure.or(late).map(|f| f + &output);
        console = Some(log);
        console_lines = Some(lines);
    }
    let recorded = recorder.finish();
    if console.is_none() && setup.control == Control::Onboard {
        // the in-process reference firmware's log: what it counted, when
        let lines = firmware_lines(&recorded.trace);
        console = Some(firmware_log(&lines));
        console_lines = Some(lines);
    }
    let mut record = Record::new(
        t,
        recorded,
        feeder.sent(),
        plant.robotat.counters().into(),
        plant.robot.counters().into(),
        failure,
    );
    record.console = console;
    record.console_lines = console_lines;
    Ok(record)
}

/// The reference firmware's own events as console lines, timed by their step.
fn firmware_lines(trace: &[TraceStep]) -> Vec<crate::model::console::ConsoleLine> {
    trace
        .iter()
        .flat_map(|s| {
            s.events
                .iter()
                .filter(|e| e.starts_with("firmware: "))
                .map(move |e| crate::model::console::ConsoleLine {
                    t: s.t,
                    text: e.clone(),
                })
        })
        .collect()
}

/// The reference firmware's console lines as its log, one line each with its run time.
fn firmware_log(lines: &[crate::model::console::ConsoleLine]) -> String {
    lines
        .iter()
        .map(|l| format!("{:9.3} {}\n", l.t, l.text))
        .collect()
}

/// Moves what fake-3pi wrote by now onto the serial line (to the firmware
/// when one listens: on the agent port nobody does) and returns it as text.
fn drain_serial(plant: &mut Plant, to_firmware: bool) -> Option<String> {
    let mut text: Option<String> = None;
    while let Some(bytes) = plant.robot.poll_transmit(plant.now) {
        text.get_or_insert_with(String::new)
            .push_str(&String::from_utf8_lossy(&bytes));
        if to_firmware {
            plant.serial_from_robot(&bytes);
        }
    }
    text
}
