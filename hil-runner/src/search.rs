//! `hil-runner search`: runs a scenario many times on the virtual clock, each with a fault plan
//! drawn from a search space, until a run fails (crashed, hung, lost, left the platform,
//! stalled, an assertion); then shrinks that plan to a minimal one that still fails with the
//! same verdict — drop fault kinds, halve probabilities and delays, shorten and move stall
//! windows, drop the start perturbation, keep a prefix of the route — each step confirmed by a
//! re-run; and writes a one-file reproducer, `minimal.toml`.
//!
//! Everything is deterministic: plan `i` comes from its own ChaCha stream split from the search
//! seed, runs are virtual-clock runs, shrinking tries candidates in a fixed order.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::run::{ClockKind, FirmwareTarget, RunError, Scenario};
use crate::verdict::Verdict;

/// The search space, narrowed or widened by a scenario's `[search]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SearchSpace {
    /// Fault kinds to draw from (default: all of [`FaultKind::ALL`]).
    pub faults: Vec<FaultKind>,
    /// Chance that a drawn plan includes a given kind.
    pub fault_probability: f64,
    /// Largest Robotat latency and jitter (ms).
    pub max_latency_ms: f64,
    /// Largest probability of a fault per reply or per report (drops, splits, delays…).
    pub max_probability: f64,
    /// Largest probability of a fault per serial byte (byte drops, bit flips).
    pub max_byte_probability: f64,
    /// Longest stall window (s).
    pub max_stall_s: f64,
    /// Draw the run seed too.
    pub seeds: bool,
    /// Routes to choose from (built-in numbers; empty: the scenario's own route).
    pub routes: Vec<u8>,
    /// Largest start pose perturbation: position (m) and heading (rad); 0 turns it off.
    pub start_offset_m: f64,
    pub start_heading_rad: f64,
}

impl Default for SearchSpace {
    fn default() -> Self {
        SearchSpace {
            faults: FaultKind::ALL.to_vec(),
            fault_probability: 0.3,
            max_latency_ms: 200.0,
            max_probability: 0.3,
            max_byte_probability: 0.003,
            max_stall_s: 3.0,
            seeds: true,
            routes: Vec::new(),
            start_offset_m: 0.05,
            start_heading_rad: 0.3,
        }
    }
}

/// A kind of fault the search can inject.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    Latency,
    Drops,
    Resets,
    Stall,
    Untracked,
    ByteDrops,
    BitFlips,
    Splits,
    Concatenations,
    Delays,
    Periodic,
}

impl FaultKind {
    pub const ALL: [FaultKind; 11] = [
        FaultKind::Latency,
        FaultKind::Drops,
        FaultKind::Resets,
        FaultKind::Stall,
        FaultKind::Untracked,
        FaultKind::ByteDrops,
        FaultKind::BitFlips,
        FaultKind::Splits,
        FaultKind::Concatenations,
        FaultKind::Delays,
        FaultKind::Periodic,
    ];
}

/// One fault with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fault {
    Latency { latency_ms: f64, jitter_ms: f64 },
    Drops { probability: f64 },
    Resets { probability: f64 },
    Stall { start_s: f64, length_s: f64 },
    Untracked { mode: String },
    ByteDrops { probability: f64 },
    BitFlips { probability: f64 },
    Splits { probability: f64, gap_ms: f64 },
    Concatenations { probability: f64 },
    Delays { probability: f64, delay_ms: f64 },
    Periodic { period_ms: u64 },
}

impl Fault {
    pub fn kind(&self) -> FaultKind {
        match self {
            Fault::Latency { .. } => FaultKind::Latency,
            Fault::Drops { .. } => FaultKind::Drops,
            Fault::Resets { .. } => FaultKind::Resets,
            Fault::Stall { .. } => FaultKind::Stall,
            Fault::Untracked { .. } => FaultKind::Untracked,
            Fault::ByteDrops { .. } => FaultKind::ByteDrops,
            Fault::BitFlips { .. } => FaultKind::BitFlips,
            Fault::Splits { .. } => FaultKind::Splits,
            Fault::Concatenations { .. } => FaultKind::Concatenations,
            Fault::Delays { .. } => FaultKind::Delays,
            Fault::Periodic { .. } => FaultKind::Periodic,
        }
    }

