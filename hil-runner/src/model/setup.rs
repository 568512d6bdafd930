//! Everything a run needs, resolved from a scenario ([`Setup`]): the track and route, the
//! components' configurations, the start pose, the seeds and the Wi-Fi link; and what a run's
//! set-up implies for its outputs (the network's name, the mocap's dead cells on the map).
//! Files are read through the caller's [`ReadText`] (the input layer's bounded reader), so
//! resolving stays pure.

use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

use fake_3pi::{Fake3piConfig, ReportMode, SerialFaults, TruePose};
use fake_robotat::{AgentConfig, RobotatConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotat_firmware::FirmwareConfig;
use track::{Route, Track};

use crate::error::{RunError, ScenarioError};
use crate::model::scenario::{self, Control, RemoteSection, Scenario};
use crate::model::seeds::Seeds;
use crate::model::target::FirmwareTarget;

/// Reads one input file of a kind as text, or says why not (the input layer's
/// `crate::io::input::read_input`: a regular file within its kind's limit).
pub type ReadText<'a> = &'a dyn Fn(&Path, InputKind) -> std::io::Result<String>;

/// The kinds of file the rig reads, each with the most of it it reads (the README's
/// "Inputs" table): larger is an error naming the file and the limit, never a memory blow-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    Scenario,
    /// A route CSV: 4 MiB is about 200 000 points, far beyond any route the platform holds.
    Route,
    Track,
    /// A recorded run's `trace.jsonl` (`hil-runner view`).
    Trace,
    /// A recorded run's `summary.json`.
    Summary,
    /// A recorded run's `report.html`.
    Report,
    /// A recorded run's `events.json` (its timeline).
    Events,
}

impl InputKind {
    /// The largest file of this kind read, bytes.
    pub fn limit(self) -> u64 {
        const MIB: u64 = 1 << 20;
        match self {
            InputKind::Scenario => MIB,
            InputKind::Route => 4 * MIB,
            InputKind::Track => 16 * MIB,
            InputKind::Trace => 1024 * MIB,
            InputKind::Summary => 16 * MIB,
            InputKind::Report => 256 * MIB,
            InputKind::Events => 64 * MIB,
        }
    }

    /// The kind as messages name it.
    pub fn name(self) -> &'static str {
        match self {
            InputKind::Scenario => "scenario",
            InputKind::Route => "route",
            InputKind::Track => "track",
            InputKind::Trace => "trace",
            InputKind::Summary => "summary",
            InputKind::Report => "report",
            InputKind::Events => "events",
        }
    }
}

/// Everything a run needs, resolved from a scenario: loaded track and route,
/// the components' configurations, start pose and seeds.
#[derive(Clone, Debug)]
pub struct Setup {
    pub seed: u64,
    pub seeds: Seeds,
    pub control: Control,
    pub track: Track,
    pub route: Route,
    /// The controller's maximum speed where the rig sets it (m/s).
    pub speed: f64,
    /// The waypoint feed rate (m/s): `feed_speed`, else `speed`.
    pub feed_speed: f64,
    pub duration: Duration,
    pub completion_radius_m: f64,
    pub start: TruePose,
    pub agent: u32,
    pub robot: Fake3piConfig,
    pub robotat: RobotatConfig,
    pub firmware: FirmwareConfig,
    pub remote: RemoteSection,
    pub bench: scenario::BenchSection,
    pub verdict_rules: scenario::VerdictRules,
    /// Sees every step as it ends (the live view); `None` for plain runs.
    pub observer: Option<crate::model::observer::StepObserver>,
    /// The Wi-Fi link between the firmware and the rig (virtual clock).
    pub link: crate::model::link::LinkConfig,
}

