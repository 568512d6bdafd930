//! The track as data: roads (for drawing), directed lanes forming the lane
//! graph (road lanes and the connections through junctions), junction areas,
//! lane lines, zones and features; read and written by [`crate::fixture`].

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::geometry::{self, Point};

/// A rectangle given by its corners.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rect {
    pub min: Point,
    pub max: Point,
}

impl Rect {
    pub fn contains(&self, p: Point) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
}

/// A city area of the track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Short identifier: `obelisco`, `muxbal`, `reforma`, `zona1`.
    pub id: String,
    /// The name drawn on the map.
    pub name: String,
    pub area: Rect,
    /// Where the name is drawn.
    pub label_at: Point,
}

/// A stretch of asphalt between junctions, for drawing: a centre line and a
/// width (the lanes on it are in [`Track::lanes`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Road {
    pub name: String,
    pub zone: String,
    pub width_m: f64,
    pub centre: Vec<Point>,
}

/// Whether a lane runs along a road or through a junction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneKind {
    Road,
    Junction,
}

/// One directed lane of the lane graph: its centre line in the direction of
/// travel, its width and the lanes that may follow it (each starts where this
/// one ends).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lane {
    pub kind: LaneKind,
    /// The road (index into [`Track::roads`]) or junction (into
    /// [`Track::junctions`]) the lane belongs to.
    pub on: usize,
    pub width_m: f64,
    pub centre: Vec<Point>,
    pub next: Vec<usize>,
}

impl Lane {
    pub fn length(&self) -> f64 {
        geometry::length(&self.centre)
    }
}

/// An area where lanes cross or meet (intersections, roundabout entries).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Junction {
    pub name: String,
    pub zone: String,
    pub area: Vec<Point>,
}

/// How a painted line looks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineStyle {
    /// Road edge or no-overtaking line.
    Solid,
    /// Between lanes that may be changed.
    Dashed,
}

/// A painted lane line (8 mm wide on the real canvas).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneLine {
    pub style: LineStyle,
    pub width_m: f64,
    /// Yellow centre line between opposite directions (white otherwise).
    pub centre_line: bool,
    pub points: Vec<Point>,
}

/// Something placed on the track.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    TrafficLight,
    ZebraCrossing,
    Monument,
}

/// A traffic light (facing the traffic it controls), a zebra crossing
/// (across a road, `heading` along the road, `size_m` its length across) or
/// the Obelisco monument.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feature {
    pub kind: FeatureKind,
    pub at: Point,
    pub heading: f64,
    pub size_m: f64,
}

/// The whole track.
///
/// Lane queries cache each lane's bounding box on first use; edit the lanes
/// of a track that was already queried through a clone (a clone starts with
/// an empty cache).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    pub name: String,
    pub platform: Rect,
    pub zones: Vec<Zone>,
    pub roads: Vec<Road>,
    pub junctions: Vec<Junction>,
    pub lanes: Vec<Lane>,
    pub lane_lines: Vec<LaneLine>,
    pub features: Vec<Feature>,
    #[serde(skip)]
    pub(crate) bounds: LaneBounds,
}

/// Bounding boxes of the lanes, grown by half their width, computed on first
/// use. Not data: a clone starts empty and equality ignores it.
#[derive(Default)]
pub(crate) struct LaneBounds(OnceLock<Vec<Rect>>);

impl Clone for LaneBounds {
    fn clone(&self) -> Self {
        LaneBounds::default()
    }
}

impl PartialEq for LaneBounds {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for LaneBounds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("LaneBounds")
    }
}

impl Track {
    /// True when `p` (the robot's centre) is outside every lane: farther than
    /// half a lane's width from each lane's centre line and outside every
    /// junction area.
    pub fn lane_departure(&self, p: Point) -> bool {
        let bounds = self.bounds.0.get_or_init(|| {
            self.lanes
                .iter()
                .map(|lane| {
                    let grow = lane.width_m / 2.0;
                    let (mut min, mut max) = (
                        Point::new(f64::MAX, f64::MAX),
                        Point::new(f64::MIN, f64::MIN),
                    );
                    for q in &lane.centre {
                        min = Point::new(min.x.min(q.x), min.y.min(q.y));
                        max = Point::new(max.x.max(q.x), max.y.max(q.y));
                    }
                    Rect {
                        min: Point::new(min.x - grow, min.y - grow),
                        max: Point::new(max.x + grow, max.y + grow),
                    }
                })
                .collect()
        });
        let in_lane = self.lanes.iter().zip(bounds).any(|(lane, b)| {
            b.contains(p)
                && geometry::project(&lane.centre, p)
                    .is_some_and(|pr| pr.distance <= lane.width_m / 2.0)
        });
        let in_junction = || {
            self.junctions
                .iter()
                .any(|j| geometry::polygon_contains(&j.area, p))
        };
        !(in_lane || in_junction())
    }

    /// The lanes that lead into each lane (the lane graph reversed).
    pub fn predecessors(&self) -> Vec<Vec<usize>> {
        let mut pred = vec![Vec::new(); self.lanes.len()];
        for (i, lane) in self.lanes.iter().enumerate() {
            for &n in &lane.next {
                pred[n].push(i);
            }
        }
        pred
    }

    /// The zone whose area holds `p`, if any.
    pub fn zone_at(&self, p: Point) -> Option<&Zone> {
        self.zones.iter().find(|z| z.area.contains(p))
    }
}
