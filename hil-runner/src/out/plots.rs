//! The run's figures, drawn to show what happened and why: `errors.svg` (the cross-track error
//! against run time and against the distance along the route, with the max limit as a line and
//! the run's mean beside the mean limit; the firmware's estimate errors in metres and degrees on
//! axes of their own; the run's stalls, tracking losses, dead-zone passages and lane departures
//! shaded, its faults ticked) and `route.svg` (the track with the mocap dead zones, the planned
//! route with its direction, the true and the estimated path with heading arrows, start and end,
//! lane departures, the largest error, where tracking was lost and regained, metre axes, a
//! scale bar and a title with the verdict). One colour-blind safe palette (Okabe and Ito's),
//! with line styles as well as hues.
//!
//! `errors.svg` is drawn with plotters, behind the default feature `plots`; without it a run
//! writes `route.svg` only. Every line is drawn with at most [`MAX_DRAWN`] points
//! ([`crate::out::decimate`]): the files stay small for a route of a million points.

#[cfg(feature = "plots")]
use plotters::prelude::*;
use track::{MapSvg, Marker, PathStyle, Point, Track};

use crate::model::recorder::{EstimateSample, TrackingChange};
use crate::model::world::PathSample;
use crate::out::decimate::{self, MAX_DRAWN};

/// What `route.svg` shows.
pub struct RoutePlot<'a> {
    pub track: &'a Track,
    pub title: String,
    pub planned: &'a [Point],
    pub path: &'a [PathSample],
    pub estimate: &'a [EstimateSample],
    pub tracking: &'a [TrackingChange],
    /// Mocap dead-zone cells (centre x, centre y, side) for the run's marker layout.
    pub dead_cells: &'a [(f64, f64, f64)],
    /// With several robots: the name of the robot drawn above, the others (name, true path)
    /// each in its own colour, and where robots touched.
    pub robot: Option<&'a str>,
    pub others: Vec<OtherPath<'a>>,
    pub contacts: Vec<Point>,
    /// The robot's true poses (x, y, θ) over the run, for its heading arrows.
    pub poses: &'a [(f64, f64, f64)],
}

/// The other robots' colours (and `compare`'s runs'): Okabe and Ito's palette, safe for
/// colour-blind readers.
pub const ROBOT_COLOURS: [&str; 7] = [
    "#0072b2", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#d55e00", "#000000",
];

