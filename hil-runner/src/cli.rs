//! The command line: `run` a scenario (`--view` to watch it in a browser),
//! `view` a recorded run, `search` fault plans for one that breaks a firmware,
//! plan a `route`, draw the `map`, `idf build` an ESP-IDF app for the host and
//! `bench check` the bench set-up. Exit codes: 0 all assertions hold, 1 an
//! assertion failed (`search`: a failure found), 2 usage or config error, 3 the
//! firmware crashed or hung (`bench check`: 0 every step passed, 1 one failed,
//! 2 usage or config error).

use std::io::Write;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use clap::{Parser, Subcommand};
use track::{MapSvg, Point, Track};

use crate::run::{exit_code, ClockKind, FirmwareTarget, Scenario};

#[derive(Parser)]
#[command(
    name = "hil-runner",
    version,
    about = "Runs firmware around the Guatemala track against the fake Robotat and the fake 3pi"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs a scenario and writes trace.jsonl, summary.json, route.svg, errors.svg.
    Run(RunArgs),
    /// Plans a route on the lane graph and reports its tightest radius.
    Route {
        /// Start, `X,Y` in metres.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        from: Point,
        /// End, `X,Y` in metres.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        to: Point,
        /// Point spacing in metres.
        #[arg(long, default_value_t = 0.1)]
        spacing: f64,
        /// Writes the route as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Draws the track with its zones and the mocap dead zones shaded.
    Map {
        #[arg(long)]
        out: PathBuf,
        /// Marker layout on the robot: 3 or 4 markers.
        #[arg(long, default_value_t = 4)]
        markers: u32,
        /// Size of a visibility cell in metres.
        #[arg(long, default_value_t = 0.05)]
        cell: f64,
    },
    /// Serves the view of a recorded run (trace.jsonl, summary.json) with play, pause,
    /// speed and seek; prints `view on http://IP:PORT/` and serves until Ctrl-C.
    View {
        /// A run's output directory.
        dir: PathBuf,
        /// IP:PORT to listen on (port 0: a free one).
        #[arg(long, default_value = DEFAULT_VIEW)]
        bind: String,
    },
    /// ESP-IDF apps on the host.
    Idf {
        #[command(subcommand)]
        command: IdfCommand,
    },
    /// A real ESP32 on the bench.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// Searches fault plans on the virtual clock for one that breaks the firmware and shrinks
    /// it to a one-file reproducer (DIR/minimal.toml).
    Search(SearchArgs),
}

#[derive(clap::Args)]
struct SearchArgs {
    /// The scenario TOML file (its `[search]` table narrows the search space).
    scenario: PathBuf,
    /// reference | idf:DIR
    #[arg(long, default_value = "reference", value_parser = str::parse::<FirmwareTarget>)]
    firmware: FirmwareTarget,
    /// Runs to try before giving up.
    #[arg(long, default_value_t = 100, conflicts_with = "time")]
    budget: usize,
    /// Wall time to search for, s (instead of a budget of runs).
    #[arg(long)]
    time: Option<f64>,
    /// Seed of the plans (each run's own seed is drawn from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Plans run in parallel.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Output directory: search.jsonl, summary.json, minimal.toml, failing/, minimal/.
    #[arg(long)]
    out: PathBuf,
    /// Overrides a scenario key (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Keep searching the whole budget and shrink the worst failure (the earliest verdict).
    #[arg(long)]
    keep_searching: bool,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Checks step by step what `run --firmware bench` needs and says what to do for each
    /// failure: the serial device, the console, the lab addresses and ports, the ESP32.
    Check {
        /// A scenario whose `[bench]` section to check (default: the built-in bench defaults).
        scenario: Option<PathBuf>,
        /// Overrides a scenario key, e.g. `--set bench.serial=/dev/ttyUSB1` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Also waits up to S seconds for a wheel command from the ESP32 on the serial line.
        #[arg(long, value_name = "S")]
        wait_s: Option<f64>,
    },
}

