//! Many robots on one platform: the `[[robots]]` tables ([`RobotEntry`]), the world's own
//! settings (`[world]`, [`WorldSection`]) and how one robot's view of the scenario is made
//! ([`ScenarioFile::for_robot`]): the scenario's sections with the robot's own keys in their
//! place. A scenario without `[[robots]]` is one robot, exactly as before.

use serde::{Deserialize, Serialize};

use super::format::{FaultsSection, RobotSection, ScenarioFile, StartPose};
use super::validation::{check, Problem};

/// The lab's standard fleet: 20 Pololu 3pi+ agents (SPEC §1).
pub const MAX_ROBOTS: usize = 20;

/// One robot of a `[[robots]]` scenario. Every key but `name` is optional: left out, the
/// scenario's own value applies (its `route`, `speed`, `[robot]`, `[faults.serial]`,
/// `[network]`). A robot's table replaces the scenario's table of the same name whole.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotEntry {
    /// The robot's name in every output (letters, digits, `-`, `_`; at most 32).
    pub name: String,
    /// Its Robotat rigid body; default: its place in the list, from 1 (robot N carries
    /// rigid body N, SPEC §3a).
    pub agent: Option<u32>,
    /// `reference`, `exec:CMD`, `idf:DIR` or `bench`; default: the run's `--firmware`.
    /// `parked`: no firmware, the robot stands at its start (an obstacle).
    pub firmware: Option<String>,
    /// Its static address on the lab network; default from SPEC §1's agent addressing,
    /// `192.168.50.(100 + agent)` (agents 0–9 → .10N, 10–19 → .1NN).
    pub address: Option<String>,
    pub route: Option<String>,
    pub start: Option<StartPose>,
    pub speed: Option<f64>,
    pub feed_speed: Option<f64>,
    /// The marker set's yaw offset on this robot (the lab's differ per robot, SPEC §3a);
    /// default: the scenario's `firmware.marker_offset_rad`.
    pub marker_offset_rad: Option<f64>,
    /// The height of the robot's markers above the floor, m: what the camera model sees them
    /// at (dead zones, occlusion) and the z the Robotat reports. The lab's robots differ,
    /// 0.038–0.069 m (SPEC §3a, "marker height, tilt"); default: fake-robotat's 0.06. Only
    /// while the scenario leaves `[[mocap.agents]]` out (they give each body's height).
    pub marker_height_m: Option<f64>,
    /// The robot's 32U4 (fake-3pi's keys), replacing `[robot]`.
    pub robot: Option<fake_3pi::Fake3piConfig>,
    /// Its serial faults (`[robots.faults.serial]`), replacing `[faults.serial]`.
    pub faults: Option<RobotFaults>,
    /// Its Wi-Fi link, replacing `[network]`.
    pub network: Option<crate::model::link::NetworkSection>,
    /// An `idf:` robot's own configuration values (`CONFIG_NAME = value`), applied after the
    /// app's sdkconfig like `--set-config`: each robot's build of one app can differ (its
    /// rigid-body id, say).
    pub sdkconfig: std::collections::BTreeMap<String, toml::Value>,
}

/// A configuration value as `--set-config` takes it: strings bare, bools `y`/`n`.
pub fn sdkconfig_value(v: &toml::Value) -> Option<String> {
    match v {
        toml::Value::String(s) => Some(s.clone()),
        toml::Value::Integer(i) => Some(i.to_string()),
        toml::Value::Float(f) => Some(f.to_string()),
        toml::Value::Boolean(b) => Some(if *b { "y" } else { "n" }.into()),
        _ => None,
    }
}

/// A robot's own faults: those of its serial link.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotFaults {
    pub serial: fake_3pi::SerialFaults,
}

/// The world's settings: bodies, contact and how near counts as a near miss.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldSection {
    /// A robot's footprint diameter (m): the Pololu 3pi+ is 97 mm across (SPEC §5).
    pub robot_diameter_m: f64,
    /// Two robots closer than this (gap between their bodies, m) without touching are a
    /// near miss, counted once per approach.
    pub near_miss_m: f64,
}

impl Default for WorldSection {
    fn default() -> Self {
        WorldSection {
            robot_diameter_m: 0.097,
            near_miss_m: 0.05,
        }
    }
}

/// The address SPEC §1 gives agent `id` on the lab network, if it has one there.
pub fn default_address(agent: u32) -> Option<String> {
    (agent <= 154).then(|| format!("192.168.50.{}", 100 + agent))
}

