//! Configuration of the fake Robotat server, as a scenario TOML section gives it.
//!
//! Every struct deserialises with `#[serde(default, deny_unknown_fields)]`, and its
//! `Default` is the documented default, so `[robotat]` in a scenario maps straight here.

use serde::{Deserialize, Serialize};

use crate::camera::CameraLayout;

/// Everything the server core needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotatConfig {
    /// How replies are framed (SPEC §3); default `array`.
    pub framing: Framing,
    /// Cameras, bodies, frame rate, noise.
    pub mocap: MocapConfig,
    /// Reply latency, drops, resets, stalls.
    pub faults: RobotatFaults,
    /// Largest request the server buffers on one connection before closing it (64 KiB).
    pub max_request_bytes: usize,
    /// Most connections served at once (128: the lab's 20 agents several times over). A
    /// connection beyond it takes the place of the client idle the longest (idle ≥ 1 s), or
    /// is refused when every client is active; both are counted.
    pub max_connections: usize,
    /// A client that sends nothing for this long is disconnected (counted as `timed_out`);
    /// default 120 s, far above any polling client's period.
    pub idle_timeout_ms: u64,
    /// Whether a new connection is first sent [`GREETING`] (52 bytes, no line terminator), as
    /// the lab's server does (SPEC §3a). Default true ([`RobotatConfig::before_2026`]: false).
    pub greeting: bool,
}

/// What the lab's server sends on accept (SPEC §3a): 52 bytes, no line terminator. A client
/// that sends its first request without draining it reads it glued in front of the reply.
pub const GREETING: &[u8; 52] = b"Connected to the Robotat server... Type EXIT to stop";

impl Default for RobotatConfig {
    fn default() -> Self {
        RobotatConfig {
            framing: Framing::Array,
            mocap: MocapConfig::default(),
            faults: RobotatFaults::default(),
            max_request_bytes: 64 * 1024,
            max_connections: 128,
            idle_timeout_ms: 120_000,
            greeting: true,
        }
    }
}

impl RobotatConfig {
    /// The server as the rig modelled it before the 2026 measurements (SPEC §3a) became the
    /// defaults: no greeting, never-tracked rows of zeros, every camera frame published (the
    /// default frame rate), no modelled request latency. Everything else is the default.
    pub fn before_2026() -> RobotatConfig {
        let now = RobotatConfig::default();
        RobotatConfig {
            greeting: false,
            mocap: MocapConfig {
                never_tracked: NeverTracked::Zeros,
                pose_rate_hz: now.mocap.frame_rate_hz,
                ..now.mocap
            },
            faults: RobotatFaults {
                latency_profile: LatencyProfile::None,
                ..now.faults
            },
            ..now
        }
    }
}

/// Reply framing: a bare array (MATLAB/Python toolboxes) or `{"data":[…]}` (field firmware).
pub use robot_wire::Framing;

/// The motion-capture model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MocapConfig {
    /// Camera layout, inline or as a path to a layout file (relative to the working
    /// directory); default: `fixtures/cameras.toml` ([`CameraLayout::builtin`]).
    #[serde(deserialize_with = "layout_or_path")]
    pub cameras: CameraLayout,
    /// Frames per second (180 nominal, at most 250).
    pub frame_rate_hz: f64,
    /// How often the server publishes a new pose (Hz): a request is answered from the latest
    /// camera frame at or before the latest publication instant `k / pose_rate_hz` (a fixed
    /// grid from t = 0). The lab's server changes its poses at about 82 Hz (SPEC §3a). At or
    /// above `frame_rate_hz`, every frame is published. Default 82 (before 2026: 180).
    pub pose_rate_hz: f64,
    /// Per-frame measurement noise.
    pub noise: MocapNoise,
    /// What an untracked body's reply holds.
    pub untracked: UntrackedMode,
    /// The row of a body that was never tracked (in `freeze` mode) and of an id the scenario
    /// does not define. Default `identity`, the lab's (before 2026: `zeros`).
    pub never_tracked: NeverTracked,
    /// How tracking is decided.
    pub visibility: VisibilityMode,
    /// Extra dead zones (polygons in platform metres) added to the camera model.
    pub dead_zones: Vec<DeadZone>,
    /// The rigid bodies the server knows.
    pub agents: Vec<AgentConfig>,
    /// How much deeper (+) or shallower (−) than the camera model's the dead bands along the
    /// top and bottom edges are (m): a pose is tracked when the camera model tracks it this much
    /// nearer its edge (y + sign(y) · band_depth_m). For testing against the lab's worst and
    /// best case (README, "The camera model against the lab"). Default 0.
    pub band_depth_m: f64,
    /// Whether the other defined bodies stand in the lines of sight (their body, electronics
    /// stack and markers; README, "Many bodies"). Default true; no effect with one body.
    pub occlusion: bool,
}

