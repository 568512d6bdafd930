//! The track's file format (`fixtures/track/*.json`): reading with the checks the
//! planner relies on, and writing one field a line and one item a line, as the
//! committed fixture is laid out. The built-in track is that fixture, embedded.

use std::path::Path;

use crate::model::{LaneKind, Track};

/// The built-in track, `fixtures/track/guatemala.json`.
const GUATEMALA_JSON: &str = include_str!("../../fixtures/track/guatemala.json");

/// Why a track file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    #[error("cannot read track file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("track file {path}: {source}")]
    Parse {
        path: String,
        source: serde_json::Error,
    },
    #[error("track file {path}: {problem}")]
    Invalid { path: String, problem: String },
}

impl Track {
    /// The scaled Guatemala City track (`fixtures/track/guatemala.json`,
    /// embedded at build time), parsed once per process: a fleet of 20 robots asks for it
    /// 20 times, and parsing it costs more than cloning it.
    pub fn builtin() -> Track {
        static BUILTIN: std::sync::OnceLock<Track> = std::sync::OnceLock::new();
        BUILTIN
            .get_or_init(|| {
                Track::parse(GUATEMALA_JSON, "fixtures/track/guatemala.json")
                    .expect("the embedded track fixture is valid (checked by tests)")
            })
            .clone()
    }

    /// Reads a track from a JSON file.
    pub fn load(path: &Path) -> Result<Track, TrackError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| TrackError::Read {
            path: shown.clone(),
            source,
        })?;
        Track::parse(&text, &shown)
    }

    /// Parses and validates a track from JSON text; `path` names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<Track, TrackError> {
        let track: Track = serde_json::from_str(text).map_err(|source| TrackError::Parse {
            path: path.to_string(),
            source,
        })?;
        track.validate().map_err(|problem| TrackError::Invalid {
            path: path.to_string(),
            problem,
        })?;
        Ok(track)
    }

    /// Checks the references and the geometry the planner relies on.
    fn validate(&self) -> Result<(), String> {
        for (i, lane) in self.lanes.iter().enumerate() {
            if lane.centre.len() < 2 {
                return Err(format!("lane {i} has fewer than two points"));
            }
            let owners = match lane.kind {
                LaneKind::Road => self.roads.len(),
                LaneKind::Junction => self.junctions.len(),
            };
            if lane.on >= owners {
                return Err(format!(
                    "lane {i} belongs to a missing {:?} {}",
                    lane.kind, lane.on
                ));
            }
            let end = *lane.centre.last().expect("two points");
            for &n in &lane.next {
                let Some(next) = self.lanes.get(n) else {
                    return Err(format!("lane {i} is followed by missing lane {n}"));
                };
                if next.centre[0].distance(end) > 1e-3 {
                    return Err(format!("lane {n} does not start where lane {i} ends"));
                }
            }
        }
        Ok(())
    }

    /// The track as the fixture stores it: a JSON object with one field a line
    /// and, in each list, one item a line (so diffs show which lane changed).
    pub fn to_json(&self) -> String {
        fn compact<T: serde::Serialize>(v: &T) -> String {
            serde_json::to_string(v).expect("track data serialises")
        }
        fn list<T: serde::Serialize>(key: &str, items: &[T]) -> String {
            let lines: Vec<String> = items.iter().map(compact).collect();
            format!("\"{key}\": [\n{}\n]", lines.join(",\n"))
        }
        let fields = [
            format!("\"name\": {}", compact(&self.name)),
            format!("\"platform\": {}", compact(&self.platform)),
            list("zones", &self.zones),
            list("roads", &self.roads),
            list("junctions", &self.junctions),
            list("lanes", &self.lanes),
            list("lane_lines", &self.lane_lines),
            list("features", &self.features),
        ];
        format!("{{\n{}\n}}\n", fields.join(",\n"))
    }
}
