//! Same scenario and seed on the virtual clock ⇒ byte-identical trace.jsonl
//! and the same summary.json apart from wall_s; another seed ⇒ another run.

use std::path::Path;

use hil_runner::Summary;
use rig_tests::{out_dir, scenario};

fn run_into(dir: &Path, overrides: &[&str]) -> (Vec<u8>, Summary) {
    scenario("route1", overrides).out_dir(dir).run().unwrap();
    let trace = std::fs::read(dir.join("trace.jsonl")).unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut summary: Summary = serde_json::from_str(&text).unwrap();
    summary.wall_s = 0.0;
    (trace, summary)
}

#[test]
fn same_seed_same_run() {
    let (trace_a, summary_a) = run_into(&out_dir("determinism-a"), &[]);
    let (trace_b, summary_b) = run_into(&out_dir("determinism-b"), &[]);
    assert!(!trace_a.is_empty());
    assert!(trace_a == trace_b, "trace.jsonl differs between two runs");
    assert_eq!(summary_a, summary_b);
}

#[test]
fn another_seed_another_run() {
    let (trace_a, _) = run_into(&out_dir("determinism-seed-a"), &[]);
    let (trace_c, _) = run_into(&out_dir("determinism-seed-c"), &["seed=99"]);
    assert!(trace_a != trace_c, "the seed reaches the noise models");
}

#[test]
fn every_output_is_written() {
    let dir = out_dir("outputs");
    let summary = scenario("route1", &[]).out_dir(&dir).run().unwrap();
    for file in [
        "trace.jsonl",
        "summary.json",
        "route.svg",
        "errors.svg",
        "report.html",
    ] {
        let len = std::fs::metadata(dir.join(file))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 0, "{file} written");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "firmware",
        "clock",
        "seed",
        "duration_s",
        "wall_s",
        "waypoints_sent",
        "completed",
        "cross_track_error_m",
        "lane_departures",
        "mocap",
        "serial",
        "assertions",
    ] {
        assert!(json.get(key).is_some(), "summary.json has {key}");
    }
    // serde_json's default float parser reads a written f64 back within one ulp
    let written = json["cross_track_error_m"]["p95"].as_f64().unwrap();
    let p95 = summary.cross_track_error_m.p95;
    assert!(
        (written - p95).abs() <= 4.0 * f64::EPSILON * p95.abs(),
        "{written} against {p95}"
    );
    assert_eq!(json["clock"], "virtual");
    let first = std::fs::read_to_string(dir.join("trace.jsonl")).unwrap();
    let step: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    assert!(step["pose"].is_array() && step["t"] == 0.0);
}

#[test]
fn remote_control_is_deterministic_too() {
    let run = |dir: &str| {
        let dir = out_dir(dir);
        scenario("remote-route2", &[]).out_dir(&dir).run().unwrap();
        std::fs::read(dir.join("trace.jsonl")).unwrap()
    };
    assert!(run("determinism-remote-a") == run("determinism-remote-b"));
}
