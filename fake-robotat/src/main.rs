//! `fake-robotat`: the emulated Robotat server on its own, with static or scripted bodies.
//!
//! Prints `fake-robotat listening on IP:PORT` on stdout once it listens, logs to stderr, and
//! prints its counters to stderr when stopped by Ctrl-C or SIGTERM.

use std::io::IsTerminal;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Parser;
use fake_robotat::{
    server, AgentConfig, CameraLayout, Framing, MarkerLayout, Motion, PlanarPose, PoseSource,
    Robotat, RobotatConfig, ScriptedPoses, Trajectory, UntrackedMode,
};
use tokio::io::AsyncWriteExt;

/// Fake Robotat motion-capture server (TCP + JSON, SPEC §3).
#[derive(Parser, Debug)]
#[command(name = "fake-robotat", version)]
struct Args {
    /// Address to listen on; port 0 picks a free one; `:PORT` means 127.0.0.1:PORT.
    #[arg(long, default_value = "127.0.0.1:1883", value_parser = parse_bind)]
    bind: SocketAddr,
    /// Reply framing: `array` (MATLAB/Python toolboxes) or `object` (`{"data":[…]}`, field firmware).
    #[arg(long, default_value = "array", value_parser = parse_framing)]
    framing: Framing,
    /// A body standing still: `ID=X,Y,YAW_DEG` (metres, degrees). Repeatable.
    #[arg(long = "static", value_name = "ID=X,Y,YAW_DEG", value_parser = parse_static)]
    statics: Vec<(u32, PlanarPose)>,
    /// A body following a looped CSV trajectory (`t,x,y,yaw_deg` lines): `ID=FILE.csv`. Repeatable.
    #[arg(long = "trajectory", value_name = "ID=FILE.csv", value_parser = parse_trajectory)]
    trajectories: Vec<(u32, PathBuf)>,
    /// Camera layout file (default: the built-in `fixtures/cameras.toml`).
    #[arg(long)]
    cameras: Option<PathBuf>,
    /// Markers on every body: 3 or 4.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(3..=4))]
    markers: u8,
    /// Reply for untracked bodies: `freeze`, `zeros` or `silent`.
    #[arg(long, default_value = "freeze", value_parser = parse_untracked)]
    untracked: UntrackedMode,
    /// Fixed reply latency in milliseconds.
    #[arg(long, default_value_t = 0.0)]
    latency_ms: f64,
    /// Extra reply latency, uniform in [0, JITTER] milliseconds.
    #[arg(long, default_value_t = 0.0)]
    jitter_ms: f64,
    /// Probability that a reply is dropped.
    #[arg(long = "drop", value_name = "P", default_value_t = 0.0)]
    drop_probability: f64,
    /// Seed of the noise and fault randomness.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Most clients served at once; a new one takes an idle client's place or is refused.
    #[arg(long, default_value_t = RobotatConfig::default().max_connections)]
    max_connections: usize,
    /// A client silent this long (ms) is disconnected.
    #[arg(long, default_value_t = RobotatConfig::default().idle_timeout_ms)]
    idle_timeout_ms: u64,
    /// The server as modelled before the 2026 measurements (`RobotatConfig::before_2026`): no
    /// greeting, never-tracked rows of zeros, every frame published, no modelled latency.
    #[arg(long)]
    before_2026: bool,
}

fn parse_bind(text: &str) -> Result<SocketAddr, String> {
    let full = if text.starts_with(':') {
        format!("127.0.0.1{text}")
    } else {
        text.to_string()
    };
    full.parse()
        .map_err(|_| format!("`{text}`: expected IP:PORT (or :PORT for loopback)"))
}

fn parse_framing(text: &str) -> Result<Framing, String> {
    match text {
        "array" => Ok(Framing::Array),
        "object" => Ok(Framing::Object),
        _ => Err(format!("`{text}`: expected `array` or `object`")),
    }
}

fn parse_untracked(text: &str) -> Result<UntrackedMode, String> {
    match text {
        "freeze" => Ok(UntrackedMode::Freeze),
        "zeros" => Ok(UntrackedMode::Zeros),
        "silent" => Ok(UntrackedMode::Silent),
        _ => Err(format!("`{text}`: expected `freeze`, `zeros` or `silent`")),
    }
}