impl RobotEntry {
    /// The agent id of the robot at `index` in the list.
    pub fn agent_id(&self, index: usize) -> u32 {
        self.agent.unwrap_or(index as u32 + 1)
    }

    /// The robot's address (its own, or SPEC §1's for its agent).
    pub fn address_at(&self, index: usize) -> Option<String> {
        self.address
            .clone()
            .or_else(|| default_address(self.agent_id(index)))
    }
}

impl ScenarioFile {
    /// Whether this is a `[[robots]]` scenario.
    pub fn is_fleet(&self) -> bool {
        !self.robots.is_empty()
    }

    /// Robot `index`'s view of the scenario: the scenario's sections with the robot's own
    /// keys in their place, its agent as the firmware's and the mocap's, no `[[robots]]`.
    pub fn for_robot(&self, index: usize) -> ScenarioFile {
        let entry = &self.robots[index];
        let mut f = self.clone();
        f.robots = Vec::new();
        if let Some(route) = &entry.route {
            f.route = route.clone();
        }
        if let Some(start) = entry.start {
            f.robot.start = Some(start);
        }
        if let Some(speed) = entry.speed {
            f.speed = speed;
        }
        if entry.feed_speed.is_some() {
            f.feed_speed = entry.feed_speed;
        }
        if let Some(model) = &entry.robot {
            f.robot = RobotSection {
                start: f.robot.start,
                model: model.clone(),
            };
        }
        if let Some(faults) = &entry.faults {
            f.faults = FaultsSection {
                serial: faults.serial.clone(),
                ..f.faults.clone()
            };
        }
        if let Some(network) = &entry.network {
            f.network = network.clone();
        }
        f.firmware.agent = entry.agent_id(index);
        if let Some(offset) = entry.marker_offset_rad {
            f.firmware.marker_offset_rad = offset;
        }
        if let (Some(height), true) = (entry.marker_height_m, f.mocap.model.agents.is_empty()) {
            // the robot's own rigid body, as the set-up would make it, at its own height
            f.mocap.model.agents.push(fake_robotat::AgentConfig {
                id: f.firmware.agent,
                marker_yaw_offset_rad: f.firmware.marker_offset_rad,
                marker_height_m: height,
                ..fake_robotat::AgentConfig::default()
            });
        }
        f
    }
}

/// The keys a robot's entry can set: as named in its view of the scenario, as named under
/// `robots[i]`, and whether the entry set it.
type RobotKey = (&'static str, &'static str, fn(&RobotEntry) -> bool);
const ROBOT_KEYS: &[RobotKey] = &[
    ("route", "route", |r| r.route.is_some()),
    ("speed", "speed", |r| r.speed.is_some()),
    ("feed_speed", "feed_speed", |r| r.feed_speed.is_some()),
    ("robot.start", "start", |r| r.start.is_some()),
    ("robot.", "robot.", |r| r.robot.is_some()),
    ("faults.serial", "faults.serial", |r| r.faults.is_some()),
    ("network.", "network.", |r| r.network.is_some()),
    ("firmware.marker_offset_rad", "marker_offset_rad", |r| {
        r.marker_offset_rad.is_some()
    }),
    ("mocap.agents[0].marker_height_m", "marker_height_m", |r| {
        r.marker_height_m.is_some()
    }),
];

