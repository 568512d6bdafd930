//! `hil-runner compare SCENARIO --firmware A --firmware B [--clock virtual] [--clock real]
//! [--repeat N] --out DIR`: one scenario and seed run on every firmware × clock (the real
//! clock `--repeat` times, for its spread; the virtual clock once, it is deterministic), each
//! run into `DIR/runs/<label>/`, then compared (`model::compare`) into `DIR/compare.json` and
//! `DIR/compare.html`. Exit 0 all agree, 1 verdicts disagree or a figure differs, 2 usage or
//! config error, 3 every firmware crashed or hung.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{flags, printable, say, shell_words};
use crate::model::compare::{compare as compare_runs, RunToCompare};
use crate::model::record::RunOutput;
use crate::model::scenario::Scenario;
use crate::model::target::{ClockKind, FirmwareTarget};
use crate::out::compare::{write_comparison, COMPARE_FILES};
use crate::out::compare_html::{compare_html, ComparePage};
use crate::out::files::{check_out_dir, RUN_FILES};

#[derive(clap::Args)]
pub(super) struct CompareArgs {
    /// The scenario TOML file.
    pub(super) scenario: PathBuf,
    /// reference | exec:CMD | idf:DIR | bench; repeatable, in order (the first is the
    /// reference).
    #[arg(long = "firmware", required = true, value_parser = str::parse::<FirmwareTarget>)]
    pub(super) firmwares: Vec<FirmwareTarget>,
    /// virtual | real; repeatable, in order; default: the scenario's `clock`, else virtual
    /// (exec and bench always run on the real clock).
    #[arg(long = "clock", value_parser = str::parse::<ClockKind>)]
    pub(super) clocks: Vec<ClockKind>,
    /// Runs on the real clock N times each, for its spread (the virtual clock runs once).
    #[arg(long, default_value_t = 1, value_parser = flags::count(&flags::REPEAT))]
    pub(super) repeat: usize,
    /// Run seed (the scenario's `seed`).
    #[arg(long)]
    pub(super) seed: Option<u64>,
    /// Overrides a scenario key (repeatable), as for `run`; every run takes it.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(super) set: Vec<String>,
    /// Real clock: the firmware's process and fake-3pi's serial thread run under SCHED_FIFO
    /// at priority N (1–99; default 10), so their wake-ups are on time on a busy host; `off`:
    /// the host's normal scheduling. Refused (no CAP_SYS_NICE, `ulimit -r` too low), the run
    /// goes on without it and its summary warns.
    #[arg(long, value_name = "N|off", default_value = crate::model::host::DEFAULT_REALTIME_PRIORITY_FLAG, allow_hyphen_values = true, value_parser = flags::realtime_priority)]
    pub(super) realtime_priority: flags::RealtimePriority,
    /// Output directory: compare.json, compare.html, runs/<label>/.
    #[arg(long)]
    pub(super) out: PathBuf,
}

/// One run to make: its label, series, scenario and directory.
struct Planned {
    label: String,
    series: String,
    firmware: String,
    scenario: Scenario,
    dir: PathBuf,
}

pub(super) fn compare(args: CompareArgs) -> Result<i32, String> {
    let mut overrides = args.set.clone();
    if let Some(seed) = args.seed {
        overrides.push(format!("seed={seed}"));
    }
    check_out_dir(&args.out, COMPARE_FILES, "--out")?;
    let loaded = Scenario::load_with(&args.scenario, &overrides).map_err(|e| e.to_string())?;
    let planned = plan(&args, &loaded)?;
    if planned.len() < 2 {
        return Err(
            "nothing to compare: one run (give a second --firmware or --clock, or --repeat N \
             with the real clock)"
                .into(),
        );
    }
    for p in &planned {
        check_out_dir(&p.dir, RUN_FILES, "--out")?;
    }
    if args.repeat > 1
        && planned
            .iter()
            .any(|p| p.scenario.effective_clock() == ClockKind::Virtual)
    {
        progress("note: the virtual clock is deterministic: its runs run once (--repeat is the real clock's)");
    }
    crate::io::signals::install();
    let mut outputs: Vec<RunOutput> = Vec::new();
    for (i, p) in planned.iter().enumerate() {
        progress(&format!(
            "compare: run {}/{}: {} ({}, {} clock) …",
            i + 1,
            planned.len(),
            p.label,
            p.firmware,
            p.scenario.effective_clock()
        ));
        let output = p
            .scenario
            .run_full()
            .map_err(|e| format!("{}: {e}", p.label))?;
        if let Some(signal) = crate::io::signals::interrupted() {
            say(format!("interrupted by {}", signal.name()));
            return Ok(signal.exit_code());
        }
        let s = &output.summary;
        progress(&format!(
            "compare: {}: {} at t = {:.1} s, cross-track max {:.3} m, mean {:.3} m ({})",
            p.label,
            crate::model::verdict::verdict_name(s.verdict),
            s.verdict_at_s,
            s.cross_track_error_m.max,
            s.cross_track_error_m.mean,
            p.dir.display()
        ));
        outputs.push(output);
    }
    let to_compare: Vec<RunToCompare> = planned
        .iter()
        .zip(&outputs)
        .map(|(p, o)| RunToCompare {
            label: p.label.clone(),
            series: p.series.clone(),
            firmware: p.firmware.clone(),
            clock: p.scenario.effective_clock(),
            dir: p.dir.display().to_string(),
            summary: &o.summary,
            trace: &o.record.trace,
        })
        .collect();
    let comparison = compare_runs(&to_compare).expect("two runs or more");
    let reference = &outputs[0].setup;
    let dead = crate::model::setup::dead_cells(reference);
    let html = compare_html(&ComparePage {
        comparison: &comparison,
        track: &reference.track,
        planned: &reference.route.points,
        dead_cells: &dead,
        paths: outputs.iter().map(|o| o.record.metrics.path()).collect(),
    });
    write_comparison(&args.out, &comparison, &html)?;
    for r in &comparison.runs {
        say(format!(
            "{}: {} — {}",
            r.label,
            crate::model::verdict::verdict_name(r.verdict),
            r.cause
        ));
    }
    let differing: Vec<&str> = comparison
        .figures
        .iter()
        .filter(|f| f.differs)
        .map(|f| f.name.as_str())
        .collect();
    say(format!(
        "compare: {} runs: verdicts {}; {}",
        comparison.runs.len(),
        if comparison.verdicts_agree {
            "agree"
        } else {
            "disagree"
        },
        if differing.is_empty() {
            "every figure within its tolerance".to_string()
        } else {
            format!("beyond tolerance: {}", differing.join(", "))
        }
    ));
    if let Some(p) = &comparison.parting {
        say(format!(
            "  {} parts from {} {:.3} s after the first waypoint (its t = {:.3} s): {:.3} m apart",
            p.run, p.reference_run, p.since_start_s, p.t_s, p.distance_m
        ));
    }
    say(format!(
        "  compare: {}",
        args.out.join("compare.html").display()
    ));
    say(format!("  exit {}", comparison.exit_code));
    Ok(comparison.exit_code)
}

