//! The scenario file's format: [`ScenarioFile`] and its sections, each with
//! its defaults. Sections embed the components' own serde config structs, so
//! every key a component documents is a scenario key.

use fake_robotat::{Framing, MocapConfig, RobotatFaults};
use robotat_firmware::control::{Geometry, PidGains};
use robotat_firmware::FirmwareConfig;
use serde::{Deserialize, Serialize};

use crate::model::console::{ConsoleExpectation, ConsoleFailOn};
use crate::model::target::ClockKind;

/// A scenario file, deserialised.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioFile {
    /// Run seed; every component's seed is split from it.
    pub seed: u64,
    /// Longest simulated run, in seconds.
    pub duration: f64,
    /// The controller's maximum linear speed (m/s) where the rig sets it: the
    /// reference firmware's `v_max` and the remote PC's (SPEC §9's 0.2 and
    /// 0.7 m/s). A C app's own compiled-in maximum is what it is.
    pub speed: f64,
    /// Waypoint feed rate (m/s): one waypoint every spacing / feed_speed
    /// seconds. Default: `speed`.
    pub feed_speed: Option<f64>,
    /// Who runs the controller: the firmware on board, or the runner as the
    /// remote PC of SPEC §9.
    pub control: Control,
    /// `"virtual"` or `"real"`; default: virtual for the reference firmware
    /// and `idf:` apps, real for `exec:` and `bench` (which cannot run on
    /// the virtual clock). `--clock` overrides it.
    pub clock: Option<ClockKind>,
    /// `"builtin"` or a path to a track JSON file (relative to the scenario).
    pub track: String,
    /// `"route1"`…`"route3"` or a path to a route CSV (relative to the scenario).
    pub route: String,
    pub robot: RobotSection,
    /// The reference firmware's configuration (`robotat_firmware::FirmwareConfig`).
    pub firmware: FirmwareConfig,
    pub mocap: MocapSection,
    pub faults: FaultsSection,
    /// The Wi-Fi link between the firmware and the rig ([`crate::model::link`]): `profile` and the
    /// access point's beacon timing.
    pub network: crate::model::link::NetworkSection,
    pub remote: RemoteSection,
    pub bench: BenchSection,
    pub assertions: Assertions,
    /// `[[expect]]`: lines the firmware's console must show ([`crate::model::console`]).
    pub expect: Vec<ConsoleExpectation>,
    /// `[[fail_on]]`: lines that fail the run wherever they appear on the console.
    pub fail_on: Vec<ConsoleFailOn>,
    /// The robot is lost once it has been more than `lost_distance_m` off the
    /// route for this long (s); the run then ends (`verdict = "lost"`).
    pub lost_after_s: f64,
    /// How far off the route counts as off it (m).
    pub lost_distance_m: f64,
    /// No progress along the route for this long (s) while waypoints are
    /// fed ahead ends the run (`verdict = "stalled"`).
    pub stall_after_s: f64,
    /// What `hil-runner search` may vary ([`crate::drive::search::SearchSpace`]).
    pub search: crate::model::search_space::SearchSpace,
    /// `[[robots]]`: many robots on one platform ([`super::fleet`]); empty: one robot.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<super::fleet::RobotEntry>,
    /// The world's bodies and near misses (robots meet only in a `[[robots]]` scenario).
    pub world: super::fleet::WorldSection,
}

/// The rules of the verdict that can end a run early ([`crate::model::verdict`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerdictRules {
    pub lost_after_s: f64,
    pub lost_distance_m: f64,
    pub stall_after_s: f64,
}

impl Default for VerdictRules {
    fn default() -> Self {
        VerdictRules {
            lost_after_s: 5.0,
            lost_distance_m: 0.5,
            stall_after_s: 10.0,
        }
    }
}

impl ScenarioFile {
    /// The verdict's rules this scenario sets.
    pub fn verdict_rules(&self) -> VerdictRules {
        VerdictRules {
            lost_after_s: self.lost_after_s,
            lost_distance_m: self.lost_distance_m,
            stall_after_s: self.stall_after_s,
        }
    }
}