/// The problems of the `[[robots]]` tables: the count, names, agents, addresses, firmware
/// words, and each robot's own values (checked in its view of the scenario, named under
/// `robots[i]`).
pub fn check_robots(f: &ScenarioFile) -> Vec<Problem> {
    let mut problems = Vec::new();
    let mut fail = |key: String, message: String| problems.push(Problem { key, message });
    if f.robots.len() > MAX_ROBOTS {
        fail(
            format!("robots[{MAX_ROBOTS}]"),
            format!(
                "{} robots: the lab's fleet is {MAX_ROBOTS} (agents 0–19, SPEC §1)",
                f.robots.len()
            ),
        );
        return problems;
    }
    for (i, r) in f.robots.iter().enumerate() {
        let key = format!("robots[{i}]");
        let good_name = !r.name.is_empty()
            && r.name.len() <= 32
            && r.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !good_name {
            fail(
                format!("{key}.name"),
                format!(
                    "{key}.name = {:?}: a robot needs a name of 1–32 letters, digits, `-` or `_`",
                    r.name
                ),
            );
        }
        if let Some(other) = f.robots[..i].iter().find(|o| o.name == r.name) {
            fail(
                format!("{key}.name"),
                format!("{key}.name: two robots are called {:?}", other.name),
            );
        }
        let agent = r.agent_id(i);
        if agent == 0 {
            fail(
                format!("{key}.agent"),
                format!("{key}.agent = 0: rigid-body ids are positive"),
            );
        }
        if let Some((j, other)) = f.robots[..i]
            .iter()
            .enumerate()
            .find(|(j, o)| o.agent_id(*j) == agent)
        {
            fail(
                format!("{key}.agent"),
                format!(
                    "robots {:?} and {:?} both carry rigid body {agent}: the Robotat would \
                     report one body for both (robots[{j}] and {key})",
                    other.name, r.name
                ),
            );
        }
        match r.address_at(i) {
            None => fail(
                format!("{key}.agent"),
                format!(
                    "{key}: agent {agent} has no address in SPEC §1's addressing: give it \
                     `address = \"192.168.50.N\"`"
                ),
            ),
            Some(address) => {
                if address.parse::<core::net::Ipv4Addr>().is_err() {
                    fail(
                        format!("{key}.address"),
                        format!("{key}.address = {address:?}: not an IPv4 address"),
                    );
                }
                if let Some(other) = f.robots[..i]
                    .iter()
                    .enumerate()
                    .find(|(j, o)| o.address_at(*j).as_deref() == Some(address.as_str()))
                    .map(|(_, o)| o)
                {
                    fail(
                        format!("{key}.address"),
                        format!(
                            "robots {:?} and {:?} both claim the static address {address}: on \
                             the lab network their packets would collide",
                            other.name, r.name
                        ),
                    );
                }
            }
        }
        for (name, v) in &r.sdkconfig {
            if sdkconfig_value(v).is_none() {
                fail(
                    format!("{key}.sdkconfig.{name}"),
                    format!("{key}.sdkconfig.{name}: a string, number or bool"),
                );
            }
        }
        if let Some(word) = &r.firmware {
            if word != "parked" {
                if let Err(e) = word.parse::<crate::model::target::FirmwareTarget>() {
                    fail(format!("{key}.firmware"), format!("{key}.firmware: {e}"));
                }
            }
        }
        if r.marker_height_m.is_some() && !f.mocap.model.agents.is_empty() {
            fail(
                format!("{key}.marker_height_m"),
                format!(
                    "{key}.marker_height_m: the scenario's [[mocap.agents]] define the rigid \
                     bodies; give the height there (marker_height_m)"
                ),
            );
        }
        for p in check(&f.for_robot(i)) {
            if let Some(own) = own_key(r, &p.key) {
                let named = format!("{key}.{own}");
                let message = p.message.replacen(&p.key, &named, 1);
                fail(named, message);
            }
        }
    }
    problems
}

/// The name under `robots[i]` of a problem's key in a robot's view, when the robot's entry
/// set it (else the problem is the scenario's own, reported there).
fn own_key(r: &RobotEntry, key: &str) -> Option<String> {
    ROBOT_KEYS.iter().find_map(|(view, own, set)| {
        let rest = key.strip_prefix(view)?;
        set(r).then(|| format!("{own}{rest}"))
    })
}

#[cfg(test)]
mod tests {
    use crate::model::scenario::testing::place;

    fn robots(n: usize) -> String {
        (0..n)
            .map(|i| format!("[[robots]]\nname = \"r{i}\"\n"))
            .collect()
    }

    #[test]
    fn a_robot_view_takes_its_own_keys() {
        let text = "route = \"route1\"\nspeed = 0.5\n[[robots]]\nname = \"a\"\n\
                    [[robots]]\nname = \"b\"\nroute = \"route2\"\nspeed = 0.3\nagent = 7\n\
                    start = { x = 0.5, y = 0.2 }\n[robots.faults.serial]\ndelay_probability = 0.1\n";
        let f = place(text, &[]).unwrap();
        assert!(f.is_fleet());
        let a = f.for_robot(0);
        assert_eq!(
            (a.route.as_str(), a.speed, a.firmware.agent),
            ("route1", 0.5, 1)
        );
        assert!(a.robots.is_empty());
        let b = f.for_robot(1);
        assert_eq!(
            (b.route.as_str(), b.speed, b.firmware.agent),
            ("route2", 0.3, 7)
        );
        assert_eq!(b.robot.start.map(|s| s.x), Some(0.5));
        assert_eq!(b.faults.serial.delay_probability, 0.1);
        assert_eq!(a.faults.serial.delay_probability, 0.0);
    }

