//! A recorded run read back for `hil-runner view RUN_DIR`: `summary.json`
//! and `trace.jsonl` folded into the page's frames, the run's events (its `events.json`
//! when there is one, else the trace's event strings in words), and the scene. The
//! scene is exact for the shipped scenarios (re-resolved by name with the
//! run's overrides: track, route, dead zones for its marker count); for any
//! other it is the built-in track with the route as it was fed.

use std::path::{Path, PathBuf};

use track::{Point, Route, Track};

use super::events::parse_events_json;
use super::{FrameBuilder, RunEnd, Scene, ViewEvent, ViewFrame};
use crate::model::setup::{InputKind, ReadText};
use crate::model::summary::Summary;
use crate::model::trace::TraceStep;

/// A run directory ready to serve.
pub struct Recording {
    pub dir: PathBuf,
    /// `report.html`, read once, when the run wrote one.
    pub report: Option<String>,
    pub summary: Summary,
    pub scene: Scene,
    /// The frames, without their events: those are in `events`, the whole run's.
    pub frames: Vec<ViewFrame>,
    pub events: Vec<ViewEvent>,
    /// Events left out (a flood beyond [`MAX_EVENTS`], or beyond a frame's share).
    pub events_dropped: usize,
    pub end: RunEnd,
}

/// Events a recording lists at most.
pub const MAX_EVENTS: usize = 10_000;

/// What the server hands out for one recorded run: the scene and the recording as JSON, and
/// its report.html.
pub struct Served {
    pub scene: String,
    pub recording: String,
    pub report: Option<String>,
}

impl Recording {
    /// Reads `dir`'s summary.json, trace.jsonl, events.json (when there is one) and
    /// report.html through `read` (the input layer's bounded reader); errors name the file
    /// (and line).
    pub fn load(dir: &Path, read: ReadText<'_>) -> Result<Recording, String> {
        let read_file = |name: &str, kind: InputKind| {
            let p = dir.join(name);
            read(&p, kind).map_err(|e| format!("{}: {e}", p.display()))
        };
        let summary: Summary =
            serde_json::from_str(&read_file("summary.json", InputKind::Summary)?)
                .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?;
        let trace = crate::model::trace::read_jsonl(&read_file("trace.jsonl", InputKind::Trace)?)
            .map_err(|e| format!("{}: {e}", dir.join("trace.jsonl").display()))?;
        let title = format!(
            "{} · {} · {} clock · network {} · seed {} (recorded)",
            summary.scenario, summary.firmware, summary.clock, summary.network, summary.seed
        );
        let resolved =
            crate::model::scenario::Scenario::builtin_with(&summary.scenario, &summary.overrides)
                .ok()
                .and_then(|s| crate::model::setup::Setup::resolve_with(&s, read).ok());
        let limit = summary
            .assertions
            .iter()
            .find(|a| a.name == "max_cross_track_m")
            .map(|a| a.limit);
        let (mut scene, route, agent) = match resolved {
            Some(setup) => (
                Scene::of_setup(title, &setup, "replay"),
                setup.route.clone(),
                Some(setup.agent),
            ),
            None => {
                let route = fed_route(&trace);
                let scene = Scene::new(title, &Track::builtin(), &route, &[], "replay", None);
                (scene, route, None)
            }
        };
        scene.max_cross_track_m = limit;
        let agents = summary
            .robots
            .iter()
            .filter_map(|r| Some((r.robot.clone()?, r.agent?)));
        let mut frames = frames(&trace, FrameBuilder::new(route, agent).with_agents(agents));
        let mut events_dropped = 0;
        let mut events = Vec::new();
        for f in &mut frames {
            events.append(&mut f.events);
            events_dropped += std::mem::take(&mut f.events_dropped);
        }
        let events_path = dir.join("events.json");
        match read(&events_path, InputKind::Events) {
            Ok(text) => {
                events = parse_events_json(&text)
                    .map_err(|e| format!("{}: {e}", events_path.display()))?;
                events_dropped = 0;
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(format!("{}: {e}", events_path.display())),
        }
        if events.len() > MAX_EVENTS {
            events_dropped += events.len() - MAX_EVENTS;
            events.truncate(MAX_EVENTS);
        }
        let report_path = dir.join("report.html");
        let report = read(&report_path, InputKind::Report).ok();
        let end = RunEnd::of_summary(
            &summary,
            report.is_some().then(|| report_path.display().to_string()),
        );
        Ok(Recording {
            dir: dir.to_path_buf(),
            report,
            summary,
            scene,
            frames,
            events,
            events_dropped,
            end,
        })
    }

    /// `{"frames": […], "events": […], "events_dropped": N, "end": {…}}`, as
    /// `/api/recording` serves it.
    pub fn to_json(&self) -> String {
        serde_json::json!({
            "frames": self.frames,
            "events": self.events,
            "events_dropped": self.events_dropped,
            "end": self.end,
        })
        .to_string()
    }

    /// The scene, the recording and the report, ready to serve.
    pub fn served(&self) -> Result<Served, String> {
        Ok(Served {
            scene: serde_json::to_string(&self.scene).map_err(|e| format!("view scene: {e}"))?,
            recording: self.to_json(),
            report: self.report.clone(),
        })
    }
}

/// The route as it was fed (the trace's waypoints), for a scenario that cannot be re-resolved.
fn fed_route(trace: &[TraceStep]) -> Route {
    let points: Vec<Point> = trace
        .iter()
        .filter_map(|s| s.waypoint)
        .map(|[x, y]| Point {
            x: f64::from(x),
            y: f64::from(y),
        })
        .collect();
    if points.len() >= 2 {
        Route { points }
    } else {
        // a run that fed nothing still shows where the robot was
        let p = trace.first().map_or([0.0; 3], |s| s.pose);
        Route {
            points: vec![Point { x: p[0], y: p[1] }, Point { x: p[0], y: p[1] }],
        }
    }
}

/// The page's frames of a recorded trace (the last step always ends one).
pub fn frames(trace: &[TraceStep], mut builder: FrameBuilder) -> Vec<ViewFrame> {
    let mut frames: Vec<ViewFrame> = trace
        .iter()
        .filter_map(|s| builder.push_recorded(s))
        .collect();
    if let Some(last) = trace.last() {
        if frames.last().map_or(true, |f| f.t < last.t) {
            frames.push(builder.flush(last));
        }
    }
    frames
}