impl Default for ScenarioFile {
    fn default() -> Self {
        ScenarioFile {
            seed: 1,
            duration: 120.0,
            speed: 0.7,
            feed_speed: None,
            control: Control::Onboard,
            clock: None,
            track: "builtin".into(),
            route: "route1".into(),
            robot: RobotSection::default(),
            firmware: FirmwareConfig::default(),
            mocap: MocapSection::default(),
            faults: FaultsSection::default(),
            network: crate::model::link::NetworkSection::default(),
            remote: RemoteSection::default(),
            bench: BenchSection::default(),
            assertions: Assertions::default(),
            expect: Vec::new(),
            fail_on: Vec::new(),
            lost_after_s: VerdictRules::default().lost_after_s,
            lost_distance_m: VerdictRules::default().lost_distance_m,
            stall_after_s: VerdictRules::default().stall_after_s,
            search: crate::model::search_space::SearchSpace::default(),
            robots: Vec::new(),
            world: super::fleet::WorldSection::default(),
        }
    }
}

/// Where the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Control {
    /// The firmware under test drives (EKF, controller on the ESP32).
    Onboard,
    /// The runner plays the PC controller over the Robotat and agent ports.
    Remote,
}

/// The robot: fake-3pi's configuration plus where it starts.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RobotSection {
    /// Start pose in the world frame; default: the route's first point,
    /// facing along the route.
    pub start: Option<StartPose>,
    /// fake-3pi's own keys (edition, geometry, report mode, …). Its `faults`
    /// come from the scenario's `[faults.serial]`.
    #[serde(flatten)]
    pub model: fake_3pi::Fake3piConfig,
}

impl<'de> Deserialize<'de> for RobotSection {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut table = toml::Table::deserialize(d)?;
        let start = take::<StartPose, D>(&mut table, "start")?;
        let model = rest::<fake_3pi::Fake3piConfig, D>(table, "robot")?;
        Ok(RobotSection { start, model })
    }
}

/// Takes `key` out of `table` and deserialises it.
fn take<'de, T: serde::de::DeserializeOwned, D: serde::Deserializer<'de>>(
    table: &mut toml::Table,
    key: &str,
) -> Result<Option<T>, D::Error> {
    table
        .remove(key)
        .map(|v| v.try_into::<T>())
        .transpose()
        .map_err(|e| serde::de::Error::custom(format!("{key}: {}", e.message())))
}

/// Deserialises what is left of a section into a component's config, so its
/// `deny_unknown_fields` still catches misspelt keys (serde's `flatten` would
/// let them through).
fn rest<'de, T: serde::de::DeserializeOwned, D: serde::Deserializer<'de>>(
    table: toml::Table,
    section: &str,
) -> Result<T, D::Error> {
    toml::Value::Table(table)
        .try_into::<T>()
        .map_err(|e| serde::de::Error::custom(format!("[{section}]: {}", e.message())))
}

/// A start pose (metres, radians).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    pub x: f64,
    pub y: f64,
    /// Heading; default: along the route.
    pub theta: Option<f64>,
}

/// Motion capture: fake-robotat's reply framing plus its mocap model
/// (cameras, frame rate, noise, untracked mode, agents and their markers).
#[derive(Clone, Debug, Serialize)]
pub struct MocapSection {
    pub framing: Framing,
    /// Whether the Robotat greets each connection (`RobotatConfig::greeting`, SPEC §3a).
    pub greeting: bool,
    #[serde(flatten)]
    pub model: MocapConfig,
}

impl<'de> Deserialize<'de> for MocapSection {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut table = toml::Table::deserialize(d)?;
        let framing = take::<Framing, D>(&mut table, "framing")?;
        let greeting = take::<bool, D>(&mut table, "greeting")?;
        let model = rest::<MocapConfig, D>(table, "mocap")?;
        Ok(MocapSection {
            framing: framing.unwrap_or_default(),
            greeting: greeting.unwrap_or(fake_robotat::RobotatConfig::default().greeting),
            model,
        })
    }
}

impl Default for MocapSection {
    fn default() -> Self {
        let robotat = fake_robotat::RobotatConfig::default();
        MocapSection {
            framing: robotat.framing,
            greeting: robotat.greeting,
            model: robotat.mocap,
        }
    }
}

