//! `hil-runner search` on a `[[robots]]` scenario: a plan's faults per robot (its serial
//! line, its report mode, its rigid body's tracking) keyed by the robot's name, beside the
//! world's (the platform's Robotat and mocap, marker-set swaps); each robot perturbed around
//! its own start, never into another; the shrinking candidates that remove whole robots; and
//! the scenario table a plan makes ([`apply_fleet_plan`]): robots removed (the others keep
//! their rigid bodies), each robot's faults and start written into its own `[[robots]]` entry.
//!
//! Pure: plans come from the search seed and the plan's index (each robot's from a stream of
//! its own, split by its name, so adding a robot does not shift another's draws).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::model::search_space::{draw_fault, draw_offset, round3, Fault, Plan, SearchSpace};

/// One robot's part of a fleet plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotPlan {
    /// The robot's `name` in `[[robots]]`.
    pub name: String,
    /// Its start pose perturbation (dx, dy, dθ) from its own start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_offset: Option<[f64; 3]>,
    /// Its own faults.
    pub faults: Vec<Fault>,
}

/// A robot of the scenario as the search sees it: its name, rigid body and start pose.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotAt {
    pub name: String,
    pub agent: u32,
    /// x, y (m), θ (rad) of its resolved start.
    pub start: [f64; 3],
}

impl Plan {
    /// Plan `index` of a search of a fleet of `robots` seeded with `seed`: the world's faults
    /// and the run seed from the plan's stream, each robot's faults and start perturbation from
    /// its own. A robot's perturbed start is kept only while it stays `clearance_m` (a body and
    /// a near miss) from every other robot's start; else the robot keeps its own start. No
    /// route is drawn: every robot keeps its own.
    pub fn draw_fleet(
        space: &SearchSpace,
        seed: u64,
        index: u64,
        robots: &[RobotAt],
        clearance_m: f64,
    ) -> Plan {
        let stream = |name: &str| {
            ChaCha8Rng::seed_from_u64(crate::model::seeds::derive(
                seed,
                &format!("search plan {index}{name}"),
            ))
        };
        let mut kinds = Vec::new();
        for kind in space.faults.iter().chain(&space.fleet_faults) {
            if !kinds.contains(kind) {
                kinds.push(*kind);
            }
        }
        let draw = |rng: &mut ChaCha8Rng, per_robot: bool| {
            let mut faults = Vec::new();
            for kind in kinds.iter().filter(|k| k.per_robot() == per_robot) {
                if rng.random::<f64>() < space.fault_probability {
                    faults.push(draw_fault(*kind, space, rng));
                }
            }
            faults
        };
        let mut rng = stream("");
        let faults = draw(&mut rng, false);
        let run_seed = space.seeds.then(|| rng.random_range(1..1_000_000));
        let mut plans: Vec<RobotPlan> = robots
            .iter()
            .map(|r| {
                let mut rng = stream(&format!(" robot {}", r.name));
                let faults = draw(&mut rng, true);
                RobotPlan {
                    name: r.name.clone(),
                    start_offset: draw_offset(space, &mut rng),
                    faults,
                }
            })
            .collect();
        // in order: each perturbed start against the others' as decided so far (the earlier
        // robots' final starts, the later robots' own), so every pair is checked at its end
        let mut at: Vec<[f64; 2]> = robots.iter().map(|r| [r.start[0], r.start[1]]).collect();
        for (i, plan) in plans.iter_mut().enumerate() {
            let Some([dx, dy, _]) = plan.start_offset else {
                continue;
            };
            let moved = [at[i][0] + dx, at[i][1] + dy];
            let clear = at
                .iter()
                .enumerate()
                .all(|(j, p)| j == i || (moved[0] - p[0]).hypot(moved[1] - p[1]) >= clearance_m);
            if clear {
                at[i] = moved;
            } else {
                plan.start_offset = None;
            }
        }
        Plan {
            seed: run_seed,
            route: None,
            route_points: None,
            start_offset: None,
            faults,
            robots: plans,
            removed: Vec::new(),
        }
    }

