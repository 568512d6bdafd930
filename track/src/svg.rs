//! SVG map of the track: platform, green areas, roads, lane lines, junctions,
//! features and zone names, with caller-given shaded cells (e.g. mocap dead
//! zones), polylines (planned route, executed path), labelled markers, a
//! title and a legend. The view grows to show anything drawn off the platform.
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

/// The rig's one colour scheme for paths, colour-blind safe (Okabe–Ito) and told apart by line
/// style as well: the report's map, the live view and `compare` draw with these.
impl PathStyle {
    /// A planned route: dashed dark grey.
    pub fn planned() -> PathStyle {
        PathStyle {
            colour: "#555555".into(),
            width_px: 2.5,
            dashed: true,
        }
    }

    /// An executed (true) path: solid blue.
    pub fn executed() -> PathStyle {
        PathStyle {
            colour: "#0072b2".into(),
            width_px: 3.0,
            dashed: false,
        }
    }

    /// A firmware's estimated path: dashed orange.
    pub fn estimated() -> PathStyle {
        PathStyle {
            colour: "#e69f00".into(),
            width_px: 2.0,
            dashed: true,
        }
    }
}

/// The shape of a marker.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
    Cross,
    Diamond,
}

/// Where the map puts the world: pixel `x = x0 + x_m · scale`, `y = y0 − y_m · scale`
/// (an SVG `matrix(scale 0 0 −scale x0 y0)`), for drawing over the map in metres.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MapFrame {
    pub x0: f64,
    pub y0: f64,
    /// Pixels per metre.
    pub scale: f64,
}

/// Builder of the map drawing.
pub struct MapSvg<'a> {
    track: &'a Track,
    overlays: String,
    legend: Vec<(String, String)>,
    title: Option<String>,
    /// The drawn area in metres: the platform, grown to what is drawn off it.
    view_min: Point,
    view_max: Point,
    /// Overlays are drawn after the view is known: (kind, data) replayed in finish().
    items: Vec<Item>,
}

/// Something drawn over the map.
enum Item {
    Cells(Vec<(f64, f64, f64)>),
    Line(Vec<Point>, PathStyle, bool),
    Mark(Point, Marker, String),
}

/// Height of the title line, pixels.
const TITLE_PX: f64 = 26.0;

/// The stroke attributes of a line style.
fn stroke(style: &PathStyle) -> String {
    let dash = if style.dashed {
        " stroke-dasharray=\"8 5\""
    } else {
        ""
    };
    format!(
        "fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash}",
        escape_xml(&style.colour),
        style.width_px
    )
}

/// One marker centred at pixel (x, y).
fn marker_svg(x: f64, y: f64, shape: Marker, colour: &str) -> String {
    let c = escape_xml(colour);
    match shape {
        Marker::Circle => format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"{c}\" stroke=\"white\" stroke-width=\"1.5\"/>"),
        Marker::Square => format!("<rect x=\"{:.1}\" y=\"{:.1}\" width=\"11\" height=\"11\" fill=\"{c}\" stroke=\"white\" stroke-width=\"1.5\"/>", x - 5.5, y - 5.5),
        Marker::Diamond => format!("<polygon points=\"{x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1}\" fill=\"{c}\" stroke=\"white\" stroke-width=\"1.5\"/>", y - 7.0, x + 7.0, y + 7.0, x - 7.0),
        Marker::Cross => format!("<path d=\"M{:.1},{:.1} L{:.1},{:.1} M{:.1},{:.1} L{:.1},{:.1}\" stroke=\"{c}\" stroke-width=\"3\"/>", x - 6.0, y - 6.0, x + 6.0, y + 6.0, x - 6.0, y + 6.0, x + 6.0, y - 6.0),
    }
}

/// Text for XML or HTML content and attributes (the rig's SVG maps, HTML
/// reports and JUnit files): markup and quotes escaped, and the characters
/// XML 1.0 cannot carry (control characters from a firmware's output) shown
/// as `\u{…}`.
pub fn escape_xml(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\n' | '\t' => out.push(c),
            '\r' => out.push_str("&#13;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
            c => out.push(c),
        }
    }
    out
}

