//! `hil-runner search` on a `[[robots]]` scenario (issue 23, item 6), through the built binary:
//! the same seed gives the same search, another seed another; a search of
//! `fixtures/demos/search-fleet.toml` (the car follows the bus, a taxi on the other lane)
//! finds the rear-end a loss of the bus's rigid body causes, shrinks the taxi away and writes a
//! `minimal.toml` of two robots that `hil-runner run` fails the same way, byte for byte; with
//! frozen poses instead every plan passes; and shards merge to the single search.

use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{hil_runner, scratch};

const FLEET: &str = "fixtures/demos/search-fleet.toml";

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

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// `hil-runner search FLEET --out OUT ARGS…`, its exit code checked.
fn search(out: &Path, args: &[&str], code: i32) -> Output {
    let mut all = vec!["search", FLEET, "--out", s(out)];
    all.extend(args);
    let o = hil_runner(&all);
    assert_eq!(o.status.code(), Some(code), "{all:?}:\n{}", text(&o));
    o
}

/// search.jsonl without the wall times (the one thing that differs from run to run).
fn log(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("search.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_s");
            v
        })
        .collect()
}

fn names(robots: &serde_json::Value) -> Vec<String> {
    robots
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_fleet_search_is_the_same_for_the_same_seed_and_another_for_another() {
    let tmp = scratch("fleet-search-determinism");
    let args = [
        "--budget",
        "6",
        "--seed",
        "5",
        "--set",
        "mocap.untracked=\"freeze\"",
    ];
    search(&tmp.join("a"), &args, 0);
    search(&tmp.join("b"), &args, 0);
    let mut jobs = args.to_vec();
    jobs.extend(["--jobs", "2"]);
    search(&tmp.join("jobs"), &jobs, 0);
    let a = log(&tmp.join("a"));
    assert_eq!(a.len(), 6);
    assert_eq!(a, log(&tmp.join("b")), "two searches with seed 5");
    assert_eq!(a, log(&tmp.join("jobs")), "--jobs 2");
    // every plan has a tracking loss for each robot, by name, each on its own route
    for line in &a {
        let robots = &line["plan"]["robots"];
        assert_eq!(names(robots), ["taxi", "bus", "car"], "{line}");
        for r in robots.as_array().unwrap() {
            assert_eq!(r["faults"][0]["kind"], "tracking_loss", "{line}");
        }
        assert_eq!(line["plan"]["route"], serde_json::Value::Null);
    }
    let mut other = args.to_vec();
    other[3] = "6";
    search(&tmp.join("c"), &other, 0);
    assert_ne!(a, log(&tmp.join("c")), "seed 6 drew seed 5's plans");
}

#[test]
fn a_fleet_search_shrinks_away_the_robot_that_does_not_matter_and_the_reproducer_fails_alike() {
    let tmp = scratch("fleet-search-found");
    let out = tmp.join("search");
    search(&out, &["--budget", "30", "--seed", "1"], 1);
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["verdict"], "collided", "{summary}");
    assert!(
        summary["cause"]
            .as_str()
            .unwrap()
            .starts_with("bus and car collided"),
        "{summary}"
    );
    // found with three robots; the taxi (on its own lane) shrunk away, its agent freed
    assert_eq!(
        names(&summary["failing_plan"]["robots"]),
        ["taxi", "bus", "car"]
    );
    let minimal = &summary["minimal_plan"];
    assert_eq!(names(&minimal["robots"]), ["bus", "car"], "{minimal}");
    assert_eq!(minimal["removed"], serde_json::json!(["taxi"]));
    // the fault that matters is the bus's tracking loss: the car, not seeing it, runs into it
    assert_eq!(minimal["robots"][0]["faults"][0]["kind"], "tracking_loss");
    assert_eq!(minimal["robots"][1]["faults"], serde_json::json!([]));
    // every accepted step failed the same way, with the same robots
    let lines = log(&out);
    for l in lines.iter().filter(|l| l["phase"] == "minimal") {
        assert_eq!(l["failing"], serde_json::json!(["bus", "car"]), "{l}");
    }
    assert!(lines
        .iter()
        .any(|l| l["phase"] == "shrink" && l["verdict"] == "passed"));

    // minimal.toml: a two-robot scenario; run from elsewhere, it fails the same way
    let reproducer = std::fs::read_to_string(out.join("minimal.toml")).unwrap();
    assert!(
        reproducer.contains("# Robots: 2 of 3 left (bus, car); removed: taxi."),
        "{reproducer}"
    );
    let table: toml::Table = reproducer.parse().unwrap();
    let robots = table["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 2);
    // the bus and the car keep their rigid bodies (2 and 3) without the taxi before them
    assert_eq!(robots[0]["agent"].as_integer(), Some(2));
    assert_eq!(robots[1]["agent"].as_integer(), Some(3));
    let losses = table["faults"]["robotat"]["tracking_loss"]
        .as_array()
        .unwrap();
    assert_eq!(losses.len(), 1);
    assert_eq!(losses[0]["agent"].as_integer(), Some(2));
    let elsewhere = scratch("fleet-search-found-elsewhere");
    let o = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
        .current_dir(&elsewhere)
        .arg("run")
        .arg(out.join("minimal.toml"))
        .args(["-q", "--out", "rerun"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let rerun = json(&elsewhere.join("rerun/summary.json"));
    assert_eq!(rerun["verdict"], "collided");
    assert_eq!(rerun["cause"], summary["cause"]);
    let rerun_robots: Vec<&str> = rerun["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["robot"].as_str().unwrap())
        .collect();
    assert_eq!(rerun_robots, ["bus", "car"]);
    let a = std::fs::read(elsewhere.join("rerun/trace.jsonl")).unwrap();
    let b = std::fs::read(out.join("minimal/trace.jsonl")).unwrap();
    assert!(a == b, "the reproducer's trace equals the minimal run's");
}

#[test]
fn a_fleet_search_that_finds_nothing_exits_0() {
    // frozen poses instead of zeros: the car holds behind the bus's last pose, every plan passes
    let tmp = scratch("fleet-search-passes");
    let out = tmp.join("search");
    let o = search(
        &out,
        &["--budget", "8", "--set", "mocap.untracked=\"freeze\""],
        0,
    );
    assert!(text(&o).contains("nothing found"), "{}", text(&o));
    let summary = json(&out.join("summary.json"));
    assert_eq!(
        (summary["found"].clone(), summary["runs"].clone()),
        (false.into(), 8.into())
    );
    assert!(!out.join("minimal.toml").exists());
}

/// Seed 1's first failing plan is plan 5 (0-based): shard 1/2 runs plans 0, 2, 4 (all pass),
/// shard 2/2 plans 1, 3, 5; merged, the two shards give the single search's failure, minimal
/// plan and reproducer.
#[test]
fn fleet_search_shards_merge_to_the_single_search() {
    let tmp = scratch("fleet-search-shards");
    let one = tmp.join("one");
    search(&one, &["--budget", "6", "--seed", "1"], 1);
    let single = json(&one.join("summary.json"));
    assert_eq!(single["search_runs"], 6, "{single}");
    for i in 1..=2 {
        let shard = format!("{i}/2");
        let o = hil_runner(&[
            "search",
            FLEET,
            "--budget",
            "3",
            "--seed",
            "1",
            "--shard",
            &shard,
            "--out",
            s(&tmp.join(format!("shard{i}"))),
        ]);
        assert_eq!(o.status.code(), Some(i - 1), "{shard}: {}", text(&o));
    }
    let merged = tmp.join("merged");
    let o = hil_runner(&[
        "merge",
        s(&merged),
        s(&tmp.join("shard2")),
        s(&tmp.join("shard1")),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("first failure at plan 5"), "{}", text(&o));
    let m = json(&merged.join("summary.json"));
    for key in [
        "failing_plan",
        "minimal_plan",
        "verdict",
        "cause",
        "shrink_steps",
    ] {
        assert_eq!(m[key], single[key], "{key}");
    }
    assert_eq!(
        std::fs::read_to_string(merged.join("minimal.toml")).unwrap(),
        std::fs::read_to_string(one.join("minimal.toml")).unwrap()
    );
}

#[test]
fn a_fleet_search_names_what_it_cannot_take() {
    let tmp = scratch("fleet-search-refused");
    // a tracking loss of a body no robot carries: the platform's mocap refuses it
    let o = search(
        &tmp.join("a"),
        &[
            "--budget",
            "1",
            "--set",
            "faults.robotat.tracking_loss=[{ agent = 9, start_s = 1.0, end_s = 2.0 }]",
        ],
        2,
    );
    assert!(
        text(&o).contains("tracking_loss names agent 9, which is not defined"),
        "{}",
        text(&o)
    );
    // a one-robot search does not draw a fleet's kinds
    let o = hil_runner(&[
        "search",
        "fixtures/demos/search-route1.toml",
        "--budget",
        "1",
        "--set",
        "search.faults=[\"tracking_loss\"]",
        "--out",
        s(&tmp.join("b")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("\"tracking_loss\" is a fleet's fault kind"),
        "{}",
        text(&o)
    );
}
