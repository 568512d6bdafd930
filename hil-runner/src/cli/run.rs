//! `hil-runner run SCENARIO|DIR…`: scenarios run (with `--seeds` once per seed), one by one
//! or in parallel, each result printed as it comes, JUnit written, `--shard` writing its
//! share, the CI service told (`cli::ci`), and with `--view` a live view in the browser.

use std::path::PathBuf;

use super::flags;
use super::jobs::{run_jobs, Ended, Job};
use super::{say, shell_words, timestamp, DEFAULT_VIEW};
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
    /// A seed sweep: runs each scenario once per seed, each a run of its own — `A..B`
    /// (inclusive) or `S,S,…`, 1 to 100000 seeds. Each writes DIR/<scenario>-seed-S/ and is
    /// the JUnit test suite `<scenario>[seed=S]`.
    #[arg(long, value_name = "A..B|S,S,…", allow_hyphen_values = true, conflicts_with = "seed", value_parser = flags::seeds)]
    pub(super) seeds: Option<flags::SeedList>,
    /// Runs every virtual-clock run twice with its seed (the second into RUN_DIR/rerun/) and
    /// fails it (exit 1, assertion `deterministic`) when the two trace.jsonl differ, naming
    /// the first differing line; a real-clock run is noted as not checkable.
    #[arg(long, conflicts_with = "view")]
    pub(super) check_determinism: bool,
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
    /// Real clock: the firmware's process and fake-3pi's serial thread run under SCHED_FIFO
    /// at priority N (1–99; default 10), so their wake-ups are on time on a busy host; `off`:
    /// the host's normal scheduling. Refused (no CAP_SYS_NICE, `ulimit -r` too low), the run
    /// goes on without it and its summary warns.
    #[arg(long, value_name = "N|off", default_value = crate::model::host::DEFAULT_REALTIME_PRIORITY_FLAG, allow_hyphen_values = true, value_parser = flags::realtime_priority)]
    pub(super) realtime_priority: flags::RealtimePriority,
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
    /// With --view, the view goes on serving the finished run after it (its replay and
    /// report.html; a reload shows it) until Ctrl-C; the exit code stays the run's.
    #[arg(long, requires = "view")]
    pub(super) view_keep: bool,
    /// Runs only shard I of N (1 ≤ I ≤ N ≤ 1000): the runs at positions I-1, I-1+N, … of the
    /// sorted scenario paths (with --seeds: each path's seeds in turn); writes DIR/summary.json
    /// and DIR/junit.xml for `merge`.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true, requires = "out", conflicts_with = "view", value_parser = flags::shard)]
    pub(super) shard: Option<Shard>,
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
    let seeds: Vec<Option<u64>> = match &args.seeds {
        Some(list) => list.0.iter().copied().map(Some).collect(),
        None => vec![None],
    };
    // a shard or a sweep always writes DIR/<run>/, as the whole list would
    let several = files.len() > 1 || args.shard.is_some() || args.seeds.is_some();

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
    // every (scenario, seed) and its position: the sorted path's, then the seed's in the list
    let mut items: Vec<Item> = Vec::new();
    for (i, name) in names.iter().enumerate() {
        for (k, &seed) in seeds.iter().enumerate() {
            let (name, label) = match seed {
                Some(s) => (format!("{name}-seed-{s}"), format!("{name}[seed={s}]")),
                None => (name.clone(), name.clone()),
            };
            items.push(Item {
                file: i,
                seed,
                position: positions[i] * seeds.len() + k,
                name,
                label,
            });
        }
    }
    let chosen: Vec<&Item> = items
        .iter()
        .filter(|item| args.shard.map_or(true, |shard| shard.takes(item.position)))
        .collect();
    let jobs: Vec<Job> = chosen
        .iter()
        .map(|item| {
            let (path, name) = (&files[item.file], item.name.clone());
            let mut overrides = overrides.clone();
            if let Some(seed) = item.seed {
                overrides.push(format!("seed={seed}"));
            }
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
                        .realtime_priority(args.realtime_priority.0)
                        .progress(!args.quiet && (!several || !stderr_terminal))
                        .out_dir(&out)
                })
                .map_err(|e| e.to_string());
            Job {
                name,
                label: item.label.clone(),
                scenario,
                out,
            }
        })
        .collect();
    let shard_record = args.shard.map(|shard| crate::out::shards::RunShard {
        shard: shard.to_string(),
        scenarios: items.len(),
        runs: chosen
            .iter()
            .map(|item| crate::out::shards::ShardRun {
                position: item.position,
                scenario: item.label.clone(),
                file: files[item.file].display().to_string(),
                dir: item.name.clone(),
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
                items.len()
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
        Some(bind) => Some(super::live::start_live_view(
            &mut jobs,
            bind,
            args.view_speed,
        )?),
        None => None,
    };
    crate::io::signals::install();
    let ended = run_jobs(&jobs, args.jobs, args.quiet, args.check_determinism);
    if let Some(live) = live {
        live.finish(
            &jobs[0],
            ended.first().and_then(Option::as_ref),
            args.view_keep,
        );
    }
    if args.junit.is_some() || args.shard.is_some() {
        let runs: Vec<crate::out::junit::JunitRun<'_>> = jobs
            .iter()
            .zip(&ended)
            .map(|(job, ended)| {
                let Some(ended) = ended else {
                    return crate::out::junit::JunitRun::Skipped {
                        scenario: job.label.clone(),
                        reason: "interrupted: not run".into(),
                    };
                };
                match ended {
                    Ended::Ran(summary) => crate::out::junit::JunitRun::Ran {
                        summary,
                        out_dir: Some(&job.out),
                        name: args.seeds.is_some().then(|| job.label.clone()),
                    },
                    Ended::Unavailable(reason) => crate::out::junit::JunitRun::Skipped {
                        scenario: job.label.clone(),
                        reason: reason.clone(),
                    },
                    Ended::Error(message) => crate::out::junit::JunitRun::Error {
                        scenario: job.label.clone(),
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
    super::ci::report(&jobs, &ended)?;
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

/// One run of the whole list: its scenario file (an index), seed, 0-based position (what
/// `--shard` partitions), directory name and label.
struct Item {
    file: usize,
    seed: Option<u64>,
    position: usize,
    name: String,
    label: String,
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
