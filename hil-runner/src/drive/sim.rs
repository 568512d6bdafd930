//! The run on the virtual clock: event-driven and deterministic. The
//! firmware is the reference firmware in-process or an ESP-IDF app built for
//! the host ([`IdfApp`], a child process on the rig's clock); either way it
//! sees the same plant. Each step jumps to the earliest of the firmware's
//! next wakeup, the next Robotat reply's arrival, fake-3pi's next deadline,
//! the feeder's next waypoint and the next metrics sample; moves the physics
//! there; carries the bytes across the links; and polls whoever has work. The
//! same loop paces itself to the wall clock for `--clock real` (reference
//! firmware only). Several robots share the loop: one clock, one platform Robotat, bodies
//! that meet ([`run_world`]); one robot is the world of one.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use fake_3pi::Fake3pi;
use fake_robotat::Robotat;
use robotat_firmware::Firmware;

use crate::error::RunError;
use crate::io::idf_app::IdfApp;
use crate::model::bodies::{Bodies, WorldFigures};
use crate::model::failure::FirmwareFailure;
use crate::model::feeder::RouteFeeder;
use crate::model::link::WifiLink;
use crate::model::plant::Plant;
use crate::model::record::Record;
use crate::model::recorder::Recorder;
use crate::model::remote::in_process::InProcessSession;
use crate::model::remote::RemotePc;
use crate::model::scenario::{Control, WorldSection};
use crate::model::setup::Setup;
use crate::model::step_events::{
    asked_for_another_body, command_times, device_events, firmware_events, parked_event,
    replied_with,
};
use crate::model::target::ClockKind;
use crate::model::trace::{HiddenSight, TraceStep};
use crate::model::world::{Platform, PoseHistory, Poses};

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
    /// None: the robot stands where it started (a parked robot, an obstacle).
    Parked,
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

/// One robot of a world: its name (none for a one-robot run), its set-up and its firmware.
pub struct WorldRobot<'a> {
    pub name: Option<String>,
    pub setup: &'a Setup,
    pub onboard: OnboardFirmware,
}

/// What a world's run recorded: each robot's record, in order, and the world's figures.
pub struct WorldRecord {
    pub robots: Vec<Record>,
    pub world: WorldFigures,
}

/// Runs `setup` on the virtual clock; `progress` is told where the run is at each step.
/// On the real clock each step waits for its wall time.
pub fn run(
    setup: &Setup,
    onboard: OnboardFirmware,
    clock: ClockKind,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Result<Record, RunError> {
    let robot = WorldRobot {
        name: None,
        setup,
        onboard,
    };
    let mut record = run_world(vec![robot], &WorldSection::default(), clock, progress)?;
    Ok(record.robots.remove(0))
}

/// One robot's part of the loop.
struct Robot<'a> {
    name: Option<String>,
    setup: &'a Setup,
    plant: Plant,
    feeder: RouteFeeder,
    /// None: a parked robot, no firmware.
    driver: Option<Driver>,
    recorder: Recorder,
    feeder_connected: bool,
    failure: Option<FirmwareFailure>,
    /// Its run is over (route completed, a verdict, its firmware failed) at this time: it is
    /// no longer recorded; a firmware still alive goes on driving its robot.
    over_at: Option<Duration>,
    /// Events waiting for the robot's next step (the contacts that began; a parked robot's
    /// word that it stands there, so its body is in the trace from the start).
    pending: Vec<String>,
    /// The other robots' rigid bodies and names, and whether this robot was already seen
    /// asking for one of them instead of its own.
    others: Vec<(u32, String)>,
    asked_for_another: bool,
    /// When its 32U4 took each wheel command (s).
    command_times: Vec<f64>,
}