impl<'a> MapSvg<'a> {
    pub fn new(track: &'a Track) -> MapSvg<'a> {
        MapSvg {
            track,
            overlays: String::new(),
            legend: Vec::new(),
            title: None,
            view_min: track.platform.min,
            view_max: track.platform.max,
            items: Vec::new(),
        }
    }

    /// A title above the map (also the document's `<title>`); a long one is wrapped into lines
    /// as wide as the drawing.
    pub fn title(mut self, text: &str) -> MapSvg<'a> {
        self.title = Some(text.to_string());
        self
    }

    /// Grows the view to show `pts` (with a margin), e.g. a robot that left the platform.
    fn include(&mut self, pts: &[Point]) {
        const MARGIN_M: f64 = 0.2;
        const FARTHEST_M: f64 = 50.0;
        for p in pts.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
            let (x, y) = (
                p.x.clamp(-FARTHEST_M, FARTHEST_M),
                p.y.clamp(-FARTHEST_M, FARTHEST_M),
            );
            self.view_min.x = self.view_min.x.min(x - MARGIN_M);
            self.view_min.y = self.view_min.y.min(y - MARGIN_M);
            self.view_max.x = self.view_max.x.max(x + MARGIN_M);
            self.view_max.y = self.view_max.y.max(y + MARGIN_M);
        }
    }

    fn top(&self) -> f64 {
        MARGIN_PX + TITLE_PX * self.title_lines().len() as f64
    }

    /// The title wrapped at word boundaries to about the drawing's width (7 px a character).
    fn title_lines(&self) -> Vec<String> {
        let Some(title) = &self.title else {
            return Vec::new();
        };
        let width_px = (self.view_max.x - self.view_min.x) * SCALE + LEGEND_PX;
        let max_chars = ((width_px / 7.5) as usize).max(40);
        let mut lines: Vec<String> = Vec::new();
        for part in title.split('\n') {
            let mut line = String::new();
            for word in part.split(' ') {
                if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > max_chars {
                    lines.push(std::mem::take(&mut line));
                }
                if !line.is_empty() {
                    line.push(' ');
                }
                line.push_str(word);
            }
            lines.push(line);
        }
        lines
    }

    fn px(&self, p: Point) -> (f64, f64) {
        (
            MARGIN_PX + (p.x - self.view_min.x) * SCALE,
            self.top() + (self.view_max.y - p.y) * SCALE,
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
        self.items.push(Item::Cells(cells.to_vec()));
        self.legend.push((
            // as the zones look over a road (left) and over a green area (right)
            format!(
                "<rect x=\"0\" y=\"-8\" width=\"11\" height=\"14\" fill=\"{ASPHALT}\"/>\
                 <rect x=\"11\" y=\"-8\" width=\"11\" height=\"14\" fill=\"{GRASS}\"/>\
                 <rect x=\"0\" y=\"-8\" width=\"22\" height=\"14\" fill=\"#b0124f\" fill-opacity=\"0.28\"/>"
            ),
            label.into(),
        ));
        self
    }

    /// Draws a polyline in `style`, its start marked with a dot and named
    /// `label` in the legend. An empty label draws the bare line only (for
    /// many lines in one style).
    pub fn polyline(mut self, pts: &[Point], style: PathStyle, label: &str) -> MapSvg<'a> {
        self.include(pts);
        let stroke = stroke(&style);
        self.items
            .push(Item::Line(pts.to_vec(), style, !label.is_empty()));
        if !label.is_empty() {
            self.legend.push((
                format!("<line x1=\"0\" y1=\"0\" x2=\"22\" y2=\"0\" {stroke}/>"),
                label.into(),
            ));
        }
        self
    }

    /// Marks each of `pts` with `shape` in `colour`, named `label` once in the legend (nothing
    /// is added for no points).
    pub fn markers(
        mut self,
        pts: &[Point],
        shape: Marker,
        colour: &str,
        label: &str,
    ) -> MapSvg<'a> {
        if pts.is_empty() {
            return self;
        }
        self.include(pts);
        for p in pts {
            self.items.push(Item::Mark(*p, shape, colour.to_string()));
        }
        self.legend
            .push((marker_svg(11.0, 0.0, shape, colour), label.into()));
        self
    }

    fn draw_items(&mut self) {
        let items = std::mem::take(&mut self.items);
        for item in items {
            match item {
                Item::Cells(cells) => {
                    let mut g = String::from("<g fill=\"#b0124f\" fill-opacity=\"0.28\">\n");
                    for (x, y, size) in cells {
                        let (px, py) = self.px(Point::new(x - size / 2.0, y + size / 2.0));
                        let s = size * SCALE;
                        let _ = writeln!(
                            g,
                            "<rect x=\"{px:.1}\" y=\"{py:.1}\" width=\"{s:.1}\" height=\"{s:.1}\"/>"
                        );
                    }
                    g.push_str("</g>\n");
                    self.overlays.push_str(&g);
                }
                Item::Line(pts, style, mark_start) => {
                    let _ = writeln!(
                        self.overlays,
                        "<path d=\"{}\" {}/>",
                        self.path_data(&pts, false),
                        stroke(&style)
                    );
                    if let (true, Some(&start)) = (mark_start, pts.first()) {
                        let (x, y) = self.px(start);
                        let _ = writeln!(
                            self.overlays,
                            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{}\"/>",
                            escape_xml(&style.colour)
                        );
                    }
                }
                Item::Mark(p, shape, colour) => {
                    let (x, y) = self.px(p);
                    let _ = writeln!(self.overlays, "{}", marker_svg(x, y, shape, &colour));
                }
            }
        }
    }

    /// The finished SVG document and where it put the world.
    pub fn finish_with_frame(self) -> (String, MapFrame) {
        let frame = MapFrame {
            x0: MARGIN_PX - self.view_min.x * SCALE,
            y0: self.top() + self.view_max.y * SCALE,
            scale: SCALE,
        };
        (self.finish(), frame)
    }

    /// The finished SVG document.
    pub fn finish(mut self) -> String {
        self.draw_items();
        let t = self.track;
        let (w, h) = (
            (self.view_max.x - self.view_min.x) * SCALE,
            (self.view_max.y - self.view_min.y) * SCALE,
        );
        let total_w = w + 2.0 * MARGIN_PX + LEGEND_PX;
        let total_h = h + 2.0 * MARGIN_PX + self.top() - MARGIN_PX;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{total_w:.0}\" height=\"{total_h:.0}\" viewBox=\"0 0 {total_w:.0} {total_h:.0}\" font-family=\"sans-serif\">"
        );
        let _ = writeln!(
            s,
            "<title>{}</title>",
            escape_xml(self.title.as_deref().unwrap_or(&t.name))
        );
        let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
        for (k, line) in self.title_lines().iter().enumerate() {
            let _ = writeln!(
                s,
                "<text class=\"title\" x=\"{MARGIN_PX}\" y=\"{:.0}\" font-size=\"15\"{}>{}</text>",
                MARGIN_PX + 6.0 + TITLE_PX * k as f64,
                if k == 0 { " font-weight=\"bold\"" } else { "" },
                escape_xml(line)
            );
        }
        // Platform: green areas everywhere roads are not.
        let (px0, py0) = self.px(Point::new(t.platform.min.x, t.platform.max.y));
        let (pw, ph) = (
            (t.platform.max.x - t.platform.min.x) * SCALE,
            (t.platform.max.y - t.platform.min.y) * SCALE,
        );
        let _ = writeln!(
            s,
            "<rect class=\"platform\" x=\"{px0:.1}\" y=\"{py0:.1}\" width=\"{pw:.1}\" height=\"{ph:.1}\" fill=\"{GRASS}\" stroke=\"black\" stroke-width=\"2\"/>"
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
                escape_xml(&z.name)
            );
        }
        // Legend.
        let lx = w + 2.0 * MARGIN_PX;
        let _ = writeln!(
            s,
            "<g class=\"legend\" transform=\"translate({lx:.1},{:.1})\" font-size=\"13\">",
            self.top()
        );
        let _ = writeln!(
            s,
            "<text x=\"0\" y=\"0\" font-weight=\"bold\">{}</text>",
            escape_xml(&t.name)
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
                escape_xml(label)
            );
        }
        s.push_str("</g>\n</svg>\n");
        s
    }
}
