//! `hil-runner merge OUT_DIR SHARD_DIR…`: the `--out` directories of the shards of one `run`
//! or one `search` (`--shard I/N`) made into one result. Every shard 1..N must be there once,
//! finished (its summary.json written), else exit 1 naming the one missing or at odds; a
//! directory that cannot be read or written is a usage error (exit 2).

use std::path::{Path, PathBuf};

use super::say;
use crate::drive::search::SearchSummary;
use crate::model::shard::Shard;
use crate::out::shards::{junit_of_parts, junit_parts, JunitParts, RunEntry, RunShard};

#[derive(clap::Args)]
pub(super) struct MergeArgs {
    /// Where the merged files go: junit.xml and runs.json (runs); search.jsonl, summary.json,
    /// runs.json and minimal.toml (searches).
    pub(super) out: PathBuf,
    /// The shards' `--out` directories, all N of them, in any order.
    #[arg(required = true, value_name = "SHARD_DIR")]
    pub(super) shards: Vec<PathBuf>,
}

/// What `merge` writes into OUT_DIR.
const MERGE_FILES: &[&str] = &[
    "junit.xml",
    "runs.json",
    "search.jsonl",
    "summary.json",
    "minimal.toml",
];

/// One shard's directory, read.
struct Loaded {
    dir: PathBuf,
    shard: Shard,
    kind: Kind,
}

enum Kind {
    Run(RunShard),
    Search(Box<SearchSummary>),
}

/// Why a merge cannot go on: a shard missing or at odds (exit 1), or a file that cannot be
/// read or written (exit 2).
enum Refusal {
    Shard(String),
    Usage(String),
}

pub(super) fn merge(args: MergeArgs) -> Result<i32, String> {
    crate::out::files::check_out_dir(&args.out, MERGE_FILES, "OUT_DIR")?;
    let outcome = load_all(&args.shards).and_then(|loaded| {
        std::fs::create_dir_all(&args.out)
            .map_err(|e| Refusal::Usage(format!("OUT_DIR {}: {e}", args.out.display())))?;
        match loaded[0].kind {
            Kind::Run(_) => merge_runs(&args.out, &loaded),
            Kind::Search(_) => merge_searches(&args.out, &loaded),
        }
    });
    match outcome {
        Ok(()) => Ok(0),
        Err(Refusal::Usage(message)) => Err(message),
        Err(Refusal::Shard(message)) => {
            super::complain(&format!("merge: {message}"));
            Ok(1)
        }
    }
}

/// Every shard directory read and checked against the others: one kind, one N, each I once,
/// every I from 1 to N.
fn load_all(dirs: &[PathBuf]) -> Result<Vec<Loaded>, Refusal> {
    let mut loaded = dirs
        .iter()
        .map(|d| load(d))
        .collect::<Result<Vec<_>, _>>()?;
    loaded.sort_by_key(|l| l.shard.index);
    let first = &loaded[0];
    for l in &loaded {
        if l.shard.count != first.shard.count {
            return Err(Refusal::Shard(format!(
                "{} is shard {}, but {} is shard {}: not one split",
                l.dir.display(),
                l.shard,
                first.dir.display(),
                first.shard
            )));
        }
        if matches!(l.kind, Kind::Run(_)) != matches!(first.kind, Kind::Run(_)) {
            return Err(Refusal::Shard(format!(
                "{} and {}: one is a run's shard, the other a search's",
                first.dir.display(),
                l.dir.display()
            )));
        }
    }
    for pair in loaded.windows(2) {
        if pair[0].shard == pair[1].shard {
            return Err(Refusal::Shard(format!(
                "{} and {} are both shard {}",
                pair[0].dir.display(),
                pair[1].dir.display(),
                pair[0].shard
            )));
        }
    }
    let n = first.shard.count;
    let missing: Vec<String> = (1..=n)
        .filter(|i| !loaded.iter().any(|l| l.shard.index == *i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(Refusal::Shard(format!(
            "shard {} missing: {} of {n} given",
            missing.join(", "),
            loaded.len()
        )));
    }
    Ok(loaded)
}

/// One shard's directory: its summary.json (with its `shard`), and its junit.xml (a run's)
/// or search.jsonl (a search's).
fn load(dir: &Path) -> Result<Loaded, Refusal> {
    let at = dir.display();
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Refusal::Shard(format!(
            "shard directory {at}: no summary.json ({e}): the shard did not finish, or this is not a shard's --out"
        ))
    })?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Refusal::Shard(format!("{}: {e}", path.display())))?;
    let Some(shard) = value.get("shard").and_then(|s| s.as_str()) else {
        return Err(Refusal::Shard(format!(
            "{}: records no shard: not run with --shard I/N",
            path.display()
        )));
    };
    let shard = Shard::parse(shard)
        .map_err(|e| Refusal::Shard(format!("{}: shard {e}", path.display())))?;
    let kind = if value.get("search_runs").is_some() {
        let summary: SearchSummary = serde_json::from_value(value)
            .map_err(|e| Refusal::Shard(format!("{}: {e}", path.display())))?;
        if !dir.join("search.jsonl").is_file() {
            return Err(Refusal::Shard(format!(
                "shard {shard} in {at}: no search.jsonl"
            )));
        }
        Kind::Search(Box::new(summary))
    } else {
        let record: RunShard = serde_json::from_value(value)
            .map_err(|e| Refusal::Shard(format!("{}: {e}", path.display())))?;
        if !dir.join("junit.xml").is_file() {
            return Err(Refusal::Shard(format!(
                "shard {shard} in {at}: no junit.xml"
            )));
        }
        Kind::Run(record)
    };
    Ok(Loaded {
        dir: dir.to_path_buf(),
        shard,
        kind,
    })
}