#[derive(Subcommand)]
enum IdfCommand {
    /// Builds the app in DIR for the host and prints the executable's path.
    Build {
        dir: PathBuf,
        /// CONFIG_NAME=VALUE applied after the app's sdkconfig (repeatable), as menuconfig would
        #[arg(long = "set-config", value_name = "CONFIG_X=VALUE", value_parser = idf_host::BuildOptions::parse_config)]
        set_config: Vec<(String, String)>,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario TOML files, or directories (each means its `*.toml`, in name order).
    #[arg(required = true, value_name = "SCENARIO|DIR")]
    scenarios: Vec<PathBuf>,
    /// reference | exec:CMD | idf:DIR | bench
    #[arg(long, default_value = "reference", value_parser = str::parse::<FirmwareTarget>)]
    firmware: FirmwareTarget,
    /// virtual | real; default: the scenario's `clock`, else virtual
    /// (exec and bench always run on the real clock).
    #[arg(long, value_parser = str::parse::<ClockKind>)]
    clock: Option<ClockKind>,
    /// Run seed (the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory; default runs/<scenario>-<timestamp>. With several
    /// scenarios, each writes into DIR/<scenario>/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overrides a scenario key, e.g. `--set speed=0.2` (repeatable; applies to every scenario).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Writes every run's assertions as JUnit XML (one test suite per scenario).
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Runs up to N virtual-clock scenarios at a time (real-clock ones run one by one).
    #[arg(long, short = 'j', default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
    jobs: u16,
    /// exec/idf: start the firmware stopped and print how to attach gdb.
    #[arg(long)]
    gdb: bool,
    /// More log output on stderr (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count)]
    verbose: u8,
    /// Only the summary line of each run and its failures; no progress.
    #[arg(short, long, conflicts_with = "verbose")]
    quiet: bool,
    /// Serves a live view of the run at ADDR (default 127.0.0.1:8700; port 0: a free one)
    /// and prints `view on http://IP:PORT/` when it is ready. One scenario only.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_VIEW)]
    view: Option<String>,
    /// With --view, a virtual-clock run goes X times as fast as the wall clock (default 1).
    #[arg(long, value_name = "X", default_value_t = 1.0, requires = "view")]
    view_speed: f64,
}

/// Where the view listens unless told: loopback.
const DEFAULT_VIEW: &str = "127.0.0.1:8700";

/// `X,Y` in metres (robot-wire's validating parser).
fn parse_point(s: &str) -> Result<Point, String> {
    let p = robot_wire::parse_point(s).map_err(|e| e.to_string())?;
    Ok(Point { x: p.x, y: p.y })
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let level = match &cli.command {
        Command::Run(args) if args.quiet => "error",
        Command::Run(args) => match args.verbose {
            0 => "warn",
            1 => "info",
            2 => "debug",
            _ => "trace",
        },
        _ => "warn",
    };
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| level.into()),
        )
        .with_writer(std::io::stderr)
        .try_init();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Route {
            from,
            to,
            spacing,
            csv,
        } => route(from, to, spacing, csv),
        Command::Map { out, markers, cell } => map(out, markers, cell),
        Command::View { dir, bind } => view_recorded(dir, bind),
        Command::Idf {
            command: IdfCommand::Build { dir, set_config },
        } => idf_build(dir, set_config),
        Command::Search(args) => search(args),
        Command::Bench {
            command:
                BenchCommand::Check {
                    scenario,
                    set,
                    wait_s,
                },
        } => bench_check(scenario, &set, wait_s),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            eprintln!("hil-runner: {message}");
            2
        }
    }
}

/// One scenario of a `run`: where it came from, the loaded scenario (or
/// why it did not load) and its output directory.
struct Job {
    name: String,
    scenario: Result<Scenario, String>,
    out: PathBuf,
}

/// How one scenario's run ended.
enum Ended {
    Ran(Box<crate::summary::Summary>),
    /// The target is not available here (a bench serial device not plugged in).
    Unavailable(String),
    /// Config or setup error.
    Error(String),
}

impl Ended {
    fn exit_code(&self) -> i32 {
        match self {
            Ended::Ran(summary) => exit_code(summary),
            Ended::Unavailable(_) | Ended::Error(_) => 2,
        }
    }
}

