//! SVG map of the track: platform, green areas, roads, lane lines, junctions,
//! features and zone names, with caller-given shaded cells (e.g. mocap dead
//! zones) and polylines (planned route, executed path) and a legend.
//!
//! ```
//! use track::{MapSvg, PathStyle, Route, Track};
//! let track = Track::builtin();
//! let route = Route::builtin(1).unwrap();
//! let svg = MapSvg::new(&track)
//!     .shade_cells(&[(-1.8, 2.3, 0.1)], "mocap dead zone")
//!     .polyline(&route.points, PathStyle::planned(), "planned route 1")
//!     .finish();
//! assert!(svg.starts_with("<svg"));
//! ```

use std::fmt::Write;

use crate::geometry::Point;
use crate::model::{FeatureKind, LineStyle, Track};

/// Pixels per metre.
const SCALE: f64 = 180.0;
const MARGIN_PX: f64 = 30.0;
const LEGEND_PX: f64 = 250.0;
const ASPHALT: &str = "#5b5e63";
const GRASS: &str = "#8fc07a";

/// How a polyline is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct PathStyle {
    /// Any SVG colour.
    pub colour: String,
    pub width_px: f64,
    pub dashed: bool,
}

impl PathStyle {
    /// A planned route: dashed blue.
    pub fn planned() -> PathStyle {
        PathStyle {
            colour: "#1f4fd1".into(),
            width_px: 2.5,
            dashed: true,
        }
    }

    /// An executed path: solid red.
    pub fn executed() -> PathStyle {
        PathStyle {
            colour: "#d6261b".into(),
            width_px: 2.0,
            dashed: false,
        }
    }
}

/// Builder of the map drawing.
pub struct MapSvg<'a> {
    track: &'a Track,
    overlays: String,
    legend: Vec<(String, String)>,
}

