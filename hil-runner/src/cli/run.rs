//! `hil-runner run SCENARIO|DIR…`: scenarios run, one by one or in parallel, each result
//! printed as it comes, JUnit written, and with `--view` a live view in the browser.

use std::io::Write;
use std::path::PathBuf;

use super::flags;
use super::{complain, printable, say, shell_words, timestamp, DEFAULT_VIEW};
use crate::model::record::exit_code;
use crate::model::scenario::Scenario;
use crate::model::shard::Shard;
use crate::model::target::{ClockKind, FirmwareTarget};

#[derive(clap::Args)]
pub(super) struct RunArgs {
    /// Scenario TOML files, or directories (each means its `*.toml`, in name order).
    #[arg(required = true, value_name = "SCENARIO|DIR")]
    pub(super) scenarios: Vec<PathBuf>,
    /// reference | exec:CMD | idf:DIR | bench
    #[arg(long, default_value = "reference", value_parser = str::parse::<FirmwareTarget>)]
    pub(super) firmware: FirmwareTarget,
    /// virtual | real; default: the scenario's `clock`, else virtual
    /// (exec and bench always run on the real clock).
    #[arg(long, value_parser = str::parse::<ClockKind>)]
    pub(super) clock: Option<ClockKind>,
    /// Run seed (the scenario's `seed`).
    #[arg(long)]
    pub(super) seed: Option<u64>,
    /// Output directory; default runs/<scenario>-<timestamp>. With several
    /// scenarios, each writes into DIR/<scenario>/.
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Overrides a scenario key, e.g. `--set speed=0.2` (repeatable; applies to every scenario).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(super) set: Vec<String>,
    /// Writes every run's assertions as JUnit XML (one test suite per scenario).
    #[arg(long)]
    pub(super) junit: Option<PathBuf>,
    /// Runs up to N virtual-clock scenarios at a time (real-clock ones run one by one).
    #[arg(long, short = 'j', default_value_t = 1, value_parser = flags::count(&flags::JOBS))]
    pub(super) jobs: usize,
    /// exec/idf: start the firmware stopped and print how to attach gdb.
    #[arg(long)]
    pub(super) gdb: bool,
    /// More log output on stderr (-v info, -vv debug, -vvv trace); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub(super) verbose: u8,
    /// Only the summary line of each run and its failures; no progress.
    #[arg(short, long, conflicts_with = "verbose")]
    pub(super) quiet: bool,
    /// Serves a live view of the run at ADDR (default 127.0.0.1:8700; port 0: a free one)
    /// and prints `view on http://IP:PORT/` when it is ready. One scenario only.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = DEFAULT_VIEW)]
    pub(super) view: Option<String>,
    /// With --view, a virtual-clock run goes X times as fast as the wall clock (default 1).
    #[arg(long, value_name = "X", default_value_t = 1.0, requires = "view", value_parser = flags::number(&flags::VIEW_SPEED))]
    pub(super) view_speed: f64,
    /// Runs only shard I of N (1 ≤ I ≤ N ≤ 1000): the scenarios at positions I-1, I-1+N, …
    /// of the sorted scenario paths; writes DIR/summary.json and DIR/junit.xml for `merge`.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true, requires = "out", conflicts_with = "view", value_parser = flags::shard)]
    pub(super) shard: Option<Shard>,
}

/// One scenario of a `run`: where it came from, the loaded scenario (or
/// why it did not load) and its output directory.
pub(super) struct Job {
    name: String,
    scenario: Result<Scenario, String>,
    out: PathBuf,
}