impl Setup {
    /// Resolves `scenario`: loads the track and route and assembles and
    /// checks the components' configurations.
    pub fn resolve_with(scenario: &Scenario, read: ReadText<'_>) -> Result<Setup, RunError> {
        let f = &scenario.file;
        let invalid = |message: String| {
            RunError::Scenario(ScenarioError::Invalid {
                path: scenario.path.clone(),
                message,
            })
        };
        let at =
            |key: &str, message: String| RunError::Scenario(scenario.locations.error(key, message));
        // Checked at load too; again here for scenarios changed in code.
        if let Some(p) = scenario::check(f).into_iter().next() {
            return Err(at(&p.key, p.message));
        }
        let dir = scenario.path.parent().unwrap_or(Path::new("."));
        let track = match f.track.as_str() {
            "builtin" => Track::builtin(),
            path => {
                load_track(&dir.join(path), read).map_err(|e| at("track", format!("track: {e}")))?
            }
        };
        let route =
            load_route(dir, &f.route, read).map_err(|e| at("route", format!("route: {e}")))?;
        scenario::check_route(&route.points)
            .map_err(|e| at("route", format!("route {}: {e}", f.route)))?;
        let seeds = Seeds::split(f.seed);
        let mut robot = f.robot.model.clone();
        if f.faults.serial != SerialFaults::default() {
            robot.faults = f.faults.serial.clone();
        }
        if f.control == Control::Remote {
            robot.report = ReportMode::Off;
        }
        robot.validate().map_err(|e| invalid(e.to_string()))?;
        let mut firmware = f.firmware.clone();
        firmware.v_max = f.speed;
        let (agent, marker_offset_rad) = match f.control {
            Control::Onboard => (firmware.agent, firmware.marker_offset_rad),
            Control::Remote => (f.remote.agent, f.remote.marker_offset_rad),
        };
        let mut mocap = f.mocap.model.clone();
        if mocap.agents.is_empty() {
            mocap.agents.push(AgentConfig {
                id: agent,
                marker_yaw_offset_rad: marker_offset_rad,
                ..AgentConfig::default()
            });
        }
        let link = link_config(&f.network, &scenario.target, f.control);
        let robotat = RobotatConfig {
            framing: f.mocap.framing,
            greeting: f.mocap.greeting,
            mocap,
            faults: robotat_faults(&f.faults, [link.profile]),
            ..RobotatConfig::default()
        };
        robotat
            .validate()
            .map_err(|e| invalid(format!("mocap: {e}")))?;
        let (p0, p1) = (route.points[0], route.points[1]);
        let along = (p1.y - p0.y).atan2(p1.x - p0.x);
        let mut start = match f.robot.start {
            Some(s) => TruePose {
                x: s.x,
                y: s.y,
                theta: s.theta.unwrap_or(along),
            },
            None => TruePose {
                x: p0.x,
                y: p0.y,
                theta: along,
            },
        };
        if f.control == Control::Remote && f.remote.random_heading {
            start.theta = ChaCha8Rng::seed_from_u64(seeds.runner).random_range(-PI..PI);
        }
        Ok(Setup {
            seed: f.seed,
            seeds,
            control: f.control,
            track,
            route,
            speed: f.speed,
            feed_speed: f.feed_speed.unwrap_or(f.speed),
            duration: Duration::from_secs_f64(f.duration),
            completion_radius_m: f.assertions.completion_radius_m,
            start,
            agent,
            robot,
            robotat,
            firmware,
            remote: f.remote.clone(),
            bench: f.bench.clone(),
            verdict_rules: f.verdict_rules(),
            observer: scenario.observer.clone(),
            link,
        })
    }
}

/// The network a run of `target` meets, as the summary names it: the link's profile, or
/// `bench` for an ESP32's own radio.
pub fn network_name(target: &FirmwareTarget, setup: &Setup) -> &'static str {
    match target {
        FirmwareTarget::Bench => "bench",
        _ => setup.link.profile.name(),
    }
}

/// The link of a run: the scenario's `network.profile`, else modem sleep for firmware on an
/// ESP32 (ESP-IDF apps, `exec:`, bench: ESP-IDF's default for a station) and the ideal network
/// for the reference firmware and the remote PC.
pub fn link_config(
    network: &crate::model::link::NetworkSection,
    target: &FirmwareTarget,
    control: Control,
) -> crate::model::link::LinkConfig {
    use crate::model::link::Profile;
    let default = match (target, control) {
        (_, Control::Remote) | (FirmwareTarget::Reference, _) => Profile::Ideal,
        (FirmwareTarget::Idf(_) | FirmwareTarget::Exec(_) | FirmwareTarget::Bench, _) => {
            Profile::Esp32ModemSleep
        }
    };
    crate::model::link::LinkConfig {
        profile: network.profile.unwrap_or(default),
        beacon_interval: Duration::from_secs_f64(network.beacon_interval_ms / 1000.0),
        dtim_period: network.dtim_period,
        awake_after_packet: Duration::from_secs_f64(network.awake_after_packet_ms / 1000.0),
    }
}