fn parse_id(text: &str) -> Result<u32, String> {
    match text.trim().parse::<u32>() {
        Ok(id) if id > 0 => Ok(id),
        _ => Err(format!("`{text}` is not a positive rigid-body id")),
    }
}

fn parse_static(text: &str) -> Result<(u32, PlanarPose), String> {
    let (id, values) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}`: expected ID=X,Y,YAW_DEG"))?;
    let numbers: Vec<f64> = values
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().filter(|n| n.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("`{values}`: expected three numbers X,Y,YAW_DEG"))?;
    let [x, y, yaw_deg] = numbers[..] else {
        return Err(format!("`{values}`: expected three numbers X,Y,YAW_DEG"));
    };
    Ok((
        parse_id(id)?,
        PlanarPose {
            x,
            y,
            yaw: yaw_deg.to_radians(),
        },
    ))
}

fn parse_trajectory(text: &str) -> Result<(u32, PathBuf), String> {
    let (id, path) = text
        .split_once('=')
        .ok_or_else(|| format!("`{text}`: expected ID=FILE.csv"))?;
    Ok((parse_id(id)?, PathBuf::from(path)))
}

/// The server configuration and the standalone world the flags describe.
fn build(args: &Args) -> Result<(RobotatConfig, ScriptedPoses)> {
    let mut poses = ScriptedPoses::new();
    for (id, pose) in &args.statics {
        poses.insert(*id, Motion::Static(*pose));
    }
    for (id, path) in &args.trajectories {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read trajectory {}", path.display()))?;
        let trajectory = Trajectory::parse_csv(&text)
            .with_context(|| format!("trajectory {}", path.display()))?;
        if args.statics.iter().any(|(s, _)| s == id) {
            bail!("body {id} is given both --static and --trajectory");
        }
        poses.insert(*id, Motion::Trajectory(trajectory));
    }
    let mut config = RobotatConfig {
        framing: args.framing,
        max_connections: args.max_connections,
        idle_timeout_ms: args.idle_timeout_ms,
        ..if args.before_2026 {
            RobotatConfig::before_2026()
        } else {
            RobotatConfig::default()
        }
    };
    if let Some(path) = &args.cameras {
        config.mocap.cameras = CameraLayout::load(path)?;
    }
    config.mocap.untracked = args.untracked;
    let markers = if args.markers == 3 {
        MarkerLayout::Three
    } else {
        MarkerLayout::Four
    };
    config.mocap.agents = poses
        .ids()
        .map(|id| AgentConfig {
            id,
            markers: markers.clone(),
            ..AgentConfig::default()
        })
        .collect();
    config.faults.latency_ms = args.latency_ms;
    config.faults.jitter_ms = args.jitter_ms;
    config.faults.drop_probability = args.drop_probability;
    Ok((config, poses))
}

async fn stop_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut terminate) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = terminate.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// One thread serves every client, as the rig's own real-clock runs serve them: under 1000
/// connections with 100 hostile its good clients' p99 is 0.46× the epoll floor's, against
/// 2.5× on two workers (README, "Tests, fuzzing, benchmark").
#[tokio::main(flavor = "current_thread")]
async fn main() -> ExitCode {
    match run().await {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fake-robotat: {e:#}");
            ExitCode::FAILURE
        }
    }
}

async fn run() -> Result<()> {
    tracing_subscriber::fmt()
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "fake_robotat=info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let args = Args::parse();
    let (config, poses) = build(&args)?;
    if args.statics.is_empty() && args.trajectories.is_empty() {
        tracing::warn!(
            "no bodies defined (--static/--trajectory): every id is answered with zeros"
        );
    }
    let robotat = Robotat::new(config, args.seed).context("invalid configuration")?;
    let listener = tokio::net::TcpListener::bind(args.bind)
        .await
        .with_context(|| format!("cannot listen on {}", args.bind))?;
    let address = listener.local_addr()?;
    let mut stdout = tokio::io::stdout();
    stdout
        .write_all(format!("fake-robotat listening on {address}\n").as_bytes())
        .await?;
    stdout.flush().await?;
    let core = Arc::new(Mutex::new(robotat));
    let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(poses));
    server::serve(
        listener,
        core.clone(),
        source,
        Instant::now(),
        stop_signal(),
    )
    .await?;
    let counters = core.lock().unwrap_or_else(|p| p.into_inner()).counters();
    eprintln!(
        "fake-robotat counters: {}",
        serde_json::to_string(&counters)?
    );
    Ok(())
}