    /// Whether this is a `[[robots]]` scenario's plan.
    pub fn is_fleet(&self) -> bool {
        !self.robots.is_empty()
    }

    /// A fleet plan's simpler plans, in the order shrinking tries them: each robot that is not
    /// one of the `failing` removed (never the last); each robot's faults and perturbation all
    /// dropped; one world fault dropped; one robot's fault or perturbation dropped; the drawn
    /// seed dropped; then smaller world faults and smaller robot faults.
    pub fn fleet_candidates(&self, failing: &[String]) -> Vec<Plan> {
        let mut out = Vec::new();
        if self.robots.len() > 1 {
            for (i, r) in self.robots.iter().enumerate() {
                if failing.contains(&r.name) {
                    continue;
                }
                let mut p = self.clone();
                let gone = p.robots.remove(i);
                p.removed.push(gone.name);
                out.push(p);
            }
        }
        let with_robot = |i: usize, f: &dyn Fn(&mut RobotPlan)| {
            let mut p = self.clone();
            f(&mut p.robots[i]);
            p
        };
        for (i, r) in self.robots.iter().enumerate() {
            if r.faults.len() + usize::from(r.start_offset.is_some()) > 1 {
                out.push(with_robot(i, &|r| {
                    r.faults.clear();
                    r.start_offset = None;
                }));
            }
        }
        self.push_without_each_fault(&mut out);
        for (i, r) in self.robots.iter().enumerate() {
            for k in 0..r.faults.len() {
                out.push(with_robot(i, &|r| {
                    r.faults.remove(k);
                }));
            }
            if r.start_offset.is_some() {
                out.push(with_robot(i, &|r| r.start_offset = None));
            }
        }
        self.push_without_seed_and_smaller_faults(&mut out);
        for (i, r) in self.robots.iter().enumerate() {
            for (k, f) in r.faults.iter().enumerate() {
                for smaller in f.smaller() {
                    out.push(with_robot(i, &|r| r.faults[k] = smaller.clone()));
                }
            }
        }
        out
    }
}

