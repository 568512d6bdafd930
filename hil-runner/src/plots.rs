//! The run's figures: `errors.svg` (x, y and cross-track error over time,
//! planned against executed, like the published figures) and `route.svg`
//! (the track with the planned route dashed and the executed path).

use plotters::prelude::*;
use track::{MapSvg, PathStyle, Point, Track};

use crate::world::PathSample;

/// One panel: its label, the executed series and the planned one.
type Panel<'a> = (&'a str, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// A goal the firmware was given, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalSample {
    pub t: f64,
    pub x: f64,
    pub y: f64,
}

/// `errors.svg`: three panels over time — x, y (executed solid, fed goal
/// dashed) and the cross-track error.
pub fn errors_svg(path: &[PathSample], goals: &[GoalSample]) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let panels = root.split_evenly((3, 1));
        let t_end = path
            .last()
            .map(|s| s.t)
            .into_iter()
            .chain(goals.last().map(|g| g.t))
            .fold(1.0_f64, f64::max);
        let t_start = path.first().map_or(0.0, |s| s.t);
        let series: [Panel; 3] = [
            (
                "x (m)",
                path.iter().map(|s| (s.t, s.x)).collect(),
                goals.iter().map(|g| (g.t, g.x)).collect(),
            ),
            (
                "y (m)",
                path.iter().map(|s| (s.t, s.y)).collect(),
                goals.iter().map(|g| (g.t, g.y)).collect(),
            ),
            (
                "cross-track error (m)",
                path.iter().map(|s| (s.t, s.cross_track_m)).collect(),
                Vec::new(),
            ),
        ];
        for (area, (label, executed, planned)) in panels.iter().zip(series) {
            let (lo, hi) = executed
                .iter()
                .chain(&planned)
                .fold((f64::MAX, f64::MIN), |(lo, hi), &(_, v)| {
                    (lo.min(v), hi.max(v))
                });
            let (lo, hi) = if lo > hi { (0.0, 1.0) } else { (lo, hi) };
            let pad = ((hi - lo) * 0.05).max(0.01);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(50)
                .build_cartesian_2d(t_start..t_end, (lo - pad)..(hi + pad))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(label)
                .draw()
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(LineSeries::new(executed, BLUE.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label("executed");
            if !planned.is_empty() {
                chart
                    .draw_series(DashedLineSeries::new(planned, 6, 4, RED.stroke_width(1)))
                    .map_err(|e| e.to_string())?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// `route.svg`: the track, the planned route dashed, the executed path solid.
pub fn route_svg(track: &Track, planned: &[Point], path: &[PathSample]) -> String {
    let executed: Vec<Point> = path.iter().map(|s| Point { x: s.x, y: s.y }).collect();
    MapSvg::new(track)
        .polyline(planned, PathStyle::planned(), "planned route")
        .polyline(&executed, PathStyle::executed(), "executed path")
        .finish()
}
