//! `--junit FILE`: runs as JUnit XML for CI servers' test views (Jenkins,
//! GitLab). One `<testsuite>` per scenario run, and in it one `<testcase>`
//! per assertion plus `firmware_alive`:
//!
//! - `time` on every test case: `firmware_alive` carries the run's wall time,
//!   the assertions (checked at the end) 0;
//! - `<failure message="value V against limit L">` for an assertion that
//!   failed, `<error>` on `firmware_alive` when the firmware crashed or hung
//!   (the cause and its last output lines);
//! - a scenario that could not run gets one test case `run`: `<skipped>` when
//!   the target is not available here (a bench serial device that is not
//!   plugged in), `<error>` for a scenario or config error;
//! - `<system-out>` in every test case: the summary line and the paths of
//!   the run's artefacts.
//!
//! The shape is checked against `hil-runner/tests/data/junit.xsd` in the tests.

use std::fmt::Write as _;
use std::path::Path;

use track::escape_xml;

use crate::model::summary::Summary;
use crate::out::report::{summary_line, verdict_line};

/// One scenario as JUnit reports it.
#[derive(Debug)]
pub enum JunitRun<'a> {
    /// The run finished (assertions checked, firmware maybe crashed).
    Ran {
        summary: &'a Summary,
        /// Where trace.jsonl, summary.json, route.svg and errors.svg went.
        out_dir: Option<&'a Path>,
        /// The test suite's name when not the scenario's (a sweep's `route1[seed=17]`).
        name: Option<String>,
    },
    /// The target is not available here: reported as skipped.
    Skipped { scenario: String, reason: String },
    /// The scenario could not run (config or setup error).
    Error { scenario: String, message: String },
}

/// The JUnit XML of one finished run.
pub fn junit_xml(summary: &Summary) -> String {
    junit_xml_runs(&[JunitRun::Ran {
        summary,
        out_dir: None,
        name: None,
    }])
}

/// The JUnit XML of several runs, one test suite each.
pub fn junit_xml_runs(runs: &[JunitRun<'_>]) -> String {
    let mut suites = String::new();
    let (mut tests, mut failures, mut errors, mut skipped, mut time) = (0, 0, 0, 0, 0.0);
    for run in runs {
        let suite = Suite::of(run);
        tests += suite.cases.len();
        failures += suite.count(Kind::Failure);
        errors += suite.count(Kind::Error);
        skipped += suite.count(Kind::Skipped);
        time += suite.time;
        suite.write(&mut suites);
    }
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"hil-runner\" tests=\"{tests}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{skipped}\" time=\"{time:.3}\">\n{suites}</testsuites>\n"
    )
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Failure,
    Error,
    Skipped,
}

struct Case {
    name: String,
    time: f64,
    outcome: Option<(Kind, String, String)>, // kind, message, text
}

/// One robot of a run with several, as a testcase `robot NAME`: an error when its firmware
/// crashed or hung, a failure when its verdict is not `passed` (its failed assertions and
/// cause in the text).
fn robot_case(robot: &Summary) -> Case {
    use crate::model::verdict::Verdict;
    let name = format!("robot {}", robot.robot.as_deref().unwrap_or("?"));
    let failed: Vec<String> = robot
        .assertions
        .iter()
        .filter(|a| !a.ok)
        .map(|a| format!("{}: value {}, limit {}", a.name, a.value, a.limit))
        .collect();
    let outcome = match robot.verdict {
        Verdict::Passed => None,
        v => {
            let kind = match v {
                Verdict::Crashed | Verdict::Hung => Kind::Error,
                _ => Kind::Failure,
            };
            let message = format!(
                "{}: {}",
                crate::model::verdict::verdict_name(v),
                robot.cause
            );
            let mut text = message.clone();
            for line in failed.iter().chain(robot.firmware_failure.iter()) {
                text.push('\n');
                text.push_str(line);
            }
            Some((kind, message, text))
        }
    };
    Case {
        name,
        time: robot.wall_s,
        outcome,
    }
}

struct Suite {
    name: String,
    time: f64,
    cases: Vec<Case>,
    out: String,
}