impl Default for MocapConfig {
    fn default() -> Self {
        MocapConfig {
            cameras: CameraLayout::builtin(),
            frame_rate_hz: 180.0,
            pose_rate_hz: 82.0,
            noise: MocapNoise::default(),
            untracked: UntrackedMode::Freeze,
            never_tracked: NeverTracked::Identity,
            visibility: VisibilityMode::Cameras,
            dead_zones: Vec::new(),
            agents: Vec::new(),
            band_depth_m: 0.0,
            occlusion: true,
        }
    }
}

/// Reads `cameras = "path/to/cameras.toml"` or an inline layout table.
fn layout_or_path<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> Result<CameraLayout, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum LayoutOrPath {
        Path(std::path::PathBuf),
        Layout(CameraLayout),
    }
    match LayoutOrPath::deserialize(deserializer)? {
        LayoutOrPath::Path(path) => CameraLayout::load(&path).map_err(serde::de::Error::custom),
        LayoutOrPath::Layout(layout) => Ok(layout),
    }
}

/// Gaussian noise drawn once per frame and body (SPEC §2: 0.1 mm, 0.5°).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MocapNoise {
    /// Standard deviation of x, y and z, in millimetres.
    pub position_sigma_mm: f64,
    /// Standard deviation of the yaw, in degrees.
    pub yaw_sigma_deg: f64,
}

impl Default for MocapNoise {
    fn default() -> Self {
        MocapNoise {
            position_sigma_mm: 0.1,
            yaw_sigma_deg: 0.5,
        }
    }
}

impl MocapNoise {
    /// No noise at all: replies carry the true pose.
    pub const OFF: MocapNoise = MocapNoise {
        position_sigma_mm: 0.0,
        yaw_sigma_deg: 0.0,
    };
}

/// What the server replies for a body it does not track (the real behaviour is unknown).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UntrackedMode {
    /// The last tracked pose (zeros if the body was never tracked).
    #[default]
    Freeze,
    /// Seven zeros.
    Zeros,
    /// No reply at all to a request naming the body.
    Silent,
}

/// The row the server answers for an id it has no pose of (default: [`MocapConfig::default`]'s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NeverTracked {
    /// Seven zeros.
    Zeros,
    /// The identity pose at the origin, `[0,-0,0,1,0,-0,0]`, as the lab's server answers
    /// (SPEC §3a; the reply encoder prints −0 as `0`).
    Identity,
}

impl NeverTracked {
    /// The seven numbers of the row.
    pub fn row(self) -> [f64; 7] {
        match self {
            NeverTracked::Zeros => [0.0; 7],
            NeverTracked::Identity => [0.0, -0.0, 0.0, 1.0, 0.0, -0.0, 0.0],
        }
    }
}

/// How the server decides whether a body is tracked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VisibilityMode {
    /// From the camera layout and marker layout (plus `dead_zones`).
    #[default]
    Cameras,
    /// Every body is always tracked, except inside `dead_zones`.
    Everywhere,
}

/// A polygon (platform metres) inside which no body is tracked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeadZone {
    pub polygon: Vec<[f64; 2]>,
}

impl DeadZone {
    /// Even-odd point-in-polygon test.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let n = self.polygon.len();
        let mut inside = false;
        for i in 0..n {
            let [xi, yi] = self.polygon[i];
            let [xj, yj] = self.polygon[(i + n - 1) % n];
            if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
                inside = !inside;
            }
        }
        inside
    }
}

/// One rigid body (robot) the server reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AgentConfig {
    /// Rigid-body id clients ask for (positive).
    pub id: u32,
    /// Markers on the robot; TOML `3`, `4` or `[[x, y], …]` in the robot frame (metres).
    pub markers: MarkerLayout,
    /// Height of the markers above the platform; the reported z.
    pub marker_height_m: f64,
    /// Marker body yaw minus robot heading (the field firmware subtracts 3.2 rad).
    pub marker_yaw_offset_rad: f64,
    /// Radius of the robot's body, a vertical cylinder standing on the platform, as it hides
    /// other bodies' markers (Pololu 3pi+: diameter 97 mm, SPEC §5).
    pub body_radius_m: f64,
    /// Height of that cylinder (3pi+: 39 mm, SPEC §5).
    pub body_height_m: f64,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            id: 1,
            markers: MarkerLayout::Four,
            marker_height_m: 0.06,
            marker_yaw_offset_rad: 0.0,
            body_radius_m: 0.0485,
            body_height_m: 0.039,
        }
    }
}

