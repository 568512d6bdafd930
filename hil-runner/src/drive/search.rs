//! `hil-runner search`: runs a scenario many times on the virtual clock, each with a fault plan
//! drawn from a search space, until a run fails (crashed, hung, lost, left the platform,
//! stalled, an assertion); then shrinks that plan to a minimal one that still fails with the
//! same verdict — drop fault kinds, halve probabilities and delays, shorten and move stall
//! windows, drop the start perturbation, keep a prefix of the route — each step confirmed by a
//! re-run; and writes a one-file reproducer, `minimal.toml`.
//!
//! A `[[robots]]` scenario's plans put faults on each robot and on the world, and shrinking
//! also removes the robots that do not matter ([`crate::model::fleet_plan`], the scenario a
//! plan makes in [`super::search_fleet`]): a step is kept only when the same robots, by name,
//! fail with the same verdict.
//!
//! Everything is deterministic: plan `i` comes from its own ChaCha stream split from the search
//! seed, runs are virtual-clock runs, shrinking tries candidates in a fixed order.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::model::scenario::Scenario;
use crate::model::search_space::{round3, FaultKind, Outcome, Plan};
use crate::model::setup::Setup;
use crate::model::shard::Shard;
use crate::model::target::{ClockKind, FirmwareTarget};
use crate::model::verdict::{verdict_name, Verdict};
use crate::out::reproducer::{write_reproducer, write_route_prefix, Reproducer};

use super::search_fleet::FleetBase;

/// One line of `search.jsonl`.
#[derive(Serialize)]
struct LogLine<'a> {
    run: usize,
    phase: &'a str,
    /// A sharded search's `search` lines: the plan's 0-based index in the seeded sequence.
    #[serde(skip_serializing_if = "Option::is_none")]
    index: Option<u64>,
    plan: &'a Plan,
    verdict: Verdict,
    cause: &'a str,
    /// A fleet's: the robots that failed.
    #[serde(skip_serializing_if = "<[String]>::is_empty")]
    failing: &'a [String],
    wall_s: f64,
}

/// `summary.json` of a search.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SearchSummary {
    pub scenario: String,
    pub firmware: String,
    pub seed: u64,
    pub runs: usize,
    pub search_runs: usize,
    /// Failures by verdict.
    pub failures: std::collections::BTreeMap<String, usize>,
    pub found: bool,
    /// The failing plan first found, and the minimal one.
    pub failing_plan: Option<Plan>,
    pub minimal_plan: Option<Plan>,
    pub verdict: Option<Verdict>,
    pub cause: Option<String>,
    pub shrink_steps: usize,
    pub shrink_attempts: usize,
    pub wall_s: f64,
    pub runs_per_s: f64,
    /// A sharded search's `I/N`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<String>,
    /// A sharded search's: the 0-based plan index of `failing_plan`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failing_index: Option<u64>,
    /// A merged search's: its shards, `I/N` each.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shards: Vec<String>,
}

/// What a search is asked to do.
pub struct SearchRequest {
    pub scenario_path: PathBuf,
    pub overrides: Vec<String>,
    pub firmware: FirmwareTarget,
    pub budget: usize,
    pub time: Option<Duration>,
    pub seed: u64,
    pub jobs: usize,
    pub out: PathBuf,
    pub keep_searching: bool,
    pub progress: bool,
}

/// Shrink re-runs at most.
const MAX_SHRINK_ATTEMPTS: usize = 300;

/// The searcher: the base scenario, where to write, counters.
struct Search<'a> {
    req: &'a SearchRequest,
    base: Scenario,
    started: Instant,
    runs: usize,
    shard: Option<Shard>,
    log: std::io::BufWriter<std::fs::File>,
    start: fake_3pi::TruePose,
    route: track::Route,
    /// A `[[robots]]` scenario's robots and text.
    fleet: Option<FleetBase>,
}