/// Every firmware × clock (× repeat on the real clock), in the order given.
fn plan(args: &CompareArgs, loaded: &Scenario) -> Result<Vec<Planned>, String> {
    let command = shell_words(&std::env::args().collect::<Vec<_>>());
    let clocks: Vec<Option<ClockKind>> = if args.clocks.is_empty() {
        vec![None]
    } else {
        args.clocks.iter().copied().map(Some).collect()
    };
    let labels = firmware_labels(&args.firmwares);
    let mut planned = Vec::new();
    for (target, name) in args.firmwares.iter().zip(&labels) {
        for clock in &clocks {
            let mut scenario = loaded
                .clone()
                .firmware(target.clone())
                .command_line(command.clone())
                .realtime_priority(args.realtime_priority.0)
                .progress(false);
            if let Some(clock) = clock {
                scenario = scenario.clock(*clock);
            }
            let effective = scenario.effective_clock();
            if clock.is_some_and(|c| c != effective) {
                return Err(format!(
                    "--firmware {target} runs on the real clock only: drop --clock virtual or \
                     compare it on --clock real"
                ));
            }
            let series = format!("{name}-{effective}");
            if planned.iter().any(|p: &Planned| p.series == series) {
                return Err(format!("--clock {effective} is given twice"));
            }
            let times = match effective {
                ClockKind::Real => args.repeat,
                ClockKind::Virtual => 1,
            };
            for k in 1..=times {
                let label = match times {
                    1 => series.clone(),
                    _ => format!("{series}-{k}"),
                };
                let dir = args.out.join("runs").join(&label);
                planned.push(Planned {
                    scenario: scenario.clone().out_dir(&dir),
                    label,
                    series: series.clone(),
                    firmware: target.to_string(),
                    dir,
                });
            }
        }
    }
    Ok(planned)
}

/// Each firmware's name in run labels: `reference`, `bench`, `idf-<app directory>`,
/// `exec-<program>`, letters, digits, `.`, `_` and `-` only; `-2`, `-3`… after the first of
/// a name.
fn firmware_labels(targets: &[FirmwareTarget]) -> Vec<String> {
    let base = |target: &FirmwareTarget| -> String {
        let last = |s: &str| {
            Path::new(s.trim_end_matches('/'))
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        };
        let raw = match target {
            FirmwareTarget::Reference => "reference".to_string(),
            FirmwareTarget::Bench => "bench".to_string(),
            FirmwareTarget::Idf(dir) => format!("idf-{}", last(&dir.to_string_lossy())),
            FirmwareTarget::Exec(cmd) => {
                format!("exec-{}", last(cmd.split_whitespace().next().unwrap_or("")))
            }
        };
        let clean: String = raw
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        clean.trim_end_matches('-').to_string()
    };
    let mut labels: Vec<String> = Vec::new();
    for target in targets {
        let stem = base(target);
        let mut label = stem.clone();
        let mut n = 1;
        while labels.contains(&label) {
            n += 1;
            label = format!("{stem}-{n}");
        }
        labels.push(label);
    }
    labels
}

/// A progress line on stderr.
fn progress(line: &str) {
    let _ = writeln!(std::io::stderr(), "{}", printable(line));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn firmware_labels_are_short_safe_and_unique() {
        let targets: Vec<FirmwareTarget> = [
            "reference",
            "idf:idf-host/examples/robotat-idf-app/",
            "exec:target/release/robotat-firmware --quiet",
            "reference",
            "exec:sh -c 'exit 1'",
            "bench",
        ]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
        assert_eq!(
            firmware_labels(&targets),
            [
                "reference",
                "idf-robotat-idf-app",
                "exec-robotat-firmware",
                "reference-2",
                "exec-sh",
                "bench"
            ]
        );
    }
}
