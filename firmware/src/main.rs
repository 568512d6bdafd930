//! The `robotat-firmware` host binary: the reference firmware on real sockets
//! and a serial device (or pty), in real time. `--help` lists every flag.

use clap::{Parser, ValueEnum};
use robotat_firmware::control::{PidGains, Point};
use robotat_firmware::host::{self, HostConfig, HostIo};
use robotat_firmware::{ControllerKind, Firmware, FirmwareConfig};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The controller, as the command line names it.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum Controller {
    /// The field firmware's exponential-approach PID toward the latest waypoint.
    Pid,
    /// Pure pursuit along the received waypoints with curvature-limited speed.
    Lookahead,
}

impl From<Controller> for ControllerKind {
    fn from(controller: Controller) -> ControllerKind {
        match controller {
            Controller::Pid => ControllerKind::Pid,
            Controller::Lookahead => ControllerKind::Lookahead,
        }
    }
}

/// Gain presets of the exponential-approach PID.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum GainPreset {
    /// α = 50, kpO = 2, kiO = 0.0001, kdO = −1 (the field firmware).
    Field,
    /// α = 1000, kpO = 5, kiO = 0.001, kdO = 0.0001 (the published simulation).
    PublishedSim,
}

/// Reference firmware for the Robotat 3pi+ robot (host build): asks the
/// Robotat server for its pose every 100 ms, fuses it with the 32U4's odometry
/// in an EKF, follows the waypoints it is sent on TCP and streams telemetry
/// over UDP. Flags override values from --config.
#[derive(Debug, Parser)]
#[command(name = "robotat-firmware", version)]
struct Args {
    /// Robotat server address.
    #[arg(
        long,
        env = "HIL_ROBOTAT",
        value_name = "ADDR",
        default_value = "192.168.50.200:1883"
    )]
    robotat: SocketAddr,
    /// Serial device (or pty) of the 32U4, 115200 8N1.
    #[arg(long, env = "HIL_SERIAL", value_name = "PATH")]
    serial: PathBuf,
    /// Where the waypoint server listens (8-byte little-endian float32 x, y records).
    #[arg(
        long,
        env = "HIL_WAYPOINTS",
        value_name = "ADDR",
        default_value = "0.0.0.0:5005"
    )]
    waypoints_bind: SocketAddr,
    /// Where telemetry datagrams go.
    #[arg(
        long,
        env = "HIL_TELEMETRY",
        value_name = "ADDR",
        default_value = "192.168.50.116:8888"
    )]
    telemetry: SocketAddr,
    /// The robot's own address, which telemetry is sent from (hil-runner gives each robot of
    /// a fleet its own in HIL_ADDRESS); default: any.
    #[arg(long, env = "HIL_ADDRESS", value_name = "IP")]
    address: Option<std::net::IpAddr>,
    /// TOML file with a firmware configuration (the keys of FirmwareConfig);
    /// hil-runner hands one in HIL_FIRMWARE_CONFIG.
    #[arg(long, env = "HIL_FIRMWARE_CONFIG", value_name = "FILE")]
    config: Option<PathBuf>,
    /// Robotat agent id [config default: 125].
    #[arg(long, value_name = "ID")]
    agent: Option<u32>,
    /// Marker yaw offset subtracted from the body yaw, rad [default: 3.2].
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    marker_offset: Option<f64>,
    /// Controller [default: pid].
    #[arg(long, value_enum)]
    controller: Option<Controller>,
    /// PID gain preset; the single-gain flags override it [default: field].
    #[arg(long, value_enum, value_name = "PRESET")]
    gains: Option<GainPreset>,
    /// PID distance gain α.
    #[arg(long, allow_negative_numbers = true)]
    alpha: Option<f64>,
    /// PID proportional heading gain kpO.
    #[arg(long, allow_negative_numbers = true)]
    kp_o: Option<f64>,
    /// PID integral heading gain kiO.
    #[arg(long, allow_negative_numbers = true)]
    ki_o: Option<f64>,
    /// PID derivative heading gain kdO.
    #[arg(long, allow_negative_numbers = true)]
    kd_o: Option<f64>,
    /// Top speed, m/s [default: 0.5].
    #[arg(long, value_name = "M_PER_S", allow_negative_numbers = true)]
    v_max: Option<f64>,
    /// Look-ahead distance of the look-ahead controller, m [default: 0.15].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    lookahead_m: Option<f64>,
    /// Lateral acceleration limit of the look-ahead controller, m/s² [default: 1.2].
    #[arg(long, value_name = "M_PER_S2", allow_negative_numbers = true)]
    max_lateral_accel: Option<f64>,
    /// Goal driven to until the first waypoint arrives, "X,Y" in m [default: 0,0].
    #[arg(long, value_name = "X,Y", value_parser = point, allow_hyphen_values = true)]
    first_goal: Option<Point>,
    /// Stop after this many seconds (default: run until killed).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration_s: Option<f64>,
    /// Print no link messages or status lines.
    #[arg(long)]
    quiet: bool,
}