fn read(path: &Path) -> Result<String, Refusal> {
    std::fs::read_to_string(path).map_err(|e| Refusal::Usage(format!("{}: {e}", path.display())))
}

fn write(path: &Path, text: &str) -> Result<(), Refusal> {
    std::fs::write(path, text).map_err(|e| Refusal::Usage(format!("{}: {e}", path.display())))
}

/// A run summary.json in `dir`, if there is a readable one.
fn run_summary(dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// The runs' shards: one junit.xml with every test suite in the whole list's order, and
/// runs.json.
fn merge_runs(out: &Path, loaded: &[Loaded]) -> Result<(), Refusal> {
    let mut totals = JunitParts::default();
    let mut runs: Vec<(usize, String, RunEntry)> = Vec::new();
    let mut scenarios = None;
    for l in loaded {
        let Kind::Run(record) = &l.kind else {
            continue;
        };
        let shard = l.shard.to_string();
        if scenarios.is_some_and(|n| n != record.scenarios) {
            return Err(Refusal::Shard(format!(
                "shard {shard} in {} ran a list of {} scenarios, the others another",
                l.dir.display(),
                record.scenarios
            )));
        }
        scenarios = Some(record.scenarios);
        let path = l.dir.join("junit.xml");
        let parts = junit_parts(&read(&path)?)
            .map_err(|e| Refusal::Shard(format!("{}: {e}", path.display())))?;
        if parts.suites.len() != record.runs.len() {
            return Err(Refusal::Shard(format!(
                "shard {shard} in {}: junit.xml has {} test suites for {} runs",
                l.dir.display(),
                parts.suites.len(),
                record.runs.len()
            )));
        }
        totals.tests += parts.tests;
        totals.failures += parts.failures;
        totals.errors += parts.errors;
        totals.skipped += parts.skipped;
        totals.time += parts.time;
        for (run, suite) in record.runs.iter().zip(parts.suites) {
            let dir = l.dir.join(&run.dir);
            let entry = RunEntry::of(
                run,
                &shard,
                dir.display().to_string(),
                run_summary(&dir).as_ref(),
            );
            runs.push((run.position, suite, entry));
        }
    }
    runs.sort_by_key(|(position, _, _)| *position);
    let total = scenarios.unwrap_or(0);
    let covered = runs.iter().map(|(p, _, _)| *p).eq(0..total);
    if !covered {
        return Err(Refusal::Shard(format!(
            "the shards ran {} runs, not each of the {total} scenarios once",
            runs.len()
        )));
    }
    let suites: Vec<String> = runs.iter().map(|(_, s, _)| s.clone()).collect();
    write(
        &out.join("junit.xml"),
        &junit_of_parts("hil-runner", &totals, &suites),
    )?;
    let entries: Vec<&RunEntry> = runs.iter().map(|(_, _, e)| e).collect();
    write_index(out, loaded, &entries)?;
    let passed = entries.iter().filter(|e| e.verdict == "passed").count();
    let not_run = entries.iter().filter(|e| e.verdict == "not run").count();
    say(format!(
        "merged {} shards: {} runs, {passed} passed, {} failed, {not_run} not run; {} and {}",
        loaded.len(),
        entries.len(),
        entries.len() - passed - not_run,
        out.join("junit.xml").display(),
        out.join("runs.json").display()
    ));
    Ok(())
}

/// runs.json: the shards and every run.
fn write_index(out: &Path, loaded: &[Loaded], runs: &[&RunEntry]) -> Result<(), Refusal> {
    let index = serde_json::json!({
        "shards": loaded.iter().map(|l| l.shard.to_string()).collect::<Vec<_>>(),
        "runs": runs,
    });
    let text = serde_json::to_string_pretty(&index).expect("indices serialise");
    write(&out.join("runs.json"), &(text + "\n"))
}

/// The searches' shards: search.jsonl (the `search` lines by plan index, then each shard's
/// failing, shrink and minimal lines, the chosen shard's first), summary.json (the failure
/// with the lowest plan index), its minimal.toml, and runs.json (the failing and minimal runs).
fn merge_searches(out: &Path, loaded: &[Loaded]) -> Result<(), Refusal> {
    let summaries: Vec<(&Loaded, &SearchSummary)> = loaded
        .iter()
        .filter_map(|l| match &l.kind {
            Kind::Search(s) => Some((l, s.as_ref())),
            Kind::Run(_) => None,
        })
        .collect();
    let (_, first) = summaries[0];
    for (l, s) in &summaries {
        if (s.seed, &s.scenario, &s.firmware) != (first.seed, &first.scenario, &first.firmware) {
            return Err(Refusal::Shard(format!(
                "shard {} in {}: a search of {} on {} with seed {}, the others of {} on {} with seed {}",
                l.shard,
                l.dir.display(),
                s.scenario,
                s.firmware,
                s.seed,
                first.scenario,
                first.firmware,
                first.seed
            )));
        }
        if s.found && s.failing_index.is_none() {
            return Err(Refusal::Shard(format!(
                "shard {} in {}: its summary.json has no failing_index",
                l.shard,
                l.dir.display()
            )));
        }
    }
    // the shards by their failure's plan index (none last)
    let mut by_failure = summaries.clone();
    by_failure.sort_by_key(|(l, s)| (s.failing_index.unwrap_or(u64::MAX), l.shard.index));
    let mut searched: Vec<(u64, serde_json::Value)> = Vec::new();
    let mut shrinking: Vec<serde_json::Value> = Vec::new();
    for (l, _) in &by_failure {
        let path = l.dir.join("search.jsonl");
        for (n, line) in read(&path)?.lines().enumerate() {
            let mut value: serde_json::Value = serde_json::from_str(line)
                .map_err(|e| Refusal::Shard(format!("{}:{}: {e}", path.display(), n + 1)))?;
            value["shard"] = serde_json::Value::String(l.shard.to_string());
            if value["phase"] == "search" {
                let Some(index) = value["index"].as_u64() else {
                    return Err(Refusal::Shard(format!(
                        "{}:{}: a search line without its plan index",
                        path.display(),
                        n + 1
                    )));
                };
                searched.push((index, value));
            } else {
                shrinking.push(value);
            }
        }
    }
    searched.sort_by_key(|(index, _)| *index);
    let mut jsonl = String::new();
    for value in searched.iter().map(|(_, v)| v).chain(&shrinking) {
        jsonl.push_str(&value.to_string());
        jsonl.push('\n');
    }
    write(&out.join("search.jsonl"), &jsonl)?;
    let (chosen_dir, chosen) = by_failure[0];
    let found = chosen.found;
    let mut merged = SearchSummary {
        runs: summaries.iter().map(|(_, s)| s.runs).sum(),
        search_runs: summaries.iter().map(|(_, s)| s.search_runs).sum(),
        failures: Default::default(),
        wall_s: summaries.iter().map(|(_, s)| s.wall_s).fold(0.0, f64::max),
        shard: None,
        shards: summaries.iter().map(|(l, _)| l.shard.to_string()).collect(),
        ..chosen.clone()
    };
    if !found {
        merged.failing_index = None;
    }
    for (_, s) in &summaries {
        for (verdict, n) in &s.failures {
            *merged.failures.entry(verdict.clone()).or_default() += n;
        }
    }
    merged.runs_per_s = merged.runs as f64 / merged.wall_s.max(1e-9);
    let text = serde_json::to_string_pretty(&merged).expect("summaries serialise");
    write(&out.join("summary.json"), &(text + "\n"))?;
    let minimal = chosen_dir.dir.join("minimal.toml");
    if found && minimal.is_file() {
        write(&out.join("minimal.toml"), &read(&minimal)?)?;
    }
    let mut entries = Vec::new();
    for (l, s) in &by_failure {
        if !s.found {
            continue;
        }
        for phase in ["failing", "minimal"] {
            let dir = l.dir.join(phase);
            let run = crate::out::shards::ShardRun {
                position: 0,
                scenario: format!("{} ({phase})", s.scenario),
                file: String::new(),
                dir: phase.into(),
            };
            entries.push(RunEntry::of(
                &run,
                &l.shard.to_string(),
                dir.display().to_string(),
                run_summary(&dir).as_ref(),
            ));
        }
    }
    write_index(out, loaded, &entries.iter().collect::<Vec<_>>())?;
    say(format!(
        "merged {} search shards: {} runs; {}",
        loaded.len(),
        merged.runs,
        match (merged.failing_index, &merged.cause) {
            (Some(i), Some(cause)) => format!(
                "first failure at plan {i} (shard {}): {cause}; reproducer {}",
                chosen_dir.shard,
                out.join("minimal.toml").display()
            ),
            _ => "nothing found: every run passed".into(),
        }
    ));
    Ok(())
}