/// Marker positions on the robot, in the robot frame (x forward, metres).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MarkerRepr", into = "MarkerRepr")]
pub enum MarkerLayout {
    /// The robot's first, three-marker layout.
    Three,
    /// The current four-marker layout (the three plus one).
    #[default]
    Four,
    /// Explicit positions.
    Custom(Vec<[f64; 2]>),
}

/// Standard three-marker layout: an asymmetric triangle on the 97 mm 3pi+ top plate.
const THREE_MARKERS: [[f64; 2]; 3] = [[0.035, 0.0], [-0.022, 0.030], [-0.025, -0.022]];
/// The fourth marker added to the three.
const FOURTH_MARKER: [f64; 2] = [0.008, -0.036];

impl MarkerLayout {
    /// Marker positions in the robot frame.
    pub fn positions(&self) -> Vec<[f64; 2]> {
        match self {
            MarkerLayout::Three => THREE_MARKERS.to_vec(),
            MarkerLayout::Four => {
                let mut markers = THREE_MARKERS.to_vec();
                markers.push(FOURTH_MARKER);
                markers
            }
            MarkerLayout::Custom(markers) => markers.clone(),
        }
    }
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum MarkerRepr {
    Count(u32),
    Positions(Vec<[f64; 2]>),
}

impl TryFrom<MarkerRepr> for MarkerLayout {
    type Error = String;
    fn try_from(repr: MarkerRepr) -> Result<Self, String> {
        match repr {
            MarkerRepr::Count(3) => Ok(MarkerLayout::Three),
            MarkerRepr::Count(4) => Ok(MarkerLayout::Four),
            MarkerRepr::Count(n) => Err(format!(
                "markers = {n}: the standard layouts are 3 and 4 (or give positions)"
            )),
            MarkerRepr::Positions(p) if p.len() < 3 => Err(format!(
                "markers: {} positions given, a rigid body needs at least 3",
                p.len()
            )),
            MarkerRepr::Positions(p) => Ok(MarkerLayout::Custom(p)),
        }
    }
}

impl From<MarkerLayout> for MarkerRepr {
    fn from(layout: MarkerLayout) -> Self {
        match layout {
            MarkerLayout::Three => MarkerRepr::Count(3),
            MarkerLayout::Four => MarkerRepr::Count(4),
            MarkerLayout::Custom(p) => MarkerRepr::Positions(p),
        }
    }
}

/// Faults applied to replies (ARCHITECTURE: faults are data).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotatFaults {
    /// The request latency model ([`LatencyProfile`]); `latency_ms` and `jitter_ms` add to it.
    /// Default `lab-2026`, the lab's network as measured (before 2026: `none`).
    pub latency_profile: LatencyProfile,
    /// Fixed delay added to every reply (on top of the profile's).
    pub latency_ms: f64,
    /// Extra delay, uniform in `[0, jitter_ms]`, drawn per reply (on top of the profile's).
    pub jitter_ms: f64,
    /// Probability that a reply is dropped.
    pub drop_probability: f64,
    /// Probability that a request makes the server reset the connection.
    pub reset_probability: f64,
    /// Windows during which no request gets a reply.
    pub stalls: Vec<StallWindow>,
    /// Identity swap: two bodies whose true positions are at most this far apart (m) may have
    /// their observations exchanged at a frame. Default 0 (off).
    pub swap_within_m: f64,
    /// Probability, per frame and pair of bodies that near, that their observations are
    /// exchanged for that frame. Default 0 (off).
    pub swap_probability: f64,
    /// Windows during which one body is untracked whatever the cameras see.
    pub tracking_loss: Vec<TrackingLoss>,
    /// Windows during which the motion-capture software is not running: the server still
    /// accepts and answers, every row frozen garbage (SPEC §3a: values like 9.083e+223).
    pub mocap_down: Vec<StallWindow>,
    /// Probability, per tracked body in a reply, that its row comes back tilted by
    /// `tilt_deg` about a horizontal axis (drawn per row): a pose no robot on the floor has,
    /// which clients reject past 30° (SPEC §3a: "clients reject poses tilted more than 30°").
    /// Default 0 (off).
    pub tilt_probability: f64,
    /// How far a tilted row leans from the vertical, in degrees, (0, 180]. Default 45.
    pub tilt_deg: f64,
}