    #[test]
    fn a_robots_marker_height_is_its_bodys_and_checked_under_its_name() {
        let text = "route = \"route1\"\n[[robots]]\nname = \"low\"\nmarker_height_m = 0.038\n\
                    [[robots]]\nname = \"plain\"\n";
        let f = place(text, &[]).unwrap();
        let low = f.for_robot(0);
        let [body] = &low.mocap.model.agents[..] else {
            panic!("one body: {:?}", low.mocap.model.agents)
        };
        assert_eq!((body.id, body.marker_height_m), (1, 0.038));
        assert_eq!(body.marker_yaw_offset_rad, low.firmware.marker_offset_rad);
        assert!(
            f.for_robot(1).mocap.model.agents.is_empty(),
            "the default set-up's"
        );
        let err = place(&text.replace("0.038", "4.0"), &[])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("robots[0].marker_height_m = 4: must be in [0, 3] m"),
            "{err}"
        );
        let with_agents = format!("{text}[[mocap.agents]]\nid = 1\n[[mocap.agents]]\nid = 2\n");
        let err = place(&with_agents, &[]).unwrap_err().to_string();
        assert!(
            err.contains("robots[0].marker_height_m: the scenario's [[mocap.agents]]"),
            "{err}"
        );
    }

    #[test]
    fn twenty_robots_are_the_fleet_and_one_more_is_placed() {
        assert!(place(&format!("route = \"route1\"\n{}", robots(20)), &[]).is_ok());
        let err = place(&format!("route = \"route1\"\n{}", robots(21)), &[])
            .unwrap_err()
            .to_string();
        // robots[20] is the 21st table: line 2 + 20 × 2
        assert!(err.starts_with("s.toml:42:1:"), "{err}");
        assert!(err.contains("21 robots"), "{err}");
    }

    #[test]
    fn two_robots_on_one_body_or_address_name_both() {
        let text = "route = \"route1\"\n[[robots]]\nname = \"ana\"\nagent = 3\n\
                    [[robots]]\nname = \"beto\"\nagent = 3\n";
        let err = place(text, &[]).unwrap_err().to_string();
        assert!(err.starts_with("s.toml:7:1:"), "{err}");
        assert!(
            err.contains("\"ana\" and \"beto\" both carry rigid body 3"),
            "{err}"
        );
        let text = "route = \"route1\"\n[[robots]]\nname = \"ana\"\n\
                    [[robots]]\nname = \"beto\"\naddress = \"192.168.50.101\"\n";
        let err = place(text, &[]).unwrap_err().to_string();
        assert!(err.starts_with("s.toml:6:1:"), "{err}");
        assert!(
            err.contains("both claim the static address 192.168.50.101"),
            "{err}"
        );
    }

    #[test]
    fn names_agents_and_firmware_words_are_checked() {
        for (robot, line, needle) in [
            ("name = \"\"", 4, "needs a name"),
            ("name = \"a b\"", 4, "needs a name"),
            ("name = \"a\"\nagent = 0", 5, "rigid-body ids are positive"),
            ("name = \"a\"\nagent = 300", 5, "no address"),
            ("name = \"a\"\naddress = \"lab\"", 5, "not an IPv4"),
            (
                "name = \"a\"\nfirmware = \"arduino\"",
                5,
                "unknown firmware",
            ),
            ("name = \"a\"\nspeed = 9.0", 5, "robots[0].speed = 9"),
            (
                "name = \"a\"\nstart = { x = 9.0, y = 0.0 }",
                5,
                "robots[0].start",
            ),
            (
                "name = \"a\"\n[robots.robot]\nwheel_radius_m = -1.0",
                6,
                "robots[0].robot",
            ),
            ("name = \"a\"\ncolour = 1", 5, "unknown field"),
        ] {
            let text = format!("route = \"route1\"\n\n[[robots]]\n{robot}\n");
            let err = place(&text, &[]).unwrap_err().to_string();
            assert!(
                err.starts_with(&format!("s.toml:{line}:")),
                "{robot}: {err}"
            );
            assert!(err.contains(needle), "{robot}: {err}");
        }
    }

    #[test]
    fn a_robot_is_overridden_by_name() {
        let text = "route = \"route1\"\n[[robots]]\nname = \"a\"\n[[robots]]\nname = \"b\"\n";
        let f = place(
            text,
            &["robots.b.speed=0.3", "robots.b.robot.slip_sigma=0.01"],
        )
        .unwrap();
        assert_eq!(f.robots[1].speed, Some(0.3));
        assert_eq!(f.robots[0].speed, None);
        assert_eq!(f.robots[1].robot.as_ref().map(|r| r.slip_sigma), Some(0.01));
        let err = place(text, &["robots.c.speed=0.3"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("no robot named \"c\""), "{err}");
    }
}
