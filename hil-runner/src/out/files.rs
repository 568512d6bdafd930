//! A finished run's files in its output directory: trace.jsonl, summary.json, events.json
//! (every event in words, [`crate::model::timeline`]), firmware.log, route.svg, errors.svg and
//! report.html; and the checks made before any run that its output
//! directory and its other output files can take them.

use std::path::Path;

use crate::error::RunError;
use crate::model::record::RunOutput;
use crate::model::setup::dead_cells;
use crate::model::timeline::RunEvent;
use crate::model::trace;
use crate::model::verdict::verdict_name;
use crate::out::plots;

impl RunOutput {
    /// Writes trace.jsonl, summary.json, events.json, route.svg, errors.svg and report.html into `dir`
    /// (and firmware.log when the firmware has a console): the data on a thread of its own
    /// while the figures are drawn.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        std::fs::create_dir_all(dir).map_err(|source| RunError::Output {
            path: dir.to_path_buf(),
            source,
        })?;
        let events = self.events();
        std::thread::scope(|scope| {
            let data = scope.spawn(|| self.write_data(dir, &events));
            let figures = self.write_figures(dir, &events);
            let data = data.join().unwrap_or_else(|_| {
                Err(RunError::Output {
                    path: dir.join("trace.jsonl"),
                    source: std::io::Error::other("writing the run's data failed"),
                })
            });
            data.and(figures)
        })
    }

    /// trace.jsonl, summary.json, events.json and the firmware logs.
    fn write_data(&self, dir: &Path, events: &[RunEvent]) -> Result<(), RunError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RunError::Output { path, source }
        };
        // every robot's steps in time order (one robot: its trace as it is)
        let steps: Vec<&trace::TraceStep> = if self.others.is_empty() {
            self.record.trace.iter().collect()
        } else {
            self.fleet_trace()
        };
        let p = dir.join("trace.jsonl");
        let mut w = std::io::BufWriter::new(std::fs::File::create(&p).map_err(io(&p))?);
        trace::write_jsonl(&mut w, steps.iter().copied()).map_err(io(&p))?;
        let p = dir.join("summary.json");
        std::fs::write(&p, self.summary.to_json() + "\n").map_err(io(&p))?;
        let p = dir.join("events.json");
        std::fs::write(&p, crate::model::timeline::to_json(events)).map_err(io(&p))?;
        if self.others.is_empty() {
            if let Some(console) = &self.record.console {
                let p = dir.join("firmware.log");
                std::fs::write(&p, console).map_err(io(&p))?;
            }
        } else {
            // one firmware.log per robot: robots/<name>/firmware.log
            for (name, record) in self.robot_records() {
                let Some(console) = &record.console else {
                    continue;
                };
                let d = dir.join("robots").join(name);
                std::fs::create_dir_all(&d).map_err(io(&d))?;
                let p = d.join("firmware.log");
                std::fs::write(&p, console).map_err(io(&p))?;
            }
        }
        Ok(())
    }

    /// route.svg, errors.svg and report.html.
    fn write_figures(&self, dir: &Path, events: &[RunEvent]) -> Result<(), RunError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RunError::Output { path, source }
        };
        let s = &self.summary;
        let title = format!(
            "{} · {} · seed {} · {} · {} — {} · cross-track max {:.3} m, mean {:.3} m",
            s.scenario,
            s.firmware,
            s.seed,
            s.clock,
            s.network,
            verdict_name(s.verdict),
            s.cross_track_error_m.max,
            s.cross_track_error_m.mean
        );
        // the plots' robot: the one that decided the verdict
        let decided = self.summary.robot.as_deref();
        let own_events: Vec<RunEvent> = events
            .iter()
            .filter(|e| e.robot.is_none() || e.robot.as_deref() == decided)
            .cloned()
            .collect();
        let path = self.record.metrics.path();
        // errors.svg on a thread of its own while route.svg is drawn
        let (route_svg, frame, errors) = std::thread::scope(|scope| {
            let errors = scope.spawn(|| self.write_errors(dir, &own_events));
            let p = dir.join("route.svg");
            let dead = dead_cells(&self.setup);
            let poses: Vec<(f64, f64, f64)> = self
                .record
                .trace
                .iter()
                .map(|s| (s.pose[0], s.pose[1], s.pose[2]))
                .collect();
            let (svg, frame) = plots::route_svg(&plots::RoutePlot {
                track: &self.setup.track,
                title: format!("{title}\n{}", s.cause),
                planned: &self.setup.route.points,
                path,
                estimate: &self.record.estimate,
                tracking: &self.record.tracking_changes,
                dead_cells: &dead,
                robot: self.summary.robot.as_deref(),
                others: self
                    .others
                    .iter()
                    .map(|o| plots::OtherPath {
                        name: &o.name,
                        path: o.record.metrics.path(),
                        estimate: &o.record.estimate,
                    })
                    .collect(),
                contacts: self
                    .summary
                    .world
                    .iter()
                    .flat_map(|w| &w.contacts)
                    .map(|c| track::Point { x: c.x, y: c.y })
                    .collect(),
                poses: &poses,
            });
            std::fs::write(&p, &svg).map_err(io(&p))?;
            let route_svg = svg;
            let errors = errors.join().unwrap_or_else(|_| {
                Err(RunError::Output {
                    path: dir.join("errors.svg"),
                    source: std::io::Error::other("drawing errors.svg failed"),
                })
            })?;
            Ok::<_, RunError>((route_svg, frame, errors))
        })?;
        let p = dir.join("report.html");
        let html = crate::out::report_html::report_html(&crate::out::report_html::RunReport {
            summary: &self.summary,
            events,
            console: self.record.console.as_deref(),
            route_svg: &route_svg,
            route_frame: frame,
            path,
            errors_svg: &errors.svg,
            errors_panels: &errors.panels,
        });
        std::fs::write(&p, html).map_err(io(&p))?;
        Ok(())
    }

    /// errors.svg, of the robot that decided the verdict (`own_events` its events).
    #[cfg(feature = "plots")]
    fn write_errors(
        &self,
        dir: &Path,
        own_events: &[RunEvent],
    ) -> Result<plots::ErrorsSvg, RunError> {
        let s = &self.summary;
        let decided = s.robot.as_deref();
        let path = self.record.metrics.path();
        let p = dir.join("errors.svg");
        let limit = |name: &str| {
            s.assertions
                .iter()
                .find(|a| a.name == name)
                .map(|a| a.limit)
        };
        let decided_summary = s
            .robots
            .iter()
            .find(|r| r.robot.as_deref() == decided)
            .unwrap_or(s);
        let plot = plots::errors_svg(&plots::ErrorsPlot {
            title: format!(
                "{} · {} — {}",
                s.scenario,
                decided.map_or(s.firmware.clone(), |r| format!("robot {r}")),
                verdict_name(s.verdict)
            ),
            path,
            route: &self.setup.route.points,
            estimate: &self.record.estimate,
            max_limit: limit("max_cross_track_m"),
            mean_limit: limit("mean_cross_track_m"),
            mean: decided_summary.cross_track_error_m.mean,
            events: own_events,
            end_s: self.record.duration.as_secs_f64(),
        })
        .map_err(|e| RunError::Output {
            path: p.clone(),
            source: std::io::Error::other(e),
        })?;
        std::fs::write(&p, &plot.svg).map_err(|source| RunError::Output { path: p, source })?;
        Ok(plot)
    }

    /// Without plotters: no errors.svg.
    #[cfg(not(feature = "plots"))]
    fn write_errors(
        &self,
        _dir: &Path,
        _own_events: &[RunEvent],
    ) -> Result<plots::ErrorsSvg, RunError> {
        Ok(plots::ErrorsSvg {
            svg: String::new(),
            panels: Vec::new(),
        })
    }
}

