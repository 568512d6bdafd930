//! `trace.jsonl`: one JSON line per run step — true pose, mocap reply (or
//! drop / untracked), odometry report, wheel command, firmware telemetry,
//! waypoint fed and events. Deterministic on the virtual clock; read back
//! ([`read_jsonl`]) by `hil-runner view`.

use std::io::Write;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use robot_wire::Telemetry;

/// One step of a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TraceStep {
    /// Run time (s).
    pub t: f64,
    /// The robot this step is of (several robots only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// True pose x, y, θ (world frame).
    pub pose: [f64; 3],
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub mocap: Vec<MocapRecord>,
    /// Odometry report as fake-3pi sent it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub odometry: Option<String>,
    /// Wheel command (left, right rpm) fake-3pi accepted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel: Option<[f32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub telemetry: Option<Telemetry>,
    /// Waypoint fed to the firmware (x, y).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub waypoint: Option<[f32; 2]>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<String>,
    /// Lines of sight to this robot's markers that other robots hid at the frame its last
    /// reply came from (several robots only; occlusion on).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<HiddenSight>,
}

/// One line of sight from a camera to one of a robot's markers that another robot hides.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HiddenSight {
    /// Index of the camera in the mocap's camera layout.
    pub camera: usize,
    /// Index of the marker in the robot's marker layout.
    pub marker: usize,
    /// The robot in the way.
    pub by: String,
}

impl HiddenSight {
    /// fake-robotat's occlusions of a robot's markers, the bodies in the way named by
    /// `names` (rigid body, robot name).
    pub fn named(
        occlusions: Vec<fake_robotat::Occlusion>,
        names: &[(u32, String)],
    ) -> Vec<HiddenSight> {
        occlusions
            .into_iter()
            .map(|o| HiddenSight {
                camera: o.camera,
                marker: o.marker,
                by: names
                    .iter()
                    .find(|(agent, _)| *agent == o.by)
                    .map_or_else(|| format!("body {}", o.by), |(_, name)| name.clone()),
            })
            .collect()
    }
}

impl TraceStep {
    /// Nothing but the pose happened.
    pub fn is_idle(&self) -> bool {
        self.mocap.is_empty()
            && self.odometry.is_none()
            && self.wheel.is_none()
            && self.telemetry.is_none()
            && self.waypoint.is_none()
            && self.events.is_empty()
            && self.hidden.is_empty()
    }
}

/// What the fake Robotat did with one pose request (one record per request, on either clock).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MocapRecord {
    /// A reply went out: bodies as sent (x y z qw qx qy qz) and whether tracked, and how long
    /// after the request reached fake-robotat it was sent (`latency_s`: fake-robotat's own
    /// latency and faults). On a modelled Wi-Fi link ([`crate::model::link`]) also what the link took:
    /// the request from the firmware's send to fake-robotat (`request_link_s`) and the reply
    /// from fake-robotat's send to the firmware (`reply_link_s`); the firmware's round trip is
    /// their sum with `latency_s`.
    Reply {
        bodies: Vec<MocapBody>,
        latency_s: f64,
        #[serde(skip_serializing_if = "Option::is_none")]
        request_link_s: Option<f64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        reply_link_s: Option<f64>,
    },
    /// The reply was dropped (fault).
    Dropped { ids: Vec<u32> },
    /// No reply: the request came inside a stall window (fault).
    Stalled { ids: Vec<u32> },
    /// No reply: untracked body in `silent` mode.
    Untracked { ids: Vec<u32> },
}

impl MocapRecord {
    /// A reply's link times: its request from the firmware to fake-robotat, itself from
    /// fake-robotat to the firmware (nothing for the other records).
    pub fn set_link_times(&mut self, request_link: Duration, reply_link: Duration) {
        if let MocapRecord::Reply {
            request_link_s,
            reply_link_s,
            ..
        } = self
        {
            *request_link_s = Some(request_link.as_secs_f64());
            *reply_link_s = Some(reply_link.as_secs_f64());
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MocapBody {
    pub id: u32,
    pub tracked: bool,
    pub pose: [f64; 7],
    /// For an untracked body: what the untracked mode sent in its place.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub untracked_sent: Option<UntrackedSent>,
}

/// What a reply carries for an untracked body (`silent` mode sends no reply: [`MocapRecord::Untracked`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UntrackedSent {
    /// The last tracked pose (`freeze`).
    Frozen,
    /// All zeros (`zeros`).
    Zeros,
}

/// Writes `steps` as JSON lines.
pub fn write_jsonl<'a>(
    out: &mut impl Write,
    steps: impl IntoIterator<Item = &'a TraceStep>,
) -> std::io::Result<()> {
    for s in steps {
        serde_json::to_writer(&mut *out, s)?;
        out.write_all(b"\n")?;
    }
    out.flush()
}

/// Reads `trace.jsonl` back: one step a line, `Err` naming the first line that is not one.
pub fn read_jsonl(text: &str) -> Result<Vec<TraceStep>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("line {}: {e}", i + 1)))
        .collect()
}
