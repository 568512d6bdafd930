//! Real-time runs of firmware outside the runner's process: a host-built executable
//! (`exec:`), an ESP-IDF app built for the host (`idf:`) or a real ESP32 on the bench
//! (`bench`) — one robot, or several on one platform, mixed freely.
//!
//! The rig's parts run on their real adapters (`crate::io::realtime`: `servers`): one
//! fake-robotat core (one camera model, every robot's rigid body) answering on a tokio server
//! per robot (127.0.0.1:0, or the bench address), its sessions tagged by robot; each robot its
//! own fake-3pi on a pty (or the bench's serial device), its telemetry monitor on a UDP
//! socket, and the route feeder as a TCP client of its firmware's waypoint port (`links`). Each
//! firmware process is told where its wires are (`wiring`) and supervised
//! ([`crate::io::process`]); the run loop ([`crate::drive::run_loop`]) watches them
//! (`watchdog`): an exit or 2 s without any wheel command or pose request ends that robot's run
//! with the failure recorded (exit code 3). The Robotat answers with the pose at each frame's
//! time (`poses`). Between a host-run firmware and the rig sits the virtual clock's Wi-Fi model
//! (`wifi`), one link per robot. Remote control scenarios on the real clock run the PC
//! ([`crate::model::remote::RemotePc`]) here too, on real TCP to fake-robotat and to fake-3pi's
//! agent port ([`crate::io::remote_tcp`]).

use std::net::SocketAddr;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{Running, SharedFake3pi};
use fake_3pi::Fake3pi;
use fake_robotat::Robotat;

use crate::drive::run_loop::{Driven, Ended, LoopRobot, Rig, World};
use crate::drive::sim::WorldRecord;
use crate::error::RunError;
use crate::io::process::{FirmwareProcess, LineClock};
use crate::io::realtime::poses::{LivePoses, SharedPoses};
use crate::io::realtime::servers::{RobotatServer, TelemetryMonitor, TelemetryStation};
use crate::io::realtime::watchdog::Watch;
use crate::io::realtime::wifi::{PowerSaveSocket, RealLink, SharedRealLink};
use crate::io::realtime::wiring::{FirmwareConfigFile, Settings, Wiring};
use crate::io::remote_tcp::TcpWires;
use crate::io::scheduling;
use crate::io::serial_console::SerialConsole;
use crate::model::bodies::Bodies;
use crate::model::host::{HostOptions, HostScheduling};
use crate::model::record::Record;
use crate::model::remote::RemotePc;
use crate::model::scenario::{Control, WorldSection};
use crate::model::setup::Setup;
use crate::model::target::FirmwareTarget;

/// What a robot of a real-clock run runs.
#[derive(Clone, Debug)]
pub enum RealFirmware {
    /// `exec:CMD`, its placeholders filled in per robot.
    Exec(String),
    /// A host-built ESP-IDF app: its executable.
    Idf(PathBuf),
    /// The ESP32 on the bench (the scenario's `[bench]` wiring).
    Bench,
    /// No firmware process: the remote PC drives the robot (`control = "remote"`).
    Pc,
    /// None: the robot stands where it started.
    Parked,
}

impl RealFirmware {
    /// `target` for the real clock, building an ESP-IDF app with the default configuration;
    /// `None` for the in-process reference firmware, which is not a process.
    pub fn of(target: &FirmwareTarget) -> Result<Option<RealFirmware>, RunError> {
        Ok(match target {
            FirmwareTarget::Reference => None,
            FirmwareTarget::Exec(cmd) => Some(RealFirmware::Exec(cmd.clone())),
            FirmwareTarget::Bench => Some(RealFirmware::Bench),
            FirmwareTarget::Idf(dir) => {
                Some(RealFirmware::Idf(idf_host::build(dir).map_err(|e| {
                    RunError::Setup(format!("idf build {}: {e}", dir.display()))
                })?))
            }
        })
    }
}

