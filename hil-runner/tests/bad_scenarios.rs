//! Bad scenario files as a new user writes them: every one is refused
//! before the run with exit code 2 and the offending key's
//! `file:line:column` (or its `--set`), within 3 s, and never a panic.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use hil_runner::scenario::limits;
use hil_runner::{Scenario, ScenarioError};

mod common;
use common::{root, scratch};

/// A bad scenario: its text, overrides, and where the error must point
/// (`Some((line, column))`, or `None` for a `--set` override).
struct Case {
    text: &'static str,
    sets: &'static [&'static str],
    at: Option<(usize, usize)>,
}

const fn case(text: &'static str, line: usize, column: usize) -> Case {
    Case {
        text,
        sets: &[],
        at: Some((line, column)),
    }
}

const fn set(text: &'static str, sets: &'static [&'static str]) -> Case {
    Case {
        text,
        sets,
        at: None,
    }
}

/// The bad files tried (the README's reliability figures count them).
fn cases() -> Vec<Case> {
    vec![
        // The issue's table.
        set("route = \"route1\"\n", &["duration=1e300"]),
        case("route = \"route1\"\nspeed = 1e-300\n", 2, 1),
        case("route = \"points.csv\"\n", 1, 1),
        case("", 1, 1),
        case("# just a comment\nseed = 4\n", 1, 1),
        case("route = \"route1\"\nspeed = 1e300\n", 2, 1),
        case("route = \"same.csv\"\n", 1, 1),
        case(
            "route = \"route1\"\n[robot]\nstart = { x = nan, y = 0.0 }\n",
            3,
            11,
        ),
        case(
            "route = \"route1\"\n[mocap]\nframe_rate_hz = 1000.0\n",
            3,
            1,
        ),
        // Syntax and types.
        case("route = \"route1\"\nspeed = \n", 2, 9),
        case("route = \"route1\"\n[robot\n", 2, 7),
        case("route = \"route1\"\nspeed = \"fast\"\n", 2, 1),
        case("route = \"route1\"\nseed = -1\n", 2, 1),
        case("route = 1\n", 1, 1),
        case("route = \"route9\"\n", 1, 1),
        case("route = \"missing.csv\"\n", 1, 1),
        case("route = \"route1\"\ntrack = \"missing.json\"\n", 2, 1),
        case("route = \"route1\"\ncontrol = \"wireless\"\n", 2, 1),
        case("route = \"route1\"\nclock = \"sundial\"\n", 2, 1),
        case("route = \"route1\"\nsped = 0.7\n", 2, 1),
        // Ranges, key by key.
        case("route = \"route1\"\nduration = 0.0\n", 2, 1),
        case("route = \"route1\"\nduration = -5.0\n", 2, 1),
        case("route = \"route1\"\nduration = inf\n", 2, 1),
        case("route = \"route1\"\nspeed = nan\n", 2, 1),
        case("route = \"route1\"\nspeed = 0.0\n", 2, 1),
        case(
            "route = \"route1\"\n[robot]\nstart = { x = 1e30, y = 0.0 }\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[robot]\nstart = { x = 0.0, y = 0.0, theta = 1e9 }\n",
            3,
            29,
        ),
        case("route = \"route1\"\n[robot]\nwheel_radius_m = 0.0\n", 3, 1),
        case("route = \"route1\"\n[robot]\nclamp_rpm = 1e12\n", 3, 1),
        case(
            "route = \"route1\"\n[robot]\nreport = \"periodic:0\"\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[robot]\nedition = \"titanium\"\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[robot]\nwheel_scale_error = [nan, 0.0]\n",
            3,
            1,
        ),
        case("route = \"route1\"\n[robot]\nwhel_radius_m = 0.016\n", 3, 1),
        case("route = \"route1\"\n[mocap]\nframing = \"xml\"\n", 3, 1),
        case(
            "route = \"route1\"\n[mocap]\nuntracked = \"vanish\"\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[mocap]\nnoise = { yaw_sigma_deg = -2.0 }\n",
            3,
            11,
        ),
        case("route = \"route1\"\n[mocap]\nframe_rat_hz = 100.0\n", 3, 1),
        case("route = \"route1\"\n[[mocap.agents]]\nid = 0\n", 3, 1),
        case(
            "route = \"route1\"\n[[mocap.agents]]\nid = 5\n[[mocap.agents]]\nid = 5\n",
            5,
            1,
        ),
        case(
            "route = \"route1\"\n[[mocap.agents]]\nid = 5\nmarkers = [[0.0, 0.0]]\n",
            4,
            1,
        ),
        case(
            "route = \"route1\"\n[firmware]\ncommand_period_ms = 0\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[firmware]\nfirst_goal = { x = 100.0, y = 0.0 }\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[firmware]\ncontroller = \"fuzzy\"\n",
            3,
            1,
        ),
        case("route = \"route1\"\n[firmware.pid]\nkp_o = inf\n", 3, 1),
        case(
            "route = \"route1\"\n[faults.robotat]\ndrop_probability = 2.0\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[faults.robotat]\nlatency_ms = -1.0\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[faults.robotat]\nstalls = [{ start_s = 5.0, end_s = 1.0 }]\n",
            3,
            11,
        ),
        case(
            "route = \"route1\"\n[faults.serial]\nsplit_probability = 1.5\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[faults.serial]\ndelay_ms = 1e300\n",
            3,
            1,
        ),
        case("route = \"route1\"\n[remote]\nloop_ms = 0\n", 3, 1),
        case("route = \"route1\"\n[remote]\nclamp_rpm = -800.0\n", 3, 1),
        case("route = \"route1\"\n[bench]\nwait_s = 0.0\n", 3, 1),
        case(
            "route = \"route1\"\n[assertions]\nmax_cross_track_m = -0.1\n",
            3,
            1,
        ),
        case(
            "route = \"route1\"\n[assertions]\ncompletion_radius_m = 0.0\n",
            3,
            1,
        ),
        // Overrides.
        set("route = \"route1\"\n", &["speed=1e-300"]),
        set("route = \"route1\"\n", &["speed=fast"]),
        set("route = \"route1\"\n", &["mocap.frame_rate_hz=nan"]),
        set(
            "route = \"route1\"\n",
            &["robot.start={ x = 1e30, y = 0.0 }"],
        ),
        set("route = \"route1\"\n", &["route=route7"]),
        set("route = \"route1\"\n", &["route.sub=1"]),
        set("route = \"route1\"\n", &["speed"]),
    ]
}

/// Writes `case` into `dir` with the route CSVs it may name.
fn write(dir: &Path, i: usize, case: &Case) -> PathBuf {
    std::fs::write(dir.join("points.csv"), "x,y\n0.0,0.0\n1e30,0.0\n").unwrap();
    let same: String = std::iter::once("x,y\n".to_string())
        .chain((0..20).map(|_| "0.5,0.5\n".to_string()))
        .collect();
    std::fs::write(dir.join("same.csv"), same).unwrap();
    let path = dir.join(format!("bad{i}.toml"));
    std::fs::write(&path, case.text).unwrap();
    path
}

#[test]
fn every_bad_scenario_names_its_key() {
    let dir = scratch("bad-scenarios");
    let mut placed = 0;
    let cases = cases();
    for (i, case) in cases.iter().enumerate() {
        let path = write(&dir, i, case);
        let sets: Vec<String> = case.sets.iter().map(|s| s.to_string()).collect();
        let err = match Scenario::load_with(&path, &sets).and_then(|s| {
            // Route and track problems show when the setup is resolved.
            hil_runner::Setup::resolve(&s)
                .map(|_| ())
                .map_err(|e| match e {
                    hil_runner::RunError::Scenario(e) => e,
                    other => panic!("{}: not a scenario error: {other}", case.text),
                })
        }) {
            Ok(()) => panic!("case {i} {:?} {:?} was accepted", case.text, case.sets),
            Err(e) => e,
        };
        match (&err, case.at) {
            (ScenarioError::Syntax { line, column, .. }, Some(at)) => {
                assert_eq!((*line, *column), at, "case {i} {:?}: {err}", case.text);
                placed += 1;
            }
            (ScenarioError::Override { assignment, .. }, None) => {
                assert_eq!(assignment, case.sets[0], "case {i}: {err}");
                placed += 1;
            }
            _ => panic!(
                "case {i} {:?} {:?}: unplaced error {err}",
                case.text, case.sets
            ),
        }
    }
    assert_eq!(placed, cases.len());
    println!(
        "{placed} of {} bad scenarios placed (file:line:col or --set)",
        cases.len()
    );
}

/// The issue's table through the command line: exit 2 within 3 s, the
/// place in the message, no panic, nothing run.
#[test]
fn the_issues_cases_exit_2_with_a_place() {
    let _turn = realtime_turn::take();
    let dir = scratch("bad-scenarios-cli");
    let cases = cases();
    for (i, case) in cases.iter().take(9).enumerate() {
        let path = write(&dir, i, case);
        let out = dir.join(format!("out{i}"));
        let mut args = vec![
            "run".to_string(),
            path.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        for s in case.sets {
            args.push("--set".into());
            args.push(s.to_string());
        }
        let started = Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(root())
            .args(&args)
            .output()
            .expect("running hil-runner");
        let took = started.elapsed();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i} {:?}: {err}", case.text);
        assert!(!err.contains("panicked"), "case {i}: {err}");
        assert!(took < Duration::from_secs(3), "case {i} took {took:?}");
        let want = match case.at {
            Some((line, column)) => format!("bad{i}.toml:{line}:{column}: "),
            None => format!("--set {}: ", case.sets[0]),
        };
        assert!(err.contains(&want), "case {i}: want {want} in {err}");
        assert!(!out.exists(), "case {i}: a refused scenario runs nothing");
    }
}

/// The step tried beyond each bound of a documented range (`limits::RANGES`), per key: a
/// range without a step fails the test below.
const RANGE_STEPS: &[(&str, f64)] = &[
    ("duration", 0.01),
    ("speed", 0.0001),
    ("mocap.frame_rate_hz", 0.1),
    ("firmware.stale_pose_stop_m", 0.01),
    ("bench.wait_s", 0.01),
    ("network.beacon_interval_ms", 0.1),
    ("bench.console_baud", 1.0),
];

/// The README's ranges table's rows of one key with a numeric range, as the table reads:
/// `(key, "[0.01, 2.0]", "m/s")` from `| \`speed\` | [0.01, 2.0] m/s (…) |`.
fn readme_ranges() -> Vec<(String, String, String)> {
    let readme = std::fs::read_to_string(root().join("hil-runner/README.md")).unwrap();
    let table = readme
        .split("| keys | range |")
        .nth(1)
        .expect("the README's ranges table");
    let mut rows = Vec::new();
    for line in table.lines().skip(2).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let (keys, range) = (cells[1], cells[2]);
        let Some(key) = keys
            .strip_prefix('`')
            .and_then(|k| k.strip_suffix('`'))
            .filter(|k| !k.contains('`') && !k.contains('*'))
        else {
            continue;
        };
        if !range.starts_with(['[', '(']) {
            continue;
        }
        let close_at = range.find([']', ')']).unwrap() + 1;
        let unit = range[close_at..]
            .split(['(', ';'])
            .next()
            .unwrap()
            .trim()
            .to_string();
        rows.push((key.to_string(), range[..close_at].to_string(), unit));
    }
    rows
}

