//! `fake-3pi`: the emulated 3pi+ 32U4 standalone, on a pty, a serial device or the TCP agent
//! port. Prints `fake-3pi ready on <path or address>` when ready and its counters at exit
//! (Ctrl-C or SIGTERM).

use std::net::{Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::{ArgGroup, Parser};
use fake_3pi::adapters::{AgentPort, Pty, Running, SerialDevice};
use fake_3pi::{Edition, Fake3pi, Fake3piConfig, ReportMode, TruePose};
use nix::sys::signal::{sigaction, SaFlags, SigAction, SigHandler, SigSet, Signal};

#[derive(Parser, Debug)]
#[command(
    name = "fake-3pi",
    version,
    about = "The Pololu 3pi+ 32U4 emulated: CBOR wheel speeds in, odometry JSON out"
)]
#[command(group(ArgGroup::new("port").required(true).args(["pty", "serial", "tcp"])))]
struct Cli {
    /// Serve on a new pty pair (the slave path is printed).
    #[arg(long)]
    pty: bool,
    /// With --pty: also make a symlink to the slave at PATH (printed instead of the slave).
    #[arg(long, value_name = "PATH", requires = "pty")]
    link: Option<PathBuf>,
    /// Serve on a serial device, e.g. /dev/ttyUSB0 (bench: the ESP32's UART2).
    #[arg(long, value_name = "DEV")]
    serial: Option<String>,
    /// With --serial: baud rate of the device (default 115200).
    #[arg(long, value_name = "N", requires = "serial")]
    baud: Option<u32>,
    /// Serve the Robotat TCP agent port at ADDR (e.g. 127.0.0.1:9090; a bare port means 127.0.0.1).
    #[arg(long, value_name = "ADDR")]
    tcp: Option<String>,
    /// reply | periodic:MS | off (default: reply; off with --tcp).
    #[arg(long, value_name = "MODE", value_parser = str::parse::<ReportMode>)]
    report: Option<ReportMode>,
    /// standard | turtle | hyper.
    #[arg(long, default_value = "standard", value_parser = str::parse::<Edition>)]
    edition: Edition,
    /// Seed of the slip noise and the serial faults.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
}

static SIGNALLED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: i32) {
    SIGNALLED.store(true, Ordering::Relaxed);
}

fn catch_signals() -> anyhow::Result<()> {
    let action = SigAction::new(
        SigHandler::Handler(on_signal),
        SaFlags::SA_RESTART,
        SigSet::empty(),
    );
    for signal in [Signal::SIGINT, Signal::SIGTERM] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe { sigaction(signal, &action) }
            .with_context(|| format!("installing a {signal} handler"))?;
    }
    Ok(())
}

fn agent_addr(text: &str) -> anyhow::Result<SocketAddr> {
    if let Ok(port) = text.parse::<u16>() {
        return Ok(SocketAddr::from((Ipv4Addr::LOCALHOST, port)));
    }
    text.parse()
        .with_context(|| format!("--tcp {text}: expected HOST:PORT with a numeric host, or a port"))
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fake-3pi: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .init();
    let cli = Cli::parse();
    let config = Fake3piConfig {
        edition: cli.edition,
        report: cli.report.unwrap_or(if cli.tcp.is_some() {
            ReportMode::Off
        } else {
            ReportMode::Reply
        }),
        baud: cli.baud.unwrap_or(Fake3piConfig::default().baud),
        // a real serial device has a real wire: its time is not modelled twice
        wire_timing: cli.serial.is_none(),
        ..Fake3piConfig::default()
    };
    config.validate()?;
    let baud = config.baud;
    catch_signals()?;

    let core = Arc::new(Mutex::new(Fake3pi::new(
        config,
        TruePose::default(),
        cli.seed,
    )));
    let start = Instant::now();
    let running: Running = if cli.pty {
        Pty::open(cli.link.as_deref())?.spawn(Arc::clone(&core), start)?
    } else if let Some(dev) = &cli.serial {
        SerialDevice::open(dev, baud)?.spawn(Arc::clone(&core), start)?
    } else if let Some(addr) = &cli.tcp {
        AgentPort::bind(agent_addr(addr)?)?.spawn(Arc::clone(&core), start)?
    } else {
        bail!("one of --pty, --serial DEV or --tcp ADDR is needed");
    };
    println!("fake-3pi ready on {}", running.location());

    while !SIGNALLED.load(Ordering::Relaxed) && !running.is_finished() {
        std::thread::sleep(Duration::from_millis(20));
    }
    let lost = running.lost_output_bytes();
    let ended = running.join();
    let counters = core
        .lock()
        .map_err(|_| anyhow::anyhow!("core mutex poisoned"))?
        .counters();
    println!(
        "fake-3pi counters {}",
        serde_json::json!({ "core": counters, "lost_output_bytes": lost })
    );
    ended.context("adapter failed")
}
