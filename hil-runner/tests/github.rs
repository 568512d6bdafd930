//! Runs in GitHub Actions (issue 28, item 4): with `GITHUB_STEP_SUMMARY` set, `run` appends a
//! Markdown table of its runs to that file; with `GITHUB_ACTIONS=true`, a failed assertion is
//! an `::error file=…,line=…::` at the scenario line that set its limit (line 1 when the file
//! did not) and a crashed firmware an `::error` at its firmware.log. Without them, neither.

use std::path::Path;
use std::process::Output;

mod common;
use common::{root, scratch};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `hil-runner ARGS` with the GitHub variables set (or, `github` false, removed).
fn in_actions(args: &[&str], summary: Option<&Path>, github: bool) -> Output {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    command.current_dir(root()).args(args);
    command
        .env_remove("GITHUB_ACTIONS")
        .env_remove("GITHUB_STEP_SUMMARY");
    if github {
        command.env("GITHUB_ACTIONS", "true");
    }
    if let Some(path) = summary {
        command.env("GITHUB_STEP_SUMMARY", path);
    }
    command.output().expect("running hil-runner")
}

#[test]
fn a_failed_assertion_points_at_its_scenario_line_and_the_summary_gets_a_table() {
    let tmp = scratch("github-assertions");
    let route1 = std::fs::read_to_string(root().join("fixtures/scenarios/route1.toml")).unwrap();
    let strict = route1.replace("max_cross_track_m = 0.10", "max_cross_track_m = 0.001");
    let line = strict
        .lines()
        .position(|l| l.starts_with("max_cross_track_m = 0.001"))
        .expect("route1 sets max_cross_track_m")
        + 1;
    let scenario = tmp.join("strict.toml");
    std::fs::write(&scenario, &strict).unwrap();
    let summary = tmp.join("step-summary.md");
    std::fs::write(&summary, "earlier step\n").unwrap();
    let out = tmp.join("out");
    let o = in_actions(
        &[
            "run",
            s(&scenario),
            "fixtures/scenarios/route2.toml",
            "-q",
            "--out",
            s(&out),
            // a limit the file does not set: line 1
            "--set",
            "assertions.min_mean_cross_track_m=0.5",
        ],
        Some(&summary),
        true,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let want = format!(
        "::error file={},line={line},title=max_cross_track_m::strict: max_cross_track_m is ",
        scenario.display()
    );
    assert!(
        stdout.lines().any(|l| l.starts_with(&want)),
        "{want}\n{stdout}"
    );
    let defaulted = "::error file=fixtures/scenarios/route2.toml,line=1,title=min_mean_cross_track_m::route2: min_mean_cross_track_m is ";
    assert!(stdout.lines().any(|l| l.starts_with(defaulted)), "{stdout}");

    let md = std::fs::read_to_string(&summary).unwrap();
    let lines: Vec<&str> = md.lines().collect();
    assert_eq!(lines[0], "earlier step", "appended, not overwritten");
    assert!(lines.contains(&"### hil-runner run"), "{md}");
    assert!(lines.contains(&"| scenario | firmware | verdict | cross-track max (m) | cross-track mean (m) | path |"), "{md}");
    let rows: Vec<&&str> = lines
        .iter()
        .filter(|l| l.starts_with("| strict |") || l.starts_with("| route2 |"))
        .collect();
    assert_eq!(rows.len(), 2, "{md}");
    let strict_row = rows[0];
    let max = serde_json::from_str::<serde_json::Value>(
        &std::fs::read_to_string(out.join("strict/summary.json")).unwrap(),
    )
    .unwrap()["cross_track_error_m"]["max"]
        .as_f64()
        .unwrap();
    assert!(
        strict_row.starts_with(&format!("| strict | reference | failed | {max:.3} | ")),
        "{strict_row}"
    );
    assert!(strict_row.ends_with(&format!("| `{}` |", out.join("strict").display())));
}

#[test]
fn a_crashed_firmware_points_at_its_log() {
    let tmp = scratch("github-crash");
    let out = tmp.join("out");
    let o = in_actions(
        &[
            "run",
            "fixtures/scenarios/idf-route1.toml",
            "--firmware",
            "idf:idf-host/tests/apps/crash",
            "-q",
            "--out",
            s(&out),
        ],
        None,
        true,
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let want = format!(
        "::error file={},title=firmware failed::idf-route1: firmware killed by signal 6 (SIGABRT",
        out.join("firmware.log").display()
    );
    assert!(
        stdout.lines().any(|l| l.starts_with(&want)),
        "{want}\n{stdout}"
    );
    assert!(out.join("firmware.log").is_file());
}

#[test]
fn outside_actions_nothing_is_added() {
    let tmp = scratch("github-none");
    let o = in_actions(
        &[
            "run",
            "fixtures/scenarios/route1.toml",
            "-q",
            "--out",
            s(&tmp.join("out")),
            "--set",
            "assertions.max_cross_track_m=0.001",
        ],
        None,
        false,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(!text(&o).contains("::error"), "{}", text(&o));
}