    /// The scenario keys that set it.
    fn overrides(&self) -> Vec<String> {
        let r = "faults.robotat";
        let s = "faults.serial";
        match self {
            Fault::Latency {
                latency_ms,
                jitter_ms,
            } => vec![
                format!("{r}.latency_ms={latency_ms}"),
                format!("{r}.jitter_ms={jitter_ms}"),
            ],
            Fault::Drops { probability } => vec![format!("{r}.drop_probability={probability}")],
            Fault::Resets { probability } => vec![format!("{r}.reset_probability={probability}")],
            Fault::Stall { start_s, length_s } => vec![format!(
                "{r}.stalls=[{{ start_s = {start_s}, end_s = {} }}]",
                start_s + length_s
            )],
            Fault::Untracked { mode } => vec![format!("mocap.untracked=\"{mode}\"")],
            Fault::ByteDrops { probability } => {
                vec![format!("{s}.byte_drop_probability={probability}")]
            }
            Fault::BitFlips { probability } => {
                vec![format!("{s}.bit_flip_probability={probability}")]
            }
            Fault::Splits {
                probability,
                gap_ms,
            } => vec![
                format!("{s}.split_probability={probability}"),
                format!("{s}.split_gap_ms={gap_ms}"),
            ],
            Fault::Concatenations { probability } => {
                vec![format!("{s}.concatenate_probability={probability}")]
            }
            Fault::Delays {
                probability,
                delay_ms,
            } => vec![
                format!("{s}.delay_probability={probability}"),
                format!("{s}.delay_ms={delay_ms}"),
            ],
            Fault::Periodic { period_ms } => vec![format!("robot.report=\"periodic:{period_ms}\"")],
        }
    }