impl RunOutput {
    /// Every robot's steps in one trace, in time order (robots in the scenario's order
    /// within an instant).
    fn fleet_trace(&self) -> Vec<&trace::TraceStep> {
        let mut steps: Vec<&trace::TraceStep> = self
            .robot_records()
            .into_iter()
            .flat_map(|(_, r)| &r.trace)
            .collect();
        // stable: the scenario's order stays within an instant
        steps.sort_by(|a, b| a.t.total_cmp(&b.t));
        steps
    }
}

/// The files a run writes into its output directory.
pub const RUN_FILES: &[&str] = &[
    "trace.jsonl",
    "summary.json",
    "events.json",
    "firmware.log",
    "route.svg",
    "errors.svg",
    "report.html",
    // several robots: robots/<name>/firmware.log
    "robots",
    // `run --check-determinism`: the second run of the same seed
    "rerun",
];

/// Whether `dir` may take a run's outputs (`what` names the flag in the message): it does
/// not exist yet, is empty, or holds only what earlier runs wrote there — `files` at its top,
/// JUnit files, and subdirectories that are run directories themselves (a run of several
/// scenarios). Anything else is refused, so a run never mixes its files with unrelated ones
/// (`--out /`, `--out ~`).
pub fn check_out_dir(dir: &Path, files: &[&str], what: &str) -> Result<(), String> {
    let refuse = |why: String| {
        Err(format!(
            "{what} {}: {why}; choose a new or empty directory, or a previous run's",
            dir.display()
        ))
    };
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        return refuse("not a directory".into());
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => return refuse(e.to_string()),
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        let ours = files.contains(&name.as_str())
            || name.ends_with(".xml")
            || (path.is_dir() && is_run_dir(&path, files));
        if !ours {
            return refuse(format!("it holds `{name}`, which no run wrote"));
        }
    }
    Ok(())
}

/// A directory holding only a run's files, with its summary.
fn is_run_dir(dir: &Path, files: &[&str]) -> bool {
    dir.join("summary.json").is_file()
        && std::fs::read_dir(dir).is_ok_and(|entries| {
            entries
                .flatten()
                .all(|e| files.contains(&e.file_name().to_string_lossy().as_ref()))
        })
}

/// Whether `path` can be written (`what` names the flag): tried before the runs, so an
/// unwritable `--junit` file is found at once, not after every run has finished. Nothing is
/// left behind by the try.
pub fn check_writable(path: &Path, what: &str) -> Result<(), String> {
    let shown = |e: std::io::Error| format!("{what} {}: cannot write it: {e}", path.display());
    if path.is_dir() {
        return Err(format!("{what} {}: is a directory", path.display()));
    }
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map_err(shown)?;
    if !existed {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}