/// How one scenario's run ended.
pub(super) enum Ended {
    Ran(Box<crate::model::summary::Summary>),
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

/// The scenario files named on the command line: files as given, directories as every entry
/// named `*.toml` in name order — one that is not a readable scenario (a dangling or looping
/// link, a directory) stays in the list, so it is reported and counted like any scenario
/// that does not load, never skipped in silence.
pub(super) fn scenario_files(args: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for arg in args {
        if arg.is_dir() {
            let entries = std::fs::read_dir(arg).map_err(|e| format!("{}: {e}", arg.display()))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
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

pub(super) fn run(args: RunArgs) -> Result<i32, String> {
    let mut overrides = args.set.clone();
    if let Some(seed) = args.seed {
        overrides.push(format!("seed={seed}"));
    }
    let files = scenario_files(&args.scenarios)?;
    // a shard always writes DIR/<scenario>/, as the whole list would
    let several = files.len() > 1 || args.shard.is_some();
    if let Some(dir) = &args.out {
        crate::out::files::check_out_dir(dir, crate::out::files::RUN_FILES, "--out")?;
        if args.shard.is_some() {
            // a rerun's shard is unfinished until it writes its own
            match std::fs::remove_file(dir.join("summary.json")) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(format!("--out {}: {e}", dir.display()));
                }
                _ => {}
            }
        }
    }
    if let Some(path) = &args.junit {
        crate::out::files::check_writable(path, "--junit")?;
    }
    // Bars of parallel runs would overwrite each other; status lines don't.
    let stderr_terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let stamp = timestamp();
    let command: Vec<String> = std::env::args().collect();
    // names over the whole list, so a scenario has the same name in every shard
    let names = run_names(&files);
    let positions = sorted_positions(&files);
    let chosen: Vec<usize> = (0..files.len())
        .filter(|&i| args.shard.map_or(true, |shard| shard.takes(positions[i])))
        .collect();
    let jobs: Vec<Job> = chosen
        .iter()
        .map(|&i| {
            let (path, name) = (&files[i], names[i].clone());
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
    let shard_record = args.shard.map(|shard| crate::out::shards::RunShard {
        shard: shard.to_string(),
        scenarios: files.len(),
        runs: chosen
            .iter()
            .map(|&i| crate::out::shards::ShardRun {
                position: positions[i],
                scenario: names[i].clone(),
                file: files[i].display().to_string(),
                dir: names[i].clone(),
            })
            .collect(),
    });
    if let (Some(shard), Some(dir), Some(record)) = (args.shard, &args.out, &shard_record) {
        if jobs.is_empty() {
            let xml = shard_junit(shard, &[]);
            std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
            write_junit(&dir.join("junit.xml"), &xml, "--out")?;
            write_shard_record(dir, record)?;
            if let Some(path) = &args.junit {
                write_junit(path, &xml, "--junit")?;
            }
            say(format!(
                "shard {shard}: no scenarios (of {} in all); nothing to run",
                files.len()
            ));
            return Ok(0);
        }
    }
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
    crate::io::signals::install();
    let ended = run_jobs(&jobs, args.jobs, args.quiet);
    if let Some(live) = live {
        live.finish(&jobs[0], ended.first().and_then(Option::as_ref));
    }
    if args.junit.is_some() || args.shard.is_some() {
        let runs: Vec<crate::out::junit::JunitRun<'_>> = jobs
            .iter()
            .zip(&ended)
            .map(|(job, ended)| {
                let Some(ended) = ended else {
                    return crate::out::junit::JunitRun::Skipped {
                        scenario: job.name.clone(),
                        reason: "interrupted: not run".into(),
                    };
                };
                match ended {
                    Ended::Ran(summary) => crate::out::junit::JunitRun::Ran {
                        summary,
                        out_dir: Some(&job.out),
                    },
                    Ended::Unavailable(reason) => crate::out::junit::JunitRun::Skipped {
                        scenario: job.name.clone(),
                        reason: reason.clone(),
                    },
                    Ended::Error(message) => crate::out::junit::JunitRun::Error {
                        scenario: job.name.clone(),
                        message: message.clone(),
                    },
                }
            })
            .collect();
        let xml = match args.shard {
            Some(shard) => shard_junit(shard, &runs),
            None => crate::out::junit::junit_xml_runs(&runs),
        };
        if let Some(path) = &args.junit {
            write_junit(path, &xml, "--junit")?;
        }
        if let (Some(dir), Some(_)) = (&args.out, &shard_record) {
            write_junit(&dir.join("junit.xml"), &xml, "--out")?;
        }
    }
    // a signal that came after every run had ended and written its summary cut nothing short:
    // the exit code then says how the runs went, as their summaries do
    let cut_short = ended.iter().any(|e| match e {
        None => true,
        Some(Ended::Ran(summary)) => summary.interrupted,
        Some(_) => false,
    });
    if let Some(signal) = crate::io::signals::interrupted().filter(|_| cut_short) {
        say(format!("interrupted by {}", signal.name()));
        // no summary.json: `merge` reports the shard unfinished
        return Ok(signal.exit_code());
    }
    if let (Some(dir), Some(record)) = (&args.out, &shard_record) {
        // last: a shard with its summary.json has finished
        write_shard_record(dir, record)?;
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

/// Each file's run name: its stem, `-2`, `-3`… after the first of a stem.
fn run_names(files: &[PathBuf]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for path in files {
        let stem = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        let mut name = stem.clone();
        let mut n = 1;
        while names.contains(&name) {
            n += 1;
            name = format!("{stem}-{n}");
        }
        names.push(name);
    }
    names
}

/// Each file's 0-based position in the list sorted by path (equal paths in the order
/// given): what `--shard` partitions, the same on every machine for the same command line.
fn sorted_positions(files: &[PathBuf]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..files.len()).collect();
    order.sort_by(|&a, &b| files[a].cmp(&files[b]));
    let mut positions = vec![0; files.len()];
    for (position, &i) in order.iter().enumerate() {
        positions[i] = position;
    }
    positions
}

/// The JUnit XML of a shard's runs, its `<testsuites>` named after the shard.
fn shard_junit(shard: Shard, runs: &[crate::out::junit::JunitRun<'_>]) -> String {
    crate::out::junit::junit_xml_runs(runs).replacen(
        "<testsuites name=\"hil-runner\"",
        &format!(
            "<testsuites name=\"{}\"",
            crate::out::shards::junit_name(&shard.to_string())
        ),
        1,
    )
}

fn write_junit(path: &std::path::Path, xml: &str, what: &str) -> Result<(), String> {
    std::fs::write(path, xml).map_err(|e| format!("{what} {}: {e}", path.display()))
}

/// DIR/summary.json of a run shard.
fn write_shard_record(
    dir: &std::path::Path,
    record: &crate::out::shards::RunShard,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(record).expect("shard records serialise");
    std::fs::write(&path, text + "\n").map_err(|e| format!("--out {}: {e}", path.display()))
}

/// Runs the jobs: virtual-clock ones up to `parallel` at a time, then the
/// real-clock ones one by one; each result is printed as it comes. `None`
/// for a job not started because a signal ended the run.
pub(super) fn run_jobs(jobs: &[Job], parallel: usize, quiet: bool) -> Vec<Option<Ended>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let results: Vec<Mutex<Option<Ended>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let run_one = |i: usize| {
        if crate::io::signals::interrupted().is_some() {
            return;
        }
        let job = &jobs[i];
        let ended = match &job.scenario {
            Err(e) => Ended::Error(e.clone()),
            Ok(scenario) => match scenario.run() {
                Ok(summary) => Ended::Ran(Box::new(summary)),
                Err(crate::error::RunError::Setup(e)) if scenario_is_bench(scenario) => {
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
pub(super) struct LiveView {
    server: crate::out::view::server::ViewServer,
    feed: std::sync::Arc<crate::out::view::LiveFeed>,
}

/// Starts the view of `jobs`' one scenario at `bind` and sets the run to feed it.
pub(super) fn start_live_view(
    jobs: &mut [Job],
    bind: &str,
    speed: f64,
) -> Result<LiveView, String> {
    let [job] = jobs else {
        return Err("--view watches one scenario; name one".into());
    };
    let scenario = job.scenario.as_ref().map_err(Clone::clone)?;
    let setup = crate::model::setup::Setup::resolve(scenario).map_err(|e| e.to_string())?;
    let clock = scenario.effective_clock();
    let title = format!(
        "{} · {} · {clock} clock · network {} · seed {}",
        job.name,
        scenario.target(),
        crate::model::setup::network_name(scenario.target(), &setup),
        setup.seed
    );
    let mut scene = crate::out::view::Scene::of_setup(title, &setup, "live");
    scene.max_cross_track_m = scenario.file.assertions.max_cross_track_m;
    let feed = crate::out::view::LiveFeed::new();
    let pace = (clock == ClockKind::Virtual).then_some(speed);
    let observer =
        crate::out::view::live_observer(feed.clone(), setup.route.clone(), setup.agent, pace);
    let server = crate::out::view::server::ViewServer::start(
        bind,
        &scene,
        crate::out::view::server::Source::Live(feed.clone()),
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
                crate::out::view::RunEnd::of_summary(summary, Some(report.display().to_string()))
            }
            Some(Ended::Unavailable(e)) | Some(Ended::Error(e)) => crate::out::view::RunEnd {
                verdict: "not run".into(),
                at_s: 0.0,
                cause: e.clone(),
                passed: false,
                report: None,
            },
            None => crate::out::view::RunEnd {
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

pub(super) fn scenario_is_bench(scenario: &Scenario) -> bool {
    scenario.target() == &FirmwareTarget::Bench
}

/// Prints one run's result as one block (runs in parallel do not interleave).
pub(super) fn print_result(job: &Job, ended: &Ended, quiet: bool) {
    let mut lines = Vec::new();
    match ended {
        Ended::Ran(summary) => {
            lines.push(crate::out::report::summary_line(summary));
            for warning in &summary.warnings {
                lines.push(format!("  warning: {warning}"));
            }
            lines.extend(crate::out::report::fleet_lines(summary));
            for a in &summary.assertions {
                if !quiet || !a.ok {
                    lines.push(crate::out::report::assertion_line(a));
                }
            }
            lines.push(crate::out::report::verdict_line(summary));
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
            complain(e);
            lines.push(format!(
                "{}: not run, the target is not available",
                job.name
            ));
        }
        Ended::Error(e) => {
            complain(e);
            lines.push(format!("{}: not run (config or setup error)", job.name));
        }
    }
    let mut out = std::io::stdout().lock();
    for line in lines {
        let _ = writeln!(out, "{}", printable(&line));
    }
}