/// `route.svg` and where it put the world (for marking a position on it): the track, the
/// mocap dead zones, the planned route with arrows in its direction, the true path (solid)
/// and the firmware's estimate (dashed), each with heading arrows at intervals, markers, metre
/// axes along the platform's edges and a 1 m scale bar.
pub fn route_svg(plot: &RoutePlot) -> (String, track::MapFrame) {
    let executed: Vec<Point> = plot.path.iter().map(|s| Point { x: s.x, y: s.y }).collect();
    let executed = decimate::path(&executed, MAX_DRAWN);
    let estimated = decimate::path(
        &crate::model::recorder::estimated_path(plot.estimate),
        MAX_DRAWN,
    );
    let planned = decimate::path(plot.planned, MAX_DRAWN);
    let departures: Vec<Point> = plot
        .path
        .windows(2)
        .filter(|w| {
            let (a, b) = (
                Point {
                    x: w[0].x,
                    y: w[0].y,
                },
                Point {
                    x: w[1].x,
                    y: w[1].y,
                },
            );
            !plot.track.lane_departure(a) && plot.track.lane_departure(b)
        })
        .map(|w| Point {
            x: w[1].x,
            y: w[1].y,
        })
        .collect();
    let worst: Vec<Point> = plot
        .path
        .iter()
        .max_by(|a, b| a.cross_track_m.total_cmp(&b.cross_track_m))
        .map(|s| Point { x: s.x, y: s.y })
        .into_iter()
        .collect();
    let at = |tracked: bool| -> Vec<Point> {
        plot.tracking
            .iter()
            .filter(|c| c.tracked == tracked)
            .map(|c| Point { x: c.x, y: c.y })
            .collect()
    };
    let ends = |p: Option<&PathSample>| -> Vec<Point> {
        p.map(|s| Point { x: s.x, y: s.y }).into_iter().collect()
    };
    let true_path = match plot.robot {
        Some(name) => format!("{name}: true path"),
        None => "true path".into(),
    };
    let mut map = MapSvg::new(plot.track)
        .title(&plot.title)
        .shade_cells(plot.dead_cells, "mocap dead zone")
        .polyline(
            &planned,
            PathStyle::planned(),
            "planned route (arrows: its direction)",
        )
        .polyline(&executed, PathStyle::executed(), &true_path)
        .polyline(
            &estimated,
            PathStyle::estimated(),
            if estimated.is_empty() {
                ""
            } else {
                "firmware's estimate"
            },
        )
        // legend rows for what the map draws without a line of its own
        .polyline(&[], arrow_legend_style(), "heading arrows (every 0.4 m)")
        .polyline(&[], zone_style(), "zone boundary");
    for (i, other) in plot.others.iter().enumerate() {
        let name = other.name;
        let colour = ROBOT_COLOURS[(i + 1) % ROBOT_COLOURS.len()];
        let points: Vec<Point> = other
            .path
            .iter()
            .map(|s| Point { x: s.x, y: s.y })
            .collect();
        let points = decimate::path(&points, MAX_DRAWN);
        let style = PathStyle {
            colour: colour.into(),
            width_px: 2.0,
            dashed: false,
        };
        map = map.polyline(&points, style, &format!("{name}: true path"));
        let estimated = decimate::path(
            &crate::model::recorder::estimated_path(other.estimate),
            MAX_DRAWN,
        );
        if !estimated.is_empty() {
            let style = PathStyle {
                colour: colour.into(),
                width_px: 1.5,
                dashed: true,
            };
            map = map.polyline(&estimated, style, &format!("{name}: estimate"));
        }
        let end: Vec<Point> = points.last().copied().into_iter().collect();
        map = map.markers(&end, Marker::Square, colour, "");
    }
    if !plot.contacts.is_empty() {
        map = map.markers(&plot.contacts, Marker::Cross, "#000000", "robots touched");
    }
    let (svg, frame) = map
        .markers(&ends(plot.path.first()), Marker::Circle, "#009e73", "start")
        .markers(&ends(plot.path.last()), Marker::Square, "#000000", "end")
        .markers(&departures, Marker::Diamond, "#f0e442", "lane departure")
        .markers(&at(false), Marker::Cross, "#cc79a7", "tracking lost")
        .markers(&at(true), Marker::Circle, "#cc79a7", "tracking regained")
        .markers(&worst, Marker::Cross, "#000000", "largest error")
        .finish_with_frame();
    let mut extra = String::new();
    let px = |x: f64, y: f64| (frame.x0 + x * frame.scale, frame.y0 - y * frame.scale);
    let true_poses: Vec<(f64, f64, f64)> = plot.poses.to_vec();
    let estimate_poses: Vec<(f64, f64, f64)> =
        plot.estimate.iter().map(|e| (e.x, e.y, e.theta)).collect();
    let route_poses: Vec<(f64, f64, f64)> = plot
        .planned
        .windows(2)
        .map(|w| (w[0].x, w[0].y, (w[1].y - w[0].y).atan2(w[1].x - w[0].x)))
        .collect();
    for (poses, style, spacing_m) in [
        (&route_poses, PathStyle::planned(), 0.5),
        (&true_poses, PathStyle::executed(), ARROW_SPACING_M),
        (&estimate_poses, PathStyle::estimated(), ARROW_SPACING_M),
    ] {
        for (x, y, theta) in every(poses, spacing_m) {
            extra.push_str(&arrow(px(x, y), theta, &style.colour));
        }
    }
    extra.push_str(&metre_axes(&plot.track.platform, px));
    let svg = match svg.rfind("</svg>") {
        Some(end) => format!("{}{extra}{}", &svg[..end], &svg[end..]),
        None => svg,
    };
    (svg, frame)
}