impl Default for RobotatFaults {
    fn default() -> Self {
        RobotatFaults {
            latency_profile: LatencyProfile::Lab2026,
            latency_ms: 0.0,
            jitter_ms: 0.0,
            drop_probability: 0.0,
            reset_probability: 0.0,
            stalls: Vec::new(),
            swap_within_m: 0.0,
            swap_probability: 0.0,
            tracking_loss: Vec::new(),
            mocap_down: Vec::new(),
            tilt_probability: 0.0,
            tilt_deg: DEFAULT_TILT_DEG,
        }
    }
}

/// [`RobotatFaults::tilt_deg`]'s default: well past the clients' 30° (SPEC §3a).
pub const DEFAULT_TILT_DEG: f64 = 45.0;

/// The request latency on the lab's network as a model (SPEC §3a; README, "Latency"). The
/// delay of a reply naming `n` ids is `base_ms + per_id_ms · (n − 1)`, plus a lognormal body of
/// median `body_median_ms` and log-spread `body_sigma`, plus, with probability `tail_probability`,
/// a heavy-tail delay log-uniform in `[tail_min_ms, tail_max_ms]`. (Default: [`RobotatFaults::default`]'s.)
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LatencyProfile {
    /// No modelled latency: only `latency_ms` and `jitter_ms`.
    #[serde(rename = "none")]
    None,
    /// The lab's network in an ordinary session (one id: min ≈ 1.9 ms, p50 2.6 ms, p95 4.2 ms;
    /// six ids: p50 3.7 ms, p95 5.3 ms, max ≈ 34–38 ms in 10 000 requests).
    #[serde(rename = "lab-2026")]
    Lab2026,
    /// The degraded session of the same study (six ids: p50 3.7 ms, p95 20–30 ms, max ≈ 730 ms).
    #[serde(rename = "lab-2026-degraded")]
    Lab2026Degraded,
}

/// The parameters of a [`LatencyProfile`] (milliseconds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatencyModel {
    pub base_ms: f64,
    pub per_id_ms: f64,
    pub body_median_ms: f64,
    pub body_sigma: f64,
    pub tail_probability: f64,
    pub tail_min_ms: f64,
    pub tail_max_ms: f64,
}

impl LatencyProfile {
    /// The model's parameters; `None` for no modelled latency.
    pub fn model(self) -> Option<LatencyModel> {
        let lab = LatencyModel {
            base_ms: 1.8,
            per_id_ms: 0.22,
            body_median_ms: 0.8,
            body_sigma: 0.64,
            tail_probability: 0.005,
            tail_min_ms: 5.0,
            tail_max_ms: 34.0,
        };
        match self {
            LatencyProfile::None => None,
            LatencyProfile::Lab2026 => Some(lab),
            LatencyProfile::Lab2026Degraded => Some(LatencyModel {
                tail_probability: 0.06,
                tail_min_ms: 10.0,
                tail_max_ms: 730.0,
                ..lab
            }),
        }
    }
}

impl LatencyModel {
    /// The delay of a reply naming `ids` ids, from three draws: `normal` standard normal,
    /// `tail` and `tail_size` uniform in [0, 1).
    pub fn delay_ms(&self, ids: usize, normal: f64, tail: f64, tail_size: f64) -> f64 {
        let body = self.body_median_ms * (self.body_sigma * normal).exp();
        let heavy = if tail < self.tail_probability {
            self.tail_min_ms * (self.tail_max_ms / self.tail_min_ms).powf(tail_size)
        } else {
            0.0
        };
        self.base_ms + self.per_id_ms * ids.saturating_sub(1) as f64 + body + heavy
    }
}

/// `[start_s, end_s)` of frame time: body `agent` is untracked in this window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackingLoss {
    pub agent: u32,
    pub start_s: f64,
    pub end_s: f64,
}

impl TrackingLoss {
    /// Whether the window holds frame time `t_s` for body `id`.
    pub fn covers(&self, id: u32, t_s: f64) -> bool {
        self.agent == id && self.start_s <= t_s && t_s < self.end_s
    }
}

/// `[start_s, end_s)`: requests arriving in this window get no reply.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StallWindow {
    pub start_s: f64,
    pub end_s: f64,
}