/// The Robotat's faults for a run whose firmwares reach the server over links of `profiles`: the
/// scenario's, with the request latency profile decided by the links when the scenario leaves
/// `faults.robotat.latency_profile` out. The default profile (`lab-2026`) was measured end to end
/// by a client on the lab's network; a modelled Wi-Fi link (any profile but `ideal`) is that
/// network's share for an ESP32 station, so behind one the default is `none` and the network's
/// delay is the link's alone (README, "The Robotat's latency and the Wi-Fi link"). A profile the
/// scenario names is applied as named, on top of any link.
pub fn robotat_faults(
    faults: &scenario::FaultsSection,
    profiles: impl IntoIterator<Item = crate::model::link::Profile>,
) -> fake_robotat::RobotatFaults {
    let mut robotat = faults.robotat.clone();
    if !faults.robotat_latency_profile_given
        && profiles
            .into_iter()
            .any(|p| p != crate::model::link::Profile::Ideal)
    {
        robotat.latency_profile = fake_robotat::LatencyProfile::None;
    }
    robotat
}

/// `route1`…`route3` or a CSV path relative to `dir`.
fn load_route(dir: &Path, spec: &str, read: ReadText<'_>) -> Result<Route, String> {
    if let Some(n) = spec
        .strip_prefix("route")
        .and_then(|n| n.parse::<u8>().ok())
    {
        return Route::builtin(n).ok_or_else(|| format!("no built-in route {n} (1..=3)"));
    }
    let path = dir.join(spec);
    let shown = path.display().to_string();
    let text = read(&path, InputKind::Route).map_err(|source| {
        track::RouteError::Read {
            path: shown.clone(),
            source,
        }
        .to_string()
    })?;
    Route::parse_csv(&text, &shown).map_err(|e| e.to_string())
}

/// A track JSON file, read through `read`, with the track crate's messages.
fn load_track(path: &Path, read: ReadText<'_>) -> Result<Track, track::TrackError> {
    let shown = path.display().to_string();
    let text = read(path, InputKind::Track).map_err(|source| track::TrackError::Read {
        path: shown.clone(),
        source,
    })?;
    Track::parse(&text, &shown)
}

/// The mocap's dead zones for the run's robot, as map cells (10 cm).
pub fn dead_cells(setup: &Setup) -> Vec<(f64, f64, f64)> {
    const CELL_M: f64 = 0.1;
    let mocap = &setup.robotat.mocap;
    if mocap.visibility != fake_robotat::VisibilityMode::Cameras {
        return Vec::new();
    }
    let Some(agent) = mocap.agents.iter().find(|a| a.id == setup.agent) else {
        return Vec::new();
    };
    let map = fake_robotat::VisibilityMap::compute(
        &mocap.cameras,
        &agent.markers,
        agent.marker_height_m,
        CELL_M,
    );
    // dead bands shifted by mocap.band_depth_m: a cell is as the model's cell nearer its edge
    let shift = mocap.band_depth_m;
    map.cells()
        .filter(|(x, y, tracked)| {
            if shift == 0.0 {
                !tracked
            } else {
                !map.is_tracked(*x, fake_robotat::mocap::band_shifted_y(*y, shift))
            }
        })
        .map(|(x, y, _)| (x, y, CELL_M))
        .collect()
}

/// What a robot of a `[[robots]]` scenario runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RobotFirmware {
    Target(FirmwareTarget),
    /// No firmware: the robot stands at its start.
    Parked,
}

/// One robot of a `[[robots]]` scenario, resolved.
pub struct FleetRobot {
    pub name: String,
    pub agent: u32,
    pub address: String,
    pub firmware: RobotFirmware,
    /// The robot's view of the scenario: what its summary is judged by.
    pub scenario: Scenario,
    /// An `idf:` robot's own configuration values (`[robots.sdkconfig]`).
    pub sdkconfig: Vec<(String, String)>,
    pub setup: Setup,
}