/// Heading arrows along the true and the estimated path, this far apart (m).
const ARROW_SPACING_M: f64 = 0.4;

/// The heading arrows' legend row: a thin line in the true path's colour.
fn arrow_legend_style() -> PathStyle {
    PathStyle {
        width_px: 1.5,
        ..PathStyle::executed()
    }
}

/// The zones' outlines as the map draws them.
fn zone_style() -> PathStyle {
    PathStyle {
        colour: "#2d5a27".into(),
        width_px: 1.0,
        dashed: true,
    }
}

/// The poses of `poses` (x, y, θ) at every `spacing_m` travelled, from the first.
fn every(poses: &[(f64, f64, f64)], spacing_m: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    let mut travelled = 0.0;
    for &(x, y, theta) in poses {
        if !(x.is_finite() && y.is_finite() && theta.is_finite()) {
            continue;
        }
        match last {
            None => out.push((x, y, theta)),
            Some((lx, ly)) => {
                travelled += (x - lx).hypot(y - ly);
                if travelled >= spacing_m {
                    travelled = 0.0;
                    out.push((x, y, theta));
                }
            }
        }
        last = Some((x, y));
    }
    out
}

/// A heading arrow at pixel `(x, y)` pointing along `theta` (world frame, y up).
fn arrow((x, y): (f64, f64), theta: f64, colour: &str) -> String {
    let deg = -theta.to_degrees();
    format!(
        "<path transform=\"translate({x:.1},{y:.1}) rotate({deg:.0})\" d=\"M-6,-5 L6,0 L-6,5 L-3,0 Z\" fill=\"{colour}\" stroke=\"white\" stroke-width=\"0.8\"/>\n"
    )
}

/// Metre ticks along the platform's bottom and left edges (labelled every metre) and a 1 m
/// scale bar beside its bottom right corner.
fn metre_axes(platform: &track::Rect, px: impl Fn(f64, f64) -> (f64, f64)) -> String {
    let mut s = String::from("<g class=\"axes\" font-size=\"13\" fill=\"#222\" stroke=\"none\">\n");
    let (min, max) = (platform.min, platform.max);
    let steps = |a: f64, b: f64| {
        let first = (a * 2.0).ceil() as i64;
        let last = (b * 2.0).floor() as i64;
        (first..=last).map(|k| k as f64 / 2.0)
    };
    for x in steps(min.x, max.x) {
        let (cx, cy) = px(x, min.y);
        let long = x.fract() == 0.0;
        let _ = std::fmt::Write::write_fmt(
            &mut s,
            format_args!(
                "<line x1=\"{cx:.1}\" y1=\"{cy:.1}\" x2=\"{cx:.1}\" y2=\"{:.1}\" stroke=\"#222\"/>\n",
                cy + if long { 8.0 } else { 4.0 }
            ),
        );
        if long {
            let _ = std::fmt::Write::write_fmt(
                &mut s,
                format_args!(
                    "<text x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{x:.0}</text>\n",
                    cy + 21.0
                ),
            );
        }
    }
    for y in steps(min.y, max.y) {
        let (cx, cy) = px(min.x, y);
        let long = y.fract() == 0.0;
        let _ = std::fmt::Write::write_fmt(
            &mut s,
            format_args!(
                "<line x1=\"{cx:.1}\" y1=\"{cy:.1}\" x2=\"{:.1}\" y2=\"{cy:.1}\" stroke=\"#222\"/>\n",
                cx - if long { 8.0 } else { 4.0 }
            ),
        );
        if long {
            let _ = std::fmt::Write::write_fmt(
                &mut s,
                format_args!(
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{y:.0}</text>\n",
                    cx - 10.0,
                    cy + 4.5
                ),
            );
        }
    }
    // beside the platform, under the legend
    let (right, bottom) = px(max.x, min.y);
    let (x0, y0) = (right + 30.0, bottom - 12.0);
    let (x1, _) = (x0 + px(1.0, 0.0).0 - px(0.0, 0.0).0, 0.0);
    let _ = std::fmt::Write::write_fmt(
        &mut s,
        format_args!(
            "<g class=\"scale-bar\"><path d=\"M{x0:.1},{:.1} V{y0:.1} H{x1:.1} V{:.1}\" fill=\"none\" stroke=\"#000\" stroke-width=\"2\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">1 m (axes in metres)</text></g>\n",
            y0 - 6.0,
            y0 - 6.0,
            (x0 + x1) / 2.0,
            y0 - 10.0
        ),
    );
    s.push_str("</g>\n");
    s
}

