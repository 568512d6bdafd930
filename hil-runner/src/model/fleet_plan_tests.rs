//! Fleet plans: drawn from the seed, per robot by name; perturbed starts never into another
//! robot; shrinking candidates that remove only robots that do not fail; the table a plan
//! makes (robots removed, bodies kept, faults in each robot's own entry).

use toml::{Table, Value};

use super::{apply_fleet_plan, RobotAt, RobotPlan};
use crate::model::search_space::{Fault, FaultKind, Plan, SearchSpace};

fn robot(name: &str, agent: u32, x: f64, y: f64) -> RobotAt {
    RobotAt {
        name: name.into(),
        agent,
        start: [x, y, 0.0],
    }
}

fn three() -> Vec<RobotAt> {
    vec![
        robot("ana", 1, -1.0, 0.4),
        robot("beto", 2, -0.6, 0.4),
        robot("carlos", 3, -1.0, 1.18),
    ]
}

fn every_kind() -> SearchSpace {
    SearchSpace {
        fault_probability: 0.5,
        ..SearchSpace::default()
    }
}

#[test]
fn fleet_plans_are_drawn_from_the_seed_and_each_robot_from_its_own_stream() {
    let space = every_kind();
    let robots = three();
    let draw =
        |seed, index, robots: &[RobotAt]| Plan::draw_fleet(&space, seed, index, robots, 0.15);
    let a = draw(7, 3, &robots);
    assert_eq!(a, draw(7, 3, &robots));
    assert_ne!(a, draw(7, 4, &robots));
    assert_ne!(a, draw(8, 3, &robots));
    let names: Vec<&str> = a.robots.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["ana", "beto", "carlos"]);
    // world faults only in `faults`, each robot's only in its own
    for i in 0..50 {
        let p = draw(1, i, &robots);
        assert!(p.faults.iter().all(|f| !f.kind().per_robot()), "{p:?}");
        assert!(
            p.robots
                .iter()
                .flat_map(|r| &r.faults)
                .all(|f| f.kind().per_robot()),
            "{p:?}"
        );
        assert!((p.route, p.route_points, p.start_offset) == (None, None, None));
    }
    // a robot removed from the scenario does not shift the others' draws
    let two = draw(7, 3, &robots[..2]);
    assert_eq!(two.robots[..], a.robots[..2]);
    assert_eq!((two.faults, two.seed), (a.faults.clone(), a.seed));
    // the fleet's kinds are drawn, the swap for the world and tracking loss per robot
    let all: Vec<FaultKind> = (0..50).flat_map(|i| draw(1, i, &robots).kinds()).collect();
    for kind in FaultKind::ALL.iter().chain(&FaultKind::FLEET) {
        assert!(all.contains(kind), "{kind:?} never drawn");
    }
    // a one-robot plan is as before: no fleet keys in its JSON
    let one = serde_json::to_string(&Plan::draw(&space, 7, 3)).unwrap();
    assert!(!one.contains("robots") && !one.contains("removed"), "{one}");
}

#[test]
fn a_perturbed_start_never_comes_within_a_body_and_a_near_miss_of_another() {
    // two robots 0.16 m apart: with offsets up to 0.05 m many draws would bring them closer
    let robots = vec![robot("a", 1, 0.0, 0.0), robot("b", 2, 0.16, 0.0)];
    let space = SearchSpace {
        start_offset_m: 0.05,
        ..SearchSpace::default()
    };
    let (mut kept, mut dropped) = (0, 0);
    for i in 0..200 {
        let p = Plan::draw_fleet(&space, 1, i, &robots, 0.147);
        let at: Vec<[f64; 2]> = p
            .robots
            .iter()
            .zip(&robots)
            .map(|(plan, r)| {
                let [dx, dy, _] = plan.start_offset.unwrap_or_default();
                [r.start[0] + dx, r.start[1] + dy]
            })
            .collect();
        let gap = (at[0][0] - at[1][0]).hypot(at[0][1] - at[1][1]);
        assert!(gap >= 0.147, "plan {i}: starts {gap} m apart: {p:?}");
        for r in &p.robots {
            if r.start_offset.is_some() {
                kept += 1
            } else {
                dropped += 1
            }
        }
    }
    assert!(kept > 50 && dropped > 50, "kept {kept}, dropped {dropped}");
}

fn plan() -> Plan {
    Plan {
        seed: Some(5),
        route: None,
        route_points: None,
        start_offset: None,
        faults: vec![Fault::Drops { probability: 0.2 }],
        robots: vec![
            RobotPlan {
                name: "ana".into(),
                start_offset: Some([0.01, 0.0, 0.1]),
                faults: vec![Fault::TrackingLoss {
                    start_s: 2.0,
                    length_s: 1.0,
                }],
            },
            RobotPlan {
                name: "beto".into(),
                start_offset: None,
                faults: vec![Fault::ByteDrops { probability: 0.001 }],
            },
            RobotPlan {
                name: "carlos".into(),
                start_offset: None,
                faults: vec![
                    Fault::Splits {
                        probability: 0.2,
                        gap_ms: 5.0,
                    },
                    Fault::Periodic { period_ms: 50 },
                ],
            },
        ],
        removed: Vec::new(),
    }
}

