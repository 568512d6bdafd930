//! A planned route: the sampled centre line a robot should follow, its CSV
//! form (`x,y` header, one point a line, metres), and the measures the runner
//! reports on it (length, cross-track error, tightest radius).

use std::path::Path;

use crate::geometry::{self, Point};

/// The validation routes, `fixtures/routes/route{1,2,3}.csv`, embedded.
const BUILTIN: [&str; 3] = [
    include_str!("../../fixtures/routes/route1.csv"),
    include_str!("../../fixtures/routes/route2.csv"),
    include_str!("../../fixtures/routes/route3.csv"),
];

/// Arc length each side of a sample over which `tightest_radius` fits its
/// circles: long enough that millimetre rounding does not read as curvature.
pub const RADIUS_WINDOW_M: f64 = 0.1;

/// A route as sampled points, in driving order.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    pub points: Vec<Point>,
}

/// Why a route CSV could not be used.
#[derive(Debug, thiserror::Error)]
pub enum RouteError {
    #[error("cannot read route file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("route {path}, line {line}: {problem}")]
    Parse {
        path: String,
        line: usize,
        problem: String,
    },
    #[error("route {path} has {count} points; a route needs at least two")]
    TooShort { path: String, count: usize },
}

impl Route {
    /// Validation route `n` (1..=3) of the built-in track.
    pub fn builtin(n: u8) -> Option<Route> {
        let text = BUILTIN.get(usize::from(n).checked_sub(1)?)?;
        Some(
            Route::parse_csv(text, &format!("fixtures/routes/route{n}.csv"))
                .expect("the embedded routes are valid (checked by tests)"),
        )
    }

    /// Reads a route from a CSV file with an `x,y` header.
    pub fn load_csv(path: &Path) -> Result<Route, RouteError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| RouteError::Read {
            path: shown.clone(),
            source,
        })?;
        Route::parse_csv(&text, &shown)
    }

    /// Parses CSV text with an `x,y` header; `path` names it in errors.
    /// Blank lines are skipped.
    pub fn parse_csv(text: &str, path: &str) -> Result<Route, RouteError> {
        let err = |line: usize, problem: String| RouteError::Parse {
            path: path.to_string(),
            line,
            problem,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        match lines.next() {
            Some((_, h)) if h.trim().replace(' ', "") == "x,y" => {}
            Some((i, h)) => {
                return Err(err(
                    i + 1,
                    format!("expected the header `x,y`, found `{}`", h.trim()),
                ))
            }
            None => return Err(err(1, "empty file: expected the header `x,y`".into())),
        }
        let mut points = Vec::new();
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let [x, y] = fields[..] else {
                return Err(err(
                    i + 1,
                    format!("expected two fields `x,y`, found {}", fields.len()),
                ));
            };
            let num = |f: &str, name: &str| {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(i + 1, format!("{name} `{f}` is not a finite number")))
            };
            points.push(Point::new(num(x, "x")?, num(y, "y")?));
        }
        if points.len() < 2 {
            return Err(RouteError::TooShort {
                path: path.to_string(),
                count: points.len(),
            });
        }
        Ok(Route { points })
    }

    /// The CSV form: header `x,y`, then one `x,y` line a point, 0.1 mm resolution.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("x,y\n");
        for p in &self.points {
            let p = p.rounded();
            out.push_str(&format!("{:.4},{:.4}\n", p.x, p.y));
        }
        out
    }

    /// Distance from `p` to the route polyline.
    pub fn cross_track_error(&self, p: Point) -> f64 {
        geometry::project(&self.points, p).map_or(f64::INFINITY, |pr| pr.distance)
    }

    /// The smallest radius of the circles through each sample and the samples
    /// [`RADIUS_WINDOW_M`] before and after it, and the sample where it is.
    /// Infinite (at the first point) for a straight or too short route.
    pub fn tightest_radius(&self) -> (f64, Point) {
        let pts = &self.points;
        let first = pts.first().copied().unwrap_or(Point::new(0.0, 0.0));
        if pts.len() < 3 {
            return (f64::INFINITY, first);
        }
        let mean_spacing = self.length() / (pts.len() - 1) as f64;
        let w = ((RADIUS_WINDOW_M / mean_spacing - 1e-9).ceil() as usize).max(1);
        (w..pts.len().saturating_sub(w))
            .map(|i| {
                (
                    geometry::circumradius(pts[i - w], pts[i], pts[i + w]),
                    pts[i],
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .unwrap_or((f64::INFINITY, first))
    }

    /// Length of the route polyline.
    pub fn length(&self) -> f64 {
        geometry::length(&self.points)
    }
}
