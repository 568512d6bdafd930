//! `hil-runner compare` as a user runs it: the reference firmware against the example ESP-IDF
//! app on the virtual clock (their verdicts disagree on route 1: exit 1; compare.json's
//! structure; compare.html in headless Chromium), the reference firmware against itself (all
//! agree: exit 0), the reference firmware on both clocks with `--repeat 2` (the real clock's
//! spread), two firmwares that crash (exit 3), and usage errors (exit 2).

use std::path::Path;
use std::time::Duration;

use serde_json::Value;

mod common;
use common::browser::{browser_available, Browser};
use common::{hil_runner, scratch};

const APP: &str = "idf:idf-host/examples/robotat-idf-app";

/// Runs `compare` with `args` into `out`; its exit code, stdout and stderr, and compare.json.
fn compare(args: &[&str], out: &Path) -> (Option<i32>, String, Value) {
    let mut all = vec!["compare"];
    all.extend_from_slice(args);
    let out_text = out.display().to_string();
    all.extend(["--out", out_text.as_str()]);
    let o = hil_runner(&all);
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let json = std::fs::read_to_string(out.join("compare.json"))
        .unwrap_or_else(|e| panic!("no compare.json ({e}): {text}"));
    (o.status.code(), text, serde_json::from_str(&json).unwrap())
}

fn labels(c: &Value) -> Vec<&str> {
    c["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label"].as_str().unwrap())
        .collect()
}

fn figure<'a>(c: &'a Value, name: &str) -> &'a Value {
    c["figures"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == name)
        .unwrap_or_else(|| panic!("no figure {name}"))
}

#[test]
fn the_reference_firmware_against_the_example_app_disagrees_and_says_where_they_part() {
    let out = scratch("compare-reference-app");
    let (code, text, c) = compare(
        &[
            "fixtures/scenarios/route1.toml",
            "--firmware",
            "reference",
            "--firmware",
            APP,
        ],
        &out,
    );
    // route 1's limits (max 0.10 m) are the reference firmware's: the app's 0.18 m fails them
    assert_eq!(code, Some(1), "{text}");
    assert_eq!(c["exit_code"], 1);
    assert_eq!(
        labels(&c),
        ["reference-virtual", "idf-robotat-idf-app-virtual"]
    );
    assert_eq!(c["reference"], "reference-virtual");
    assert_eq!(
        (c["scenario"].as_str(), c["seed"].as_u64()),
        (Some("route1"), Some(1))
    );
    let runs = c["runs"].as_array().unwrap();
    for run in runs {
        let dir = out.join("runs").join(run["label"].as_str().unwrap());
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(run["verdict"], summary["verdict"], "{}", run["label"]);
        assert_eq!(run["cause"], summary["cause"]);
        assert_eq!(run["clock"], "virtual");
        for file in ["trace.jsonl", "route.svg", "report.html"] {
            assert!(dir.join(file).is_file(), "{}/{file}", dir.display());
        }
    }
    assert_eq!(runs[0]["verdict"], "passed");
    assert_eq!(runs[1]["verdict"], "failed");
    assert_eq!(c["verdicts_agree"], false);
    let max = figure(&c, "cross_track_max_m");
    let values = max["values"].as_array().unwrap();
    assert_eq!(values.len(), 2, "a value per run");
    assert!(values[1].as_f64().unwrap() > values[0].as_f64().unwrap() + 0.05);
    assert_eq!(max["differs"], true);
    assert_eq!(max["series"][1]["differs"], true);
    assert_eq!(c["figures_agree"], false);
    let parting = &c["parting"];
    assert_eq!(parting["run"], "idf-robotat-idf-app-virtual");
    assert_eq!(parting["reference_run"], "reference-virtual");
    assert!(parting["distance_m"].as_f64().unwrap() > c["parting_threshold_m"].as_f64().unwrap());
    assert_eq!(runs[1]["parted_at_s"], parting["t_s"]);
    for side in ["records", "reference_records"] {
        let records = parting[side].as_array().unwrap();
        assert!(
            records.iter().any(|r| r.get("wheel").is_some()),
            "{side}: the wheel commands around the parting"
        );
        assert!(
            records
                .iter()
                .any(|r| r.get("mocap").is_some() || r.get("odometry").is_some()),
            "{side}: what the firmware saw"
        );
    }
    assert!(
        text.contains("compare: 2 runs: verdicts disagree"),
        "{text}"
    );
    assert!(
        text.contains("compare: run 2/2: idf-robotat-idf-app-virtual"),
        "{text}"
    );

    let html = std::fs::read_to_string(out.join("compare.html")).unwrap();
    for outside in ["src=\"http", "href=\"http", "<link", "<script src", "url("] {
        assert!(!html.contains(outside), "self-contained: found `{outside}`");
    }
    if !browser_available() {
        return;
    }
    let browser = Browser::start("compare");
    // the console check sees a script error: a planted one first
    browser.open("data:text/html,<script>throw new Error('planted')</script>");
    let planted = browser.console_errors();
    assert!(planted.iter().any(|e| e.contains("planted")), "{planted:?}");
    let page = std::fs::canonicalize(out.join("compare.html")).unwrap();
    browser.open(&format!("file://{}", page.display()));
    let columns = browser.wait_for(
        "the figures table",
        "return document.querySelectorAll('#figures tr:first-child th.run').length;",
        Duration::from_secs(10),
    );
    assert_eq!(columns, 2, "a column per run");
    let colours = browser.js(
        "return [...document.querySelectorAll('#figures tr:first-child th.run')]\
         .map(th => document.querySelectorAll(`#map svg path[stroke=\"${th.dataset.colour}\"]`).length);",
    );
    assert_eq!(
        colours,
        serde_json::json!([1, 1]),
        "one path per run on the map"
    );
    let marked = browser.js(
        "return document.querySelector('#figures tr[data-figure=cross_track_max_m] td.differs') !== null;",
    );
    assert_eq!(marked, true, "the differing cell is marked");
    let parting = browser.js("return document.querySelectorAll('#parting-run li').length;");
    assert!(
        parting.as_u64().unwrap() > 0,
        "the records around the parting"
    );
    let errors = browser.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
    browser.screenshot("compare.png");
}