/// Runs every robot of `robots` in one world on one clock (the virtual clock, or paced
/// to the wall clock for `--clock real`): one platform Robotat answers all of them, their
/// bodies meet (`world`), and the run ends when every robot's run is over.
pub fn run_world(
    robots: Vec<WorldRobot<'_>>,
    world: &WorldSection,
    clock: ClockKind,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Result<WorldRecord, RunError> {
    let wall_start = Instant::now();
    let first = robots.first().expect("a world has a robot").setup;
    let robotat = Robotat::new(first.robotat.clone(), first.seeds.robotat)
        .map_err(|e| RunError::Config(format!("mocap: {e}")))?;
    let histories = robots
        .iter()
        .map(|r| PoseHistory::new(r.setup.agent, Duration::ZERO, r.setup.start))
        .collect();
    let mut platform = Platform {
        robotat,
        poses: Poses::new(histories),
    };
    let names: Vec<String> = robots
        .iter()
        .map(|r| r.name.clone().unwrap_or_default())
        .collect();
    let mut bodies = Bodies::new(names, world.robot_diameter_m, world.near_miss_m);
    let bodies_of: Vec<(u32, String)> = robots
        .iter()
        .map(|r| (r.setup.agent, r.name.clone().unwrap_or_default()))
        .collect();
    let mut fleet = Vec::with_capacity(robots.len());
    for r in robots {
        let mut robot = Robot::start(r)?;
        robot.others = bodies_of
            .iter()
            .filter(|(agent, _)| *agent != robot.setup.agent)
            .cloned()
            .collect();
        fleet.push(robot);
    }
    let end = first.duration;
    let mut t = Duration::ZERO;
    let mut steps_here = 0;
    loop {
        if clock == ClockKind::Real {
            if let Some(wait) = t.checked_sub(wall_start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        for r in &mut fleet {
            r.plant.now = t;
            r.plant.robot.advance(t);
        }
        let close = fleet.len() > 1 && meet(&mut bodies, &mut fleet, t);
        for (i, r) in fleet.iter().enumerate() {
            platform.poses.record(i, t, r.plant.robot.true_pose());
        }
        // a robot with nothing due now (another robot's instant) is not stepped; its pending
        // events wait for its next step
        for r in &mut fleet {
            if r.next_due().map_or(true, |due| due <= t) || !r.pending.is_empty() {
                r.step(t, &mut platform);
            }
        }
        let interrupted = crate::io::signals::interrupted().is_some();
        // parked robots (no firmware) never end a run by themselves
        let driven = || fleet.iter().filter(|r| r.driver.is_some());
        if interrupted || driven().all(|r| r.over_at.is_some()) {
            break;
        }
        let next = fleet
            .iter()
            .flat_map(|r| r.next_due())
            .chain(close.then_some(t + Bodies::CLOSE_STEP))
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
            let lead = &fleet[0];
            progress(&crate::io::progress::Status {
                t,
                waypoints_sent: lead.feeder.sent(),
                sample: lead.recorder.last_sample(),
            });
        }
    }
    let records = fleet.into_iter().map(|r| r.finish(t)).collect();
    Ok(WorldRecord {
        robots: records,
        world: bodies.finish(),
    })
}

/// The bodies meet at `t`: those that overlap are pushed apart (their wheels slip) and the
/// contacts that began become events of both robots. Returns whether two are close.
fn meet(bodies: &mut Bodies, fleet: &mut [Robot<'_>], t: Duration) -> bool {
    let positions: Vec<(f64, f64)> = fleet
        .iter()
        .map(|r| {
            let p = r.plant.robot.true_pose();
            (p.x, p.y)
        })
        .collect();
    let (moved, contacts, close) = bodies.step(t.as_secs_f64(), &positions);
    for (r, (dx, dy)) in fleet.iter_mut().zip(moved) {
        if dx != 0.0 || dy != 0.0 {
            r.plant.robot.displace(dx, dy);
        }
    }
    for c in contacts {
        for r in fleet.iter_mut() {
            if let Some(event) = r.name.as_deref().and_then(|name| c.event_for(name)) {
                r.pending.push(event);
            }
        }
    }
    close
}

impl<'a> Robot<'a> {
    fn start(r: WorldRobot<'a>) -> Result<Robot<'a>, RunError> {
        let setup = r.setup;
        let robot = Fake3pi::new(setup.robot.clone(), setup.start, setup.seeds.robot);
        let link = WifiLink::new(setup.link, setup.seeds.link);
        let driver = match (setup.control, r.onboard) {
            (_, OnboardFirmware::Parked) => None,
            (Control::Remote, _) => Some(Driver::Remote(
                Box::new(RemotePc::new(&setup.remote, setup.speed)),
                InProcessSession::default(),
            )),
            (Control::Onboard, OnboardFirmware::Reference) => Some(Driver::Onboard(Box::new(
                Firmware::new(setup.firmware.clone()),
            ))),
            (Control::Onboard, OnboardFirmware::Idf { exe, gdb }) => {
                Some(Driver::Idf(Box::new(IdfApp::start(&exe, gdb)?)))
            }
        };
        let pending = match driver {
            None => vec![parked_event(setup.start)],
            Some(_) => Vec::new(),
        };
        Ok(Robot {
            name: r.name,
            setup,
            plant: Plant::new(robot, link),
            feeder: RouteFeeder::new(&setup.route, setup.feed_speed),
            driver,
            recorder: Recorder::new(setup),
            // The reference firmware and the PC read their waypoint port from the first
            // instant; an app's port takes the feeder once it listens.
            feeder_connected: false,
            failure: None,
            over_at: None,
            pending,
            others: Vec::new(),
            asked_for_another: false,
            command_times: Vec::new(),
        })
    }

    /// When this robot next needs the loop: its firmware's wakeup, a packet's arrival, its
    /// 32U4's deadline, the next waypoint, the next metrics sample (while recorded).
    fn next_due(&self) -> Option<Duration> {
        let alive = self.failure.is_none();
        [
            self.driver
                .as_ref()
                .filter(|_| alive)
                .and_then(Driver::next_wakeup),
            self.plant.next_arrival(),
            self.plant.robot.next_deadline(),
            self.feeder.next_due().filter(|_| self.driver.is_some()),
            self.recorder
                .next_sample()
                .filter(|_| self.over_at.is_none()),
        ]
        .into_iter()
        .flatten()
        .min()
    }

    /// One step at `t`: serial bytes, the feeder, the firmware's polls, the links; recorded
    /// while its run is not over.
    fn step(&mut self, t: Duration, platform: &mut Platform) {
        let plant = &mut self.plant;
        let pose = plant.robot.true_pose();
        let listens = !matches!(self.driver, Some(Driver::Remote(..)) | None);
        let mut odometry = drain_serial(plant, listens);
        let port_open = self
            .driver
            .as_ref()
            .is_some_and(|d| self.failure.is_none() && d.waypoint_port_open());
        if !self.feeder_connected && port_open {
            self.feeder.connected(t);
            self.feeder_connected = true;
        }
        let mut record = TraceStep {
            t: t.as_secs_f64(),
            robot: self.name.clone(),
            pose: [pose.x, pose.y, pose.theta],
            ..TraceStep::default()
        };
        let fed = self.feeder.poll(t).filter(|_| self.driver.is_some());
        if let Some(bytes) = fed {
            self.recorder.fed(bytes, &mut record);
            match &mut self.driver {
                Some(Driver::Onboard(_) | Driver::Idf(_)) => plant.waypoint_from_feeder(bytes),
                Some(Driver::Remote(pc, _)) => pc.waypoint(bytes),
                None => {}
            }
        }
        match &mut self.driver {
            _ if self.failure.is_some() => {}
            None => {}
            Some(Driver::Onboard(fw)) => {
                plant.deliver_replies(platform);
                let before = fw.state();
                for _ in 0..MAX_POLLS_PER_STEP {
                    plant.step.delivered = false;
                    fw.poll(t, &mut plant.io);
                    plant.carry(platform);
                    odometry = odometry.or(drain_serial(plant, true));
                    if !plant.step.delivered {
                        break;
                    }
                }
                firmware_events(&before, &fw.state(), &mut plant.step.events);
            }
            Some(Driver::Idf(app)) => {
                plant.deliver_replies(platform);
                for _ in 0..MAX_POLLS_PER_STEP {
                    plant.step.delivered = false;
                    if let Err(f) = app.poll(t, &mut plant.io) {
                        self.failure = Some(f);
                    }
                    if let Some(mode) = app.take_power_save() {
                        let event = plant.link.follow_app(mode);
                        plant.step.events.push(event);
                    }
                    plant.carry(platform);
                    odometry = odometry.or(drain_serial(plant, true));
                    if self.failure.is_some() || !plant.step.delivered {
                        break;
                    }
                }
                plant.step.events.extend(app.take_events());
            }
            Some(Driver::Remote(pc, session)) => {
                let (mut wires, events) = session.wires(plant, platform);
                pc.poll(t, &mut wires, events);
            }
        }
        let mut step = plant.take_step();
        let events = plant.robot.drain_events();
        self.command_times.extend(command_times(&events));
        record.wheel = device_events(events, &mut step.events);
        record.mocap = step.mocap;
        record.odometry = odometry;
        record.telemetry = step.telemetry;
        step.events.append(&mut self.pending);
        if !self.asked_for_another {
            if let Some(event) =
                asked_for_another_body(self.setup.agent, &self.others, &record.mocap)
            {
                self.asked_for_another = true;
                step.events.push(event);
            }
        }
        if !self.others.is_empty() && replied_with(self.setup.agent, &record.mocap) {
            let occlusions = platform
                .robotat
                .occlusions(&mut platform.poses, t, self.setup.agent);
            record.hidden = HiddenSight::named(occlusions, &self.others);
        }
        record.events = step.events;
        if self.over_at.is_some() {
            return;
        }
        let over = self
            .recorder
            .end_step(&self.setup.track, t, record, pose, &self.feeder);
        if over || self.failure.is_some() {
            self.over_at = Some(t);
        }
    }

    /// Its record at the end of the world's run at `t`.
    fn finish(self, t: Duration) -> Record {
        let mut failure = self.failure;
        let mut console = None;
        let mut console_lines = None;
        if let Some(Driver::Idf(app)) = self.driver {
            let (late, output, log, lines) = app.finish();
            failure = failure.or(late).map(|f| f.with_output(&output));
            console = Some(log);
            console_lines = Some(lines);
        }
        let recorded = self.recorder.finish();
        if console.is_none() && self.setup.control == Control::Onboard {
            // the in-process reference firmware's log: what it counted, when
            let lines = firmware_lines(&recorded.trace);
            console = Some(firmware_log(&lines));
            console_lines = Some(lines);
        }
        let mut record = Record::new(
            self.over_at.unwrap_or(t),
            recorded,
            self.feeder.sent(),
            self.plant.mocap_counts,
            self.plant.robot.counters().into(),
            failure,
        );
        record.console = console;
        record.console_lines = console_lines;
        record.command_times = self.command_times;
        record
    }
}

/// The reference firmware's own events as console lines, timed by their step: its start, its
/// connections to the Robotat and what it counted.
fn firmware_lines(trace: &[TraceStep]) -> Vec<crate::model::console::ConsoleLine> {
    let start = crate::model::console::ConsoleLine {
        t: 0.0,
        text: "firmware: reference firmware started (in the rig's process: its own events follow)"
            .into(),
    };
    let own = trace.iter().flat_map(|s| {
        s.events.iter().filter_map(move |e| {
            let text = match e.as_str() {
                "robotat: firmware connected" => "firmware: connected to the Robotat".into(),
                "robotat: firmware disconnected" => {
                    "firmware: disconnected from the Robotat".into()
                }
                e if e.starts_with("firmware: ") => e.to_string(),
                _ => return None,
            };
            Some(crate::model::console::ConsoleLine { t: s.t, text })
        })
    });
    std::iter::once(start).chain(own).collect()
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