/// The README's ranges table states exactly the ranges the checks use (`limits::RANGES`):
/// every row of one key is a range of the table, with the same bounds and unit, and every
/// range of the table is a row.
#[test]
fn the_readme_ranges_table_is_the_checks_table() {
    let readme = readme_ranges();
    let number = |s: &str| s.trim().parse::<f64>().unwrap_or_else(|_| panic!("{s}"));
    for (key, stated, unit) in &readme {
        let range = limits::RANGES
            .iter()
            .find(|r| r.key == key)
            .unwrap_or_else(|| panic!("README row `{key}` {stated} is not in limits::RANGES"));
        let (lo, hi) = stated[1..stated.len() - 1].split_once(',').unwrap();
        assert_eq!(
            (
                stated.starts_with('['),
                number(lo),
                number(hi),
                stated.ends_with(']'),
                unit.as_str()
            ),
            (range.lo_in, range.lo, range.hi, true, range.unit.trim()),
            "README row `{key}` {stated} {unit} against {range:?}"
        );
    }
    for range in limits::RANGES {
        assert!(
            readme.iter().any(|(key, ..)| key == range.key),
            "{range:?} has no row in the README's ranges table"
        );
    }
}

/// Every documented range (`limits::RANGES`, the README's table) at both sides of both
/// bounds: the value at (or just inside) a bound is accepted, the one just outside is
/// refused with a message naming the key and the range.
#[test]
fn every_readme_range_holds_at_both_sides_of_each_bound() {
    let dir = scratch("ranges");
    let path = dir.join("ranges.toml");
    std::fs::write(&path, "route = \"route1\"\n").unwrap();
    assert_eq!(limits::RANGES.len(), RANGE_STEPS.len());
    for range in limits::RANGES {
        let key = range.key;
        let step = RANGE_STEPS
            .iter()
            .find(|(k, _)| *k == key)
            .unwrap_or_else(|| panic!("range `{key}` has no step in RANGE_STEPS"))
            .1;
        let (lo_inside, lo_outside) = if range.lo_in {
            (range.lo, range.lo - step)
        } else {
            (range.lo + step, range.lo)
        };
        let (hi_inside, hi_outside) = (range.hi, range.hi + step);
        for v in [lo_inside, hi_inside] {
            let set = format!("{key}={v}");
            if let Err(e) = Scenario::load_with(&path, std::slice::from_ref(&set)) {
                panic!("{set} is inside {range:?} but refused: {e}");
            }
        }
        for v in [lo_outside, hi_outside] {
            let set = format!("{key}={v}");
            match Scenario::load_with(&path, std::slice::from_ref(&set)) {
                Ok(_) => panic!("{set} is outside {range:?} but accepted"),
                Err(ScenarioError::Override {
                    assignment,
                    message,
                }) => {
                    assert_eq!(assignment, set);
                    assert!(message.contains(key), "{set}: {message}");
                    // the range written out here, not by `stated()`: the check is independent
                    let open = if range.lo_in { '[' } else { '(' };
                    let stated =
                        format!("must be in {open}{}, {}]{}", range.lo, range.hi, range.unit);
                    assert!(
                        message.contains(&stated),
                        "{set}: {message:?} does not state the range {stated:?}"
                    );
                }
                Err(other) => panic!("{set}: not placed at its --set: {other}"),
            }
        }
    }
}