/// Escapes text for SVG content and attributes.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl<'a> MapSvg<'a> {
    pub fn new(track: &'a Track) -> MapSvg<'a> {
        MapSvg {
            track,
            overlays: String::new(),
            legend: Vec::new(),
        }
    }

    fn px(&self, p: Point) -> (f64, f64) {
        let r = &self.track.platform;
        (
            MARGIN_PX + (p.x - r.min.x) * SCALE,
            MARGIN_PX + (r.max.y - p.y) * SCALE,
        )
    }

    fn path_data(&self, pts: &[Point], close: bool) -> String {
        let mut d = String::new();
        for (i, p) in pts.iter().enumerate() {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{}{x:.1},{y:.1}", if i == 0 { "M" } else { " L" });
        }
        if close {
            d.push_str(" Z");
        }
        d
    }

    /// Shades square cells `(centre x, centre y, side)` in metres.
    pub fn shade_cells(mut self, cells: &[(f64, f64, f64)], label: &str) -> MapSvg<'a> {
        let mut g = String::from("<g fill=\"#b0124f\" fill-opacity=\"0.28\">\n");
        for &(x, y, size) in cells {
            let (px, py) = self.px(Point::new(x - size / 2.0, y + size / 2.0));
            let s = size * SCALE;
            let _ = writeln!(
                g,
                "<rect x=\"{px:.1}\" y=\"{py:.1}\" width=\"{s:.1}\" height=\"{s:.1}\"/>"
            );
        }
        g.push_str("</g>\n");
        self.overlays.push_str(&g);
        self.legend.push((
            "<rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"#b0124f\" fill-opacity=\"0.28\"/>".into(),
            label.into(),
        ));
        self
    }

    /// Draws a polyline in `style`, its start marked with a dot and named
    /// `label` in the legend. An empty label draws the bare line only (for
    /// many lines in one style).
    pub fn polyline(mut self, pts: &[Point], style: PathStyle, label: &str) -> MapSvg<'a> {
        let dash = if style.dashed {
            " stroke-dasharray=\"8 5\""
        } else {
            ""
        };
        let stroke = format!(
            "fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash}",
            escape(&style.colour),
            style.width_px
        );
        let _ = writeln!(
            self.overlays,
            "<path d=\"{}\" {stroke}/>",
            self.path_data(pts, false)
        );
        if label.is_empty() {
            return self;
        }
        if let Some(&start) = pts.first() {
            let (x, y) = self.px(start);
            let _ = writeln!(
                self.overlays,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{}\"/>",
                escape(&style.colour)
            );
        }
        self.legend.push((
            format!("<line x1=\"0\" y1=\"0\" x2=\"22\" y2=\"0\" {stroke}/>"),
            label.into(),
        ));
        self
    }

    /// The finished SVG document.
    pub fn finish(self) -> String {
        let t = self.track;
        let (w, h) = (
            (t.platform.max.x - t.platform.min.x) * SCALE,
            (t.platform.max.y - t.platform.min.y) * SCALE,
        );
        let total_w = w + 2.0 * MARGIN_PX + LEGEND_PX;
        let total_h = h + 2.0 * MARGIN_PX;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{total_w:.0}\" height=\"{total_h:.0}\" viewBox=\"0 0 {total_w:.0} {total_h:.0}\" font-family=\"sans-serif\">"
        );
        let _ = writeln!(s, "<title>{}</title>", escape(&t.name));
        let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
        // Platform: green areas everywhere roads are not.
        let _ = writeln!(
            s,
            "<rect x=\"{MARGIN_PX}\" y=\"{MARGIN_PX}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"{GRASS}\" stroke=\"black\" stroke-width=\"2\"/>"
        );
        // Zones, faintly outlined.
        for z in &t.zones {
            let (x0, y0) = self.px(Point::new(z.area.min.x, z.area.max.y));
            let (x1, y1) = self.px(Point::new(z.area.max.x, z.area.min.y));
            let _ = writeln!(
                s,
                "<rect x=\"{x0:.1}\" y=\"{y0:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#2d5a27\" stroke-width=\"1\" stroke-dasharray=\"3 4\"/>",
                x1 - x0,
                y1 - y0
            );
        }
        // Junction areas and roads.
        for j in &t.junctions {
            let _ = writeln!(
                s,
                "<path d=\"{}\" fill=\"{ASPHALT}\"/>",
                self.path_data(&j.area, true)
            );
        }
        for r in &t.roads {
            let closed = r.centre.len() > 2
                && r.centre[0].distance(*r.centre.last().expect("points")) < 1e-6;
            let _ = writeln!(
                s,
                "<path d=\"{}\" fill=\"none\" stroke=\"{ASPHALT}\" stroke-width=\"{:.1}\" stroke-linejoin=\"round\"/>",
                self.path_data(&r.centre, closed),
                r.width_m * SCALE
            );
        }
        // Lane lines.
        for l in &t.lane_lines {
            let colour = if l.centre_line { "#f2c230" } else { "white" };
            let dash = match l.style {
                LineStyle::Dashed => " stroke-dasharray=\"6 6\"",
                LineStyle::Solid => "",
            };
            let _ = writeln!(
                s,
                "<path d=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{:.2}\"{dash}/>",
                self.path_data(&l.points, false),
                l.width_m * SCALE
            );
        }
        // Features.
        for f in &t.features {
            let (x, y) = self.px(f.at);
            let deg = -f.heading.to_degrees();
            match f.kind {
                FeatureKind::ZebraCrossing => {
                    let across = f.size_m * SCALE;
                    let depth = 0.06 * SCALE;
                    let _ = write!(
                        s,
                        "<g transform=\"translate({x:.1},{y:.1}) rotate({deg:.1})\">"
                    );
                    let stripes = 7;
                    for k in 0..stripes {
                        let yy = -across / 2.0 + (k as f64 + 0.25) * across / stripes as f64;
                        let _ = write!(
                            s,
                            "<rect x=\"{:.1}\" y=\"{yy:.1}\" width=\"{depth:.1}\" height=\"{:.1}\" fill=\"white\"/>",
                            -depth / 2.0,
                            across / stripes as f64 / 2.0
                        );
                    }
                    s.push_str("</g>\n");
                }
                FeatureKind::TrafficLight => {
                    let _ = writeln!(
                        s,
                        "<g transform=\"translate({x:.1},{y:.1}) rotate({deg:.1})\"><rect x=\"-3\" y=\"-7\" width=\"6\" height=\"14\" rx=\"1.5\" fill=\"#222\"/><circle cx=\"0\" cy=\"-3.5\" r=\"2\" fill=\"#e33\"/><circle cx=\"0\" cy=\"3.5\" r=\"2\" fill=\"#3c3\"/></g>"
                    );
                }
                FeatureKind::Monument => {
                    let r = f.size_m * SCALE / 2.0;
                    let _ = writeln!(
                        s,
                        "<polygon points=\"{x:.1},{:.1} {:.1},{:.1} {:.1},{:.1}\" fill=\"#f5f0e0\" stroke=\"#555\"/>",
                        y - r * 1.6,
                        x - r * 0.6,
                        y + r,
                        x + r * 0.6,
                        y + r
                    );
                }
            }
        }
        s.push_str(&self.overlays);
        // Zone names.
        for z in &t.zones {
            let (x, y) = self.px(z.label_at);
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"15\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"#123\" stroke=\"white\" stroke-width=\"3\" paint-order=\"stroke\">{}</text>",
                escape(&z.name)
            );
        }
        // Legend.
        let lx = w + 2.0 * MARGIN_PX;
        let _ = writeln!(
            s,
            "<g transform=\"translate({lx:.1},{MARGIN_PX})\" font-size=\"13\">"
        );
        let _ = writeln!(
            s,
            "<text x=\"0\" y=\"0\" font-weight=\"bold\">{}</text>",
            escape(&t.name)
        );
        let fixed = [
            (format!("<rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"{ASPHALT}\"/>"), "road".to_string()),
            (format!("<rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"{GRASS}\"/>"), "green area".to_string()),
            (
                "<line x1=\"0\" y1=\"0\" x2=\"22\" y2=\"0\" stroke=\"white\" stroke-width=\"2\" stroke-dasharray=\"5 3\"/><rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"none\" stroke=\"#999\"/>"
                    .to_string(),
                "lane line".to_string(),
            ),
            (
                "<rect x=\"8\" y=\"-7\" width=\"6\" height=\"14\" rx=\"1.5\" fill=\"#222\"/>".to_string(),
                "traffic light".to_string(),
            ),
            (
                format!("<rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"{ASPHALT}\"/><rect x=\"3\" y=\"-6\" width=\"3\" height=\"10\" fill=\"white\"/><rect x=\"10\" y=\"-6\" width=\"3\" height=\"10\" fill=\"white\"/><rect x=\"17\" y=\"-6\" width=\"3\" height=\"10\" fill=\"white\"/>"),
                "zebra crossing".to_string(),
            ),
        ];
        for (k, (icon, label)) in fixed.iter().chain(self.legend.iter()).enumerate() {
            let y = 28.0 + 24.0 * k as f64;
            let _ = writeln!(
                s,
                "<g transform=\"translate(0,{y:.0})\">{icon}<text x=\"30\" y=\"5\">{}</text></g>",
                escape(label)
            );
        }
        s.push_str("</g>\n</svg>\n");
        s
    }
}