#[test]
fn the_same_firmware_twice_agrees_and_never_parts() {
    let out = scratch("compare-same");
    let (code, text, c) = compare(
        &[
            "fixtures/scenarios/route1.toml",
            "--firmware",
            "reference",
            "--firmware",
            "reference",
            "--seed",
            "3",
            "--set",
            "speed=0.5",
        ],
        &out,
    );
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(labels(&c), ["reference-virtual", "reference-2-virtual"]);
    assert_eq!(c["seed"], 3);
    assert_eq!(
        (c["verdicts_agree"].as_bool(), c["figures_agree"].as_bool()),
        (Some(true), Some(true))
    );
    assert_eq!(c["parting"], Value::Null);
    for f in c["figures"].as_array().unwrap() {
        assert_eq!(
            f["values"][0], f["values"][1],
            "deterministic: {}",
            f["name"]
        );
    }
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("runs/reference-2-virtual/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        summary["overrides"],
        serde_json::json!(["speed=0.5", "seed=3"])
    );
    // a second compare into the same directory is allowed (its own files)
    let (again, text, _) = compare(
        &[
            "fixtures/scenarios/route1.toml",
            "--firmware",
            "reference",
            "--firmware",
            "reference",
        ],
        &out,
    );
    assert_eq!(again, Some(0), "{text}");
}

