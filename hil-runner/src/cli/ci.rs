//! What a `run` tells the CI service it runs in, read from the environment: with
//! `GITHUB_STEP_SUMMARY` (a file) a Markdown table of the runs appended to it, with
//! `GITHUB_ACTIONS=true` an `::error` workflow command for each failed assertion (at the
//! scenario line that set its limit; line 1 for a built-in default) and for each crashed or
//! hung firmware (at its firmware.log). The text is `out::github`'s.

use std::io::Write;

use super::jobs::{Ended, Job};
use crate::out::github::{assertion_key, error_command, step_summary, SummaryRow};

/// The step summary and the workflow commands of the runs, when the environment asks.
pub(super) fn report(jobs: &[Job], ended: &[Option<Ended>]) -> Result<(), String> {
    if std::env::var("GITHUB_ACTIONS").is_ok_and(|v| v == "true") {
        let mut out = std::io::stdout().lock();
        for line in annotations(jobs, ended) {
            let _ = writeln!(out, "{line}");
        }
    }
    match std::env::var_os("GITHUB_STEP_SUMMARY") {
        Some(path) if !path.is_empty() => append_summary(std::path::Path::new(&path), jobs, ended),
        _ => Ok(()),
    }
}

fn append_summary(
    path: &std::path::Path,
    jobs: &[Job],
    ended: &[Option<Ended>],
) -> Result<(), String> {
    let rows: Vec<SummaryRow> = jobs
        .iter()
        .zip(ended)
        .map(|(job, ended)| {
            let ran = match ended {
                Some(Ended::Ran(summary)) => Some(summary),
                _ => None,
            };
            let verdict = match ended {
                Some(Ended::Ran(s)) if s.passed() && s.firmware_failure.is_none() => {
                    crate::model::verdict::verdict_name(s.verdict).to_string()
                }
                Some(Ended::Ran(s)) => match s.assertions.iter().find(|a| !a.ok) {
                    Some(a) if s.verdict == crate::model::verdict::Verdict::Passed => {
                        format!("failed: {}", a.name)
                    }
                    _ => crate::model::verdict::verdict_name(s.verdict).to_string(),
                },
                Some(Ended::Unavailable(_)) => "not run: target unavailable".into(),
                Some(Ended::Error(_)) => "not run: config or setup error".into(),
                None => "interrupted: not run".into(),
            };
            SummaryRow {
                scenario: job.label.clone(),
                firmware: ran.map(|s| s.firmware.clone()),
                verdict,
                cross_track_max_m: ran.map(|s| s.cross_track_error_m.max),
                cross_track_mean_m: ran.map(|s| s.cross_track_error_m.mean),
                path: job.out.display().to_string(),
            }
        })
        .collect();
    let text = step_summary("hil-runner run", &rows);
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| format!("GITHUB_STEP_SUMMARY {}: {e}", path.display()))?;
    file.write_all(text.as_bytes())
        .map_err(|e| format!("GITHUB_STEP_SUMMARY {}: {e}", path.display()))
}

/// The `::error` lines of the runs.
fn annotations(jobs: &[Job], ended: &[Option<Ended>]) -> Vec<String> {
    let mut lines = Vec::new();
    for (job, ended) in jobs.iter().zip(ended) {
        let (Some(Ended::Ran(summary)), Ok(scenario)) = (ended, &job.scenario) else {
            continue;
        };
        let file = scenario.path.display().to_string();
        for a in summary.assertions.iter().filter(|a| !a.ok) {
            let line = scenario
                .locations
                .line_of(&assertion_key(&a.name))
                .unwrap_or(1);
            let message = match &a.detail {
                Some(detail) => format!("{}: {} — {detail}", job.label, a.name),
                None => format!(
                    "{}: {} is {}, limit {}",
                    job.label, a.name, a.value, a.limit
                ),
            };
            lines.push(error_command(&file, Some(line), &a.name, &message));
        }
        if let Some(failure) = &summary.firmware_failure {
            let log = job.out.join("firmware.log");
            let first = failure.lines().next().unwrap_or("firmware failed");
            lines.push(error_command(
                &log.display().to_string(),
                None,
                "firmware failed",
                &format!("{}: {first}", job.label),
            ));
        }
    }
    lines
}