/// The scenario files named on the command line: files as given,
/// directories as their `*.toml` files in name order.
fn scenario_files(args: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for arg in args {
        if arg.is_dir() {
            let entries = std::fs::read_dir(arg).map_err(|e| format!("{}: {e}", arg.display()))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
                .collect();
            if found.is_empty() {
                return Err(format!(
                    "{}: no *.toml scenario in this directory",
                    arg.display()
                ));
            }
            found.sort();
            files.extend(found);
        } else {
            files.push(arg.clone());
        }
    }
    Ok(files)
}

fn run(args: RunArgs) -> Result<i32, String> {
    let mut overrides = args.set.clone();
    if let Some(seed) = args.seed {
        overrides.push(format!("seed={seed}"));
    }
    let files = scenario_files(&args.scenarios)?;
    let several = files.len() > 1;
    // Bars of parallel runs would overwrite each other; status lines don't.
    let stderr_terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let stamp = timestamp();
    let command: Vec<String> = std::env::args().collect();
    let mut names: Vec<String> = Vec::new();
    let jobs: Vec<Job> = files
        .iter()
        .map(|path| {
            let stem = path
                .file_stem()
                .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
            let mut name = stem.clone();
            let mut n = 1;
            while names.contains(&name) {
                n += 1;
                name = format!("{stem}-{n}");
            }
            names.push(name.clone());
            let out = match (&args.out, several) {
                (Some(dir), false) => dir.clone(),
                (Some(dir), true) => dir.join(&name),
                (None, _) => PathBuf::from("runs").join(format!("{name}-{stamp}")),
            };
            let scenario = Scenario::load_with(path, &overrides)
                .map(|s| {
                    let mut s = s
                        .firmware(args.firmware.clone())
                        .command_line(shell_words(&command));
                    if let Some(clock) = args.clock {
                        s = s.clock(clock);
                    }
                    s.gdb(args.gdb)
                        .progress(!args.quiet && (!several || !stderr_terminal))
                        .out_dir(&out)
                })
                .map_err(|e| e.to_string());
            Job {
                name,
                scenario,
                out,
            }
        })
        .collect();
    if !several {
        if let Err(e) = &jobs[0].scenario {
            return Err(e.clone());
        }
    }
    let mut jobs = jobs;
    let live = match &args.view {
        Some(bind) => Some(start_live_view(&mut jobs, bind, args.view_speed)?),
        None => None,
    };
    crate::signals::install();
    let ended = run_jobs(&jobs, usize::from(args.jobs), args.quiet);
    if let Some(live) = live {
        live.finish(&jobs[0], ended.first().and_then(Option::as_ref));
    }
    if let Some(path) = &args.junit {
        let runs: Vec<crate::junit::JunitRun<'_>> = jobs
            .iter()
            .zip(&ended)
            .filter_map(|(job, ended)| {
                Some(match ended.as_ref()? {
                    Ended::Ran(summary) => crate::junit::JunitRun::Ran {
                        summary,
                        out_dir: Some(&job.out),
                    },
                    Ended::Unavailable(reason) => crate::junit::JunitRun::Skipped {
                        scenario: job.name.clone(),
                        reason: reason.clone(),
                    },
                    Ended::Error(message) => crate::junit::JunitRun::Error {
                        scenario: job.name.clone(),
                        message: message.clone(),
                    },
                })
            })
            .collect();
        std::fs::write(path, crate::junit::junit_xml_runs(&runs))
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    // a signal that came after every run had ended and written its summary cut nothing short:
    // the exit code then says how the runs went, as their summaries do
    let cut_short = ended.iter().any(|e| match e {
        None => true,
        Some(Ended::Ran(summary)) => summary.interrupted,
        Some(_) => false,
    });
    if let Some(signal) = crate::signals::interrupted().filter(|_| cut_short) {
        say(format!("interrupted by {}", signal.name()));
        return Ok(signal.exit_code());
    }
    let worst = ended
        .iter()
        .map(|e| e.as_ref().map_or(2, Ended::exit_code))
        .max()
        .unwrap_or(0);
    if several {
        let count = |code: i32| {
            ended
                .iter()
                .filter(|e| e.as_ref().map_or(2, Ended::exit_code) == code)
                .count()
        };
        say(format!(
            "{} scenarios: {} passed, {} failed, {} not run (config or setup), {} firmware crashed or hung; exit {worst}",
            jobs.len(),
            count(0),
            count(1),
            count(2),
            count(3)
        ));
    }
    Ok(worst)
}

/// Runs the jobs: virtual-clock ones up to `parallel` at a time, then the
/// real-clock ones one by one; each result is printed as it comes. `None`
/// for a job not started because a signal ended the run.
fn run_jobs(jobs: &[Job], parallel: usize, quiet: bool) -> Vec<Option<Ended>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let results: Vec<Mutex<Option<Ended>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let run_one = |i: usize| {
        if crate::signals::interrupted().is_some() {
            return;
        }
        let job = &jobs[i];
        let ended = match &job.scenario {
            Err(e) => Ended::Error(e.clone()),
            Ok(scenario) => match scenario.run() {
                Ok(summary) => Ended::Ran(Box::new(summary)),
                Err(crate::run::RunError::Setup(e)) if scenario_is_bench(scenario) => {
                    Ended::Unavailable(e)
                }
                Err(e) => Ended::Error(e.to_string()),
            },
        };
        print_result(job, &ended, quiet);
        if let Ok(mut slot) = results[i].lock() {
            *slot = Some(ended);
        }
    };
    let is_virtual = |job: &Job| {
        job.scenario
            .as_ref()
            .is_ok_and(|s| s.effective_clock() == ClockKind::Virtual)
    };
    let virtual_jobs: Vec<usize> = (0..jobs.len()).filter(|&i| is_virtual(&jobs[i])).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..parallel.min(virtual_jobs.len()).max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                match virtual_jobs.get(k) {
                    Some(&i) => run_one(i),
                    None => break,
                }
            });
        }
    });
    for i in (0..jobs.len()).filter(|&i| !is_virtual(&jobs[i])) {
        run_one(i);
    }
    results
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_else(|p| p.into_inner()))
        .collect()
}

