//! Several robots on one platform, end to end on the virtual clock: one clock for every
//! firmware (same seed, same bytes), bodies that never interpenetrate and a contact that
//! ends the run as `collided` with both names, one robot's crash kept apart from the others,
//! and every robot in the summary, the trace, its own firmware.log and JUnit.

use std::path::{Path, PathBuf};

use hil_runner::verdict::Verdict;
use hil_runner::{FirmwareTarget, Scenario};
use rig_tests::{out_dir, root};

/// Writes a route CSV of the straight line from `(x0, y)` to `(x1, y)`, points 0.1 m apart.
fn straight(dir: &Path, name: &str, x0: f64, x1: f64, y: f64) -> String {
    let n = ((x1 - x0).abs() / 0.1).round() as usize;
    let mut csv = String::from("x,y\n");
    for i in 0..=n {
        let x = x0 + (x1 - x0) * i as f64 / n as f64;
        csv.push_str(&format!("{x:.4},{y:.4}\n"));
    }
    let file = format!("{name}.csv");
    std::fs::write(dir.join(&file), csv).unwrap();
    file
}

/// A scenario of reference robots, each `(name, route file, speed, firmware line)`.
fn fleet(dir: &Path, robots: &[(&str, String, f64, &str)], extra: &str) -> PathBuf {
    let mut text = String::from(
        "seed = 3\nduration = 15.0\n[robot]\nreport = \"reply\"\n[firmware]\n\
         marker_offset_rad = 3.2\ncontroller = \"lookahead\"\n[mocap]\nframing = \"object\"\n",
    );
    text.push_str(extra);
    for (name, route, speed, firmware) in robots {
        text.push_str(&format!(
            "[[robots]]\nname = \"{name}\"\nroute = \"{route}\"\nspeed = {speed}\n{firmware}\n"
        ));
    }
    let path = dir.join("fleet.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Two robots driven at each other along y = 0.4 (Avenida Reforma, eastbound lane).
fn head_on(dir: &Path) -> PathBuf {
    let east = straight(dir, "east", -0.6, 0.6, 0.4);
    let west = straight(dir, "west", 0.6, -0.6, 0.4);
    fleet(dir, &[("ana", east, 0.4, ""), ("beto", west, 0.4, "")], "")
}

fn trace_text(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("trace.jsonl")).unwrap()
}

#[test]
fn same_seed_same_world_another_seed_another() {
    let dir = out_dir("fleet-determinism");
    let path = head_on(&dir);
    let run = |seed: &str, out: &str| {
        let out = dir.join(out);
        Scenario::load_with(&path, &[format!("seed={seed}")])
            .unwrap()
            .out_dir(&out)
            .run()
            .unwrap();
        trace_text(&out)
    };
    let (a, b, c) = (run("3", "a"), run("3", "b"), run("4", "c"));
    assert!(a == b, "two runs with seed 3 differ");
    assert!(a != c, "seed 4 gave seed 3's trace");
    // every robot's steps are in the one trace, named
    for name in ["ana", "beto"] {
        assert!(
            a.contains(&format!("\"robot\":\"{name}\"")),
            "no {name} in the trace"
        );
    }
}

#[test]
fn robots_driven_head_on_stop_at_touching_distance_and_the_run_is_collided() {
    let dir = out_dir("fleet-head-on");
    let path = head_on(&dir);
    let out = dir.join("run");
    let summary = Scenario::load(&path).unwrap().out_dir(&out).run().unwrap();
    assert_eq!(summary.verdict, Verdict::Collided, "{}", summary.to_json());
    assert!(
        summary.cause.contains("ana") && summary.cause.contains("beto"),
        "{}",
        summary.cause
    );
    let world = summary.world.as_ref().unwrap();
    assert!(world.collisions >= 1);
    let contact = &world.contacts[0];
    assert!(
        contact.x.abs() < 0.1 && (contact.y - 0.4).abs() < 0.05,
        "{contact:?}"
    );
    // the bodies never overlap: at every instant both robots were stepped, centres ≥ 97 mm
    let mut at: std::collections::BTreeMap<String, [Option<(f64, f64)>; 2]> = Default::default();
    for line in trace_text(&out).lines() {
        let step: serde_json::Value = serde_json::from_str(line).unwrap();
        let i = usize::from(step["robot"] == "beto");
        let pose = &step["pose"];
        at.entry(step["t"].to_string()).or_default()[i] =
            Some((pose[0].as_f64().unwrap(), pose[1].as_f64().unwrap()));
    }
    let mut closest = f64::INFINITY;
    for pair in at.values() {
        if let [Some(a), Some(b)] = pair {
            closest = closest.min((a.0 - b.0).hypot(a.1 - b.1));
        }
    }
    assert!(
        closest >= 0.097 - 1e-6,
        "bodies overlapped: centres {closest} m apart"
    );
    assert!(closest < 0.0975, "they never touched: closest {closest} m");
    // the contact is an event of both robots
    let text = trace_text(&out);
    assert!(
        text.contains("world: contact with beto"),
        "no contact event for ana"
    );
    assert!(
        text.contains("world: contact with ana"),
        "no contact event for beto"
    );
    assert_eq!(hil_runner::exit_code(&summary), 1);
}

#[test]
fn every_robot_is_in_the_summary_its_log_and_junit() {
    let dir = out_dir("fleet-outputs");
    let a = straight(&dir, "a", -1.4, 0.3, 0.4);
    let b = straight(&dir, "b", -1.4, 0.3, 1.18);
    let path = fleet(
        &dir,
        &[("ana", a, 0.5, ""), ("beto", b, 0.5, "agent = 9")],
        "[assertions]\ncompleted = true\n",
    );
    let out = dir.join("run");
    let summary = Scenario::load(&path).unwrap().out_dir(&out).run().unwrap();
    assert_eq!(summary.verdict, Verdict::Passed, "{}", summary.to_json());
    let names: Vec<_> = summary.robots.iter().map(|r| r.robot.clone()).collect();
    assert_eq!(names, [Some("ana".into()), Some("beto".into())]);
    let agents: Vec<_> = summary.robots.iter().map(|r| r.agent).collect();
    assert_eq!(agents, [Some(1), Some(9)]);
    assert_eq!(summary.robots[1].address.as_deref(), Some("192.168.50.109"));
    assert!(summary
        .robots
        .iter()
        .all(|r| r.completed && r.waypoints_sent == 18));
    let world = summary.world.as_ref().unwrap();
    let gap = world.min_separation.as_ref().unwrap().gap_m;
    // the lanes are 0.78 m apart: the bodies' gap is that less a diameter
    assert!((gap - (0.78 - 0.097)).abs() < 0.05, "{gap}");
    assert_eq!((world.collisions, world.near_misses), (0, 0));
    for name in ["ana", "beto"] {
        let log = out.join("robots").join(name).join("firmware.log");
        assert!(log.is_file(), "no {}", log.display());
    }
    assert!(
        !out.join("firmware.log").exists(),
        "a fleet has no top-level firmware.log"
    );
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(on_disk["robots"].as_array().map(Vec::len), Some(2));
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    for needle in ["data-robot=\"ana\"", "data-robot=\"beto\"", "id=\"world\""] {
        assert!(report.contains(needle), "report.html has no {needle}");
    }
    let junit = hil_runner::junit::junit_xml(&summary);
    for case in ["robot ana", "robot beto", "max_collisions"] {
        assert!(junit.contains(&format!("name=\"{case}\"")), "{junit}");
    }
}

#[test]
fn one_robot_crashing_ends_its_run_and_keeps_the_others() {
    let dir = out_dir("fleet-crash");
    let a = straight(&dir, "a", -1.4, 0.3, 0.4);
    let b = straight(&dir, "b", -1.4, 0.3, 1.18);
    let app = root().join("idf-host/tests/apps/exits");
    let firmware = format!("firmware = \"idf:{}\"", app.display());
    let path = fleet(
        &dir,
        &[("ana", a, 0.5, ""), ("quitter", b, 0.5, &firmware)],
        "[assertions]\ncompleted = true\n",
    );
    let summary = Scenario::load(&path)
        .unwrap()
        .out_dir(dir.join("run"))
        .run()
        .unwrap();
    assert_eq!(summary.verdict, Verdict::Crashed, "{}", summary.to_json());
    assert_eq!(summary.robot.as_deref(), Some("quitter"));
    assert!(summary.cause.starts_with("quitter: "), "{}", summary.cause);
    let ana = &summary.robots[0];
    assert_eq!(ana.verdict, Verdict::Passed, "{}", ana.cause);
    assert!(ana.completed && ana.duration_s > 3.0, "{}", ana.duration_s);
    let quitter = &summary.robots[1];
    assert_eq!(quitter.verdict, Verdict::Crashed);
    assert!(quitter.duration_s < 1.0, "{}", quitter.duration_s);
    assert_eq!(hil_runner::exit_code(&summary), 3);
}

#[test]
fn a_parked_robot_stands_where_it_started_and_is_an_obstacle() {
    let dir = out_dir("fleet-parked");
    let a = straight(&dir, "a", -0.6, 0.6, 0.4);
    let path = fleet(
        &dir,
        &[
            ("ana", a.clone(), 0.4, ""),
            (
                "cone",
                a,
                0.4,
                "firmware = \"parked\"\nstart = { x = 0.0, y = 0.4 }",
            ),
        ],
        "",
    );
    let summary = Scenario::load(&path)
        .unwrap()
        .firmware(FirmwareTarget::Reference)
        .run()
        .unwrap();
    assert_eq!(summary.verdict, Verdict::Collided, "{}", summary.to_json());
    let cone = &summary.robots[1];
    assert_eq!(cone.firmware, "parked");
    let contact = &summary.world.as_ref().unwrap().contacts[0];
    // ana meets the cone's body half a diameter before its centre
    assert!((contact.x + 0.0485).abs() < 0.01, "{contact:?}");
}

/// Loads a shipped scenario or demo by its path under `fixtures/`.
fn shipped(path: &str) -> Scenario {
    Scenario::load(root().join("fixtures").join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_shipped_fleet_scenarios_pass() {
    for name in [
        "obelisco-crossing",
        "reforma-convoy",
        "fleet-20",
        "idf-fleet",
    ] {
        let summary = shipped(&format!("scenarios/{name}.toml")).run().unwrap();
        assert_eq!(
            summary.verdict,
            Verdict::Passed,
            "{name}: {}",
            summary.cause
        );
        let world = summary.world.as_ref().unwrap();
        assert_eq!(world.collisions, 0, "{name}");
        assert!(summary.robots.iter().all(|r| r.completed), "{name}");
        if name == "fleet-20" {
            assert_eq!(summary.robots.len(), 20);
            assert_eq!(world.near_misses, 0, "{name}: {world:?}");
        }
    }
}

#[test]
fn car_following_is_what_keeps_the_shipped_fleets_apart() {
    // the convoy and the crossing without it collide; with it the followers held or yielded
    for name in ["reforma-convoy", "obelisco-crossing"] {
        let path = root().join(format!("fixtures/scenarios/{name}.toml"));
        let off = Scenario::load_with(&path, &["firmware.keep_distance_m=0".into()])
            .unwrap()
            .run()
            .unwrap();
        assert_eq!(
            off.verdict,
            Verdict::Collided,
            "{name} without car-following"
        );
        let dir = out_dir(&format!("fleet-{name}"));
        shipped(&format!("scenarios/{name}.toml"))
            .out_dir(&dir)
            .run()
            .unwrap();
        let trace = trace_text(&dir);
        let held = if name == "reforma-convoy" {
            "firmware: holding for agent 1"
        } else {
            "firmware: yielding to agent 1 at the roundabout"
        };
        assert!(trace.contains(held), "{name}: no `{held}` event");
    }
    let gap = {
        let s = shipped("scenarios/reforma-convoy.toml").run().unwrap();
        s.world.unwrap().min_separation.unwrap().gap_m
    };
    // keep_distance_m = 0.25: the followers hold at a gap of 0.55 × 0.25 m at the latest,
    // and a command period's travel or so closer at the most
    assert!(
        (0.08..0.25).contains(&gap),
        "the convoy's closest gap {gap} m"
    );
}

#[test]
fn the_rear_end_demo_is_collided_and_names_both_robots() {
    let summary = shipped("demos/reforma-rear-end.toml").run().unwrap();
    assert_eq!(summary.verdict, Verdict::Collided, "{}", summary.to_json());
    assert!(
        summary.cause.starts_with("bus and taxi collided"),
        "{}",
        summary.cause
    );
    assert_eq!(hil_runner::exit_code(&summary), 1);
}

#[test]
fn the_readme_fleet_example_is_a_scenario() {
    let readme = std::fs::read_to_string(root().join("hil-runner/README.md")).unwrap();
    let section = readme
        .split("## Many robots on one platform")
        .nth(1)
        .expect("the README's fleet section");
    let example = section
        .split("```toml\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("a TOML example in it");
    let dir = out_dir("fleet-readme");
    let path = dir.join("example.toml");
    std::fs::write(&path, format!("route = \"route1\"\n{example}")).unwrap();
    let s = Scenario::load(&path).unwrap_or_else(|e| panic!("the README's example: {e}"));
    assert_eq!(s.file.robots.len(), 2);
    let taxi = s.file.for_robot(1);
    assert_eq!(taxi.firmware.agent, 7);
    assert_eq!(taxi.faults.serial.byte_drop_probability, 0.01);
}

#[test]
fn each_copy_of_an_app_is_built_with_its_own_rigid_body() {
    let dir = out_dir("fleet-idf");
    let summary = shipped("scenarios/idf-fleet.toml")
        .out_dir(&dir)
        .run()
        .unwrap();
    assert_eq!(summary.verdict, Verdict::Passed, "{}", summary.cause);
    // app-a asked the Robotat for body 2, app-b for body 3 (the field app asks for 125)
    for (name, id) in [("app-a", 2), ("app-b", 3)] {
        let asked: std::collections::BTreeSet<u64> = trace_text(&dir)
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|s| s["robot"] == name)
            .flat_map(|s| s["mocap"].as_array().cloned().unwrap_or_default())
            .flat_map(|m| m["reply"]["bodies"].as_array().cloned().unwrap_or_default())
            .filter_map(|b| b["id"].as_u64())
            .collect();
        assert_eq!(asked, [id].into(), "{name} asked for {asked:?}");
    }
}

#[test]
fn the_cli_places_a_fleet_error_and_refuses_what_cannot_run_yet() {
    let dir = out_dir("fleet-cli");
    let hil = rig_tests::binaries().join("hil-runner");
    let run = |path: &Path, extra: &[&str]| {
        std::process::Command::new(&hil)
            .arg("run")
            .arg(path)
            .args(["-q", "--out"])
            .arg(dir.join("out"))
            .args(extra)
            .output()
            .unwrap()
    };
    // two robots on one rigid body: exit 2, file:line:col, both names
    let path = dir.join("twins.toml");
    std::fs::write(
        &path,
        "route = \"route1\"\n[[robots]]\nname = \"ana\"\nagent = 4\n\
         [[robots]]\nname = \"beto\"\nagent = 4\n",
    )
    .unwrap();
    let o = run(&path, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("twins.toml:7:1:"), "{err}");
    assert!(
        err.contains("\"ana\" and \"beto\" both carry rigid body 4"),
        "{err}"
    );
    // (fleets on the real clock: realtime_fleet.rs)
    let a = straight(&dir, "a", -1.4, 0.3, 0.4);
    let path = fleet(&dir, &[("ana", a, 0.5, "")], "");
    // a fleet is searched robot by robot: each plan names its robots, on their own routes
    let o = std::process::Command::new(&hil)
        .arg("search")
        .arg(&path)
        .args(["--budget", "2", "--set", "search.faults=[]", "--out"])
        .arg(dir.join("search"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{err}");
    let log = std::fs::read_to_string(dir.join("search/search.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(log.lines().next().unwrap()).unwrap();
    assert_eq!(first["plan"]["robots"][0]["name"], "ana", "{first}");
    // one robot overridden by name on the command line
    let o = run(&path, &["--set", "robots.ana.speed=0.3"]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
            .unwrap();
    let speed = summary["robots"][0]["feed_speed_m_s"].as_f64().unwrap();
    assert_eq!(speed, 0.3);
}

#[test]
fn a_robot_asking_for_another_robots_body_is_told() {
    // app-a is built to ask for body 3, which is app-b's: both steer by the wrong pose
    let dir = out_dir("fleet-wrong-body");
    let path = root().join("fixtures/scenarios/idf-fleet.toml");
    let s = Scenario::load_with(
        &path,
        &["robots.app-a.sdkconfig.CONFIG_ROBOTAT_AGENT_ID=3".into()],
    )
    .unwrap();
    s.out_dir(&dir).run().unwrap();
    let trace = trace_text(&dir);
    let told = trace
        .lines()
        .find(|l| l.contains("asked for rigid body 3 (app-b's), not its own 2"))
        .expect("no event naming the wrong body");
    assert!(told.contains("\"robot\":\"app-a\""), "{told}");
    assert_eq!(
        trace.matches("asked for rigid body").count(),
        1,
        "said once"
    );
}

#[test]
fn one_robot_hanging_is_hung_and_the_others_drive_on() {
    let dir = out_dir("fleet-hang");
    let a = straight(&dir, "a", -1.4, 0.3, 0.4);
    let b = straight(&dir, "b", -1.4, 0.3, 1.18);
    let app = root().join("idf-host/tests/apps/busy");
    let firmware = format!("firmware = \"idf:{}\"", app.display());
    let path = fleet(
        &dir,
        &[("ana", a, 0.5, ""), ("spinner", b, 0.5, &firmware)],
        "[assertions]\ncompleted = true\n",
    );
    let summary = Scenario::load(&path).unwrap().run().unwrap();
    assert_eq!(summary.verdict, Verdict::Hung, "{}", summary.to_json());
    assert!(summary.cause.starts_with("spinner: "), "{}", summary.cause);
    let ana = &summary.robots[0];
    assert_eq!(ana.verdict, Verdict::Passed, "{}", ana.cause);
    assert!(ana.completed);
    assert_eq!(summary.robots[1].verdict, Verdict::Hung);
    assert_eq!(hil_runner::exit_code(&summary), 3);
}

/// Robot "a" at (−1.0, 0) leaving south, robot "p" parked 0.1 m east of it: fake-robotat's
/// hand-checked case (fake-robotat/tests/fleet.rs) turned a quarter: p's electronics stack
/// stands in the line of sight from a's marker 1, then at (−0.965, 0, 0.06), to the east
/// lateral camera (index 1, at (1.9, 0, 0.5)).
fn beside_a_parked_robot(dir: &Path) -> PathBuf {
    std::fs::write(dir.join("south.csv"), "x,y\n-1.0,0.0\n-1.0,-0.6\n").unwrap();
    let path = dir.join("beside.toml");
    std::fs::write(
        &path,
        "route = \"south.csv\"\nseed = 1\nduration = 2.0\nspeed = 0.2\n[mocap]\n\
         framing = \"object\"\n[[robots]]\nname = \"a\"\n[[robots]]\nname = \"p\"\n\
         firmware = \"parked\"\nstart = { x = -0.9, y = 0.0 }\n",
    )
    .unwrap();
    path
}

#[test]
fn a_robot_in_the_line_of_sight_is_in_the_trace_as_a_hidden_sight() {
    let dir = out_dir("fleet-hidden-sight");
    let path = beside_a_parked_robot(&dir);
    let run = |overrides: &[&str], out: &str| {
        let out = dir.join(out);
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::load_with(&path, &overrides)
            .unwrap()
            .firmware(FirmwareTarget::Reference)
            .out_dir(&out)
            .run()
            .unwrap();
        let trace = trace_text(&out);
        trace
            .lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .filter(|s| s["robot"] == "a" && s.get("mocap").is_some())
            .map(|s| s["hidden"].clone())
            .collect::<Vec<_>>()
    };
    let with = run(&[], "on");
    let first = &with[0];
    assert_eq!(
        first,
        &serde_json::json!([{ "camera": 1, "marker": 1, "by": "p" }]),
        "a's first reply: {first}"
    );
    let without = run(&["mocap.occlusion=false"], "off");
    assert!(!without.is_empty());
    assert!(
        without.iter().all(|h| h.is_null()),
        "no occlusion, nothing hidden: {without:?}"
    );
}
