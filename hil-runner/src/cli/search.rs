//! `hil-runner search SCENARIO`: fault plans against a firmware until one breaks it, shrunk
//! to a minimal reproducer.

use std::path::PathBuf;

use super::{flags, say};
use crate::model::target::FirmwareTarget;

#[derive(clap::Args)]
pub(super) struct SearchArgs {
    /// The scenario TOML file (its `[search]` table narrows the search space).
    pub(super) scenario: PathBuf,
    /// reference | idf:DIR
    #[arg(long, default_value = "reference", value_parser = str::parse::<FirmwareTarget>)]
    pub(super) firmware: FirmwareTarget,
    /// Runs to try before giving up.
    #[arg(long, default_value_t = 100, conflicts_with = "time", value_parser = flags::count(&flags::BUDGET))]
    pub(super) budget: usize,
    /// Wall time to search for, s (instead of a budget of runs).
    #[arg(long, value_parser = flags::number(&flags::TIME_S))]
    pub(super) time: Option<f64>,
    /// Seed of the plans (each run's own seed is drawn from it).
    #[arg(long, default_value_t = 1)]
    pub(super) seed: u64,
    /// Plans run in parallel.
    #[arg(long, default_value_t = 1, value_parser = flags::count(&flags::JOBS))]
    pub(super) jobs: usize,
    /// Output directory: search.jsonl, summary.json, minimal.toml, failing/, minimal/.
    #[arg(long)]
    pub(super) out: PathBuf,
    /// Overrides a scenario key (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(super) set: Vec<String>,
    /// Keep searching the whole budget and shrink the worst failure (the earliest verdict).
    #[arg(long)]
    pub(super) keep_searching: bool,
    /// Runs only shard I of N (1 ≤ I ≤ N ≤ 1000): plans I-1, I-1+N, … (0-based) of the same
    /// seeded sequence; `--budget` and `--time` are this shard's; for `merge`.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true, conflicts_with = "keep_searching", value_parser = flags::shard)]
    pub(super) shard: Option<crate::model::shard::Shard>,
}

/// What a search writes into its output directory (`failing/` and `minimal/` are run
/// directories).
const SEARCH_FILES: &[&str] = &["search.jsonl", "summary.json", "minimal.toml", "routes"];

pub(super) fn search(args: SearchArgs) -> Result<i32, String> {
    let time = args.time.map(std::time::Duration::from_secs_f64);
    crate::out::files::check_out_dir(&args.out, SEARCH_FILES, "--out")?;
    if args.shard.is_some() {
        // a rerun's shard is unfinished until it writes its own
        match std::fs::remove_file(args.out.join("summary.json")) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(format!("--out {}: {e}", args.out.display()));
            }
            _ => {}
        }
    }
    let budget = if time.is_some() {
        usize::MAX
    } else {
        args.budget
    };
    crate::io::signals::install();
    let request = crate::drive::search::SearchRequest {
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
    if let Some(shard) = args.shard {
        say(format!(
            "search shard {shard}: plans {}, {}, {}, … of the seeded sequence (0-based)",
            shard.position(0),
            shard.position(1),
            shard.position(2)
        ));
    }
    let summary =
        crate::drive::search::search_shard(&request, args.shard).map_err(|e| e.to_string())?;
    say(format!(
        "search: {} runs ({} searching) in {:.1} s, {:.1} runs/s; failures {:?}",
        summary.runs, summary.search_runs, summary.wall_s, summary.runs_per_s, summary.failures
    ));
    match (&summary.minimal_plan, summary.verdict, &summary.cause) {
        (Some(plan), Some(verdict), Some(cause)) => {
            say(format!(
                "  found: {} — {cause}",
                crate::model::verdict::verdict_name(verdict)
            ));
            say(format!(
                "  minimal plan after {} shrink steps: {:?}",
                summary.shrink_steps,
                plan.kinds()
            ));
            if plan.is_fleet() {
                let left: Vec<&str> = plan.robots.iter().map(|r| r.name.as_str()).collect();
                say(format!(
                    "  robots left: {} (removed: {})",
                    left.join(", "),
                    if plan.removed.is_empty() {
                        "none".to_string()
                    } else {
                        plan.removed.join(", ")
                    }
                ));
            }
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