/// Another robot of the world on `route.svg`: its name, true path and its firmware's estimate.
pub struct OtherPath<'a> {
    pub name: &'a str,
    pub path: &'a [PathSample],
    pub estimate: &'a [EstimateSample],
}

/// Okabe and Ito's colours by role, for `errors.svg` (RGB).
#[cfg(feature = "plots")]
mod colour {
    use plotters::style::RGBColor;
    pub const ERROR: RGBColor = RGBColor(0, 114, 178);
    pub const LIMIT: RGBColor = RGBColor(213, 94, 0);
    pub const MEAN: RGBColor = RGBColor(0, 158, 115);
    pub const POSITION: RGBColor = RGBColor(230, 159, 0);
    pub const HEADING: RGBColor = RGBColor(204, 121, 167);
    pub const STALL: RGBColor = RGBColor(120, 120, 120);
    pub const UNTRACKED: RGBColor = RGBColor(86, 180, 233);
    /// The mocap dead zones' colour on the map (`#b0124f`).
    pub const DEAD_ZONE: RGBColor = RGBColor(176, 18, 79);
    pub const LANE: RGBColor = RGBColor(240, 228, 66);
    pub const FAULT: RGBColor = RGBColor(0, 0, 0);
}

/// What `errors.svg` shows.
pub struct ErrorsPlot<'a> {
    pub title: String,
    pub path: &'a [PathSample],
    /// The route, for the distance along it.
    pub route: &'a [Point],
    pub estimate: &'a [EstimateSample],
    /// The assertion limits on the cross-track error: its max and its mean (metres).
    pub max_limit: Option<f64>,
    pub mean_limit: Option<f64>,
    /// The run's mean cross-track error (metres).
    pub mean: f64,
    /// The robot's events ([`crate::model::timeline`]): stalls, tracking lost, dead zones
    /// and lane departures shaded, faults ticked.
    pub events: &'a [crate::model::timeline::RunEvent],
    /// The run's end (s).
    pub end_s: f64,
}

/// Where a panel of `errors.svg` put its data, for marking an instant on it (report.html):
/// pixel `x = px0 + (v − v0) / (v1 − v0) · (px1 − px0)`; `time` when its x axis is run time.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PanelFrame {
    pub time: bool,
    pub v0: f64,
    pub v1: f64,
    pub px0: i32,
    pub px1: i32,
    pub py0: i32,
    pub py1: i32,
}

/// `errors.svg` and where its panels are.
pub struct ErrorsSvg {
    pub svg: String,
    pub panels: Vec<PanelFrame>,
}