/// A live view of the one run: its server and feed.
struct LiveView {
    server: crate::view::server::ViewServer,
    feed: std::sync::Arc<crate::view::LiveFeed>,
}

/// Starts the view of `jobs`' one scenario at `bind` and sets the run to feed it.
fn start_live_view(jobs: &mut [Job], bind: &str, speed: f64) -> Result<LiveView, String> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(format!("--view-speed {speed}: must be a positive number"));
    }
    let [job] = jobs else {
        return Err("--view watches one scenario; name one".into());
    };
    let scenario = job.scenario.as_ref().map_err(Clone::clone)?;
    let setup = crate::run::Setup::resolve(scenario).map_err(|e| e.to_string())?;
    let clock = scenario.effective_clock();
    let title = format!(
        "{} · {} · {clock} clock · network {} · seed {}",
        job.name,
        scenario.target(),
        crate::run::network_name(scenario.target(), &setup),
        setup.seed
    );
    let mut scene = crate::view::Scene::of_setup(title, &setup, "live");
    scene.max_cross_track_m = scenario.file.assertions.max_cross_track_m;
    let feed = crate::view::LiveFeed::new();
    let pace = (clock == ClockKind::Virtual).then_some(speed);
    let observer = crate::view::live_observer(feed.clone(), setup.route.clone(), setup.agent, pace);
    let server = crate::view::server::ViewServer::start(
        bind,
        &scene,
        crate::view::server::Source::Live(feed.clone()),
    )?;
    say(format!("view on {}", server.url()));
    job.scenario = Ok(scenario.clone().observe(observer));
    Ok(LiveView { server, feed })
}

impl LiveView {
    /// Shows the run's end to every browser (up to 2 s for them to read it), then stops.
    fn finish(self, job: &Job, ended: Option<&Ended>) {
        use std::sync::atomic::Ordering;
        let end = match ended {
            Some(Ended::Ran(summary)) => {
                let report = job.out.join("report.html");
                crate::view::RunEnd::of_summary(summary, Some(report.display().to_string()))
            }
            Some(Ended::Unavailable(e)) | Some(Ended::Error(e)) => crate::view::RunEnd {
                verdict: "not run".into(),
                at_s: 0.0,
                cause: e.clone(),
                passed: false,
                report: None,
            },
            None => crate::view::RunEnd {
                verdict: "interrupted".into(),
                at_s: 0.0,
                cause: "interrupted before it started".into(),
                passed: false,
                report: None,
            },
        };
        self.feed.finish(&end);
        self.feed.wait_delivered(std::time::Duration::from_secs(2));
        let _ = writeln!(
            std::io::stderr(),
            "view: {} frames, {} browser(s) connected, {} frames dropped for slow browsers",
            self.feed.frames.load(Ordering::Relaxed),
            self.feed.connected.load(Ordering::Relaxed),
            self.feed.dropped.load(Ordering::Relaxed)
        );
        self.server.stop();
    }
}

