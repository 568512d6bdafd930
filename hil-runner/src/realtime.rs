//! Real-time runs of firmware outside the runner's process: a host-built
//! executable (`exec:`), an ESP-IDF app built for the host (`idf:`) or a real
//! ESP32 on the bench (`bench`).
//!
//! The rig's parts run on their real adapters: fake-robotat's tokio server
//! (127.0.0.1:0, or the bench address), fake-3pi on a pty (or the bench's
//! serial device), the route feeder as a TCP client (TCP_NODELAY, one
//! waypoint per write) and the telemetry monitor on a UDP socket. The child
//! process is watched: an exit or 2 s without any wheel command or pose
//! request ends the run with the failure recorded (exit code 3). Remote
//! control scenarios on the real clock run the PC here too, on real TCP to
//! fake-robotat and to fake-3pi's agent port.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::{AgentPort, Pty, Running, SerialDevice, SharedFake3pi};
use fake_3pi::Fake3pi;
use fake_robotat::{PlanarPose, PoseSource, Robotat};

use crate::console::SerialConsole;
use crate::feeder::RouteFeeder;
use crate::plant::note_outcome;
use crate::process::{FirmwareProcess, LineClock};
use crate::recorder::{Recorded, Recorder};
use crate::remote::{PcController, PcSchedule};
use crate::run::{FirmwareTarget, Record, RunError, Setup};
use crate::scenario::Control;
use crate::sim::device_events;
use crate::trace::TraceStep;
use robot_wire::decode_telemetry;

/// How often the runner looks at the world.
const TICK: Duration = Duration::from_millis(5);
/// A serial stream that decodes as garbage (no well-formed wheel command
/// between undecodable bytes) this long counts as a hang too.
const GARBAGE_AFTER: Duration = Duration::from_secs(2);
/// How often the feeder retries connecting to the waypoint port.
const CONNECT_RETRY: Duration = Duration::from_millis(50);

/// The robot's true pose, read live from the shared fake-3pi core.
struct LivePoses {
    core: SharedFake3pi,
    agent: u32,
}

impl PoseSource for LivePoses {
    fn pose(&mut self, id: u32, t: Duration) -> Option<PlanarPose> {
        if id != self.agent {
            return None;
        }
        let p = self.core.lock().ok()?.true_pose_at(t);
        Some(PlanarPose {
            x: p.x,
            y: p.y,
            yaw: p.theta,
        })
    }
}

/// Addresses and settings the firmware is handed.
struct Wiring {
    robotat: SocketAddr,
    serial: String,
    waypoints: SocketAddr,
    telemetry: SocketAddr,
    settings: Settings,
}

/// The scenario's values a firmware process is told (placeholders and
/// `HIL_*` variables): `speed`, the agent, its marker offset, the
/// controller and the `[firmware]` section written as a TOML file.
struct Settings {
    speed: f64,
    agent: u32,
    marker_offset_rad: f64,
    controller: String,
    firmware_config: String,
}

impl Wiring {
    /// The addresses and settings as `HIL_*` environment variables.
    fn env(&self) -> Vec<(String, String)> {
        let s = &self.settings;
        vec![
            ("HIL_ROBOTAT".into(), self.robotat.to_string()),
            ("HIL_SERIAL".into(), self.serial.clone()),
            ("HIL_WAYPOINTS".into(), self.waypoints.to_string()),
            ("HIL_TELEMETRY".into(), self.telemetry.to_string()),
            ("HIL_SPEED".into(), s.speed.to_string()),
            ("HIL_AGENT".into(), s.agent.to_string()),
            ("HIL_MARKER_OFFSET".into(), s.marker_offset_rad.to_string()),
            ("HIL_CONTROLLER".into(), s.controller.clone()),
            ("HIL_FIRMWARE_CONFIG".into(), s.firmware_config.clone()),
        ]
    }
}

/// The scenario's `[firmware]` section (with `v_max` = `speed`) as a TOML
/// file that `robotat-firmware --config FILE` reads; removed when dropped.
struct FirmwareConfigFile {
    dir: std::path::PathBuf,
    path: std::path::PathBuf,
}

