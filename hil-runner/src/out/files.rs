//! A finished run's files in its output directory: trace.jsonl, summary.json, firmware.log,
//! route.svg, errors.svg and report.html.

use std::path::Path;

use crate::error::RunError;
use crate::model::record::RunOutput;
use crate::model::setup::dead_cells;
use crate::model::trace;
use crate::model::verdict::verdict_name;
use crate::out::plots;

impl RunOutput {
    /// Writes trace.jsonl, summary.json, route.svg, errors.svg and report.html into `dir`
    /// (and firmware.log when the firmware has a console).
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RunError::Output { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let p = dir.join("trace.jsonl");
        let mut w = std::io::BufWriter::new(std::fs::File::create(&p).map_err(io(&p))?);
        trace::write_jsonl(&mut w, &self.record.trace).map_err(io(&p))?;
        let p = dir.join("summary.json");
        std::fs::write(&p, self.summary.to_json() + "\n").map_err(io(&p))?;
        if let Some(console) = &self.record.console {
            let p = dir.join("firmware.log");
            std::fs::write(&p, console).map_err(io(&p))?;
        }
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
        let path = self.record.metrics.path();
        let p = dir.join("route.svg");
        let dead = dead_cells(&self.setup);
        let svg = plots::route_svg(&plots::RoutePlot {
            track: &self.setup.track,
            title: format!("{title}\n{}", s.cause),
            planned: &self.setup.route.points,
            path,
            estimate: &self.record.estimate,
            tracking: &self.record.tracking_changes,
            dead_cells: &dead,
        });
        std::fs::write(&p, &svg).map_err(io(&p))?;
        let route_svg = svg;
        #[cfg(feature = "plots")]
        let errors_svg = {
            let p = dir.join("errors.svg");
            let a = &self.summary.assertions;
            let limits = a
                .iter()
                .filter(|a| a.name == "max_cross_track_m" || a.name == "mean_cross_track_m")
                .map(|a| (a.name.clone(), a.limit))
                .collect();
            let svg = plots::errors_svg(&plots::ErrorsPlot {
                title,
                path,
                goals: &self.record.goals,
                estimate: &self.record.estimate,
                limits,
            })
            .map_err(|e| RunError::Output {
                path: p.clone(),
                source: std::io::Error::other(e),
            })?;
            std::fs::write(&p, &svg).map_err(io(&p))?;
            svg
        };
        #[cfg(not(feature = "plots"))]
        let errors_svg = {
            let _ = (title, path);
            String::new()
        };
        let p = dir.join("report.html");
        let html = crate::out::report_html::report_html(&crate::out::report_html::RunReport {
            summary: &self.summary,
            trace: &self.record.trace,
            console: self.record.console.as_deref(),
            route_svg: &route_svg,
            errors_svg: &errors_svg,
        });
        std::fs::write(&p, html).map_err(io(&p))?;
        Ok(())
    }
}