/// One robot of a real-clock world: its name (none for a one-robot run), set-up and firmware.
pub struct RealRobot<'a> {
    pub name: Option<String>,
    pub setup: &'a Setup,
    pub firmware: RealFirmware,
    /// Its lab address on loopback, the source of its packets (a fleet's robots; a lone
    /// robot has none).
    pub address: Option<std::net::Ipv4Addr>,
}

/// Runs `target` on the real clock.
pub fn run(
    setup: &Setup,
    target: &FirmwareTarget,
    host: HostOptions,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Result<Record, RunError> {
    // The executable first: a build may take a while and must not eat run time.
    let firmware = match setup.control {
        Control::Remote => RealFirmware::Pc,
        Control::Onboard => RealFirmware::of(target)?.ok_or_else(|| {
            RunError::Config("the reference firmware runs in-process, not as a process".into())
        })?,
    };
    let robot = RealRobot {
        name: None,
        setup,
        firmware,
        address: None,
    };
    let mut recorded = run_world(vec![robot], &WorldSection::default(), host, progress)?;
    Ok(recorded.robots.remove(0))
}

/// Runs every robot of `robots` on the real clock in one world: one Robotat core answers all
/// of them (a server per robot, its sessions tagged by robot), their bodies meet (`world`),
/// one loop drives them all, and the run ends when every robot's run is over.
pub fn run_world(
    robots: Vec<RealRobot<'_>>,
    world: &WorldSection,
    host: HostOptions,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
) -> Result<WorldRecord, RunError> {
    let first = robots.first().expect("a world has a robot").setup;
    let start = Instant::now();
    let cores: Vec<SharedFake3pi> = robots
        .iter()
        .map(|r| {
            let s = r.setup;
            let mut config = s.robot.clone();
            // the bench's serial device has a real wire: its time is not modelled twice
            config.wire_timing &= !matches!(r.firmware, RealFirmware::Bench);
            Arc::new(Mutex::new(Fake3pi::new(config, s.start, s.seeds.robot)))
        })
        .collect();
    let poses: SharedPoses = Arc::new(Mutex::new(LivePoses::of(
        robots
            .iter()
            .zip(&cores)
            .map(|(r, core)| (core.clone(), r.setup.agent, r.setup.start))
            .collect(),
    )));
    let mut robotat_core = Robotat::new(first.robotat.clone(), first.seeds.robotat)
        .map_err(|e| RunError::Config(format!("mocap: {e}")))?;
    // the servers answer on their own threads: the journal gives the trace every reply
    robotat_core.keep_journal();
    let robotat = Arc::new(Mutex::new(robotat_core));
    // the monitor PC: one socket for every robot on loopback (a bench ESP32 sends to its own)
    let monitor = TelemetryMonitor::start("127.0.0.1:0", start)
        .map_err(|e| RunError::Setup(format!("telemetry monitor 127.0.0.1:0: {e}")))?;
    let mut wired = Vec::with_capacity(robots.len());
    for (tag, (r, core)) in (0u32..).zip(robots.iter().zip(&cores)) {
        let shared = Shared {
            core,
            poses: &poses,
            robotat: &robotat,
            monitor: &monitor,
            start,
            tag,
        };
        wired.push(Wired::start(r, shared, host)?);
    }
    let names = robots
        .iter()
        .map(|r| r.name.clone().unwrap_or_default())
        .collect();
    let bodies = Bodies::new(names, world.robot_diameter_m, world.near_miss_m);
    let bodies_of: Vec<(u32, String)> = robots
        .iter()
        .map(|r| (r.setup.agent, r.name.clone().unwrap_or_default()))
        .collect();
    let mut loop_robots = Vec::with_capacity(robots.len());
    for ((tag, (r, core)), w) in (0u32..).zip(robots.iter().zip(&cores)).zip(&mut wired) {
        let mut robot = w.loop_robot(r.name.clone(), r.setup, core, tag)?;
        robot.others = bodies_of
            .iter()
            .filter(|(agent, _)| *agent != r.setup.agent)
            .cloned()
            .collect();
        loop_robots.push(robot);
    }
    let world_parts = World {
        start,
        poses: &poses,
        robotat: &robotat,
        bodies,
    };
    let (ended, figures) = crate::drive::run_loop::drive(loop_robots, world_parts, progress);
    let records = wired
        .into_iter()
        .zip(ended)
        .zip(&cores)
        .enumerate()
        .map(|(tag, ((w, ended), core))| w.finish(ended, core, &robotat, tag as u32))
        .collect();
    Ok(WorldRecord {
        robots: records,
        world: figures,
    })
}

/// What every robot's wires share: its core, the poses, the Robotat, the start, its tag.
struct Shared<'a> {
    core: &'a SharedFake3pi,
    poses: &'a SharedPoses,
    robotat: &'a Arc<Mutex<Robotat>>,
    /// The monitor PC of the robots on loopback.
    monitor: &'a Arc<TelemetryMonitor>,
    start: Instant,
    tag: u32,
}