impl FirmwareConfigFile {
    fn write(setup: &Setup) -> Result<FirmwareConfigFile, RunError> {
        static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("hil-runner-{}-{n}", std::process::id()));
        let text = toml::to_string(&setup.firmware)
            .map_err(|e| RunError::Setup(format!("writing the firmware config: {e}")))?;
        let path = dir.join("firmware.toml");
        std::fs::create_dir_all(&dir)
            .and_then(|()| std::fs::write(&path, text))
            .map_err(|e| RunError::Setup(format!("{}: {e}", path.display())))?;
        Ok(FirmwareConfigFile { dir, path })
    }
}

impl Drop for FirmwareConfigFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Runs `target` on the real clock.
pub fn run(
    setup: &Setup,
    target: &FirmwareTarget,
    gdb: bool,
    progress: &mut dyn FnMut(&crate::progress::Status),
) -> Result<Record, RunError> {
    let setup_err = |what: &str| {
        let what = what.to_string();
        move |e: std::io::Error| RunError::Setup(format!("{what}: {e}"))
    };
    let bench = matches!(target, FirmwareTarget::Bench);
    // The executable first: a build may take a while and must not eat run time.
    let program = match target {
        FirmwareTarget::Idf(dir) => Some(
            idf_host::build(dir)
                .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))?
                .display()
                .to_string(),
        ),
        FirmwareTarget::Exec(cmd) => Some(cmd.clone()),
        _ => None,
    };
    let start = Instant::now();
    let core: SharedFake3pi = Arc::new(Mutex::new(Fake3pi::new(
        setup.robot.clone(),
        setup.start,
        setup.seeds.robot,
    )));
    let remote = setup.control == Control::Remote;
    let serial: Running = if bench {
        let path = &setup.bench.serial;
        SerialDevice::open(path, setup.robot.baud)
            .map_err(|e| {
                RunError::Setup(format!(
                    "serial device {path}: {e}{}",
                    crate::bench::next_step_for_device("bench.serial", path, &e)
                ))
            })?
            .spawn(core.clone(), start)
    } else if remote {
        AgentPort::bind(([127, 0, 0, 1], 0).into())
            .map_err(setup_err("agent port"))?
            .spawn(core.clone(), start)
    } else {
        Pty::open(None)
            .map_err(setup_err("pty"))?
            .spawn(core.clone(), start)
    }
    .map_err(setup_err("fake-3pi adapter"))?;

    let robotat_bind = if bench {
        setup.bench.robotat_bind.as_str()
    } else {
        "127.0.0.1:0"
    };
    let telemetry_bind = if bench {
        setup.bench.telemetry_bind.as_str()
    } else {
        "127.0.0.1:0"
    };
    let mut robotat_core = Robotat::new(setup.robotat.clone(), setup.seeds.robotat)
        .map_err(|e| RunError::Config(format!("mocap: {e}")))?;
    // the server answers on its own thread: its journal gives the trace every reply
    robotat_core.keep_journal();
    let robotat = Arc::new(Mutex::new(robotat_core));
    let server = RobotatServer::start(
        robotat_bind,
        robotat.clone(),
        core.clone(),
        setup.agent,
        start,
    )
    .map_err(|(message, e)| {
        let next = match bench {
            true => crate::bench::next_step_for_bind("bench.robotat_bind", robotat_bind, &e, true),
            false => String::new(),
        };
        RunError::Setup(format!("{message}{next}"))
    })?;
    let monitor = UdpSocket::bind(telemetry_bind).map_err(|e| {
        let next = match bench {
            true => {
                crate::bench::next_step_for_bind("bench.telemetry_bind", telemetry_bind, &e, false)
            }
            false => String::new(),
        };
        RunError::Setup(format!("telemetry monitor {telemetry_bind}: {e}{next}"))
    })?;
    monitor
        .set_nonblocking(true)
        .map_err(setup_err("telemetry monitor"))?;
    let waypoints = if bench {
        setup
            .bench
            .waypoints
            .parse()
            .map_err(|e| RunError::Config(format!("bench.waypoints: {e}")))?
    } else {
        free_loopback_port().map_err(setup_err("waypoint port"))?
    };
    let config_file = FirmwareConfigFile::write(setup)?;
    let wiring = Wiring {
        settings: Settings {
            speed: setup.speed,
            agent: setup.agent,
            marker_offset_rad: setup.firmware.marker_offset_rad,
            controller: match setup.firmware.controller {
                robotat_firmware::ControllerKind::Pid => "pid".into(),
                robotat_firmware::ControllerKind::Lookahead => "lookahead".into(),
            },
            firmware_config: config_file.path.display().to_string(),
        },
        robotat: server.addr,
        serial: serial.location().to_string(),
        waypoints,
        telemetry: monitor
            .local_addr()
            .map_err(setup_err("telemetry monitor"))?,
    };
    let mut child = match (&program, target) {
        (Some(program), FirmwareTarget::Idf(_)) => Some(FirmwareProcess::spawn_timed(
            &shell_quote(program),
            &[wiring.env(), idf_env(&wiring, gdb)?].concat(),
            None,
            LineClock::Wall(start),
        )?),
        (Some(cmd), _) => Some(FirmwareProcess::spawn_timed(
            &substitute(cmd, &wiring),
            &wiring.env(),
            None,
            LineClock::Wall(start),
        )?),
        (None, _) => None,
    };
    // The bench ESP32's USB console, read beside the run.
    let bench_console = match (&setup.bench.console, bench) {
        (Some(path), true) => Some(
            SerialConsole::open(path, setup.bench.console_baud, start).map_err(|e| {
                RunError::Setup(format!(
                    "{e}{}",
                    crate::bench::next_step_for_device("bench.console", path, &e)
                ))
            })?,
        ),
        _ => None,
    };
    if let (true, Some(c)) = (gdb, &child) {
        let hint = match (target, &program) {
            (FirmwareTarget::Idf(_), Some(exe)) => idf_host::gdb_hint(Path::new(exe), c.pid()),
            _ => format!("attach with: gdb -p {}", c.pid()),
        };
        eprintln!(
            "hil-runner: firmware pid {}; {hint}; hang detection is off",
            c.pid()
        );
    }
    let wait_limit = if bench {
        Duration::from_secs_f64(setup.bench.wait_s)
    } else {
        crate::verdict::STARTUP_GRACE
    };
    let driven = if remote {
        let agent: SocketAddr = serial
            .location()
            .parse()
            .map_err(|e| RunError::Setup(format!("agent port address: {e}")))?;
        Driven::Pc(Box::new(TcpPc::connect(setup, server.addr, agent)?))
    } else {
        Driven::Firmware {
            waypoints,
            child: child.as_mut(),
            watch: Watch {
                hang: !gdb,
                first_activity_by: wait_limit,
            },
        }
    };
    let outcome = drive(setup, start, &core, &robotat, &monitor, driven, progress);
    let (duration, recorded, waypoints_sent, mut failure) = outcome;
    if let Some(c) = child.as_mut() {
        let exited = c.stop();
        if failure.is_none() {
            if let Some(status) =
                exited.filter(|s| !s.success() && s.signal() != Some(libc::SIGKILL))
            {
                failure = Some(c.describe_exit(status));
            }
        }
        if let Some(f) = failure.as_mut() {
            f.push_str(&c.last_output());
        }
    }
    server.stop();
    let lost = serial.lost_output_bytes();
    drop(serial);
    let mut recorded = recorded;
    if lost > 0 {
        if let Some(last) = recorded.trace.last_mut() {
            last.events
                .push(format!("3pi: {lost} output bytes found no reader"));
        }
    }
    let mocap = robotat
        .lock()
        .map(|r| r.counters())
        .unwrap_or_default()
        .into();
    let serial_counts = core.lock().map(|c| c.counters()).unwrap_or_default().into();
    let (console, console_lines) = match (child.as_ref(), bench_console) {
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
    Ok(record)
}

