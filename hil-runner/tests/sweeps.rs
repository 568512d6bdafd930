//! Seed sweeps and determinism checks (issue 28, item 3): `run --seeds` runs a scenario once
//! per seed, each its own JUnit test suite `<scenario>[seed=S]` and run directory, shardable
//! and merged into the whole; bad `--seeds` are usage errors; `--check-determinism` passes a
//! shipped scenario, fails an app whose start is drawn from /dev/urandom (naming the first
//! differing trace line) and notes a real-clock run as not checkable.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{hil_runner, scratch};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn run(args: &[&str], code: i32) -> Output {
    let o = hil_runner(args);
    assert_eq!(o.status.code(), Some(code), "{args:?}:\n{}", text(&o));
    o
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap()
}

/// Validates `xml` against the shipped JUnit schema with xmllint.
fn assert_valid_junit(xml: &Path) {
    let xsd = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/junit.xsd");
    let o = Command::new("xmllint")
        .args(["--noout", "--schema"])
        .arg(&xsd)
        .arg(xml)
        .output()
        .expect("xmllint is installed (scripts/setup installs libxml2-utils)");
    assert!(o.status.success(), "{}: {}", xml.display(), text(&o));
}

/// The test suites' names in a JUnit file, in order.
fn suites(xml: &str) -> Vec<String> {
    xml.lines()
        .filter_map(|l| l.trim().strip_prefix("<testsuite name=\""))
        .map(|l| l[..l.find('"').unwrap()].to_string())
        .collect()
}

/// A JUnit file without what differs from machine to machine: times and `<system-out>`.
fn testcases(path: &Path) -> Vec<String> {
    read(path)
        .lines()
        .filter(|l| {
            !l.contains("<system-out>") && !l.contains("<testsuites") && !l.starts_with('/')
        })
        .map(|l| match l.find(" time=\"") {
            Some(at) => {
                let end = at + 7 + l[at + 7..].find('"').unwrap() + 1;
                format!("{}{}", &l[..at], &l[end..])
            }
            None => l.to_string(),
        })
        .collect()
}

const ROUTE1: &str = "fixtures/scenarios/route1.toml";

#[test]
fn a_sweep_of_three_seeds_is_three_runs_named_by_seed() {
    let tmp = scratch("sweep-three");
    let (out, junit) = (tmp.join("out"), tmp.join("junit.xml"));
    let o = run(
        &[
            "run",
            ROUTE1,
            "--seeds",
            "4..6",
            "--jobs",
            "2",
            "-q",
            "--out",
            s(&out),
            "--junit",
            s(&junit),
        ],
        0,
    );
    assert!(text(&o).contains("3 scenarios: 3 passed"), "{}", text(&o));
    assert_valid_junit(&junit);
    let xml = read(&junit);
    assert_eq!(
        suites(&xml),
        ["route1[seed=4]", "route1[seed=5]", "route1[seed=6]"]
    );
    assert!(
        xml.contains("classname=\"hil-runner.route1[seed=5]\""),
        "{xml}"
    );
    let mut maxima = Vec::new();
    for seed in 4..=6 {
        let dir = out.join(format!("route1-seed-{seed}"));
        let summary = json(&dir.join("summary.json"));
        assert_eq!(summary["seed"], seed, "the run used its seed");
        assert!(text(&o).contains(&format!("route1[seed={seed}]: reference")));
        maxima.push(summary["cross_track_error_m"]["max"].as_f64().unwrap());
    }
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 3);
    assert!(
        maxima[0] != maxima[1] || maxima[1] != maxima[2],
        "three seeds, three runs: {maxima:?}"
    );
    // a list, in the order given
    let listed = tmp.join("listed.xml");
    run(
        &[
            "run",
            ROUTE1,
            "--seeds",
            "9,5",
            "-q",
            "--out",
            s(&tmp.join("l")),
            "--junit",
            s(&listed),
        ],
        0,
    );
    assert_eq!(suites(&read(&listed)), ["route1[seed=9]", "route1[seed=5]"]);
    // the same seed through --seed: the same run
    let single = tmp.join("single");
    run(
        &["run", ROUTE1, "--seed", "5", "-q", "--out", s(&single)],
        0,
    );
    assert_eq!(
        read(&single.join("trace.jsonl")),
        read(&out.join("route1-seed-5/trace.jsonl"))
    );
}