impl Search<'_> {
    fn out_of_time(&self) -> bool {
        self.req.time.is_some_and(|t| self.started.elapsed() >= t)
    }

    /// The `--set` overrides that make `plan`'s scenario.
    fn overrides(&self, plan: &Plan) -> Result<Vec<String>, RunError> {
        let mut o = self.req.overrides.clone();
        if let Some(seed) = plan.seed {
            o.push(format!("seed={seed}"));
        }
        if let Some(n) = plan.route {
            o.push(format!("route=\"route{n}\""));
        }
        if let Some(count) = plan.route_points {
            let route = match plan.route {
                Some(n) => track::Route::builtin(n).unwrap_or_else(|| self.route.clone()),
                None => self.route.clone(),
            };
            let abs = write_route_prefix(&self.req.out, &route, count)?;
            o.push(format!("route=\"{}\"", abs.display()));
        }
        if let Some([dx, dy, dtheta]) = plan.start_offset {
            let s = self.start;
            o.push(format!(
                "robot.start={{ x = {}, y = {}, theta = {} }}",
                round3(s.x + dx),
                round3(s.y + dy),
                round3(s.theta + dtheta)
            ));
        }
        for f in &plan.faults {
            o.extend(f.overrides());
        }
        Ok(o)
    }

    /// The scenario `plan` makes, on the virtual clock with the search's firmware.
    fn scenario(&self, plan: &Plan) -> Result<Scenario, RunError> {
        let path = &self.req.scenario_path;
        let overrides = self.overrides(plan)?;
        let s = match &self.fleet {
            Some(fleet) => fleet.scenario(path, &overrides, plan)?,
            None => Scenario::load_with(path, &overrides)?,
        };
        Ok(s.firmware(self.req.firmware.clone())
            .clock(ClockKind::Virtual))
    }

    /// Plan `index` of the seeded sequence: a fleet's, or one robot's.
    fn draw(&self, space: &crate::model::search_space::SearchSpace, index: u64) -> Plan {
        match &self.fleet {
            Some(f) => Plan::draw_fleet(space, self.req.seed, index, &f.robots, f.clearance_m),
            None => Plan::draw(space, self.req.seed, index),
        }
    }

    /// Runs `plan`; with `out`, writes the run's outputs there.
    fn run(&mut self, plan: &Plan, phase: &str, out: Option<&Path>) -> Result<Outcome, RunError> {
        let t0 = Instant::now();
        let outcome = run_plan(self.scenario(plan)?, out)?;
        self.log(phase, None, plan, &outcome, t0.elapsed().as_secs_f64());
        Ok(outcome)
    }

    /// One line of `search.jsonl`.
    fn log(
        &mut self,
        phase: &str,
        index: Option<u64>,
        plan: &Plan,
        outcome: &Outcome,
        wall_s: f64,
    ) {
        self.runs += 1;
        let line = LogLine {
            run: self.runs,
            phase,
            index: index.filter(|_| self.shard.is_some()),
            plan,
            verdict: outcome.verdict,
            cause: &outcome.cause,
            failing: &outcome.failing,
            wall_s,
        };
        let _ = serde_json::to_writer(&mut self.log, &line);
        let _ = self.log.write_all(b"\n");
    }
}

/// One run of a plan's scenario; a fleet's outcome names the robots that failed.
fn run_plan(mut s: Scenario, out: Option<&Path>) -> Result<Outcome, RunError> {
    if let Some(dir) = out {
        s = s.out_dir(dir);
    }
    let summary = s.run()?;
    // a robot fails by its own verdict, or by touching another (the world's `collided`)
    let touched = |name: &str| {
        summary.world.as_ref().is_some_and(|w| {
            w.contacts
                .iter()
                .any(|c| c.robots.iter().any(|r| r == name))
        })
    };
    let failing = summary
        .robots
        .iter()
        .filter_map(|r| Some((r, r.robot.as_deref()?)))
        .filter(|(r, name)| {
            !matches!(r.verdict, Verdict::Passed | Verdict::Interrupted) || touched(name)
        })
        .map(|(_, name)| name.to_string())
        .collect();
    Ok(Outcome {
        verdict: summary.verdict,
        cause: summary.cause,
        verdict_at_s: summary.verdict_at_s,
        failing,
    })
}

fn failed(o: &Outcome) -> bool {
    !matches!(o.verdict, Verdict::Passed | Verdict::Interrupted)
}

/// Runs the search; returns its summary (also in `out/summary.json`).
pub fn search(req: &SearchRequest) -> Result<SearchSummary, RunError> {
    search_shard(req, None)
}