/// Writes `plan`'s robots into `table` (a `[[robots]]` scenario with the world's overrides
/// already applied): removes the robots it removed (their `[[mocap.agents]]` and tracking
/// losses too) and gives every other robot its rigid body (`agent`), so none changes body;
/// puts each robot's faults into its own entry (`[robots.faults.serial]`, `[robots.robot]`,
/// each first copied from the scenario's section when the robot has none, since a robot's
/// table replaces the scenario's whole) and its tracking losses into
/// `[[faults.robotat.tracking_loss]]` under its agent; moves a perturbed robot's `start`.
pub fn apply_fleet_plan(table: &mut Table, plan: &Plan, robots: &[RobotAt]) -> Result<(), String> {
    let agent_of = |name: &str| robots.iter().find(|r| r.name == name);
    let removed: Vec<u32> = plan
        .removed
        .iter()
        .map(|n| agent_of(n).map(|r| r.agent).ok_or_else(|| unknown(n)))
        .collect::<Result<_, _>>()?;
    let serial = section(table, &["faults", "serial"]);
    let robot = section(table, &["robot"]).map(|mut t| {
        t.remove("start");
        t
    });
    let Some(Value::Array(entries)) = table.get_mut("robots") else {
        return Err("the scenario has no [[robots]]".into());
    };
    entries.retain(|e| {
        let name = e.get("name").and_then(Value::as_str).unwrap_or_default();
        !plan.removed.iter().any(|r| r == name)
    });
    let mut losses = Vec::new();
    for entry in entries.iter_mut() {
        let Some(entry) = entry.as_table_mut() else {
            return Err("a [[robots]] entry is not a table".into());
        };
        let name = entry
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        let at = agent_of(&name).ok_or_else(|| unknown(&name))?;
        entry
            .entry("agent")
            .or_insert(Value::Integer(i64::from(at.agent)));
        let Some(own) = plan.robots.iter().find(|r| r.name == name) else {
            continue;
        };
        if let Some([dx, dy, dtheta]) = own.start_offset {
            let mut start = Table::new();
            start.insert("x".into(), Value::Float(round3(at.start[0] + dx)));
            start.insert("y".into(), Value::Float(round3(at.start[1] + dy)));
            start.insert("theta".into(), Value::Float(round3(at.start[2] + dtheta)));
            entry.insert("start".into(), Value::Table(start));
        }
        for fault in &own.faults {
            if let Fault::TrackingLoss { start_s, length_s } = fault {
                let mut loss = Table::new();
                loss.insert("agent".into(), Value::Integer(i64::from(at.agent)));
                loss.insert("start_s".into(), Value::Float(*start_s));
                loss.insert("end_s".into(), Value::Float(round3(start_s + length_s)));
                losses.push(Value::Table(loss));
            }
            for o in fault.overrides() {
                let (key, value) = o.split_once('=').ok_or_else(|| bad(&o))?;
                let value = parse_value(value).ok_or_else(|| bad(&o))?;
                let (path, seed) = if let Some(k) = key.strip_prefix("faults.serial.") {
                    (vec!["faults", "serial", k], &serial)
                } else if let Some(k) = key.strip_prefix("robot.") {
                    (vec!["robot", k], &robot)
                } else {
                    return Err(format!("{o}: not a robot's key"));
                };
                let parent = &path[..path.len() - 1];
                if !entry.contains_key(path[0]) {
                    if let Some(copied) = seed {
                        insert(entry, parent, Value::Table(copied.clone()));
                    }
                }
                insert(entry, &path, value);
            }
        }
    }
    // the removed robots' bodies and windows go with them
    let gone = |v: &Value, key: &str| {
        v.get(key)
            .and_then(Value::as_integer)
            .is_some_and(|id| removed.iter().any(|a| i64::from(*a) == id))
    };
    if let Some(Value::Array(agents)) = get_mut(table, &["mocap", "agents"]) {
        agents.retain(|a| !gone(a, "id"));
    }
    let tracking = ["faults", "robotat", "tracking_loss"];
    if let Some(Value::Array(own)) = get_mut(table, &tracking) {
        own.retain(|l| !gone(l, "agent"));
    }
    if !losses.is_empty() {
        match get_mut(table, &tracking) {
            Some(Value::Array(own)) => own.extend(losses),
            _ => insert(table, &tracking, Value::Array(losses)),
        }
    }
    Ok(())
}

fn unknown(name: &str) -> String {
    format!("the plan names robot {name:?}, which the scenario has not")
}

fn bad(o: &str) -> String {
    format!("{o}: not a key=value")
}

/// A TOML value as written after `=`.
fn parse_value(text: &str) -> Option<Value> {
    format!("v = {text}").parse::<Table>().ok()?.remove("v")
}

/// The table at `path`, if there is one.
fn section(table: &Table, path: &[&str]) -> Option<Table> {
    let mut node = table;
    for key in path {
        node = node.get(*key)?.as_table()?;
    }
    Some(node.clone())
}

fn get_mut<'t>(table: &'t mut Table, path: &[&str]) -> Option<&'t mut Value> {
    let (last, parents) = path.split_last()?;
    let mut node = table;
    for key in parents {
        node = node.get_mut(*key)?.as_table_mut()?;
    }
    node.get_mut(*last)
}

/// Sets `path` in `table` to `value`, making the tables on the way.
fn insert(table: &mut Table, path: &[&str], value: Value) {
    let Some((last, parents)) = path.split_last() else {
        return;
    };
    let mut node = table;
    for key in parents {
        let next = node
            .entry(key.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        if !next.is_table() {
            *next = Value::Table(Table::new());
        }
        let Value::Table(t) = next else { return };
        node = t;
    }
    node.insert(last.to_string(), value);
}

#[cfg(test)]
#[path = "fleet_plan_tests.rs"]
mod tests;