#[test]
fn shards_of_a_sweep_merge_into_the_whole() {
    let tmp = scratch("sweep-shards");
    let all = tmp.join("all.xml");
    let files = ["fixtures/regressions/corrupted-pose.toml", ROUTE1];
    let base = |extra: &[&str], out: &Path| -> Vec<String> {
        let mut args: Vec<String> = vec!["run".into()];
        args.extend(files.iter().map(|f| f.to_string()));
        args.extend(["--seeds", "1..3", "-q", "--out"].map(String::from));
        args.push(s(out).into());
        args.extend(extra.iter().map(|a| a.to_string()));
        args
    };
    let args = base(&["--junit", s(&all)], &tmp.join("all"));
    let o = hil_runner(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let whole_code = o.status.code();
    assert!(matches!(whole_code, Some(0 | 1)), "{}", text(&o));
    assert_eq!(suites(&read(&all)).len(), 6);
    let mut names = Vec::new();
    for i in 1..=2 {
        let shard = format!("{i}/2");
        let args = base(&["--shard", &shard], &tmp.join(format!("shard{i}")));
        let o = hil_runner(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(matches!(o.status.code(), Some(0 | 1)), "{}", text(&o));
        let record = json(&tmp.join(format!("shard{i}/summary.json")));
        assert_eq!(record["scenarios"], 6, "(scenario, seed) pairs in all");
        for r in record["runs"].as_array().unwrap() {
            let dir = tmp
                .join(format!("shard{i}"))
                .join(r["dir"].as_str().unwrap());
            assert!(dir.join("summary.json").is_file(), "{}", dir.display());
            names.push(r["scenario"].as_str().unwrap().to_string());
        }
    }
    names.sort();
    let mut want = suites(&read(&all));
    want.sort();
    assert_eq!(names, want, "every (scenario, seed) in exactly one shard");
    let merged = tmp.join("merged");
    let o = run(
        &[
            "merge",
            s(&merged),
            s(&tmp.join("shard2")),
            s(&tmp.join("shard1")),
        ],
        0,
    );
    assert!(text(&o).contains("merged 2 shards: 6 runs"), "{}", text(&o));
    assert_valid_junit(&merged.join("junit.xml"));
    assert_eq!(testcases(&merged.join("junit.xml")), testcases(&all));
    let index = json(&merged.join("runs.json"));
    let listed: Vec<&str> = index["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(listed, suites(&read(&all)));
}

#[test]
fn bad_seeds_exit_2_naming_the_flag() {
    let tmp = scratch("sweep-bad");
    for (bad, says) in [
        ("5..1", "A must not be above B"),
        ("1,2,1", "seed 1 is given twice"),
        ("1..100000000", "takes from 1 to 100000"),
        ("x", "is not a seed"),
        ("1..", "is not a seed"),
        ("-3", "is not a seed"),
    ] {
        let o = hil_runner(&["run", ROUTE1, "--out", s(&tmp.join("o")), "--seeds", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", text(&o));
        let all = text(&o);
        assert!(
            all.contains("--seeds") && all.contains(says),
            "{bad}: {all}"
        );
        assert!(!tmp.join("o").exists(), "{bad}: nothing ran");
    }
    let o = hil_runner(&["run", ROUTE1, "--seed", "1", "--seeds", "1..2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn check_determinism_passes_a_shipped_scenario() {
    let tmp = scratch("determinism-pass");
    let (out, junit) = (tmp.join("out"), tmp.join("junit.xml"));
    let o = run(
        &[
            "run",
            ROUTE1,
            "--check-determinism",
            "--out",
            s(&out),
            "--junit",
            s(&junit),
        ],
        0,
    );
    assert!(text(&o).contains("ok   deterministic"), "{}", text(&o));
    // again into the same directory: the rerun's directory is the run's own
    run(
        &["run", ROUTE1, "--check-determinism", "-q", "--out", s(&out)],
        0,
    );
    assert_eq!(
        read(&out.join("trace.jsonl")),
        read(&out.join("rerun/trace.jsonl"))
    );
    let xml = read(&junit);
    assert!(xml.contains("name=\"deterministic\""), "{xml}");
    assert!(xml.contains("failures=\"0\""), "{xml}");
    let summary = json(&out.join("summary.json"));
    let names: Vec<&str> = summary["assertions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"deterministic"), "{names:?}");
    // a fleet: one world, one trace, the check a test case of the world's
    let fleet_junit = tmp.join("fleet.xml");
    run(
        &[
            "run",
            "fixtures/scenarios/fleet-20.toml",
            "--check-determinism",
            "-q",
            "--out",
            s(&tmp.join("fleet")),
            "--junit",
            s(&fleet_junit),
        ],
        0,
    );
    assert!(read(&fleet_junit).contains("name=\"deterministic\""));
}

#[test]
fn check_determinism_fails_an_app_that_reads_dev_urandom() {
    let tmp = scratch("determinism-fail");
    let (out, junit) = (tmp.join("out"), tmp.join("junit.xml"));
    let o = run(
        &[
            "run",
            "fixtures/scenarios/idf-route1.toml",
            "--firmware",
            "idf:idf-host/tests/apps/urandom_start",
            "--check-determinism",
            "--out",
            s(&out),
            "--junit",
            s(&junit),
        ],
        1,
    );
    let all = text(&o);
    assert!(all.contains("FAIL deterministic"), "{all}");
    let at = all.find("differs at line ").expect("the line is named");
    let line: usize = all[at + 16..]
        .split(':')
        .next()
        .unwrap()
        .parse()
        .expect("a line number");
    let first: Vec<String> = read(&out.join("trace.jsonl"))
        .lines()
        .map(String::from)
        .collect();
    let again: Vec<String> = read(&out.join("rerun/trace.jsonl"))
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(
        first[..line - 1],
        again[..line - 1],
        "equal before line {line}"
    );
    assert_ne!(
        first.get(line - 1),
        again.get(line - 1),
        "line {line} differs"
    );
    assert!(
        all.contains("first run: ") && all.contains(" | rerun: "),
        "{all}"
    );
    let xml = read(&junit);
    let case = xml
        .split("<testcase ")
        .find(|c| c.contains("name=\"deterministic\""))
        .expect("a deterministic testcase");
    assert!(
        case.contains("<failure message=\"not deterministic"),
        "{case}"
    );
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["verdict"], "failed");
    // the app drives well: the check is all that fails
    let held: Vec<&serde_json::Value> = summary["assertions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| a["ok"] == false)
        .collect();
    assert_eq!(held.len(), 1, "{held:?}");
    assert_eq!(held[0]["name"], "deterministic");
}

#[test]
fn a_real_clock_run_is_noted_as_not_checkable() {
    let tmp = scratch("determinism-real");
    let (out, junit) = (tmp.join("out"), tmp.join("junit.xml"));
    let o = hil_runner(&[
        "run",
        ROUTE1,
        "--clock",
        "real",
        "--set",
        "duration=1",
        "--check-determinism",
        "-q",
        "--out",
        s(&out),
        "--junit",
        s(&junit),
    ]);
    let all = text(&o);
    assert!(
        all.contains("note: determinism not checkable: route1 runs on the real clock"),
        "{all}"
    );
    assert!(!out.join("rerun").exists(), "not run twice");
    assert!(!read(&junit).contains("name=\"deterministic\""));
}