fn point(text: &str) -> Result<Point, String> {
    robot_wire::parse_point(text).map_err(|e| e.to_string())
}

fn firmware_config(args: &Args) -> Result<FirmwareConfig, String> {
    let mut config = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            toml::from_str::<FirmwareConfig>(&text)
                .map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => FirmwareConfig::default(),
    };
    if let Some(preset) = args.gains {
        config.pid = match preset {
            GainPreset::Field => PidGains::default(),
            GainPreset::PublishedSim => PidGains::published_sim(),
        };
    }
    let set = |slot: &mut f64, value: Option<f64>| {
        if let Some(v) = value {
            *slot = v;
        }
    };
    set(&mut config.pid.alpha, args.alpha);
    set(&mut config.pid.kp_o, args.kp_o);
    set(&mut config.pid.ki_o, args.ki_o);
    set(&mut config.pid.kd_o, args.kd_o);
    set(&mut config.marker_offset_rad, args.marker_offset);
    set(&mut config.v_max, args.v_max);
    set(&mut config.lookahead.lookahead_m, args.lookahead_m);
    set(
        &mut config.lookahead.max_lateral_accel,
        args.max_lateral_accel,
    );
    if let Some(agent) = args.agent {
        config.agent = agent;
    }
    if let Some(controller) = args.controller {
        config.controller = controller.into();
    }
    if let Some(goal) = args.first_goal {
        config.first_goal = goal;
    }
    config.validate().map_err(|e| e.to_string())?;
    Ok(config)
}

fn main() -> ExitCode {
    let args = Args::parse();
    let config = match firmware_config(&args) {
        Ok(config) => config,
        Err(message) => {
            eprintln!("robotat-firmware: {message}");
            return ExitCode::from(2);
        }
    };
    let until = match args.duration_s {
        Some(s) if s.is_finite() && s >= 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => {
            eprintln!("robotat-firmware: --duration-s {s} is not a number of seconds ≥ 0");
            return ExitCode::from(2);
        }
        None => None,
    };
    let host_config = HostConfig {
        robotat: args.robotat,
        serial: args.serial.clone(),
        waypoints_bind: args.waypoints_bind,
        telemetry: args.telemetry,
        source: args.address,
    };
    let mut io = match HostIo::new(host_config) {
        Ok(io) => io,
        Err(e) => {
            eprintln!("robotat-firmware: {e}");
            return ExitCode::FAILURE;
        }
    };
    if !args.quiet {
        eprintln!(
            "robotat-firmware: agent {} controller {:?} v_max {} m/s; robotat {}, serial {}, waypoints on {}, telemetry to {}",
            config.agent,
            config.controller,
            config.v_max,
            args.robotat,
            args.serial.display(),
            args.waypoints_bind,
            args.telemetry
        );
    }
    let mut firmware = Firmware::new(config);
    let start = Instant::now();
    let mut next_status = Duration::from_secs(5);
    let quiet = args.quiet;
    host::run(&mut firmware, &mut io, start, |firmware, io, now| {
        let messages = io.take_log();
        if until.is_some_and(|end| now >= end) {
            return false;
        }
        if quiet {
            return true;
        }
        for message in messages {
            eprintln!("robotat-firmware: {message}");
        }
        if now >= next_status {
            next_status = now + Duration::from_secs(5);
            let s = firmware.state();
            eprintln!(
                "robotat-firmware: t {:.1} s pose ({:.3}, {:.3}, {:.3}) goal ({:.3}, {:.3}) wheels ({:.0}, {:.0}) rpm; mocap {} corrections {} frozen {} untracked {} timeouts; {} reports",
                now.as_secs_f64(),
                s.estimate.x,
                s.estimate.y,
                s.estimate.theta,
                s.goal.x,
                s.goal.y,
                s.wheels.left_rpm,
                s.wheels.right_rpm,
                s.mocap.corrections,
                s.mocap.frozen,
                s.mocap.untracked,
                s.mocap.timeouts,
                s.serial.reports
            );
        }
        true
    });
    ExitCode::SUCCESS
}