/// Width of `errors.svg` and of its legend column, pixels.
#[cfg(feature = "plots")]
const ERRORS_WIDTH: u32 = 1000;
#[cfg(feature = "plots")]
const LEGEND_WIDTH: u32 = 280;
/// Tick labels and legend text as asked of plotters, which writes them at 1/1.24 of it:
/// 18 is 14.5 px in the SVG ([`ERRORS_SMALLEST_TEXT_PX`]).
#[cfg(feature = "plots")]
const TICK_PX: u32 = 18;
/// The smallest text of `errors.svg`, pixels: report.html never shows it smaller than 12.
pub const ERRORS_SMALLEST_TEXT_PX: f64 = 14.5;
/// The smallest text of `route.svg` (its legend and axes), pixels.
pub const ROUTE_SMALLEST_TEXT_PX: f64 = 13.0;

/// One line of a panel: its legend, colour, style and points.
#[cfg(feature = "plots")]
struct Line {
    name: String,
    colour: RGBColor,
    style: LineStyle,
    points: Vec<(f64, f64)>,
}

#[cfg(feature = "plots")]
#[derive(Clone, Copy, PartialEq)]
enum LineStyle {
    Solid,
    Dashed,
    Dotted,
}

/// A shaded span of run time and its legend.
#[cfg(feature = "plots")]
struct Shade {
    name: &'static str,
    colour: RGBColor,
    spans: Vec<(f64, f64)>,
}

/// One panel of `errors.svg`.
#[cfg(feature = "plots")]
struct Panel {
    x_label: &'static str,
    y_label: &'static str,
    time: bool,
    x_range: (f64, f64),
    lines: Vec<Line>,
}

/// The robot's progress along `route` at each of `path`'s samples (m): its projection on
/// the route, searched near the last one as the verdict's judge searches it.
pub fn distance_along(route: &[Point], path: &[PathSample]) -> Vec<f64> {
    let points: Vec<(f64, f64)> = route.iter().map(|p| (p.x, p.y)).collect();
    let arc = crate::model::verdict::arc_lengths(&points);
    let mut last = 0.0;
    path.iter()
        .map(|s| {
            last = crate::model::verdict::progress_along(&points, &arc, last, s.x, s.y);
            last
        })
        .collect()
}