    /// Smaller versions of this fault, most reduced first (none when it cannot shrink).
    fn smaller(&self) -> Vec<Fault> {
        let half = |v: f64| (v / 2.0 * 1e5).round() / 1e5;
        match self {
            Fault::Latency {
                latency_ms,
                jitter_ms,
            } => [
                (*jitter_ms > 1.0).then_some(Fault::Latency {
                    latency_ms: *latency_ms,
                    jitter_ms: 0.0,
                }),
                (*latency_ms > 1.0).then(|| Fault::Latency {
                    latency_ms: half(*latency_ms),
                    jitter_ms: *jitter_ms,
                }),
                (*jitter_ms > 1.0).then(|| Fault::Latency {
                    latency_ms: *latency_ms,
                    jitter_ms: half(*jitter_ms),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::Drops { probability } if *probability > 0.005 => vec![Fault::Drops {
                probability: half(*probability),
            }],
            Fault::Resets { probability } if *probability > 0.005 => vec![Fault::Resets {
                probability: half(*probability),
            }],
            Fault::ByteDrops { probability } if *probability > 0.00005 => vec![Fault::ByteDrops {
                probability: half(*probability),
            }],
            Fault::BitFlips { probability } if *probability > 0.00005 => vec![Fault::BitFlips {
                probability: half(*probability),
            }],
            Fault::Splits {
                probability,
                gap_ms,
            } if *probability > 0.005 => vec![Fault::Splits {
                probability: half(*probability),
                gap_ms: *gap_ms,
            }],
            Fault::Concatenations { probability } if *probability > 0.005 => {
                vec![Fault::Concatenations {
                    probability: half(*probability),
                }]
            }
            Fault::Delays {
                probability,
                delay_ms,
            } => [
                (*probability > 0.005).then(|| Fault::Delays {
                    probability: half(*probability),
                    delay_ms: *delay_ms,
                }),
                (*delay_ms > 1.0).then(|| Fault::Delays {
                    probability: *probability,
                    delay_ms: half(*delay_ms),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            Fault::Stall { start_s, length_s } => [
                (*length_s > 0.1).then(|| Fault::Stall {
                    start_s: *start_s,
                    length_s: half(*length_s),
                }),
                (*length_s > 0.1).then(|| Fault::Stall {
                    start_s: round3(start_s + length_s / 2.0),
                    length_s: half(*length_s),
                }),
            ]
            .into_iter()
            .flatten()
            .collect(),
            _ => Vec::new(),
        }
    }
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// One run's plan: what the search changes in the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The run seed, when the search draws it.
    pub seed: Option<u64>,
    /// A built-in route instead of the scenario's.
    pub route: Option<u8>,
    /// Only this many of the route's points (shrinking keeps a prefix).
    pub route_points: Option<usize>,
    /// Start pose perturbation (dx, dy, dθ) from the scenario's start.
    pub start_offset: Option<[f64; 3]>,
    pub faults: Vec<Fault>,
}

impl Plan {
    /// Plan `index` of a search seeded with `seed`.
    pub fn draw(space: &SearchSpace, seed: u64, index: u64) -> Plan {
        let mut rng =
            ChaCha8Rng::seed_from_u64(crate::seeds::derive(seed, &format!("search plan {index}")));
        let mut faults = Vec::new();
        let p = |rng: &mut ChaCha8Rng| round3(rng.random_range(0.0..space.max_probability));
        let byte_p = |rng: &mut ChaCha8Rng| {
            (rng.random_range(0.0..space.max_byte_probability) * 1e5).round() / 1e5
        };
        for kind in &space.faults {
            if rng.random::<f64>() >= space.fault_probability {
                continue;
            }
            faults.push(match kind {
                FaultKind::Latency => Fault::Latency {
                    latency_ms: round3(rng.random_range(0.0..space.max_latency_ms)),
                    jitter_ms: round3(rng.random_range(0.0..space.max_latency_ms)),
                },
                FaultKind::Drops => Fault::Drops {
                    probability: p(&mut rng),
                },
                FaultKind::Resets => Fault::Resets {
                    probability: round3(p(&mut rng) / 10.0),
                },
                FaultKind::Stall => Fault::Stall {
                    start_s: round3(rng.random_range(0.0..15.0)),
                    length_s: round3(rng.random_range(0.2..space.max_stall_s.max(0.3))),
                },
                FaultKind::Untracked => Fault::Untracked {
                    mode: ["freeze", "zeros", "silent"][rng.random_range(0..3)].into(),
                },
                FaultKind::ByteDrops => Fault::ByteDrops {
                    probability: byte_p(&mut rng),
                },
                FaultKind::BitFlips => Fault::BitFlips {
                    probability: byte_p(&mut rng),
                },
                FaultKind::Splits => Fault::Splits {
                    probability: p(&mut rng),
                    gap_ms: round3(rng.random_range(0.0..50.0)),
                },
                FaultKind::Concatenations => Fault::Concatenations {
                    probability: p(&mut rng),
                },
                FaultKind::Delays => Fault::Delays {
                    probability: p(&mut rng),
                    delay_ms: round3(rng.random_range(0.0..100.0)),
                },
                FaultKind::Periodic => Fault::Periodic {
                    period_ms: rng.random_range(10..200),
                },
            });
        }
        let offset = (space.start_offset_m > 0.0 || space.start_heading_rad > 0.0).then(|| {
            let d = |rng: &mut ChaCha8Rng, max: f64| {
                if max > 0.0 {
                    round3(rng.random_range(-max..max))
                } else {
                    0.0
                }
            };
            [
                d(&mut rng, space.start_offset_m),
                d(&mut rng, space.start_offset_m),
                d(&mut rng, space.start_heading_rad),
            ]
        });
        Plan {
            seed: space.seeds.then(|| rng.random_range(1..1_000_000)),
            route: (!space.routes.is_empty())
                .then(|| space.routes[rng.random_range(0..space.routes.len())]),
            route_points: None,
            start_offset: offset,
            faults,
        }
    }

    /// The names of its fault kinds, for the log and the reproducer.
    pub fn kinds(&self) -> Vec<FaultKind> {
        self.faults.iter().map(Fault::kind).collect()
    }

    /// Simpler plans, in the order shrinking tries them.
    fn candidates(&self) -> Vec<Plan> {
        let mut out = Vec::new();
        for i in 0..self.faults.len() {
            let mut p = self.clone();
            p.faults.remove(i);
            out.push(p);
        }
        if self.start_offset.is_some() {
            out.push(Plan {
                start_offset: None,
                ..self.clone()
            });
        }
        if self.seed.is_some() {
            out.push(Plan {
                seed: None,
                ..self.clone()
            });
        }
        for (i, f) in self.faults.iter().enumerate() {
            for smaller in f.smaller() {
                let mut p = self.clone();
                p.faults[i] = smaller;
                out.push(p);
            }
        }
        out
    }
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub verdict: Verdict,
    pub cause: String,
    pub verdict_at_s: f64,
}

/// One line of `search.jsonl`.
#[derive(Serialize)]
struct LogLine<'a> {
    run: usize,
    phase: &'a str,
    plan: &'a Plan,
    verdict: Verdict,
    cause: &'a str,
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
    log: std::io::BufWriter<std::fs::File>,
    start: fake_3pi::TruePose,
    route: track::Route,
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
            let prefix = track::Route {
                points: route.points.iter().take(count.max(2)).copied().collect(),
            };
            let dir = self.req.out.join("routes");
            std::fs::create_dir_all(&dir).map_err(|source| RunError::Output {
                path: dir.clone(),
                source,
            })?;
            let file = dir.join(format!("prefix-{count}.csv"));
            std::fs::write(&file, prefix.to_csv()).map_err(|source| RunError::Output {
                path: file.clone(),
                source,
            })?;
            let abs = std::fs::canonicalize(&file).unwrap_or(file);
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

    /// Runs `plan`; with `out`, writes the run's outputs there.
    fn run(&mut self, plan: &Plan, phase: &str, out: Option<&Path>) -> Result<Outcome, RunError> {
        let t0 = Instant::now();
        let overrides = self.overrides(plan)?;
        let outcome = run_plan(&self.req.scenario_path, &overrides, &self.req.firmware, out)?;
        self.log(phase, plan, &outcome, t0.elapsed().as_secs_f64());
        Ok(outcome)
    }

    /// One line of `search.jsonl`.
    fn log(&mut self, phase: &str, plan: &Plan, outcome: &Outcome, wall_s: f64) {
        self.runs += 1;
        let line = LogLine {
            run: self.runs,
            phase,
            plan,
            verdict: outcome.verdict,
            cause: &outcome.cause,
            wall_s,
        };
        let _ = serde_json::to_writer(&mut self.log, &line);
        let _ = self.log.write_all(b"\n");
    }
}

/// One virtual-clock run of the scenario with `overrides`.
fn run_plan(
    path: &Path,
    overrides: &[String],
    firmware: &FirmwareTarget,
    out: Option<&Path>,
) -> Result<Outcome, RunError> {
    let mut s = Scenario::load_with(path, overrides)?
        .firmware(firmware.clone())
        .clock(ClockKind::Virtual);
    if let Some(dir) = out {
        s = s.out_dir(dir);
    }
    let summary = s.run()?;
    Ok(Outcome {
        verdict: summary.verdict,
        cause: summary.cause,
        verdict_at_s: summary.verdict_at_s,
    })
}

fn failed(o: &Outcome) -> bool {
    !matches!(o.verdict, Verdict::Passed | Verdict::Interrupted)
}

/// Runs the search; returns its summary (also in `out/summary.json`).
pub fn search(req: &SearchRequest) -> Result<SearchSummary, RunError> {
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
    let setup = crate::run::Setup::resolve(&base)?;
    let log_path = req.out.join("search.jsonl");
    let log = std::io::BufWriter::new(std::fs::File::create(&log_path).map_err(io(&log_path))?);
    let mut s = Search {
        req,
        base,
        started: Instant::now(),
        runs: 0,
        log,
        start: setup.start,
        route: setup.route.clone(),
    };
    if let FirmwareTarget::Idf(dir) = &req.firmware {
        // built once, before the clock starts
        idf_host::build(dir)
            .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))?;
    }
    let mut failures = std::collections::BTreeMap::<String, usize>::new();
    let mut found: Option<(Plan, Outcome)> = None;
    let mut index = 0u64;
    let jobs = req.jobs.max(1);
    'search: while (index as usize) < req.budget && !s.out_of_time() {
        let batch: Vec<(u64, Plan)> = (index..(index + jobs as u64).min(req.budget as u64))
            .map(|i| (i, Plan::draw(&space, req.seed, i)))
            .collect();
        index += batch.len() as u64;
        let results = run_batch(&s, &batch)?;
        for ((_, plan), (outcome, wall_s)) in batch.iter().zip(results) {
            s.log("search", plan, &outcome, wall_s);
            if failed(&outcome) {
                *failures
                    .entry(crate::run::verdict_name(outcome.verdict))
                    .or_default() += 1;
                let better = match &found {
                    None => true,
                    // the worst: an earlier verdict, or the same one sooner
                    Some((_, f)) => req.keep_searching && outcome.verdict_at_s < f.verdict_at_s,
                };
                if better {
                    found = Some((plan.clone(), outcome));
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
                    .map(|(_, o)| format!(" (first: {})", crate::run::verdict_name(o.verdict)))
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
    };
    if let Some((plan, outcome)) = found {
        s.run(&plan, "failing", Some(&req.out.join("failing")))?;
        let (minimal, last, steps, attempts) = shrink(&mut s, plan.clone(), outcome.clone())?;
        s.run(&minimal, "minimal", Some(&req.out.join("minimal")))?;
        write_reproducer(&s, &minimal, &last, &plan, steps)?;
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
    let overrides: Vec<Vec<String>> = batch
        .iter()
        .map(|(_, p)| s.overrides(p))
        .collect::<Result<_, _>>()?;
    let results: Vec<Result<(Outcome, f64), RunError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = overrides
            .iter()
            .map(|o| {
                scope.spawn(move || {
                    let t0 = Instant::now();
                    run_plan(&s.req.scenario_path, o, &s.req.firmware, None)
                        .map(|r| (r, t0.elapsed().as_secs_f64()))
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

/// Shrinks `plan` while it fails with `outcome`'s verdict: returns the minimal plan, its
/// outcome, the accepted steps and the re-runs tried.
fn shrink(
    s: &mut Search<'_>,
    mut plan: Plan,
    mut outcome: Outcome,
) -> Result<(Plan, Outcome, usize, usize), RunError> {
    let mut steps = 0;
    let mut attempts = 0;
    let verdict = outcome.verdict;
    'outer: loop {
        let mut candidates = plan.candidates();
        // a prefix of the route: the points up to a little after the failure
        let total = route_len(s, &plan);
        let keep = plan.route_points.unwrap_or(total);
        if keep > 10 {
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
            if o.verdict == verdict {
                plan = candidate;
                outcome = o;
                steps += 1;
                if s.req.progress {
                    eprintln!(
                        "search: shrink step {steps}: {} fault kinds left ({:?})",
                        plan.faults.len(),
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

/// `minimal.toml`: the scenario with the minimal plan applied, and a comment block on what
/// fails, when, and how the plan was shrunk.
fn write_reproducer(
    s: &Search<'_>,
    minimal: &Plan,
    outcome: &Outcome,
    original: &Plan,
    steps: usize,
) -> Result<(), RunError> {
    let overrides = s.overrides(minimal)?;
    let text =
        std::fs::read_to_string(&s.req.scenario_path).map_err(|source| RunError::Output {
            path: s.req.scenario_path.clone(),
            source,
        })?;
    let mut table = crate::scenario::overridden_table(&s.req.scenario_path, &text, &overrides)?;
    // paths in the scenario are relative to its folder; the reproducer lives elsewhere
    let dir = s
        .req
        .scenario_path
        .parent()
        .map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf()))
        .unwrap_or_default();
    // a route prefix the search wrote stays beside the reproducer (`routes/…`), so DIR can move
    let out = std::fs::canonicalize(&s.req.out).unwrap_or_else(|_| s.req.out.clone());
    for key in ["route", "track"] {
        if let Some(toml::Value::String(v)) = table.get(key) {
            let builtin = v == "builtin" || (v.starts_with("route") && !v.ends_with(".csv"));
            let path = Path::new(v);
            let fixed = if let Ok(inside) = path.strip_prefix(&out) {
                Some(inside.to_path_buf())
            } else if !builtin && path.is_relative() {
                Some(dir.join(v))
            } else {
                None
            };
            if let Some(fixed) = fixed {
                table.insert(key.into(), toml::Value::String(fixed.display().to_string()));
            }
        }
    }
    let body =
        toml::to_string(&table).map_err(|e| RunError::Config(format!("minimal.toml: {e}")))?;
    let kinds: Vec<String> = minimal
        .kinds()
        .iter()
        .map(|k| {
            serde_json::to_value(k)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default()
        })
        .collect();
    let mut header = String::new();
    let firmware = s.req.firmware.to_string();
    header.push_str(&format!(
        "# Minimal reproducer found by `hil-runner search` (seed {}) for {} on {}.\n",
        s.req.seed, firmware, s.base.name
    ));
    header.push_str(&format!(
        "# It fails: verdict = \"{}\" at t = {:.2} s — {}\n",
        crate::run::verdict_name(outcome.verdict),
        outcome.verdict_at_s,
        outcome.cause.replace('\n', " ")
    ));
    header.push_str(&format!(
        "# The faults that matter: {}.\n",
        if kinds.is_empty() {
            "none (the run seed or start pose alone)".to_string()
        } else {
            kinds.join(", ")
        }
    ));
    header.push_str(&format!(
        "# Shrunk in {steps} confirmed steps from a plan with {} fault kinds ({}); every step was re-run and failed the same way.\n",
        original.faults.len(),
        original
            .kinds()
            .iter()
            .map(|k| format!("{k:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    header.push_str(&format!(
        "# Reproduce: hil-runner run minimal.toml --firmware {firmware}\n\n"
    ));
    let p = s.req.out.join("minimal.toml");
    std::fs::write(&p, header + &body).map_err(|source| RunError::Output { path: p, source })
}