/// `hil-runner view RUN_DIR`: serves the recorded run until a signal.
fn view_recorded(dir: PathBuf, bind: String) -> Result<i32, String> {
    let recording = crate::view::replay::Recording::load(&dir)?;
    let source = crate::view::server::Source::Replay {
        recording: recording.to_json().into(),
        dir: dir.clone(),
    };
    crate::signals::install();
    let server = crate::view::server::ViewServer::start(&bind, &recording.scene, source)?;
    say(format!("view on {}", server.url()));
    say(format!(
        "{}: {} frames over {:.1} s; Ctrl-C stops",
        dir.display(),
        recording.frames.len(),
        recording.summary.duration_s
    ));
    while crate::signals::interrupted().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    server.stop();
    Ok(0)
}

fn scenario_is_bench(scenario: &Scenario) -> bool {
    scenario.target() == &FirmwareTarget::Bench
}

/// Prints one run's result as one block (runs in parallel do not interleave).
fn print_result(job: &Job, ended: &Ended, quiet: bool) {
    let mut lines = Vec::new();
    match ended {
        Ended::Ran(summary) => {
            lines.push(crate::report::summary_line(summary));
            for a in &summary.assertions {
                if !quiet || !a.ok {
                    lines.push(crate::report::assertion_line(a));
                }
            }
            lines.push(crate::report::verdict_line(summary));
            if let Some(failure) = &summary.firmware_failure {
                lines.push(format!("  firmware failed: {failure}"));
            }
            if !quiet {
                lines.push(format!("  outputs in {}", job.out.display()));
                lines.push(format!(
                    "  report: {}",
                    job.out.join("report.html").display()
                ));
            }
        }
        Ended::Unavailable(e) => {
            let _ = writeln!(std::io::stderr(), "hil-runner: {e}");
            lines.push(format!(
                "{}: not run, the target is not available",
                job.name
            ));
        }
        Ended::Error(e) => {
            let _ = writeln!(std::io::stderr(), "hil-runner: {e}");
            lines.push(format!("{}: not run (config or setup error)", job.name));
        }
    }
    let mut out = std::io::stdout().lock();
    for line in lines {
        let _ = writeln!(out, "{line}");
    }
}

fn route(from: Point, to: Point, spacing: f64, csv: Option<PathBuf>) -> Result<i32, String> {
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(format!("--spacing {spacing}: must be positive"));
    }
    let track = Track::builtin();
    let route = track
        .plan_route(from, to, spacing)
        .map_err(|e| e.to_string())?;
    let (radius, at) = route.tightest_radius();
    say(format!(
        "{} points, {:.2} m; tightest radius {:.3} m at ({:.2}, {:.2})",
        route.points.len(),
        route.length(),
        radius,
        at.x,
        at.y
    ));
    if let Some(path) = csv {
        std::fs::write(&path, route.to_csv()).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(0)
}

fn map(out: PathBuf, markers: u32, cell: f64) -> Result<i32, String> {
    let layout = match markers {
        3 => fake_robotat::MarkerLayout::Three,
        4 => fake_robotat::MarkerLayout::Four,
        n => return Err(format!("--markers {n}: expected 3 or 4")),
    };
    if !(cell.is_finite() && cell >= 0.01) {
        return Err(format!("--cell {cell}: must be at least 0.01"));
    }
    let track = Track::builtin();
    let height = fake_robotat::AgentConfig::default().marker_height_m;
    let visibility = fake_robotat::VisibilityMap::compute(
        &fake_robotat::CameraLayout::builtin(),
        &layout,
        height,
        cell,
    );
    let dead: Vec<(f64, f64, f64)> = visibility
        .cells()
        .filter(|(_, _, tracked)| !tracked)
        .map(|(x, y, _)| (x, y, cell))
        .collect();
    let svg = MapSvg::new(&track)
        .shade_cells(&dead, "mocap dead zone")
        .finish();
    std::fs::write(&out, svg).map_err(|e| format!("{}: {e}", out.display()))?;
    say(format!(
        "{}: dead zones {:.2} m² with {markers} markers",
        out.display(),
        visibility.dead_area_m2()
    ));
    Ok(0)
}