#[test]
fn the_real_clocks_repeats_are_runs_of_their_own_and_their_spread_is_reported() {
    let _turn = realtime_turn::take();
    let out = scratch("compare-clocks");
    let (code, text, c) = compare(
        &[
            "fixtures/scenarios/route1.toml",
            "--firmware",
            "reference",
            "--clock",
            "virtual",
            "--clock",
            "real",
            "--repeat",
            "2",
        ],
        &out,
    );
    assert!(
        text.contains("note: the virtual clock is deterministic"),
        "{text}"
    );
    assert_eq!(
        labels(&c),
        ["reference-virtual", "reference-real-1", "reference-real-2"]
    );
    let agree = c["verdicts_agree"] == true && c["figures_agree"] == true;
    assert_eq!(code, Some(if agree { 0 } else { 1 }), "{text}");
    assert_eq!(c["exit_code"].as_i64().map(|v| v as i32), code);
    let max = figure(&c, "cross_track_max_m");
    let series = max["series"].as_array().unwrap();
    assert_eq!(series.len(), 2, "the virtual series and the real one");
    assert_eq!(series[1]["series"], "reference-real");
    let values: Vec<f64> = max["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let (lo, hi) = (values[1].min(values[2]), values[1].max(values[2]));
    assert_eq!(series[1]["min"].as_f64(), Some(lo));
    assert_eq!(series[1]["max"].as_f64(), Some(hi));
    assert_eq!(c["runs"][2]["clock"], "real");
}

#[test]
fn every_firmware_crashed_is_exit_3_with_compare_json_written() {
    let _turn = realtime_turn::take();
    let out = scratch("compare-crashed");
    let (code, text, c) = compare(
        &[
            "fixtures/scenarios/route1.toml",
            "--firmware",
            "exec:sh -c 'exit 1'",
            "--firmware",
            "exec:true",
        ],
        &out,
    );
    assert_eq!(code, Some(3), "{text}");
    assert_eq!(c["exit_code"], 3);
    assert_eq!(labels(&c), ["exec-sh-real", "exec-true-real"]);
    for run in c["runs"].as_array().unwrap() {
        assert_eq!(run["verdict"], "crashed", "{run}");
        assert!(
            run["firmware_failure"].as_str().unwrap().contains("exited"),
            "{run}"
        );
    }
    assert_eq!(c["parting"], Value::Null, "fed no waypoint: no parting");
    assert!(out.join("compare.html").is_file());
}

#[test]
fn usage_errors_exit_2_with_a_message() {
    let dir = scratch("compare-usage");
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let out = dir.join("out").display().to_string();
    let scenario = "fixtures/scenarios/route1.toml";
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--firmware",
                "reference",
            ],
            "--out",
        ),
        (vec![scenario, "--out", &out], "--firmware"),
        (
            vec![scenario, "--firmware", "reference", "--out", &out],
            "nothing to compare",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--repeat",
                "3",
                "--out",
                &out,
            ],
            "nothing to compare",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--clock",
                "real",
                "--repeat",
                "0",
                "--out",
                &out,
            ],
            "from 1 to 100",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--clock",
                "sundial",
                "--out",
                &out,
            ],
            "unknown clock",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--clock",
                "virtual",
                "--clock",
                "virtual",
                "--out",
                &out,
            ],
            "given twice",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--firmware",
                "exec:true",
                "--clock",
                "virtual",
                "--out",
                &out,
            ],
            "real clock only",
        ),
        (
            vec![
                "fixtures/scenarios/no-such.toml",
                "--firmware",
                "reference",
                "--firmware",
                "reference",
                "--out",
                &out,
            ],
            "no-such.toml",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--firmware",
                "reference",
                "--set",
                "speed=fast",
                "--out",
                &out,
            ],
            "speed",
        ),
        (
            vec![
                scenario,
                "--firmware",
                "reference",
                "--firmware",
                "reference",
                "--out",
                foreign.to_str().unwrap(),
            ],
            "which no run wrote",
        ),
    ];
    for (args, says) in cases {
        let mut all = vec!["compare"];
        all.extend(args.iter().copied());
        let o = hil_runner(&all);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: `{says}` not in {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!Path::new(&out).join("compare.json").exists());
}