/// One robot's wires and firmware process, started (a parked robot has none).
struct Wired {
    bench: bool,
    gdb: bool,
    serial: Option<Running>,
    server: Option<RobotatServer>,
    monitor: Option<TelemetryStation>,
    wifi: Option<SharedRealLink>,
    power_save: Option<PowerSaveSocket>,
    waypoints: Option<SocketAddr>,
    child: Option<FirmwareProcess>,
    bench_console: Option<SerialConsole>,
    /// Whether its firmware process and serial thread run real-time.
    scheduling: HostScheduling,
    /// Removed when the run is over.
    _config_file: Option<FirmwareConfigFile>,
}

impl Wired {
    /// Opens the robot's wires and starts its firmware process.
    fn start(r: &RealRobot<'_>, shared: Shared<'_>, host: HostOptions) -> Result<Wired, RunError> {
        let setup = r.setup;
        let bench = matches!(r.firmware, RealFirmware::Bench);
        let gdb = host.gdb;
        let mut wired = Wired {
            bench,
            gdb,
            serial: None,
            server: None,
            monitor: None,
            wifi: None,
            power_save: None,
            waypoints: None,
            child: None,
            bench_console: None,
            scheduling: HostScheduling::normal(),
            _config_file: None,
        };
        if matches!(r.firmware, RealFirmware::Parked) {
            return Ok(wired);
        }
        // the first part refused the priority, if any: the probe, the serial thread, the process
        let mut refusal = host
            .realtime_priority
            .and_then(|p| scheduling::allowed(p).err())
            .map(|e| e.to_string());
        let realtime = host.realtime_priority.filter(|_| refusal.is_none());
        let setup_err = |what: &str| {
            let what = what.to_string();
            move |e: std::io::Error| RunError::Setup(format!("{what}: {e}"))
        };
        let serial =
            crate::io::realtime::servers::open_robot(setup, bench, shared.core, shared.start)?;
        if let Some(p) = realtime {
            if let Err(e) = serial.set_realtime_priority(p) {
                refusal.get_or_insert(format!("fake-3pi's serial thread: {e}"));
            }
        }
        let robotat_bind = match bench {
            true => setup.bench.robotat_bind.as_str(),
            false => "127.0.0.1:0",
        };
        // on the bench, a bind that fails says what to change
        let next_step = |key: &str, bind: &str, e: &std::io::Error, tcp: bool| match bench {
            true => crate::io::bench::next_step_for_bind(key, bind, e, tcp),
            false => String::new(),
        };
        let wifi = RealLink::for_run(setup, bench);
        let client_link: fake_robotat::link::SharedLink = match &wifi {
            Some(link) => link.clone(),
            None => fake_robotat::link::direct(),
        };
        let server = RobotatServer::start(
            robotat_bind,
            shared.robotat.clone(),
            shared.poses.clone(),
            client_link,
            shared.start,
            shared.tag,
        )
        .map_err(|(message, e)| {
            let next = next_step("bench.robotat_bind", robotat_bind, &e, true);
            RunError::Setup(format!("{message}{next}"))
        })?;
        let robotat_addr = server.addr;
        wired.server = Some(server);
        let monitor = match bench {
            // the bench ESP32 sends over its own network to the monitor it is configured with
            true => {
                let bind = setup.bench.telemetry_bind.as_str();
                TelemetryMonitor::start(bind, shared.start)
                    .map_err(|e| {
                        let next = next_step("bench.telemetry_bind", bind, &e, false);
                        RunError::Setup(format!("telemetry monitor {bind}: {e}{next}"))
                    })?
                    .station(None, wifi.clone())
            }
            false => shared
                .monitor
                .station(r.address.map(std::net::IpAddr::V4), wifi.clone()),
        };
        let waypoints = if bench {
            setup
                .bench
                .waypoints
                .parse()
                .map_err(|e| RunError::Config(format!("bench.waypoints: {e}")))?
        } else {
            crate::io::realtime::wiring::free_loopback_port(
                r.address.unwrap_or(std::net::Ipv4Addr::LOCALHOST),
            )
            .map_err(setup_err("waypoint port"))?
        };
        let config_file = FirmwareConfigFile::write(setup)?;
        let wiring = Wiring {
            settings: Settings::of(setup, &config_file),
            robotat: robotat_addr,
            serial: serial.location().to_string(),
            waypoints,
            telemetry: monitor.local_addr(),
            address: r.address,
        };
        // An ESP-IDF app reports esp_wifi_set_ps to the link.
        let power_save = match (&wifi, &r.firmware) {
            (Some(_), RealFirmware::Idf(_)) => {
                Some(PowerSaveSocket::bind().map_err(setup_err("power-save socket"))?)
            }
            _ => None,
        };
        let power_save_env = match &power_save {
            Some(socket) => vec![(
                crate::io::realtime::wifi::WIFI_PS_ENV.to_string(),
                socket
                    .local_addr()
                    .map_err(setup_err("power-save socket"))?
                    .to_string(),
            )],
            None => Vec::new(),
        };
        let clock = LineClock::Wall(shared.start);
        let child = match &r.firmware {
            // the app is the process itself (its pid is what gdb and /proc are pointed at)
            RealFirmware::Idf(exe) => Some(FirmwareProcess::spawn_scheduled(
                &format!(
                    "exec {}",
                    crate::io::realtime::wiring::shell_quote(&exe.display().to_string())
                ),
                &[
                    wiring.env(),
                    crate::io::realtime::wiring::idf_env(&wiring, gdb)?,
                    power_save_env,
                ]
                .concat(),
                None,
                clock,
                realtime,
            )?),
            RealFirmware::Exec(cmd) => Some(FirmwareProcess::spawn_scheduled(
                &crate::io::realtime::wiring::substitute(cmd, &wiring),
                &wiring.env(),
                None,
                clock,
                realtime,
            )?),
            RealFirmware::Bench | RealFirmware::Pc | RealFirmware::Parked => None,
        };
        if let (Some(_), Some(c)) = (realtime, &child) {
            if !scheduling::is_realtime(c.pid()) {
                refusal.get_or_insert("the firmware's process kept its normal scheduling".into());
            }
        }
        wired.scheduling = scheduling::outcome(host.realtime_priority, refusal);
        // The bench ESP32's USB console, read beside the run.
        let bench_console = match (&setup.bench.console, bench) {
            (Some(path), true) => Some(
                SerialConsole::open(path, setup.bench.console_baud, shared.start).map_err(|e| {
                    RunError::Setup(format!(
                        "{e}{}",
                        crate::io::bench::next_step_for_device("bench.console", path, &e)
                    ))
                })?,
            ),
            _ => None,
        };
        if let (true, Some(c)) = (gdb, &child) {
            let hint = match &r.firmware {
                RealFirmware::Idf(exe) => idf_host::gdb_hint(Path::new(exe), c.pid()),
                _ => format!("attach with: gdb -p {}", c.pid()),
            };
            let who = r
                .name
                .as_ref()
                .map(|n| format!("robot {n}'s "))
                .unwrap_or_default();
            eprintln!(
                "hil-runner: {who}firmware pid {}; {hint}; hang detection is off",
                c.pid()
            );
        }
        wired.serial = Some(serial);
        wired.monitor = Some(monitor);
        wired.wifi = wifi;
        wired.power_save = power_save;
        wired.waypoints = Some(waypoints);
        wired.child = child;
        wired.bench_console = bench_console;
        wired._config_file = Some(config_file);
        Ok(wired)
    }