fn idf_build(dir: PathBuf, config: Vec<(String, String)>) -> Result<i32, String> {
    let options = idf_host::BuildOptions { config };
    let exe = idf_host::build_with(&dir, &options).map_err(|e| e.to_string())?;
    say(format!("{}", exe.display()));
    Ok(0)
}

fn search(args: SearchArgs) -> Result<i32, String> {
    let time = match args.time {
        Some(t) if !(t.is_finite() && t > 0.0 && t <= 86_400.0) => {
            return Err(format!("--time {t}: must be in (0, 86400] s"))
        }
        t => t.map(std::time::Duration::from_secs_f64),
    };
    if args.jobs == 0 || args.jobs > 64 {
        return Err(format!("--jobs {}: must be in [1, 64]", args.jobs));
    }
    let budget = if time.is_some() {
        usize::MAX
    } else {
        args.budget
    };
    crate::signals::install();
    let request = crate::search::SearchRequest {
        scenario_path: args.scenario,
        overrides: args.set,
        firmware: args.firmware,
        budget,
        time,
        seed: args.seed,
        jobs: args.jobs,
        out: args.out.clone(),
        keep_searching: args.keep_searching,
        progress: true,
    };
    let summary = crate::search::search(&request).map_err(|e| e.to_string())?;
    say(format!(
        "search: {} runs ({} searching) in {:.1} s, {:.1} runs/s; failures {:?}",
        summary.runs, summary.search_runs, summary.wall_s, summary.runs_per_s, summary.failures
    ));
    match (&summary.minimal_plan, summary.verdict, &summary.cause) {
        (Some(plan), Some(verdict), Some(cause)) => {
            say(format!(
                "  found: {} — {cause}",
                crate::run::verdict_name(verdict)
            ));
            say(format!(
                "  minimal plan after {} shrink steps: {:?}",
                summary.shrink_steps,
                plan.kinds()
            ));
            say(format!(
                "  reproducer: {}",
                args.out.join("minimal.toml").display()
            ));
            Ok(1)
        }
        _ => {
            say("  nothing found: every run passed".to_string());
            Ok(0)
        }
    }
}

fn bench_check(
    scenario: Option<PathBuf>,
    set: &[String],
    wait_s: Option<f64>,
) -> Result<i32, String> {
    let wait = match wait_s {
        Some(s) if s.is_finite() && s > 0.0 && s <= 600.0 => {
            Some(std::time::Duration::from_secs_f64(s))
        }
        Some(s) => return Err(format!("--wait-s {s}: must be in (0, 600] s")),
        None => None,
    };
    let file = match &scenario {
        Some(path) => crate::scenario::load_file(path, set),
        None => crate::scenario::parse(
            std::path::Path::new("bench check"),
            "route = \"route1\"\n",
            set,
        ),
    }
    .map_err(|e| e.to_string())?;
    say("bench check (hil-runner/README.md, \"A real ESP32: bench\"):".into());
    let steps = crate::bench::check(&file.bench, file.robot.model.baud, wait);
    for step in &steps {
        say(step.lines());
    }
    let failed = steps.iter().filter(|s| !s.ok).count();
    if wait.is_none() {
        say("  (the ESP32 itself: add --wait-s 5 to wait for its wheel commands)".into());
    }
    if failed == 0 {
        say(format!("all {} steps passed", steps.len()));
        Ok(0)
    } else {
        say(format!("{failed} of {} steps failed", steps.len()));
        Ok(1)
    }
}

/// `args` as one shell command line (quoted where needed), to copy and run again.
fn shell_words(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints a line on stdout; a closed stdout (`| head`) is not an error.
fn say(line: String) {
    let _ = writeln!(std::io::stdout(), "{line}");
}

/// `YYYYMMDD-HHMMSS` (UTC) for default output directories.
fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rest) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}