impl Suite {
    fn of(run: &JunitRun<'_>) -> Suite {
        match run {
            JunitRun::Ran {
                summary,
                out_dir,
                name,
            } => {
                let mut out = summary_line(summary);
                let _ = write!(out, "\n{}", verdict_line(summary).trim_start());
                if let Some(dir) = out_dir {
                    for file in [
                        "trace.jsonl",
                        "summary.json",
                        "route.svg",
                        "errors.svg",
                        "report.html",
                        "firmware.log",
                    ] {
                        let _ = write!(out, "\n{}", dir.join(file).display());
                    }
                }
                let alive = Case {
                    name: "firmware_alive".into(),
                    time: summary.wall_s,
                    outcome: summary.firmware_failure.as_ref().map(|f| {
                        let first = f.lines().next().unwrap_or("firmware failed").to_string();
                        (Kind::Error, first, f.clone())
                    }),
                };
                let assertions = summary.assertions.iter().map(|a| Case {
                    name: a.name.clone(),
                    time: 0.0,
                    outcome: (!a.ok).then(|| {
                        let message = match &a.detail {
                            Some(detail) => detail.clone(),
                            None => format!("value {} against limit {}", a.value, a.limit),
                        };
                        let text = format!("{}: value {}, limit {}", a.name, a.value, a.limit);
                        (Kind::Failure, message, text)
                    }),
                });
                let cases = if summary.robots.is_empty() {
                    std::iter::once(alive).chain(assertions).collect()
                } else {
                    // several robots: a testcase per robot, then the world's assertions (and
                    // `run --check-determinism`'s, of the whole world's trace)
                    let world = assertions
                        .filter(|c| c.name == "max_collisions" || c.name == "deterministic");
                    summary.robots.iter().map(robot_case).chain(world).collect()
                };
                Suite {
                    name: name.clone().unwrap_or_else(|| summary.scenario.clone()),
                    time: summary.wall_s,
                    cases,
                    out,
                }
            }
            JunitRun::Skipped { scenario, reason } => {
                Suite::single(scenario, Kind::Skipped, reason)
            }
            JunitRun::Error { scenario, message } => Suite::single(scenario, Kind::Error, message),
        }
    }

    fn single(scenario: &str, kind: Kind, message: &str) -> Suite {
        Suite {
            name: scenario.to_string(),
            time: 0.0,
            cases: vec![Case {
                name: "run".into(),
                time: 0.0,
                outcome: Some((kind, message.to_string(), message.to_string())),
            }],
            out: format!("{scenario}: {message}"),
        }
    }

    fn count(&self, kind: Kind) -> usize {
        self.cases
            .iter()
            .filter(|c| c.outcome.as_ref().is_some_and(|(k, _, _)| *k == kind))
            .count()
    }

    fn write(&self, xml: &mut String) {
        let name = escape_xml(&self.name);
        let _ = writeln!(
            xml,
            "  <testsuite name=\"{name}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{:.3}\">",
            self.cases.len(),
            self.count(Kind::Failure),
            self.count(Kind::Error),
            self.count(Kind::Skipped),
            self.time
        );
        for case in &self.cases {
            let _ = writeln!(
                xml,
                "    <testcase classname=\"hil-runner.{name}\" name=\"{}\" time=\"{:.3}\">",
                escape_xml(&case.name),
                case.time
            );
            if let Some((kind, message, text)) = &case.outcome {
                let tag = match kind {
                    Kind::Failure => "failure",
                    Kind::Error => "error",
                    Kind::Skipped => "skipped",
                };
                let _ = writeln!(
                    xml,
                    "      <{tag} message=\"{}\" type=\"{}\">{}</{tag}>",
                    escape_xml(message),
                    match kind {
                        Kind::Failure => "assertion",
                        Kind::Error if case.name == "firmware_alive" => "firmware_failure",
                        Kind::Error => "run_error",
                        Kind::Skipped => "target_unavailable",
                    },
                    escape_xml(text)
                );
            }
            let _ = writeln!(
                xml,
                "      <system-out>{}</system-out>",
                escape_xml(&self.out)
            );
            xml.push_str("    </testcase>\n");
        }
        xml.push_str("  </testsuite>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::summary::AssertionResult;

    fn summary() -> Summary {
        let mut s: Summary =
            serde_json::from_str(include_str!("../../tests/data/summary.json")).unwrap();
        s.assertions = vec![
            AssertionResult {
                name: "max_cross_track_m".into(),
                ok: false,
                value: 0.2,
                limit: 0.1,
                detail: None,
            },
            AssertionResult {
                name: "completed".into(),
                ok: true,
                value: 1.0,
                limit: 1.0,
                detail: None,
            },
        ];
        s
    }

    #[test]
    fn failed_assertions_become_failures() {
        let xml = junit_xml(&summary());
        assert!(
            xml.contains("tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"0\""),
            "{xml}"
        );
        assert!(xml.contains(
            "<failure message=\"value 0.2 against limit 0.1\" type=\"assertion\">max_cross_track_m: value 0.2, limit 0.1</failure>"
        ));
    }

    #[test]
    fn a_crash_is_an_error_and_output_is_escaped() {
        let mut s = summary();
        s.firmware_failure = Some("firmware crashed: SIGSEGV\n<last> \u{1b}[0m".into());
        let xml = junit_xml(&s);
        assert!(xml.contains(
            "<error message=\"firmware crashed: SIGSEGV\" type=\"firmware_failure\">firmware crashed: SIGSEGV\n&lt;last&gt; \\u{1b}[0m</error>"
        ), "{xml}");
        assert!(xml.contains("errors=\"1\""));
    }

    #[test]
    fn unavailable_targets_are_skipped() {
        let xml = junit_xml_runs(&[JunitRun::Skipped {
            scenario: "route1".into(),
            reason: "serial device /dev/ttyUSB0: not found".into(),
        }]);
        assert!(xml.contains("<skipped message=\"serial device /dev/ttyUSB0: not found\" type=\"target_unavailable\">"), "{xml}");
        assert!(xml.contains("skipped=\"1\""));
    }
}