    /// The robot as the run loop drives it.
    fn loop_robot<'a>(
        &'a mut self,
        name: Option<String>,
        setup: &'a Setup,
        core: &'a SharedFake3pi,
        tag: u32,
    ) -> Result<LoopRobot<'a>, RunError> {
        let wait_limit = if self.bench {
            Duration::from_secs_f64(setup.bench.wait_s)
        } else {
            crate::model::liveness::STARTUP_GRACE
        };
        let driven = match (&self.waypoints, &self.server, &self.serial) {
            (Some(_), Some(server), Some(serial)) if setup.control == Control::Remote => {
                let agent: SocketAddr = serial
                    .location()
                    .parse()
                    .map_err(|e| RunError::Setup(format!("agent port address: {e}")))?;
                Driven::Pc(
                    Box::new(RemotePc::new(&setup.remote, setup.speed)),
                    TcpWires::connect(server.addr, agent)?,
                )
            }
            (Some(waypoints), _, _) => Driven::Firmware {
                waypoints: *waypoints,
                child: self.child.as_mut(),
                watch: Watch {
                    hang: !self.gdb,
                    first_activity_by: wait_limit,
                },
            },
            (None, _, _) => Driven::Parked,
        };
        Ok(LoopRobot {
            name,
            setup,
            rig: Rig {
                core,
                monitor: self.monitor.as_ref(),
                wifi: self.wifi.as_ref(),
                power_save: self.power_save.as_ref(),
                tag,
            },
            driven,
            others: Vec::new(),
        })
    }

    /// Stops the firmware and the robot's wires and makes its record.
    fn finish(
        mut self,
        ended: Ended,
        core: &SharedFake3pi,
        robotat: &Mutex<Robotat>,
        tag: u32,
    ) -> Record {
        let Ended {
            duration,
            mut recorded,
            waypoints_sent,
            mut failure,
            command_times,
        } = ended;
        if let Some(c) = self.child.as_mut() {
            let exited = c.stop();
            if failure.is_none() {
                if let Some(status) =
                    exited.filter(|s| !s.success() && s.signal() != Some(libc::SIGKILL))
                {
                    failure = Some(c.exit_failure(status));
                }
            }
            if let Some(f) = failure.as_mut() {
                f.text.push_str(&c.last_output());
            }
        }
        if let Some(server) = self.server.take() {
            server.stop();
        }
        if let Some(serial) = self.serial.take() {
            let lost = serial.lost_output_bytes();
            drop(serial);
            if lost > 0 {
                if let Some(last) = recorded.trace.last_mut() {
                    last.events
                        .push(format!("3pi: {lost} output bytes found no reader"));
                }
            }
        }
        let mocap = robotat
            .lock()
            .map(|r| r.counters_of(tag))
            .unwrap_or_default()
            .into();
        let serial_counts = core.lock().map(|c| c.counters()).unwrap_or_default().into();
        let (console, console_lines) = match (self.child.as_ref(), self.bench_console.take()) {
            (Some(c), _) => (Some(c.console_log()), Some(c.console_lines())),
            (None, Some(serial)) => {
                let lines = serial.finish();
                let log = lines.iter().map(|l| format!("{}\n", l.text)).collect();
                (Some(log), Some(lines))
            }
            (None, None) => (None, None),
        };
        let mut record = Record::new(
            duration,
            recorded,
            waypoints_sent,
            mocap,
            serial_counts,
            failure,
        );
        record.console = console;
        record.console_lines = console_lines;
        record.command_times = command_times;
        record.host_scheduling = Some(self.scheduling);
        record
    }
}
