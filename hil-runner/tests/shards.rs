//! Shards (issue 28, items 1–2): `run --shard I/N` partitions a directory of scenarios the
//! same way on every rerun, `search --shard I/N` splits the seeded plan sequence, bad `--shard`
//! values are usage errors, and `merge` makes one JUnit file, one runs.json (and for searches
//! one search.jsonl and one summary.json) equal to a single machine's — or names the shard
//! missing.

use std::collections::BTreeSet;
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

fn run(args: &[&str]) -> Output {
    let o = hil_runner(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}:\n{}", text(&o));
    o
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A JUnit file without what differs from machine to machine: times and the paths in
/// `<system-out>`.
fn testcases(path: &Path) -> Vec<String> {
    let xml = std::fs::read_to_string(path).unwrap();
    xml.lines()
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

/// The scenario names a run shard recorded.
fn shard_names(dir: &Path) -> Vec<String> {
    let record = json(&dir.join("summary.json"));
    record["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["scenario"].as_str().unwrap().to_string())
        .collect()
}

const DIR: &str = "fixtures/regressions";

#[test]
fn run_shards_partition_a_directory_and_merge_into_one_run() {
    let tmp = scratch("shards-run");
    let all = tmp.join("all");
    run(&[
        "run",
        DIR,
        "-q",
        "--out",
        s(&all),
        "--junit",
        s(&tmp.join("all.xml")),
    ]);
    let names: BTreeSet<String> = std::fs::read_dir(&all)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    // one run a scenario file, however many regressions the directory holds
    let scenarios = std::fs::read_dir(common::root().join(DIR))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert!(scenarios >= 8, "{scenarios}");
    assert_eq!(names.len(), scenarios, "{names:?}");

    let shard_dir = |i: usize| tmp.join(format!("shard{i}"));
    let mut seen: Vec<String> = Vec::new();
    for i in 1..=3 {
        let shard = format!("{i}/3");
        run(&[
            "run",
            DIR,
            "-q",
            "--jobs",
            "2",
            "--shard",
            &shard,
            "--out",
            s(&shard_dir(i)),
        ]);
        let mine = shard_names(&shard_dir(i));
        assert!(!mine.is_empty(), "shard {shard} ran nothing");
        let record = json(&shard_dir(i).join("summary.json"));
        assert_eq!(record["shard"], shard.as_str());
        assert_eq!(record["scenarios"], scenarios);
        for name in &mine {
            assert!(
                shard_dir(i).join(name).join("summary.json").is_file(),
                "{name}"
            );
        }
        let xml = std::fs::read_to_string(shard_dir(i).join("junit.xml")).unwrap();
        assert!(
            xml.contains(&format!("name=\"hil-runner shard {shard}\"")),
            "{xml}"
        );
        seen.extend(mine);
    }
    // every scenario in exactly one shard
    let mut sorted = seen.clone();
    sorted.sort();
    assert_eq!(sorted, names.iter().cloned().collect::<Vec<_>>());
    // the same shard on a rerun
    let again = tmp.join("again2");
    run(&["run", DIR, "-q", "--shard", "2/3", "--out", s(&again)]);
    assert_eq!(shard_names(&again), shard_names(&shard_dir(2)));

    // merged: the single run's test cases, in its order, and every run in runs.json
    let merged = tmp.join("merged");
    let o = run(&[
        "merge",
        s(&merged),
        s(&shard_dir(3)),
        s(&shard_dir(1)),
        s(&shard_dir(2)),
    ]);
    assert!(
        text(&o).contains(&format!("merged 3 shards: {scenarios} runs")),
        "{}",
        text(&o)
    );
    assert_valid_junit(&merged.join("junit.xml"));
    let single = testcases(&tmp.join("all.xml"));
    assert!(single.iter().filter(|l| l.contains("<testcase")).count() >= 14);
    assert_eq!(testcases(&merged.join("junit.xml")), single);
    let head = |p: &Path| {
        let xml = std::fs::read_to_string(p).unwrap();
        let line = xml
            .lines()
            .find(|l| l.contains("<testsuites"))
            .unwrap()
            .to_string();
        line[..line.find(" time=").unwrap()].to_string()
    };
    assert_eq!(head(&merged.join("junit.xml")), head(&tmp.join("all.xml")));
    let index = json(&merged.join("runs.json"));
    let runs = index["runs"].as_array().unwrap();
    assert_eq!(runs.len(), scenarios);
    assert_eq!(index["shards"], serde_json::json!(["1/3", "2/3", "3/3"]));
    for r in runs {
        let name = r["scenario"].as_str().unwrap();
        let own = json(&all.join(name).join("summary.json"));
        assert_eq!(r["verdict"], own["verdict"], "{name}");
        assert_eq!(r["firmware"], "reference");
        assert_eq!(r["completed"], own["completed"]);
        assert_eq!(
            r["cross_track_max_m"], own["cross_track_error_m"]["max"],
            "{name}: the same run on the virtual clock"
        );
        assert!(r["cross_track_mean_m"].is_number());
        assert!(Path::new(r["dir"].as_str().unwrap())
            .join("summary.json")
            .is_file());
    }

    // a missing shard, a duplicate, another split, an unfinished one: exit 1, named
    let refused = |dirs: &[&Path], says: &str| {
        let out = tmp.join("refused");
        let mut args = vec!["merge", s(&out)];
        args.extend(dirs.iter().map(|d| s(d)));
        let o = hil_runner(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(says), "{args:?}: {}", text(&o));
        assert!(!out.join("junit.xml").exists());
    };
    refused(&[&shard_dir(1), &shard_dir(3)], "shard 2/3 missing");
    refused(
        &[&shard_dir(1), &shard_dir(2), &again, &shard_dir(3)],
        "are both shard 2/3",
    );
    let lone = tmp.join("of9");
    run(&["run", DIR, "-q", "--shard", "1/9", "--out", s(&lone)]);
    refused(&[&shard_dir(1), &lone], "is shard 1/9");
    let unfinished = tmp.join("unfinished");
    std::fs::create_dir_all(&unfinished).unwrap();
    refused(
        &[&shard_dir(1), &unfinished, &shard_dir(3)],
        &format!("{}: no summary.json", unfinished.display()),
    );
    let plain = all.join("corrupted-pose");
    refused(&[&plain], "records no shard");
}

#[test]
fn an_empty_shard_exits_0_with_an_empty_junit_file() {
    let tmp = scratch("shards-empty");
    let junit = tmp.join("empty.xml");
    let o = run(&[
        "run",
        "fixtures/regressions/corrupted-pose.toml",
        "--shard",
        "2/2",
        "--out",
        s(&tmp.join("out")),
        "--junit",
        s(&junit),
    ]);
    assert!(
        text(&o).contains("shard 2/2: no scenarios (of 1 in all)"),
        "{}",
        text(&o)
    );
    assert_valid_junit(&junit);
    assert!(std::fs::read_to_string(&junit)
        .unwrap()
        .contains("tests=\"0\""));
    assert_eq!(
        json(&tmp.join("out/summary.json"))["runs"],
        serde_json::json!([])
    );
}

#[test]
fn bad_shard_values_exit_2_with_the_rule() {
    let tmp = scratch("shards-bad");
    let out = tmp.join("out");
    for bad in [
        "0/3",
        "4/3",
        "1/1001",
        "1001/1001",
        "-1/3",
        "1.5/3",
        "3",
        "a/b",
        "1/0",
    ] {
        for command in [
            vec!["run", DIR, "--out", s(&out), "--shard", bad],
            vec![
                "search",
                "fixtures/demos/search-route3.toml",
                "--out",
                s(&out),
                "--shard",
                bad,
            ],
        ] {
            let o = hil_runner(&command);
            assert_eq!(o.status.code(), Some(2), "{command:?}: {}", text(&o));
            assert!(
                text(&o).contains("must be I/N with whole numbers 1 ≤ I ≤ N ≤ 1000"),
                "{command:?}: {}",
                text(&o)
            );
        }
    }
    assert!(!out.exists(), "nothing ran");
    // a run shard's results go to --out, for merge
    let o = hil_runner(&["run", DIR, "--shard", "1/2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--out"), "{}", text(&o));
}

/// Search shards with the seed and a share of the budget each, merged, give the single
/// search's first failure, shrunk to the same minimal plan. Route 3 with the published
/// firmware and seed 13: plan 16 (0-based, shard 2's) is the first to fail (shards 1 and 3
/// find later ones). One search of 300 plans runs plans 0..=16; 3 shards of 100
/// cover plans 0..300 between them (shard I: I-1, I-1+3, …, I-1+297), so every plan the
/// single search ran is run by one shard.
#[test]
fn search_shards_merge_to_the_single_search() {
    let tmp = scratch("shards-search");
    let scenario = "fixtures/demos/search-route3-published.toml";
    let one = tmp.join("one");
    let o = hil_runner(&[
        "search",
        scenario,
        "--budget",
        "300",
        "--seed",
        "13",
        "--out",
        s(&one),
    ]);
    assert_eq!(o.status.code(), Some(1), "a failure found: {}", text(&o));
    let shard_dir = |i: usize| tmp.join(format!("shard{i}"));
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let o = hil_runner(&[
            "search",
            scenario,
            "--budget",
            "100",
            "--seed",
            "13",
            "--jobs",
            "2",
            "--shard",
            &shard,
            "--out",
            s(&shard_dir(i)),
        ]);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{shard}: {}",
            text(&o)
        );
        let summary = json(&shard_dir(i).join("summary.json"));
        assert_eq!(summary["shard"], shard.as_str());
        // its plans: I-1, I-1+3, … in search.jsonl
        let lines = std::fs::read_to_string(shard_dir(i).join("search.jsonl")).unwrap();
        let indices: Vec<u64> = lines
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|l| l["phase"] == "search")
            .map(|l| l["index"].as_u64().unwrap())
            .collect();
        let expected: Vec<u64> = (0..indices.len() as u64)
            .map(|k| i as u64 - 1 + 3 * k)
            .collect();
        assert_eq!(indices, expected, "shard {shard}");
    }
    let merged = tmp.join("merged");
    let o = run(&[
        "merge",
        s(&merged),
        s(&shard_dir(2)),
        s(&shard_dir(1)),
        s(&shard_dir(3)),
    ]);
    assert!(
        text(&o).contains("first failure at plan 16"),
        "{}",
        text(&o)
    );

    let single = json(&one.join("summary.json"));
    let m = json(&merged.join("summary.json"));
    for key in [
        "found",
        "failing_plan",
        "minimal_plan",
        "verdict",
        "cause",
        "shrink_steps",
        "seed",
        "scenario",
        "firmware",
    ] {
        assert_eq!(m[key], single[key], "{key}");
    }
    assert_eq!(m["failing_index"], 16);
    assert_eq!(m["shards"], serde_json::json!(["1/3", "2/3", "3/3"]));
    assert_eq!(
        std::fs::read_to_string(merged.join("minimal.toml")).unwrap(),
        std::fs::read_to_string(shard_dir(2).join("minimal.toml")).unwrap()
    );

    // search.jsonl: the search lines by plan index; up to the failure, the single search's
    let lines = |p: &Path| -> Vec<serde_json::Value> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let all = lines(&merged.join("search.jsonl"));
    let searched: Vec<&serde_json::Value> = all.iter().filter(|l| l["phase"] == "search").collect();
    let indices: Vec<u64> = searched
        .iter()
        .map(|l| l["index"].as_u64().unwrap())
        .collect();
    assert!(
        indices.windows(2).all(|w| w[0] < w[1]),
        "ordered by plan index"
    );
    assert_eq!(searched.len() as u64, m["search_runs"].as_u64().unwrap());
    let single_lines: Vec<serde_json::Value> = lines(&one.join("search.jsonl"))
        .into_iter()
        .filter(|l| l["phase"] == "search")
        .collect();
    assert_eq!(single_lines.len(), 17);
    for (k, (a, b)) in single_lines.iter().zip(&searched).enumerate() {
        assert_eq!(b["index"], k as u64);
        for key in ["plan", "verdict", "cause"] {
            assert_eq!(a[key], b[key], "plan {k}: {key}");
        }
    }
    assert!(all
        .iter()
        .any(|l| l["phase"] == "minimal" && l["shard"] == "2/3"));
    let index = json(&merged.join("runs.json"));
    assert_eq!(index["runs"][0]["dir"], s(&shard_dir(2).join("failing")));
    assert_eq!(index["runs"][0]["verdict"], single["verdict"]);

    // a shard missing
    let o = hil_runner(&[
        "merge",
        s(&tmp.join("m2")),
        s(&shard_dir(1)),
        s(&shard_dir(3)),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("shard 2/3 missing"), "{}", text(&o));
    // a shard of a search with another seed
    let other = tmp.join("seed2");
    let o = hil_runner(&[
        "search",
        scenario,
        "--budget",
        "5",
        "--seed",
        "2",
        "--shard",
        "2/3",
        "--out",
        s(&other),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = hil_runner(&[
        "merge",
        s(&tmp.join("m3")),
        s(&shard_dir(1)),
        s(&other),
        s(&shard_dir(3)),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("with seed 2"), "{}", text(&o));
    assert!(!tmp.join("m3/summary.json").exists());
}

/// `merge OUT_DIR …` refuses an OUT_DIR holding other files (exit 2, the directory named),
/// and writes nothing into it.
#[test]
fn merge_refuses_an_out_dir_holding_other_files() {
    let tmp = scratch("shards-merge-occupied");
    let shard = tmp.join("shard1");
    run(&[
        "run",
        "fixtures/regressions/corrupted-pose.toml",
        "-q",
        "--shard",
        "1/1",
        "--out",
        s(&shard),
    ]);
    let out = tmp.join("occupied");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = hil_runner(&["merge", s(&out), s(&shard)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("occupied"),
        "names the directory: {}",
        text(&o)
    );
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("notes.txt")]);
}

/// `search --keep-searching` runs its whole budget and counts every failure (one still
/// shrunk); without it the search stops at the first; with `--shard` it is refused.
#[test]
fn keep_searching_runs_the_whole_budget() {
    let tmp = scratch("shards-keep-searching");
    let scenario = "fixtures/demos/search-route3-published.toml";
    let search = |extra: &[&str], out: &str| {
        let dir = tmp.join(out);
        let mut args = vec!["search", scenario, "--seed", "13", "--budget", "40"];
        args.extend(extra);
        args.extend(["--out", s(&dir)]);
        let o = hil_runner(&args);
        (o, dir)
    };
    let (o, first) = search(&[], "first");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let stopped = json(&first.join("summary.json"));
    assert_eq!(
        stopped["search_runs"], 17,
        "plans 0..=16, the first failure"
    );
    let (o, all) = search(&["--keep-searching"], "all");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let kept = json(&all.join("summary.json"));
    assert_eq!(kept["search_runs"], 40, "the whole budget");
    let failures: u64 = kept["failures"]
        .as_object()
        .unwrap()
        .values()
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert!(failures >= 2, "{kept}");
    assert_eq!(kept["found"], true, "{kept}");
    assert!(all.join("minimal.toml").is_file(), "a failure still shrunk");
    let (o, _) = search(&["--keep-searching", "--shard", "1/2"], "refused");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}