/// `errors.svg`: the cross-track error (distance to the route) against run time and against
/// the distance along the route, with the max limit as a line and the run's mean beside the
/// mean limit; the estimate's position error (m) and heading error (°) on their own axes.
/// Mocap stalls, tracking lost, dead-zone passages and lane departures are shaded spans of
/// run time, injected faults ticks along the bottom; each legend beside its panel.
#[cfg(feature = "plots")]
pub fn errors_svg(plot: &ErrorsPlot) -> Result<ErrorsSvg, String> {
    use crate::model::timeline::{spans, EventKind as K};
    let thin = |points: Vec<(f64, f64)>| decimate::series(points, MAX_DRAWN);
    let path = plot.path;
    let t_end = path
        .last()
        .map_or(plot.end_s, |s| s.t)
        .max(plot.end_s)
        .max(1e-3);
    let t_start = 0.0;
    let along = distance_along(plot.route, path);
    let along_end = along.last().copied().unwrap_or(0.0).max(1e-3);
    let limit_lines = |x_end: f64| -> Vec<Line> {
        let mut lines = Vec::new();
        if let Some(max) = plot.max_limit {
            lines.push(Line {
                name: format!("max limit {max:.3} m"),
                colour: colour::LIMIT,
                style: LineStyle::Dashed,
                points: vec![(0.0, max), (x_end, max)],
            });
        }
        lines.push(Line {
            name: format!("run's mean {:.3} m", plot.mean),
            colour: colour::MEAN,
            style: LineStyle::Dotted,
            points: vec![(0.0, plot.mean), (x_end, plot.mean)],
        });
        if let Some(mean) = plot.mean_limit {
            // a limit of the mean, not of any instant: a mark at the right edge only
            lines.push(Line {
                name: format!("mean limit {mean:.3} m (for the mean)"),
                colour: colour::MEAN,
                style: LineStyle::Solid,
                points: vec![(x_end * 0.93, mean), (x_end, mean)],
            });
        }
        lines
    };
    let error_line = |points: Vec<(f64, f64)>| Line {
        name: "cross-track error".into(),
        colour: colour::ERROR,
        style: LineStyle::Solid,
        points: thin(points),
    };
    let mut time_lines = vec![error_line(
        path.iter().map(|s| (s.t, s.cross_track_m)).collect(),
    )];
    time_lines.extend(limit_lines(t_end));
    let mut along_lines = vec![error_line(
        along
            .iter()
            .zip(path)
            .map(|(d, s)| (*d, s.cross_track_m))
            .collect(),
    )];
    along_lines.extend(limit_lines(along_end));
    let mut panels = vec![
        Panel {
            x_label: "run time (s)",
            y_label: "cross-track error (m)",
            time: true,
            x_range: (t_start, t_end),
            lines: time_lines,
        },
        Panel {
            x_label: "distance along the route (m)",
            y_label: "cross-track error (m)",
            time: false,
            x_range: (0.0, along_end),
            lines: along_lines,
        },
    ];
    if !plot.estimate.is_empty() {
        panels.push(Panel {
            x_label: "run time (s)",
            y_label: "estimate position error (m)",
            time: true,
            x_range: (t_start, t_end),
            lines: vec![Line {
                name: "estimate − truth, position".into(),
                colour: colour::POSITION,
                style: LineStyle::Solid,
                points: thin(
                    plot.estimate
                        .iter()
                        .map(|e| (e.t, e.position_error_m))
                        .collect(),
                ),
            }],
        });
        panels.push(Panel {
            x_label: "run time (s)",
            y_label: "estimate heading error (°)",
            time: true,
            x_range: (t_start, t_end),
            lines: vec![Line {
                name: "estimate − truth, heading".into(),
                colour: colour::HEADING,
                style: LineStyle::Solid,
                points: thin(
                    plot.estimate
                        .iter()
                        .map(|e| (e.t, e.heading_error_rad.to_degrees()))
                        .collect(),
                ),
            }],
        });
    }
    let ev = plot.events;
    let shades = [
        Shade {
            name: "mocap stalled",
            colour: colour::STALL,
            spans: spans(ev, K::MocapStallStarted, K::MocapStallEnded, t_end),
        },
        Shade {
            name: "tracking lost",
            colour: colour::UNTRACKED,
            spans: spans(ev, K::TrackingLost, K::TrackingRegained, t_end),
        },
        Shade {
            name: "in a mocap dead zone",
            colour: colour::DEAD_ZONE,
            spans: spans(ev, K::DeadZoneEntered, K::DeadZoneLeft, t_end),
        },
        Shade {
            name: "out of its lane",
            colour: colour::LANE,
            spans: spans(ev, K::LaneDepartureEntered, K::LaneDepartureLeft, t_end),
        },
    ];
    let faults: Vec<f64> = ev
        .iter()
        .filter(|e| e.kind == K::FaultInjected)
        .map(|e| e.t)
        .collect();
    let panel_px = 300;
    let title_px = 40;
    let mut svg = String::new();
    let mut frames = Vec::new();
    {
        let height = title_px + panel_px * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (ERRORS_WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(&plot.title, ("sans-serif", 21))
            .map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels.len(), 1));
        for (area, panel) in areas.iter().zip(panels) {
            let (area, legend) = area.split_horizontally(ERRORS_WIDTH - LEGEND_WIDTH);
            let values = panel
                .lines
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .filter(|v| v.is_finite());
            let (lo, hi) = values.fold((0.0_f64, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let hi = if hi <= lo { lo + 0.1 } else { hi };
            let pad = (hi - lo) * 0.06;
            let (x0, x1) = panel.x_range;
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(48)
                .y_label_area_size(72)
                .build_cartesian_2d(x0..x1, lo..(hi + pad))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(panel.x_label)
                .y_desc(panel.y_label)
                .label_style(("sans-serif", TICK_PX))
                .axis_desc_style(("sans-serif", TICK_PX + 1))
                .max_light_lines(0)
                .bold_line_style(RGBColor(225, 225, 225))
                .draw()
                .map_err(|e| e.to_string())?;
            let mut legend_rows: Vec<(String, RGBColor, Option<LineStyle>)> = panel
                .lines
                .iter()
                .map(|l| (l.name.clone(), l.colour, Some(l.style)))
                .collect();
            if panel.time {
                for shade in shades.iter().filter(|s| !s.spans.is_empty()) {
                    let fill = shade.colour.mix(0.22).filled();
                    chart
                        .draw_series(shade.spans.iter().map(|&(a, b)| {
                            Rectangle::new([(a, lo), (b.max(a + 0.02), hi + pad)], fill)
                        }))
                        .map_err(|e| e.to_string())?;
                    legend_rows.push((shade.name.into(), shade.colour, None));
                }
                if !faults.is_empty() {
                    let h = (hi + pad - lo) * 0.06;
                    chart
                        .draw_series(faults.iter().map(|&t| {
                            PathElement::new(
                                vec![(t, lo), (t, lo + h)],
                                colour::FAULT.stroke_width(1),
                            )
                        }))
                        .map_err(|e| e.to_string())?;
                    legend_rows.push((
                        format!("fault injected ({})", faults.len()),
                        colour::FAULT,
                        Some(LineStyle::Solid),
                    ));
                }
            }
            for line in panel.lines.iter().rev() {
                let style = line.colour.stroke_width(2);
                let points = line.points.iter().copied();
                match line.style {
                    LineStyle::Solid => chart.draw_series(LineSeries::new(points, style)),
                    LineStyle::Dashed => {
                        chart.draw_series(DashedLineSeries::new(points, 10, 6, style))
                    }
                    LineStyle::Dotted => {
                        chart.draw_series(DashedLineSeries::new(points, 3, 4, style))
                    }
                }
                .map_err(|e| e.to_string())?;
            }
            draw_legend(&legend, &legend_rows)?;
            let (xr, yr) = chart.plotting_area().get_pixel_range();
            frames.push(PanelFrame {
                time: panel.time,
                v0: x0,
                v1: x1,
                px0: xr.start,
                px1: xr.end,
                py0: yr.start,
                py1: yr.end,
            });
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(ErrorsSvg {
        svg,
        panels: frames,
    })
}

/// A panel's legend in its own column beside the data: a swatch (a line in its style, or a
/// shaded box) and the name, a row each.
#[cfg(feature = "plots")]
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[(String, RGBColor, Option<LineStyle>)],
) -> Result<(), String> {
    let row_px = 24;
    for (k, (name, colour, style)) in rows.iter().enumerate() {
        let y = 30 + row_px * k as i32;
        let swatch =
            |e: Result<(), _>| e.map_err(|e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string());
        match style {
            None => swatch(area.draw(&Rectangle::new(
                [(4, y - 8), (30, y + 8)],
                colour.mix(0.35).filled(),
            )))?,
            Some(LineStyle::Solid) => swatch(area.draw(&PathElement::new(
                vec![(4, y), (30, y)],
                colour.stroke_width(2),
            )))?,
            Some(LineStyle::Dashed) => {
                swatch(area.draw(&plotters::element::DashedPathElement::new(
                    vec![(4, y), (30, y)],
                    8,
                    4,
                    colour.stroke_width(2),
                )))?
            }
            Some(LineStyle::Dotted) => {
                swatch(area.draw(&plotters::element::DashedPathElement::new(
                    vec![(4, y), (30, y)],
                    3,
                    4,
                    colour.stroke_width(2),
                )))?
            }
        }
        swatch(area.draw(&Text::new(
            name.clone(),
            (38, y - 8),
            ("sans-serif", TICK_PX).into_font().color(&BLACK),
        )))?;
    }
    Ok(())
}
