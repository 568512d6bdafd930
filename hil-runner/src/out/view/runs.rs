//! Several recorded runs on one page: `hil-runner view RUN_DIR RUN_DIR…` (their paths
//! overlaid, their cross-track errors on one timeline) and `hil-runner view runs/` (an index
//! of the run directories found, to pick two or more to overlay). [`Catalogue`] holds each
//! run's row for the index and loads a run's recording on first request (then keeps it).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use serde::Serialize;

use super::replay::{Recording, Served};
use crate::model::setup::InputKind;
use crate::model::summary::Summary;

/// A run as the index lists it.
#[derive(Clone, Debug, Serialize)]
pub struct RunRow {
    /// Its place in the catalogue (`/api/runs/ID/…`).
    pub id: usize,
    /// Its directory, as named on the command line or under the directory given.
    pub name: String,
    pub verdict: String,
    pub passed: bool,
    pub scenario: String,
    pub firmware: String,
    pub clock: String,
    pub seed: u64,
    /// When its summary.json was written (`YYYY-MM-DD HH:MM UTC`).
    pub date: String,
    pub duration_s: f64,
    pub max_cross_track_m: f64,
    pub mean_cross_track_m: f64,
    pub lane_departures: u64,
    pub warnings: usize,
}

/// One recorded run found: its directory, its summary and when it was written.
pub struct FoundRun {
    pub dir: PathBuf,
    pub name: String,
    pub summary: Summary,
    pub date: String,
}

/// The input layer's bounded reader, as the command line hands it down (a function, so the
/// server's threads may share it).
pub type ReadFile = fn(&std::path::Path, InputKind) -> std::io::Result<String>;

/// The runs one page serves.
pub struct Catalogue {
    /// `index`: `view runs/` (the page lists the runs); `overlay`: `view A B…` (it overlays
    /// them all).
    pub mode: &'static str,
    pub title: String,
    pub rows: Vec<RunRow>,
    dirs: Vec<PathBuf>,
    read: ReadFile,
    loaded: Mutex<HashMap<usize, Arc<Served>>>,
}

impl Catalogue {
    pub fn new(
        mode: &'static str,
        title: String,
        found: Vec<FoundRun>,
        read: ReadFile,
    ) -> Catalogue {
        let rows = found
            .iter()
            .enumerate()
            .map(|(id, f)| {
                let s = &f.summary;
                RunRow {
                    id,
                    name: f.name.clone(),
                    verdict: crate::model::verdict::verdict_name(s.verdict),
                    passed: s.verdict == crate::model::verdict::Verdict::Passed,
                    scenario: s.scenario.clone(),
                    firmware: s.firmware.clone(),
                    clock: s.clock.clone(),
                    seed: s.seed,
                    date: f.date.clone(),
                    duration_s: s.duration_s,
                    max_cross_track_m: s.cross_track_error_m.max,
                    mean_cross_track_m: s.cross_track_error_m.mean,
                    lane_departures: s.lane_departures,
                    warnings: s.warnings.len(),
                }
            })
            .collect();
        Catalogue {
            mode,
            title,
            rows,
            dirs: found.into_iter().map(|f| f.dir).collect(),
            read,
            loaded: Mutex::new(HashMap::new()),
        }
    }

    /// `{"mode", "title", "runs": [row…]}`, as `/api/runs` serves it.
    pub fn to_json(&self) -> String {
        serde_json::json!({ "mode": self.mode, "title": self.title, "runs": self.rows }).to_string()
    }

    /// Run `id` ready to serve: loaded on first request, then kept.
    pub fn get(&self, id: usize) -> Result<Arc<Served>, String> {
        let dir = self
            .dirs
            .get(id)
            .ok_or_else(|| format!("no run {id}: the runs are 0 to {}", self.dirs.len()))?;
        if let Some(served) = self.lock().get(&id) {
            return Ok(served.clone());
        }
        let served = Arc::new(Recording::load(dir, &self.read)?.served()?);
        self.lock().insert(id, served.clone());
        Ok(served)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<usize, Arc<Served>>> {
        self.loaded.lock().unwrap_or_else(|p| p.into_inner())
    }
}