/// Runs shard `shard` of the search (all of it for `None`): the plans at indices I-1, I-1+N,
/// … of the seeded sequence, `req.budget` of them at most; returns its summary (also in
/// `out/summary.json`, with the shard and the failing plan's index).
pub fn search_shard(req: &SearchRequest, shard: Option<Shard>) -> Result<SearchSummary, RunError> {
    if matches!(
        req.firmware,
        FirmwareTarget::Exec(_) | FirmwareTarget::Bench
    ) {
        return Err(RunError::Config(
            "search runs on the virtual clock: use the reference firmware or an idf: app".into(),
        ));
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| RunError::Output { path, source }
    };
    std::fs::create_dir_all(&req.out).map_err(io(&req.out))?;
    let base = Scenario::load_with(&req.scenario_path, &req.overrides)?;
    let space = base.file.search.clone();
    // a fleet's robots keep their own routes and starts; the one-robot fields are unused
    let fleet = match base.file.is_fleet() {
        true => Some(FleetBase::new(&base)?),
        false => None,
    };
    if let Some(kind) = space
        .faults
        .iter()
        .find(|k| fleet.is_none() && FaultKind::FLEET.contains(k))
    {
        return Err(RunError::Config(format!(
            "{}: search.faults: {} is a fleet's fault kind (two bodies, a robot's rigid body \
             by name): a one-robot search does not draw it",
            req.scenario_path.display(),
            serde_json::to_string(kind).unwrap_or_default()
        )));
    }
    let setup = match fleet {
        Some(_) => Setup::resolve_fleet(&base)?.remove(0).setup,
        None => Setup::resolve(&base)?,
    };
    let log_path = req.out.join("search.jsonl");
    let log = std::io::BufWriter::new(std::fs::File::create(&log_path).map_err(io(&log_path))?);
    let mut s = Search {
        req,
        base,
        started: Instant::now(),
        runs: 0,
        shard,
        log,
        start: setup.start,
        route: setup.route.clone(),
        fleet,
    };
    if let FirmwareTarget::Idf(dir) = &req.firmware {
        // built once, before the clock starts
        idf_host::build(dir)
            .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))?;
    }
    let mut failures = std::collections::BTreeMap::<String, usize>::new();
    let mut found: Option<(u64, Plan, Outcome)> = None;
    // the k-th plan of this shard is plan `index(k)` of the sequence
    let index = |k: u64| shard.map_or(k, |shard| shard.position(k));
    let mut k = 0u64;
    let jobs = req.jobs.max(1);
    'search: while (k as usize) < req.budget && !s.out_of_time() {
        let batch: Vec<(u64, Plan)> = (k..(k + jobs as u64).min(req.budget as u64))
            .map(|k| (index(k), s.draw(&space, index(k))))
            .collect();
        k += batch.len() as u64;
        let results = run_batch(&s, &batch)?;
        for ((i, plan), (outcome, wall_s)) in batch.iter().zip(results) {
            s.log("search", Some(*i), plan, &outcome, wall_s);
            if failed(&outcome) {
                *failures.entry(verdict_name(outcome.verdict)).or_default() += 1;
                let better = match &found {
                    None => true,
                    // the worst: an earlier verdict, or the same one sooner
                    Some((_, _, f)) => req.keep_searching && outcome.verdict_at_s < f.verdict_at_s,
                };
                if better {
                    found = Some((*i, plan.clone(), outcome));
                }
                if !req.keep_searching {
                    break 'search;
                }
            }
        }
        if req.progress {
            eprintln!(
                "search: {} runs, {} failures{}",
                s.runs,
                failures.values().sum::<usize>(),
                found
                    .as_ref()
                    .map(|(_, _, o)| format!(" (first: {})", verdict_name(o.verdict)))
                    .unwrap_or_default()
            );
        }
    }
    let search_runs = s.runs;
    let mut summary = SearchSummary {
        scenario: s.base.name.clone(),
        firmware: req.firmware.to_string(),
        seed: req.seed,
        runs: 0,
        search_runs,
        failures,
        found: found.is_some(),
        failing_plan: None,
        minimal_plan: None,
        verdict: None,
        cause: None,
        shrink_steps: 0,
        shrink_attempts: 0,
        wall_s: 0.0,
        runs_per_s: 0.0,
        shard: shard.map(|s| s.to_string()),
        failing_index: None,
        shards: Vec::new(),
    };
    if let Some((i, plan, outcome)) = found {
        summary.failing_index = shard.map(|_| i);
        s.run(&plan, "failing", Some(&req.out.join("failing")))?;
        let (minimal, last, steps, attempts) = shrink(&mut s, plan.clone(), outcome.clone())?;
        s.run(&minimal, "minimal", Some(&req.out.join("minimal")))?;
        let overrides = s.overrides(&minimal)?;
        let table = match &s.fleet {
            Some(fleet) => Some(fleet.table(&req.scenario_path, &overrides, &minimal)?),
            None => None,
        };
        write_reproducer(&Reproducer {
            table: table.as_ref(),
            scenario_path: &req.scenario_path,
            scenario_name: &s.base.name,
            overrides: &overrides,
            firmware: &req.firmware,
            seed: req.seed,
            out_dir: &req.out,
            minimal: &minimal,
            outcome: &last,
            original: &plan,
            steps,
        })?;
        summary.failing_plan = Some(plan);
        summary.minimal_plan = Some(minimal);
        summary.verdict = Some(last.verdict);
        summary.cause = Some(last.cause);
        summary.shrink_steps = steps;
        summary.shrink_attempts = attempts;
    }
    let _ = s.log.flush();
    summary.runs = s.runs;
    summary.wall_s = s.started.elapsed().as_secs_f64();
    summary.runs_per_s = s.runs as f64 / summary.wall_s.max(1e-9);
    let p = req.out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("summaries serialise");
    std::fs::write(&p, text + "\n").map_err(io(&p))?;
    Ok(summary)
}