/// What the watchdog looks for.
#[derive(Clone, Copy)]
struct Watch {
    /// Whether silence counts as a hang (off under a debugger).
    hang: bool,
    /// The firmware must show life by then.
    first_activity_by: Duration,
}

/// Who drives the robot in a real-time run.
enum Driven<'a> {
    /// A firmware (a child process, or the bench ESP32) with its waypoint port.
    Firmware {
        waypoints: SocketAddr,
        child: Option<&'a mut FirmwareProcess>,
        watch: Watch,
    },
    /// The runner as the remote PC, over TCP.
    Pc(Box<TcpPc>),
}

/// The run loop: feeds waypoints, reads telemetry, samples the world and
/// watches the firmware (or runs the PC) until the route is done, the time is
/// up or the firmware fails.
fn drive(
    setup: &Setup,
    start: Instant,
    core: &SharedFake3pi,
    robotat: &Arc<Mutex<Robotat>>,
    monitor: &UdpSocket,
    mut driven: Driven,
    progress: &mut dyn FnMut(&crate::progress::Status),
) -> (Duration, Recorded, usize, Option<String>) {
    let mut feeder = RouteFeeder::new(&setup.route, setup.feed_speed);
    let mut recorder = Recorder::new(setup);
    let mut stream: Option<TcpStream> = None;
    let mut next_connect = Duration::ZERO;
    let mut last_activity: Option<(Duration, u64)> = None;
    let mut serial_seen = fake_3pi::Counters::default();
    let mut clean_commands = 0u64;
    let mut garbage_since: Option<Duration> = None;
    let mut seen = fake_robotat::Counters::default();
    let mut failure = None;
    if let Driven::Pc(_) = driven {
        // The PC is its own route sender.
        feeder.connected(Duration::ZERO);
    }
    let mut now = start.elapsed();
    while now <= setup.duration {
        let mut step = TraceStep {
            t: now.as_secs_f64(),
            ..TraceStep::default()
        };
        if let Driven::Firmware { child: Some(c), .. } = &mut driven {
            if let Some(status) = c.exited() {
                failure = Some(c.describe_exit(status));
                step.events.push("firmware: process ended".into());
                let pose = core
                    .lock()
                    .map(|mut r| r.true_pose_at(now))
                    .unwrap_or(setup.start);
                recorder.end_step(&setup.track, now, step, pose, &feeder);
                break;
            }
        }
        // One lock at a time: the Robotat server locks the robot inside its own lock.
        let (counters, journal) = robotat
            .lock()
            .map(|mut r| (r.counters(), r.take_journal()))
            .unwrap_or_default();
        for (at, outcome) in &journal {
            note_outcome(outcome, *at, &mut step.mocap, &mut step.events);
        }
        robotat_events(&seen, &counters, &mut step.events);
        let requests = counters.requests;
        seen = counters;
        let (pose, events, serial_now) = {
            let Ok(mut robot) = core.lock() else {
                failure = Some("fake-3pi core poisoned".into());
                break;
            };
            let pose = robot.true_pose_at(now);
            (pose, robot.drain_events(), robot.counters())
        };
        // Liveness is the protocol: wheel commands count only when they came
        // without garbage around them (random bytes decode as a command now
        // and then), pose requests always.
        let new_commands = serial_now.commands - serial_seen.commands.min(serial_now.commands);
        let garbage = serial_now.garbage_bytes > serial_seen.garbage_bytes
            || serial_now.decode_errors > serial_seen.decode_errors;
        if garbage {
            garbage_since.get_or_insert(now);
        } else if new_commands > 0 {
            clean_commands += new_commands;
            garbage_since = None;
        }
        serial_seen = serial_now;
        let activity = clean_commands + requests;
        step.pose = [pose.x, pose.y, pose.theta];
        step.odometry = report_lines(&events);
        step.wheel = device_events(events, &mut step.events);
        match last_activity {
            Some((_, seen)) if seen == activity => {}
            _ if activity > 0 => last_activity = Some((now, activity)),
            _ => {}
        }
        match &mut driven {
            Driven::Firmware {
                waypoints, watch, ..
            } => {
                if let Some(since) =
                    garbage_since.filter(|t| watch.hang && now > *t + GARBAGE_AFTER)
                {
                    failure = Some(format!(
                        "firmware hung: garbage on the serial line for {:.1} s ({} undecodable bytes, no well-formed wheel command)",
                        (now - since).as_secs_f64(),
                        serial_now.garbage_bytes
                    ));
                    step.events
                        .push("firmware: hung (garbage on the serial line)".into());
                    recorder.end_step(&setup.track, now, step, pose, &feeder);
                    break;
                }
                if let Some(hung) = hang(*watch, last_activity, now) {
                    failure = Some(hung);
                    step.events.push("firmware: hung".into());
                    recorder.end_step(&setup.track, now, step, pose, &feeder);
                    break;
                }
                if stream.is_none() && now >= next_connect && !feeder.all_sent() {
                    next_connect = now + CONNECT_RETRY;
                    if let Ok(s) = TcpStream::connect_timeout(waypoints, CONNECT_RETRY) {
                        let _ = s.set_nodelay(true);
                        step.events
                            .push(format!("feeder: connected to {waypoints}"));
                        stream = Some(s);
                        feeder.connected(start.elapsed());
                    }
                }
                if let Some(s) = stream.as_mut() {
                    if let Some(bytes) = feed(&mut feeder, &mut recorder, now, &mut step) {
                        if let Err(e) = s.write_all(&bytes) {
                            step.events
                                .push(format!("feeder: write failed ({e}); reconnecting"));
                            stream = None;
                        }
                    }
                }
            }
            Driven::Pc(pc) => {
                if let Some(bytes) = feed(&mut feeder, &mut recorder, now, &mut step) {
                    pc.pc.waypoint(bytes);
                }
                pc.poll(now, &mut step.events);
            }
        }
        let mut datagram = [0u8; 512];
        for _ in 0..64 {
            let Ok((n, _)) = monitor.recv_from(&mut datagram) else {
                break;
            };
            match decode_telemetry(&datagram[..n]) {
                Some(t) => step.telemetry = Some(t),
                None => step
                    .events
                    .push(format!("telemetry: undecodable datagram ({n} bytes)")),
            }
        }
        if recorder.end_step(&setup.track, now, step, pose, &feeder) {
            break;
        }
        if let Some(signal) = crate::signals::interrupted() {
            let event = format!("runner: {} received, ending the run", signal.name());
            recorder.event(now, pose, event);
            break;
        }
        progress(&crate::progress::Status {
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
    (
        now.min(setup.duration),
        recorder.finish(),
        feeder.sent(),
        failure,
    )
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

/// The odometry lines fake-3pi sent during a step, as the trace records them.
fn report_lines(events: &[fake_3pi::DeviceEvent]) -> Option<String> {
    let lines: String = events
        .iter()
        .filter_map(|e| match e {
            fake_3pi::DeviceEvent::Report { line, .. } => Some(line.as_str()),
            _ => None,
        })
        .collect();
    (!lines.is_empty()).then_some(lines)
}

/// The hang verdict: silence for [`crate::verdict::HANG_AFTER`] after the last activity, or
/// no activity at all by `watch.first_activity_by`.
fn hang(watch: Watch, last_activity: Option<(Duration, u64)>, now: Duration) -> Option<String> {
    if !watch.hang {
        return None;
    }
    crate::verdict::silence(last_activity.map(|(t, _)| t), watch.first_activity_by, now)
}

/// The remote PC on real sockets: pose requests to the fake Robotat over
/// TCP, CBOR wheel commands to fake-3pi's agent port over TCP.
struct TcpPc {
    pc: PcController,
    schedule: PcSchedule,
    robotat: TcpStream,
    agent: TcpStream,
    reply: Vec<u8>,
    awaiting: bool,
}

impl TcpPc {
    fn connect(setup: &Setup, robotat: SocketAddr, agent: SocketAddr) -> Result<TcpPc, RunError> {
        let connect = |addr: SocketAddr, what: &str| {
            TcpStream::connect_timeout(&addr, Duration::from_secs(2))
                .and_then(|s| s.set_nodelay(true).map(|()| s))
                .map_err(|e| RunError::Setup(format!("PC to the {what} at {addr}: {e}")))
        };
        let robotat = connect(robotat, "Robotat")?;
        robotat
            .set_nonblocking(true)
            .map_err(|e| RunError::Setup(format!("PC Robotat socket: {e}")))?;
        Ok(TcpPc {
            pc: PcController::new(&setup.remote, setup.speed),
            schedule: PcSchedule::new(&setup.remote),
            robotat,
            agent: connect(agent, "agent port")?,
            reply: Vec::new(),
            awaiting: false,
        })
    }

    /// Runs what is due at `now`: commands land, the reply is read, a loop
    /// that is due sends the next request.
    fn poll(&mut self, now: Duration, log: &mut Vec<String>) {
        for command in self.schedule.landed(now) {
            if let Err(e) = self.agent.write_all(&command) {
                log.push(format!("remote: agent port write failed: {e}"));
            }
        }
        if self.awaiting && now >= self.schedule.read_at() {
            let mut buf = [0u8; 1024];
            while let Ok(n @ 1..) = self.robotat.read(&mut buf) {
                self.reply.extend_from_slice(&buf[..n]);
            }
            if !self.reply.is_empty() {
                if let Ok(command) = self.pc.command(&self.reply) {
                    self.awaiting = false;
                    if let Some(command) = command {
                        self.schedule.send(now, command);
                    }
                }
            }
        }
        if self.schedule.loop_due(now) {
            if self.awaiting {
                log.push("remote: no pose reply within the loop".into());
            }
            self.reply.clear();
            self.awaiting = true;
            if let Err(e) = self.robotat.write_all(&self.pc.request()) {
                log.push(format!("remote: Robotat write failed: {e}"));
            }
        }
    }
}

/// What the Robotat server counted since the last look, as events (the
/// server answers on its own thread, so the trace sees its counters only).
fn robotat_events(
    was: &fake_robotat::Counters,
    is: &fake_robotat::Counters,
    log: &mut Vec<String>,
) {
    let changes = [
        (was.sessions, is.sessions, "robotat: client connected"),
        (
            was.slow_clients,
            is.slow_clients,
            "robotat: client not reading, dropped",
        ),
        (
            was.refused,
            is.refused,
            "robotat: connection refused (cap reached or out of descriptors)",
        ),
        (
            was.timed_out,
            is.timed_out,
            "robotat: idle client timed out",
        ),
        (
            was.evicted,
            is.evicted,
            "robotat: idle client closed to make room",
        ),
    ];
    for (before, after, what) in changes {
        for _ in before..after {
            log.push(what.to_string());
        }
    }
}

/// fake-robotat's tokio server on its own runtime thread.
struct RobotatServer {
    addr: SocketAddr,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl RobotatServer {
    fn start(
        bind: &str,
        core: Arc<Mutex<Robotat>>,
        robot: SharedFake3pi,
        agent: u32,
        start: Instant,
    ) -> Result<RobotatServer, (String, std::io::Error)> {
        let failed = |e: std::io::Error| (format!("fake-robotat on {bind}: {e}"), e);
        let listener = TcpListener::bind(bind).map_err(failed)?;
        let addr = listener
            .local_addr()
            .and_then(|a| listener.set_nonblocking(true).map(|()| a))
            .map_err(failed)?;
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let source: Arc<Mutex<dyn PoseSource>> =
            Arc::new(Mutex::new(LivePoses { core: robot, agent }));
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| (format!("tokio runtime: {e}"), e))?;
        let thread = std::thread::Builder::new()
            .name("fake-robotat".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => return tracing::error!("fake-robotat listener: {e}"),
                    };
                    let shutdown = async {
                        let _ = rx.await;
                    };
                    if let Err(e) =
                        fake_robotat::server::serve(listener, core, source, start, shutdown).await
                    {
                        tracing::error!("fake-robotat server: {e}");
                    }
                })
            })
            .map_err(|e| (format!("fake-robotat thread: {e}"), e))?;
        Ok(RobotatServer {
            addr,
            shutdown: Some(tx),
            thread: Some(thread),
        })
    }

    fn stop(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// CMD with `{robotat}`, `{serial}`, `{waypoints}`, `{telemetry}`,
/// `{speed}`, `{agent}`, `{marker_offset}`, `{controller}` and
/// `{firmware_config}` filled in.
fn substitute(cmd: &str, w: &Wiring) -> String {
    let s = &w.settings;
    cmd.replace("{robotat}", &w.robotat.to_string())
        .replace("{serial}", &w.serial)
        .replace("{waypoints}", &w.waypoints.to_string())
        .replace("{telemetry}", &w.telemetry.to_string())
        .replace("{speed}", &s.speed.to_string())
        .replace("{agent}", &s.agent.to_string())
        .replace("{marker_offset}", &s.marker_offset_rad.to_string())
        .replace("{controller}", &s.controller)
        .replace("{firmware_config}", &shell_quote(&s.firmware_config))
}

/// The environment of a host-built ESP-IDF app: UART2 on the pty and the
/// lab's addresses (Robotat server, monitor PC, the app's waypoint server
/// bind) mapped onto the rig's loopback ones; with `gdb`, the app waits for
/// a debugger at start-up.
fn idf_env(w: &Wiring, gdb: bool) -> Result<Vec<(String, String)>, RunError> {
    let v4 = |a: SocketAddr| match a {
        SocketAddr::V4(a) => Ok(a),
        SocketAddr::V6(_) => Err(RunError::Setup(format!("{a}: idf apps need IPv4"))),
    };
    let lab = |s: &str| {
        s.parse::<std::net::SocketAddrV4>()
            .expect("valid lab address")
    };
    let map = idf_host::net_map(&[
        (lab("192.168.50.200:1883"), v4(w.robotat)?),
        (lab("192.168.50.116:8888"), v4(w.telemetry)?),
        (lab("0.0.0.0:5005"), v4(w.waypoints)?),
    ]);
    let mut env = vec![
        (idf_host::uart_env_var(2), w.serial.clone()),
        (idf_host::NET_MAP_ENV.to_string(), map),
    ];
    if gdb {
        env.push(("HIL_GDB_WAIT".into(), "1".into()));
    }
    Ok(env)
}

/// A loopback port free right now, for a server the firmware will bind.
fn free_loopback_port() -> std::io::Result<SocketAddr> {
    TcpListener::bind("127.0.0.1:0")?.local_addr()
}

/// `path` quoted for `sh -c`.
fn shell_quote(path: &str) -> String {
    format!("'{}'", path.replace('\'', r"'\''"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wiring() -> Wiring {
        Wiring {
            robotat: "127.0.0.1:4000".parse().unwrap(),
            serial: "/dev/pts/9".into(),
            waypoints: "127.0.0.1:4001".parse().unwrap(),
            telemetry: "127.0.0.1:4002".parse().unwrap(),
            settings: Settings {
                speed: 0.7,
                agent: 125,
                marker_offset_rad: 3.2,
                controller: "lookahead".into(),
                firmware_config: "/tmp/hil/firmware.toml".into(),
            },
        }
    }

    #[test]
    fn the_firmware_config_file_reads_back() {
        let config = robotat_firmware::FirmwareConfig {
            controller: robotat_firmware::ControllerKind::Lookahead,
            v_max: 0.2,
            ..Default::default()
        };
        let text = toml::to_string(&config).unwrap();
        let back: robotat_firmware::FirmwareConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
    }

    #[test]
    fn scenario_settings_are_filled() {
        let cmd = substitute(
            "fw --v-max {speed} --agent {agent} --marker-offset {marker_offset} --controller {controller} --config {firmware_config}",
            &wiring(),
        );
        assert_eq!(
            cmd,
            "fw --v-max 0.7 --agent 125 --marker-offset 3.2 --controller lookahead --config '/tmp/hil/firmware.toml'"
        );
        let env = wiring().env();
        let get = |k: &str| env.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        assert_eq!(get("HIL_SPEED"), Some("0.7"));
        assert_eq!(get("HIL_CONTROLLER"), Some("lookahead"));
        assert_eq!(get("HIL_FIRMWARE_CONFIG"), Some("/tmp/hil/firmware.toml"));
    }

    #[test]
    fn placeholders_are_filled() {
        let cmd = substitute("fw --robotat {robotat} --serial {serial} --waypoints-bind {waypoints} --telemetry {telemetry}", &wiring());
        assert_eq!(
            cmd,
            "fw --robotat 127.0.0.1:4000 --serial /dev/pts/9 --waypoints-bind 127.0.0.1:4001 --telemetry 127.0.0.1:4002"
        );
    }

    #[test]
    fn idf_apps_get_the_lab_addresses_mapped() {
        let env = idf_env(&wiring(), false).unwrap();
        assert_eq!(env[0], ("HIL_UART_2".into(), "/dev/pts/9".into()));
        assert_eq!(
            env[1].1,
            "192.168.50.200:1883=127.0.0.1:4000,192.168.50.116:8888=127.0.0.1:4002,0.0.0.0:5005=127.0.0.1:4001"
        );
        assert_eq!(shell_quote("/a b/it's"), r"'/a b/it'\''s'");
    }
}
