//! The jobs of a `run`: each scenario (and seed) run, virtual-clock ones in parallel, with
//! `--check-determinism` run twice and the two traces compared, and each result printed as
//! one block as it comes.

use std::io::Write;
use std::path::PathBuf;

use super::{complain, printable};
use crate::model::record::exit_code;
use crate::model::scenario::Scenario;
use crate::model::summary::{AssertionResult, Summary};
use crate::model::target::{ClockKind, FirmwareTarget};

/// One scenario of a `run`: where it came from, the loaded scenario (or
/// why it did not load) and its output directory.
pub(super) struct Job {
    /// Its run directory's name (`route1`, `route1-seed-17`).
    pub(super) name: String,
    /// What JUnit, the step summary and the messages call it (`route1`, `route1[seed=17]`).
    pub(super) label: String,
    pub(super) scenario: Result<Scenario, String>,
    pub(super) out: PathBuf,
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
    pub(super) fn exit_code(&self) -> i32 {
        match self {
            Ended::Ran(summary) => exit_code(summary),
            Ended::Unavailable(_) | Ended::Error(_) => 2,
        }
    }
}

/// Runs the jobs: virtual-clock ones up to `parallel` at a time, then the
/// real-clock ones one by one; each result is printed as it comes. `None`
/// for a job not started because a signal ended the run.
pub(super) fn run_jobs(
    jobs: &[Job],
    parallel: usize,
    quiet: bool,
    check_determinism: bool,
) -> Vec<Option<Ended>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let results: Vec<Mutex<Option<Ended>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let run_one = |i: usize| {
        if crate::io::signals::interrupted().is_some() {
            return;
        }
        let job = &jobs[i];
        let mut notes = Vec::new();
        let ended = match &job.scenario {
            Err(e) => Ended::Error(e.clone()),
            Ok(scenario) => match scenario.run() {
                Ok(mut summary) => {
                    if check_determinism {
                        notes.extend(check_rerun(job, scenario, &mut summary));
                    }
                    Ended::Ran(Box::new(summary))
                }
                Err(crate::error::RunError::Setup(e)) if scenario_is_bench(scenario) => {
                    Ended::Unavailable(e)
                }
                Err(e) => Ended::Error(e.to_string()),
            },
        };
        print_result(job, &ended, quiet, &notes);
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

pub(super) fn scenario_is_bench(scenario: &Scenario) -> bool {
    scenario.target() == &FirmwareTarget::Bench
}

/// Prints one run's result as one block (runs in parallel do not interleave).
pub(super) fn print_result(job: &Job, ended: &Ended, quiet: bool, notes: &[String]) {
    let mut lines = Vec::new();
    match ended {
        Ended::Ran(summary) => {
            let line = crate::out::report::summary_line(summary);
            // a sweep's run by its label, `route1[seed=17]: …`
            lines.push(match line.strip_prefix(summary.scenario.as_str()) {
                Some(rest) if job.label != summary.scenario => format!("{}{rest}", job.label),
                _ => line,
            });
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
            lines.extend(notes.iter().map(|n| format!("  note: {n}")));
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
                job.label
            ));
        }
        Ended::Error(e) => {
            complain(e);
            lines.push(format!("{}: not run (config or setup error)", job.label));
        }
    }
    let mut out = std::io::stdout().lock();
    for line in lines {
        let _ = writeln!(out, "{}", printable(&line));
    }
}

/// The directory, inside a run's, where `--check-determinism` reruns it.
pub(super) const RERUN_DIR: &str = "rerun";

/// `--check-determinism` after `job`'s run: a virtual-clock run is run again with its seed
/// into `OUT/rerun/` and its trace compared; the result is the assertion `deterministic`
/// (a failure names the first differing line), also written into the run's summary.json.
/// A real-clock run is not checkable: the note says so.
fn check_rerun(job: &Job, scenario: &Scenario, summary: &mut Summary) -> Option<String> {
    if scenario.effective_clock() != ClockKind::Virtual {
        return Some(format!(
            "determinism not checkable: {} runs on the real clock (only virtual-clock runs repeat exactly)",
            job.label
        ));
    }
    if summary.interrupted {
        return None;
    }
    let rerun_dir = job.out.join(RERUN_DIR);
    let rerun = scenario.clone().progress(false).out_dir(&rerun_dir).run();
    let outcome = match rerun {
        Err(e) => Err(format!("the rerun did not run: {e}")),
        // a signal cut the rerun short: its trace is not the whole run's, so nothing to say
        Ok(again) if again.interrupted => return None,
        Ok(_) => crate::out::determinism::compare_traces(&job.out, &rerun_dir),
    };
    let (ok, detail) = match outcome {
        Ok(None) => (
            true,
            format!("the rerun's trace.jsonl is the same, byte for byte ({RERUN_DIR}/)"),
        ),
        Ok(Some(difference)) => (false, difference.message()),
        Err(e) => (false, e),
    };
    if !ok && summary.verdict == crate::model::verdict::Verdict::Passed {
        // the only thing wrong: the verdict says so, as for any failed assertion
        summary.verdict = crate::model::verdict::Verdict::Failed;
        summary.cause = format!(
            "assertion deterministic failed: {}",
            detail.split(": first run").next().unwrap_or(&detail)
        );
    }
    let v = |b: bool| if b { 1.0 } else { 0.0 };
    summary.assertions.push(AssertionResult {
        name: "deterministic".into(),
        ok,
        value: v(ok),
        limit: 1.0,
        detail: Some(detail),
    });
    let path = job.out.join("summary.json");
    match std::fs::write(&path, summary.to_json() + "\n") {
        Ok(()) => None,
        Err(e) => Some(format!("{}: {e}", path.display())),
    }
}