#[test]
fn shrinking_removes_robots_that_do_not_fail_first_then_their_faults() {
    let p = plan();
    let failing = vec!["ana".to_string(), "beto".to_string()];
    let c = p.fleet_candidates(&failing);
    // first: carlos removed (ana and beto fail, they stay)
    assert_eq!(c[0].removed, ["carlos"]);
    assert_eq!(c[0].robots.len(), 2);
    assert!(c
        .iter()
        .all(|c| !c.removed.iter().any(|r| failing.contains(r))));
    assert_eq!(c.iter().filter(|c| !c.removed.is_empty()).count(), 1);
    // then each robot's faults and perturbation at once (ana: a fault and an offset; carlos)
    assert!(c[1].robots[0].faults.is_empty() && c[1].robots[0].start_offset.is_none());
    assert!(c[2].robots[2].faults.is_empty());
    // every candidate is simpler: fewer robots, faults, perturbations or a smaller fault
    for cand in &c {
        assert_ne!(cand, &p);
    }
    assert!(c.iter().any(|c| c.seed.is_none()));
    assert!(c.iter().any(|c| c.faults.is_empty()));
    assert!(c.iter().any(|c| c.robots[0].faults
        == [Fault::TrackingLoss {
            start_s: 2.0,
            length_s: 0.5
        }]));
    // nobody fails by name (a world assertion): any robot may go, but never the last
    let c = p.fleet_candidates(&[]);
    assert_eq!(c.iter().filter(|c| !c.removed.is_empty()).count(), 3);
    let mut lone = p.clone();
    lone.robots.truncate(1);
    assert!(lone
        .fleet_candidates(&[])
        .iter()
        .all(|c| c.robots.len() == 1));
}

fn scenario() -> Table {
    r#"
route = "route1"
[robot]
report = "reply"
edition = "standard"
start = { x = 1.0, y = 1.0 }
[faults.serial]
split_gap_ms = 3.0
[faults.robotat]
tracking_loss = [{ agent = 1, start_s = 1.0, end_s = 2.0 }]
[[mocap.agents]]
id = 1
[[mocap.agents]]
id = 2
[[mocap.agents]]
id = 3
[[robots]]
name = "ana"
[[robots]]
name = "beto"
[robots.faults.serial]
byte_drop_probability = 0.01
[[robots]]
name = "carlos"
"#
    .parse()
    .unwrap()
}

fn entry<'t>(t: &'t Table, name: &str) -> Option<&'t Table> {
    t["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_table)
        .find(|e| e["name"].as_str() == Some(name))
}

#[test]
fn a_plan_writes_each_robots_faults_into_its_own_entry_and_removes_robots_whole() {
    let robots = three();
    let mut p = plan();
    let gone = p.robots.remove(0);
    p.removed.push(gone.name);
    p.robots[1].start_offset = Some([0.02, -0.01, 0.1]);
    let mut t = scenario();
    apply_fleet_plan(&mut t, &p, &robots).unwrap();
    assert!(entry(&t, "ana").is_none());
    // the others keep their rigid bodies, now written
    let beto = entry(&t, "beto").unwrap();
    let carlos = entry(&t, "carlos").unwrap();
    assert_eq!(
        (beto["agent"].as_integer(), carlos["agent"].as_integer()),
        (Some(2), Some(3))
    );
    // ana's body, and her scenario-level tracking loss, went with her
    let ids: Vec<i64> = t["mocap"]["agents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["id"].as_integer().unwrap())
        .collect();
    assert_eq!(ids, [2, 3]);
    assert!(t["faults"]["robotat"]["tracking_loss"]
        .as_array()
        .unwrap()
        .is_empty());
    // beto's own serial table gets the plan's key beside its own
    let serial = &beto["faults"]["serial"];
    assert_eq!(serial["byte_drop_probability"].as_float(), Some(0.001));
    // carlos had none: the scenario's [faults.serial] and [robot] copied first (no start)
    let serial = &carlos["faults"]["serial"];
    // (a whole number is written as one, as `--set` writes it)
    assert_eq!(serial["split_gap_ms"].as_integer(), Some(5));
    assert_eq!(serial["split_probability"].as_float(), Some(0.2));
    let model = carlos["robot"].as_table().unwrap();
    assert_eq!(model["report"].as_str(), Some("periodic:50"));
    assert_eq!(model["edition"].as_str(), Some("standard"));
    assert!(!model.contains_key("start"));
    // carlos perturbed around his own start
    let start = carlos["start"].as_table().unwrap();
    assert_eq!(
        (
            start["x"].as_float(),
            start["y"].as_float(),
            start["theta"].as_float()
        ),
        (Some(-0.98), Some(1.17), Some(0.1))
    );
    assert!(!beto.contains_key("start"));

    // a tracking loss is a window of the robot's own body
    let mut t = scenario();
    apply_fleet_plan(&mut t, &plan(), &robots).unwrap();
    let losses = t["faults"]["robotat"]["tracking_loss"].as_array().unwrap();
    assert_eq!(losses.len(), 2, "{losses:?}");
    assert_eq!(losses[1]["agent"].as_integer(), Some(1));
    assert_eq!(
        (
            losses[1]["start_s"].as_float(),
            losses[1]["end_s"].as_float()
        ),
        (Some(2.0), Some(3.0))
    );
    // the plan's table is a scenario that loads
    let text = toml::to_string(&t).unwrap();
    let f = crate::model::scenario::parse(std::path::Path::new("s.toml"), &text, &[]).unwrap();
    assert_eq!(f.robots.len(), 3);
    assert_eq!(f.for_robot(2).faults.serial.split_probability, 0.2);
}

#[test]
fn a_plan_naming_a_robot_the_scenario_has_not_is_an_error() {
    let mut p = plan();
    p.removed.push("dora".into());
    let err = apply_fleet_plan(&mut scenario(), &p, &three()).unwrap_err();
    assert!(err.contains("\"dora\""), "{err}");
}