/// A configuration the core cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("agent id {0} is defined twice")]
    DuplicateAgent(u32),
    #[error("agent id 0 is not allowed: rigid-body ids are positive")]
    ZeroAgentId,
    #[error("frame_rate_hz = {0}: must be in (0, 250]")]
    FrameRate(f64),
    #[error("pose_rate_hz = {0}: must be in (0, 250]")]
    PoseRate(f64),
    #[error("tilt_deg = {0}: must be in (0, 180] degrees")]
    TiltDeg(f64),
    #[error("mocap_down window [{start_s}, {end_s}) is empty or reversed")]
    MocapDown { start_s: f64, end_s: f64 },
    #[error("{name} = {value}: must be a probability in [0, 1]")]
    Probability { name: &'static str, value: f64 },
    #[error("{name} = {value}: must be finite and not negative")]
    Negative { name: &'static str, value: f64 },
    #[error("stall window [{start_s}, {end_s}) is empty or reversed")]
    Stall { start_s: f64, end_s: f64 },
    #[error("tracking_loss window [{start_s}, {end_s}) of agent {agent} is empty or reversed")]
    TrackingLoss {
        agent: u32,
        start_s: f64,
        end_s: f64,
    },
    #[error("tracking_loss names agent {0}, which is not defined")]
    TrackingLossAgent(u32),
    #[error("max_request_bytes = {0}: must be at least 64")]
    RequestCap(usize),
    #[error("max_connections = 0: must be at least 1")]
    NoConnections,
    #[error("idle_timeout_ms = {0}: must be at least 100")]
    IdleTimeout(u64),
    #[error("camera layout: {0}")]
    Cameras(String),
}

impl RobotatConfig {
    /// Checks the values the types cannot.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mocap = &self.mocap;
        if !(mocap.frame_rate_hz > 0.0 && mocap.frame_rate_hz <= 250.0) {
            return Err(ConfigError::FrameRate(mocap.frame_rate_hz));
        }
        if !(mocap.pose_rate_hz > 0.0 && mocap.pose_rate_hz <= 250.0) {
            return Err(ConfigError::PoseRate(mocap.pose_rate_hz));
        }
        let mut ids: Vec<u32> = mocap.agents.iter().map(|a| a.id).collect();
        ids.sort_unstable();
        if ids.first() == Some(&0) {
            return Err(ConfigError::ZeroAgentId);
        }
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(ConfigError::DuplicateAgent(w[0]));
        }
        let faults = &self.faults;
        let bodies = mocap.agents.iter().flat_map(|a| {
            [
                ("body_radius_m", a.body_radius_m),
                ("body_height_m", a.body_height_m),
            ]
        });
        for (name, value) in [
            ("latency_ms", faults.latency_ms),
            ("jitter_ms", faults.jitter_ms),
            ("swap_within_m", faults.swap_within_m),
            ("position_sigma_mm", mocap.noise.position_sigma_mm),
            ("yaw_sigma_deg", mocap.noise.yaw_sigma_deg),
        ]
        .into_iter()
        .chain(bodies)
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ConfigError::Negative { name, value });
            }
        }
        for (name, value) in [
            ("drop_probability", faults.drop_probability),
            ("reset_probability", faults.reset_probability),
            ("swap_probability", faults.swap_probability),
            ("tilt_probability", faults.tilt_probability),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(ConfigError::Probability { name, value });
            }
        }
        for s in &faults.stalls {
            if !(s.start_s.is_finite() && s.end_s.is_finite() && s.start_s < s.end_s) {
                return Err(ConfigError::Stall {
                    start_s: s.start_s,
                    end_s: s.end_s,
                });
            }
        }
        if !(faults.tilt_deg > 0.0 && faults.tilt_deg <= 180.0) {
            return Err(ConfigError::TiltDeg(faults.tilt_deg));
        }
        for w in &faults.mocap_down {
            if !(w.start_s.is_finite() && w.end_s.is_finite() && w.start_s < w.end_s) {
                return Err(ConfigError::MocapDown {
                    start_s: w.start_s,
                    end_s: w.end_s,
                });
            }
        }
        for l in &faults.tracking_loss {
            if !(l.start_s.is_finite() && l.end_s.is_finite() && l.start_s < l.end_s) {
                return Err(ConfigError::TrackingLoss {
                    agent: l.agent,
                    start_s: l.start_s,
                    end_s: l.end_s,
                });
            }
            if ids.binary_search(&l.agent).is_err() {
                return Err(ConfigError::TrackingLossAgent(l.agent));
            }
        }
        if self.max_request_bytes < 64 {
            return Err(ConfigError::RequestCap(self.max_request_bytes));
        }
        if self.max_connections == 0 {
            return Err(ConfigError::NoConnections);
        }
        if self.idle_timeout_ms < 100 {
            return Err(ConfigError::IdleTimeout(self.idle_timeout_ms));
        }
        mocap.cameras.validate().map_err(ConfigError::Cameras)
    }
}
