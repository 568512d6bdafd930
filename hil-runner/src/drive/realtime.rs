//! Real-time runs of firmware outside the runner's process: a host-built
//! executable (`exec:`), an ESP-IDF app built for the host (`idf:`) or a real
//! ESP32 on the bench (`bench`).
//!
//! The rig's parts run on their real adapters (`crate::io::realtime`: `servers`): fake-robotat's tokio
//! server (127.0.0.1:0, or the bench address), fake-3pi on a pty (or the bench's
//! serial device), the telemetry monitor on a UDP socket; the route feeder is a TCP
//! client of the firmware's waypoint port (`links`). The firmware process is told
//! where they are (`wiring`) and supervised ([`crate::io::process`]); the run loop
//! ([`crate::drive::run_loop`]) watches it (`watchdog`): an exit or 2 s without any wheel command or
//! pose request ends the run with the failure recorded (exit code 3). The Robotat
//! answers with the pose at each frame's time (`poses`). Between a host-run firmware
//! and the rig sits the virtual clock's Wi-Fi model (`wifi`). Remote control scenarios on
//! the real clock run the PC ([`crate::model::remote::RemotePc`]) here too, on real TCP to
//! fake-robotat and to fake-3pi's agent port ([`crate::io::remote_tcp`]).

use std::net::SocketAddr;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fake_3pi::adapters::SharedFake3pi;
use fake_3pi::Fake3pi;
use fake_robotat::Robotat;

use crate::drive::run_loop::{Driven, Ended, Rig};
use crate::error::RunError;
use crate::io::process::{FirmwareProcess, LineClock};
use crate::io::realtime::poses::LivePoses;
use crate::io::realtime::servers::{RobotatServer, TelemetryMonitor};
use crate::io::realtime::watchdog::Watch;
use crate::io::realtime::wifi::{PowerSaveSocket, RealLink};
use crate::io::realtime::wiring::{FirmwareConfigFile, Settings, Wiring};
use crate::io::remote_tcp::TcpWires;
use crate::io::serial_console::SerialConsole;
use crate::model::record::Record;
use crate::model::remote::RemotePc;
use crate::model::scenario::Control;
use crate::model::setup::Setup;
use crate::model::target::FirmwareTarget;

/// Runs `target` on the real clock.
pub fn run(
    setup: &Setup,
    target: &FirmwareTarget,
    gdb: bool,
    progress: &mut dyn FnMut(&crate::io::progress::Status),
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
    let poses = Arc::new(Mutex::new(LivePoses::new(
        core.clone(),
        setup.agent,
        setup.start,
    )));
    let serial = crate::io::realtime::servers::open_robot(setup, bench, &core, start)?;

    let (robotat_bind, telemetry_bind) = match bench {
        true => (
            setup.bench.robotat_bind.as_str(),
            setup.bench.telemetry_bind.as_str(),
        ),
        false => ("127.0.0.1:0", "127.0.0.1:0"),
    };
    let mut robotat_core = Robotat::new(setup.robotat.clone(), setup.seeds.robotat)
        .map_err(|e| RunError::Config(format!("mocap: {e}")))?;
    // the server answers on its own thread: its journal gives the trace every reply
    robotat_core.keep_journal();
    let robotat = Arc::new(Mutex::new(robotat_core));
    // on the bench, a bind that fails says what to change
    let next_step = |key: &str, bind: &str, e: &std::io::Error, tcp: bool| match bench {
        true => crate::io::bench::next_step_for_bind(key, bind, e, tcp),
        false => String::new(),
    };
    let wifi = RealLink::for_run(setup, target);
    let client_link: fake_robotat::link::SharedLink = match &wifi {
        Some(link) => link.clone(),
        None => fake_robotat::link::direct(),
    };
    let server = RobotatServer::start(
        robotat_bind,
        robotat.clone(),
        poses.clone(),
        client_link,
        start,
    )
    .map_err(|(message, e)| {
        let next = next_step("bench.robotat_bind", robotat_bind, &e, true);
        RunError::Setup(format!("{message}{next}"))
    })?;
    let monitor = TelemetryMonitor::start(telemetry_bind, start, wifi.clone()).map_err(|e| {
        let next = next_step("bench.telemetry_bind", telemetry_bind, &e, false);
        RunError::Setup(format!("telemetry monitor {telemetry_bind}: {e}{next}"))
    })?;
    let waypoints = if bench {
        setup
            .bench
            .waypoints
            .parse()
            .map_err(|e| RunError::Config(format!("bench.waypoints: {e}")))?
    } else {
        crate::io::realtime::wiring::free_loopback_port().map_err(setup_err("waypoint port"))?
    };
    let config_file = FirmwareConfigFile::write(setup)?;
    let wiring = Wiring {
        settings: Settings::of(setup, &config_file),
        robotat: server.addr,
        serial: serial.location().to_string(),
        waypoints,
        telemetry: monitor.local_addr(),
    };
    // An ESP-IDF app reports esp_wifi_set_ps to the link.
    let power_save = match (&wifi, target) {
        (Some(_), FirmwareTarget::Idf(_)) => {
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
    let mut child = match (&program, target) {
        // the app is the process itself (its pid is what gdb and /proc are pointed at)
        (Some(program), FirmwareTarget::Idf(_)) => Some(FirmwareProcess::spawn_timed(
            &format!("exec {}", crate::io::realtime::wiring::shell_quote(program)),
            &[
                wiring.env(),
                crate::io::realtime::wiring::idf_env(&wiring, gdb)?,
                power_save_env,
            ]
            .concat(),
            None,
            LineClock::Wall(start),
        )?),
        (Some(cmd), _) => Some(FirmwareProcess::spawn_timed(
            &crate::io::realtime::wiring::substitute(cmd, &wiring),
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
                    crate::io::bench::next_step_for_device("bench.console", path, &e)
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
        crate::model::liveness::STARTUP_GRACE
    };
    let driven = if setup.control == Control::Remote {
        let agent: SocketAddr = serial
            .location()
            .parse()
            .map_err(|e| RunError::Setup(format!("agent port address: {e}")))?;
        Driven::Pc(
            Box::new(RemotePc::new(&setup.remote, setup.speed)),
            TcpWires::connect(server.addr, agent)?,
        )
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
    let rig = Rig {
        start,
        core: &core,
        poses: &poses,
        robotat: &robotat,
        monitor: &monitor,
        wifi: wifi.as_ref(),
        power_save: power_save.as_ref(),
    };
    let Ended {
        duration,
        mut recorded,
        waypoints_sent,
        mut failure,
    } = crate::drive::run_loop::drive(setup, rig, driven, progress);
    if let Some(c) = child.as_mut() {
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
    server.stop();
    let lost = serial.lost_output_bytes();
    drop(serial);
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