/// Fault schedules, applied at the adapters and counted in the summary.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsSection {
    /// Robotat link: latency, jitter, dropped replies, resets, stalls.
    pub robotat: RobotatFaults,
    /// Whether the scenario (its file or a `--set`) names `faults.robotat.latency_profile`;
    /// when it does not, the run's Wi-Fi link decides the profile
    /// ([`crate::model::setup::robotat_faults`]).
    #[serde(skip)]
    pub robotat_latency_profile_given: bool,
    /// Serial link: fake-3pi's byte loss, splitting, …
    pub serial: fake_3pi::SerialFaults,
}

/// The remote PC controller of SPEC §9.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RemoteSection {
    /// The rigid body the PC asks the Robotat for (the toolboxes ask ids 1–100).
    pub agent: u32,
    /// Subtracted from the body yaw to get the robot heading.
    pub marker_offset_rad: f64,
    /// One control loop (read pose, compute, send wheel speeds) every `loop_ms`.
    pub loop_ms: u64,
    /// The PC reads the pose reply this long after its request (the
    /// toolboxes poll for it).
    pub pose_read_ms: u64,
    /// Time for a wheel command to reach the robot (TCP to the agent, WiFi,
    /// the robot's serial link).
    pub command_latency_ms: u64,
    /// Exponential-approach PID gains; default: the published simulation's.
    pub pid: PidGains,
    /// The drive geometry the PC assumes.
    pub geometry: Geometry,
    /// Wheel speeds are clamped to ±this (rpm), as the toolboxes do.
    pub clamp_rpm: f64,
    /// Start with a heading drawn uniformly from [−π, π) (seeded).
    pub random_heading: bool,
}

impl Default for RemoteSection {
    fn default() -> Self {
        RemoteSection {
            agent: 1,
            marker_offset_rad: 0.0,
            loop_ms: 300,
            pose_read_ms: 60,
            command_latency_ms: 50,
            pid: PidGains::published_sim(),
            geometry: Geometry::default(),
            clamp_rpm: 800.0,
            random_heading: true,
        }
    }
}

/// Where the rig listens when the firmware is a real ESP32 on the bench.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchSection {
    /// Address the fake Robotat binds (the lab server's address on the bench LAN).
    pub robotat_bind: String,
    /// The ESP32's waypoint server.
    pub waypoints: String,
    /// Address the telemetry monitor binds (the monitor PC's).
    pub telemetry_bind: String,
    /// Serial device wired to the ESP32's UART2 (fake-3pi's side).
    pub serial: String,
    /// How long to wait for the ESP32 to connect, in seconds.
    pub wait_s: f64,
    /// The ESP32's USB console (its UART0, e.g. `/dev/ttyUSB1`), read for `[[expect]]` and
    /// `[[fail_on]]`; none: the bench run records no console.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub console: Option<String>,
    /// The console's baud rate (ESP-IDF's default 115200).
    pub console_baud: u32,
}

impl Default for BenchSection {
    fn default() -> Self {
        BenchSection {
            robotat_bind: "192.168.50.200:1883".into(),
            waypoints: "192.168.50.100:5005".into(),
            telemetry_bind: "192.168.50.116:8888".into(),
            serial: "/dev/ttyUSB0".into(),
            wait_s: 60.0,
            console: None,
            console_baud: 115_200,
        }
    }
}

/// Pass/fail limits. A limit left out is not checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Assertions {
    /// Largest cross-track error allowed (m).
    pub max_cross_track_m: Option<f64>,
    /// Largest mean cross-track error allowed (m).
    pub mean_cross_track_m: Option<f64>,
    /// Smallest mean cross-track error required (m): for scenarios that
    /// reproduce a degradation.
    pub min_mean_cross_track_m: Option<f64>,
    /// The robot must reach the route's end.
    pub completed: Option<bool>,
    /// Most lane departures allowed.
    pub max_lane_departures: Option<u64>,
    /// How near the route's last point counts as reaching it (m).
    pub completion_radius_m: f64,
    /// Most contacts between robots allowed (`[[robots]]` scenarios; default 0): more fails
    /// the run with verdict `collided`.
    pub max_collisions: u64,
}

impl Default for Assertions {
    fn default() -> Self {
        Assertions {
            max_cross_track_m: None,
            mean_cross_track_m: None,
            min_mean_cross_track_m: None,
            completed: None,
            max_lane_departures: None,
            completion_radius_m: 0.15,
            max_collisions: 0,
        }
    }
}