/// Resolves every robot of a `[[robots]]` scenario: each robot's view of the scenario
/// ([`scenario::ScenarioFile::for_robot`]) resolved as one robot's, with seeds of its own
/// (split by its name, so adding a robot does not shift another's draws; the Robotat's is
/// the platform's), and one mocap that knows every robot's rigid body.
pub fn resolve_fleet(scenario: &Scenario, read: ReadText<'_>) -> Result<Vec<FleetRobot>, RunError> {
    let f = &scenario.file;
    let at =
        |key: &str, message: String| RunError::Scenario(scenario.locations.error(key, message));
    if let Some(p) = scenario::check(f).into_iter().next() {
        return Err(at(&p.key, p.message));
    }
    let mut robots = Vec::with_capacity(f.robots.len());
    for (i, entry) in f.robots.iter().enumerate() {
        let firmware = match entry.firmware.as_deref() {
            None => RobotFirmware::Target(scenario.target.clone()),
            Some("parked") => RobotFirmware::Parked,
            Some(word) => match word.parse() {
                // an app's folder, like a route, is relative to the scenario
                Ok(FirmwareTarget::Idf(dir)) if dir.is_relative() => {
                    let base = scenario.path.parent().unwrap_or(Path::new("."));
                    RobotFirmware::Target(FirmwareTarget::Idf(base.join(dir)))
                }
                Ok(target) => RobotFirmware::Target(target),
                Err(e) => return Err(at(&format!("robots[{i}].firmware"), e)),
            },
        };
        let mut view = scenario.clone();
        view.file = f.for_robot(i);
        if f.mocap.model.agents.is_empty() {
            // a view's mocap knows its own body only: the others' tracking losses are checked
            // below, against the platform's
            let own = view.file.firmware.agent;
            view.file
                .faults
                .robotat
                .tracking_loss
                .retain(|l| l.agent == own);
        }
        if let RobotFirmware::Target(target) = &firmware {
            view.target = target.clone();
        }
        let mut setup = Setup::resolve_with(&view, read)?;
        let name = &entry.name;
        setup.seeds = Seeds {
            robot: crate::model::seeds::derive(f.seed, &format!("fake-3pi:{name}")),
            runner: crate::model::seeds::derive(f.seed, &format!("hil-runner:{name}")),
            link: crate::model::seeds::derive(f.seed, &format!("wifi-link:{name}")),
            ..setup.seeds
        };
        robots.push(FleetRobot {
            name: name.clone(),
            agent: setup.agent,
            address: entry.address_at(i).unwrap_or_default(),
            firmware,
            sdkconfig: entry
                .sdkconfig
                .iter()
                .filter_map(|(k, v)| Some((k.clone(), scenario::sdkconfig_value(v)?)))
                .collect(),
            scenario: view,
            setup,
        });
    }
    // one mocap for the platform: every robot's rigid body
    let mut mocap = f.mocap.model.clone();
    if mocap.agents.is_empty() {
        // each robot's rigid body at the marker height its own view gave it
        // (`robots[i].marker_height_m`)
        let default = AgentConfig::default();
        mocap.agents = robots
            .iter()
            .map(|r| AgentConfig {
                id: r.agent,
                marker_yaw_offset_rad: r.setup.firmware.marker_offset_rad,
                marker_height_m: r
                    .setup
                    .robotat
                    .mocap
                    .agents
                    .iter()
                    .find(|a| a.id == r.agent)
                    .map_or(default.marker_height_m, |a| a.marker_height_m),
                ..default.clone()
            })
            .collect();
    }
    for (i, r) in robots.iter().enumerate() {
        if !mocap.agents.iter().any(|a| a.id == r.agent) {
            return Err(at(
                &format!("robots[{i}]"),
                format!(
                    "robot {:?} carries rigid body {}, which [[mocap.agents]] does not define",
                    r.name, r.agent
                ),
            ));
        }
    }
    let agents: Vec<u32> = robots.iter().map(|r| r.agent).collect();
    // one server for the platform: behind any robot's modelled Wi-Fi link, the default latency
    // profile is that link's (`robotat_faults`)
    let faults = robotat_faults(&f.faults, robots.iter().map(|r| r.setup.link.profile));
    if let Some(first) = robots.first() {
        let platform = RobotatConfig {
            mocap: mocap.clone(),
            faults: faults.clone(),
            ..first.setup.robotat.clone()
        };
        platform.validate().map_err(|e| {
            RunError::Scenario(ScenarioError::Invalid {
                path: scenario.path.clone(),
                message: format!("mocap: {e}"),
            })
        })?;
    }
    for r in &mut robots {
        r.setup.robotat.mocap = mocap.clone();
        r.setup.robotat.faults = faults.clone();
        // car-following: the others' rigid bodies, and the Obelisco on the built-in track
        let firmware = &mut r.setup.firmware;
        if firmware.keep_distance_m > 0.0 {
            if firmware.neighbours.is_empty() {
                firmware.neighbours = agents.iter().copied().filter(|&a| a != r.agent).collect();
            }
            if f.track == "builtin" && firmware.roundabout.is_none() {
                firmware.roundabout = Some(robotat_firmware::following::Roundabout::default());
            }
        }
    }
    Ok(robots)
}
