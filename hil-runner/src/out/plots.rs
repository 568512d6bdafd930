//! The run's figures, drawn to show what happened and why: `errors.svg` (x, y against the fed
//! goal, the cross-track error with the assertion limits, and the firmware's estimate error
//! over time) and `route.svg` (the track with the mocap dead zones, the planned route, the true
//! and the estimated path, start and end, lane departures, the largest error, where tracking was
//! lost and regained, and a title with the verdict).
//!
//! `errors.svg` is drawn with plotters, behind the default feature `plots`; without it a run
//! writes `route.svg` only. Every line is drawn with at most [`MAX_DRAWN`] points
//! ([`crate::out::decimate`]): the files stay small for a route of a million points.

#[cfg(feature = "plots")]
use plotters::prelude::*;
use track::{MapSvg, Marker, PathStyle, Point, Track};

use crate::model::recorder::GoalSample;
use crate::model::recorder::{EstimateSample, TrackingChange};
use crate::model::world::PathSample;
use crate::out::decimate::{self, MAX_DRAWN};

/// One panel: its label and its series (name, colour, dashed, points).
#[cfg(feature = "plots")]
struct Panel<'a> {
    label: &'a str,
    series: Vec<Series>,
    /// Horizontal limit lines (name, value).
    limits: Vec<(String, f64)>,
}

#[cfg(feature = "plots")]
struct Series {
    name: String,
    colour: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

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
}

/// The other robots' colours (and `compare`'s runs'): Okabe and Ito's palette, safe for
/// colour-blind readers.
pub const ROBOT_COLOURS: [&str; 7] = [
    "#0072b2", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#d55e00", "#000000",
];

/// `route.svg`.
pub fn route_svg(plot: &RoutePlot) -> String {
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
        .polyline(&planned, PathStyle::planned(), "planned route")
        .polyline(&executed, PathStyle::executed(), &true_path)
        .polyline(
            &estimated,
            PathStyle {
                colour: "#e68a00".into(),
                width_px: 1.5,
                dashed: true,
            },
            if estimated.is_empty() {
                ""
            } else {
                "firmware's estimate"
            },
        );
    for (i, other) in plot.others.iter().enumerate() {
        let name = other.name;
        let colour = ROBOT_COLOURS[i % ROBOT_COLOURS.len()];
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
        map = map.markers(
            &end,
            Marker::Square,
            ROBOT_COLOURS[i % ROBOT_COLOURS.len()],
            "",
        );
    }
    if !plot.contacts.is_empty() {
        map = map.markers(&plot.contacts, Marker::Cross, "#000000", "robots touched");
    }
    map.markers(&ends(plot.path.first()), Marker::Circle, "#1a9641", "start")
        .markers(&ends(plot.path.last()), Marker::Square, "#111111", "end")
        .markers(&departures, Marker::Diamond, "#f5d000", "lane departure")
        .markers(&at(false), Marker::Cross, "#7b2cbf", "tracking lost")
        .markers(&at(true), Marker::Circle, "#7b2cbf", "tracking regained")
        .markers(&worst, Marker::Cross, "#d6261b", "largest error")
        .finish()
}

/// Another robot of the world on `route.svg`: its name, true path and its firmware's estimate.
pub struct OtherPath<'a> {
    pub name: &'a str,
    pub path: &'a [PathSample],
    pub estimate: &'a [EstimateSample],
}

/// What `errors.svg` shows.
pub struct ErrorsPlot<'a> {
    pub title: String,
    pub path: &'a [PathSample],
    pub goals: &'a [GoalSample],
    pub estimate: &'a [EstimateSample],
    /// Assertion limits on the cross-track error (name, metres).
    pub limits: Vec<(String, f64)>,
}

/// `errors.svg`: panels over time — x and y (true against the fed goal), the cross-track error
/// (distance to the nearest point of the route) with the assertion limits, and, when the
/// firmware reports its estimate, its position and heading error.
#[cfg(feature = "plots")]
pub fn errors_svg(plot: &ErrorsPlot) -> Result<String, String> {
    let series = |name: &str, colour: RGBColor, dashed: bool, points: Vec<(f64, f64)>| Series {
        name: name.into(),
        colour,
        dashed,
        points: decimate::series(points, MAX_DRAWN),
    };
    let path = plot.path;
    let goals = plot.goals;
    let mut panels = vec![
        Panel {
            label: "x (m)",
            series: vec![
                series(
                    "true x",
                    BLUE,
                    false,
                    path.iter().map(|s| (s.t, s.x)).collect(),
                ),
                series(
                    "fed goal x",
                    RED,
                    true,
                    goals.iter().map(|g| (g.t, g.x)).collect(),
                ),
            ],
            limits: Vec::new(),
        },
        Panel {
            label: "y (m)",
            series: vec![
                series(
                    "true y",
                    BLUE,
                    false,
                    path.iter().map(|s| (s.t, s.y)).collect(),
                ),
                series(
                    "fed goal y",
                    RED,
                    true,
                    goals.iter().map(|g| (g.t, g.y)).collect(),
                ),
            ],
            limits: Vec::new(),
        },
        Panel {
            label: "cross-track error (m)",
            series: vec![series(
                "distance to the route",
                BLUE,
                false,
                path.iter().map(|s| (s.t, s.cross_track_m)).collect(),
            )],
            limits: plot.limits.clone(),
        },
    ];
    if !plot.estimate.is_empty() {
        panels.push(Panel {
            label: "estimate error",
            series: vec![
                series(
                    "position (m)",
                    RGBColor(230, 138, 0),
                    false,
                    plot.estimate
                        .iter()
                        .map(|e| (e.t, e.position_error_m))
                        .collect(),
                ),
                series(
                    "heading (rad)",
                    RGBColor(123, 44, 191),
                    false,
                    plot.estimate
                        .iter()
                        .map(|e| (e.t, e.heading_error_rad))
                        .collect(),
                ),
            ],
            limits: Vec::new(),
        });
    }
    let mut svg = String::new();
    {
        let height = 40 + 280 * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (900, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(&plot.title, ("sans-serif", 16))
            .map_err(|e| e.to_string())?;
        let areas = root.split_evenly((panels.len(), 1));
        let t_end = path
            .last()
            .map(|s| s.t)
            .into_iter()
            .chain(goals.last().map(|g| g.t))
            .fold(1.0_f64, f64::max);
        let t_start = path.first().map_or(0.0, |s| s.t).min(t_end - 1e-3);
        for (area, panel) in areas.iter().zip(panels) {
            let values = panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .chain(panel.limits.iter().map(|l| l.1))
                .filter(|v| v.is_finite());
            let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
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
                .y_desc(panel.label)
                .draw()
                .map_err(|e| e.to_string())?;
            for s in panel.series {
                let colour = s.colour;
                let style = colour.stroke_width(if s.dashed { 1 } else { 2 });
                let drawn = if s.dashed {
                    chart.draw_series(DashedLineSeries::new(s.points, 6, 4, style))
                } else {
                    chart.draw_series(LineSeries::new(s.points, style))
                };
                drawn
                    .map_err(|e| e.to_string())?
                    .label(s.name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            for (k, (name, value)) in panel.limits.into_iter().enumerate() {
                let colour = [RGBColor(214, 38, 27), RGBColor(255, 127, 0)][k % 2];
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(t_start, value), (t_end, value)],
                        8,
                        4,
                        colour.stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(format!("{name} limit {value:.3}"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