/// Runs plans in parallel (`jobs` at a time); each result with its wall time.
fn run_batch(s: &Search<'_>, batch: &[(u64, Plan)]) -> Result<Vec<(Outcome, f64)>, RunError> {
    let results: Vec<Result<(Outcome, f64), RunError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = batch
            .iter()
            .map(|(_, plan)| {
                scope.spawn(move || {
                    let t0 = Instant::now();
                    run_plan(s.scenario(plan)?, None).map(|r| (r, t0.elapsed().as_secs_f64()))
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(RunError::Setup("a search run panicked".into())))
            })
            .collect()
    });
    results.into_iter().collect()
}

/// Shrinks `plan` while it fails with `outcome`'s verdict (a fleet's: and the same robots
/// fail): returns the minimal plan, its outcome, the accepted steps and the re-runs tried.
fn shrink(
    s: &mut Search<'_>,
    mut plan: Plan,
    mut outcome: Outcome,
) -> Result<(Plan, Outcome, usize, usize), RunError> {
    let mut steps = 0;
    let mut attempts = 0;
    let verdict = outcome.verdict;
    let failing = outcome.failing.clone();
    'outer: loop {
        let fleet = plan.is_fleet();
        let mut candidates = match fleet {
            true => plan.fleet_candidates(&failing),
            false => plan.candidates(),
        };
        // a prefix of the route: the points up to a little after the failure (a fleet's
        // robots keep their whole routes)
        let total = route_len(s, &plan);
        let keep = plan.route_points.unwrap_or(total);
        if keep > 10 && !fleet {
            candidates.push(Plan {
                route_points: Some(keep / 2),
                ..plan.clone()
            });
            candidates.push(Plan {
                route_points: Some(keep * 3 / 4),
                ..plan.clone()
            });
        }
        for candidate in candidates {
            if attempts >= MAX_SHRINK_ATTEMPTS || s.out_of_time() {
                break 'outer;
            }
            attempts += 1;
            let o = s.run(&candidate, "shrink", None)?;
            if o.verdict == verdict && o.failing == failing {
                plan = candidate;
                outcome = o;
                steps += 1;
                if s.req.progress {
                    let robots = match plan.is_fleet() {
                        true => format!(", {} robots", plan.robots.len()),
                        false => String::new(),
                    };
                    eprintln!(
                        "search: shrink step {steps}: {} fault kinds left ({:?}){robots}",
                        plan.kinds().len(),
                        plan.kinds()
                    );
                }
                continue 'outer;
            }
        }
        break;
    }
    Ok((plan, outcome, steps, attempts))
}

fn route_len(s: &Search<'_>, plan: &Plan) -> usize {
    match plan.route {
        Some(n) => track::Route::builtin(n).map_or(0, |r| r.points.len()),
        None => s.route.points.len(),
    }
}
