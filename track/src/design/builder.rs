//! A generic road builder: roads drawn by pieces (straights and arcs) with their
//! lanes and painted lines laid out by [`Layout`], junctions whose movements
//! between arms a rule allows or bans, a two-lane roundabout ([`roundabout`]),
//! traffic lights, zebra crossings and zones. Every coordinate is rounded as the
//! fixture stores it.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::geometry::{self, wrap_angle, Piece, Point, Pose};
use crate::model::{
    Feature, FeatureKind, Junction, Lane, LaneKind, LaneLine, LineStyle, Rect, Road, Track, Zone,
};

/// Lane width.
pub const LANE_M: f64 = 0.183;
/// Painted line width.
pub const LINE_M: f64 = 0.008;
/// From a lane's outer line to the road edge.
pub const MARGIN_M: f64 = 0.025;

/// Width of a road with `n` lanes: n lanes, n + 1 lines, two margins.
pub fn road_width(n: usize) -> f64 {
    n as f64 * LANE_M + (n + 1) as f64 * LINE_M + 2.0 * MARGIN_M
}

/// How the lanes of a road are laid out across it.
#[derive(Clone, Copy)]
pub(super) enum Layout {
    /// One lane each way; `overtaking` paints the centre line dashed.
    TwoWay { overtaking: bool },
    /// `n` lanes in the road's direction.
    OneWay(usize),
    /// One lane two lanes wide, in the road's direction.
    Auxiliary,
}

/// Which end of a road meets a junction.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum End {
    Start,
    Finish,
}

/// The lanes of one built road, in road direction order (rightmost first).
struct BuiltRoad {
    forward: Vec<usize>,
    backward: Vec<usize>,
}

/// A movement through a junction, for the rule that allows or bans it.
pub(super) struct Move {
    pub from_arm: usize,
    pub to_road: usize,
    pub turn: Turn,
    /// Sideways offset between the two lanes (for straight movements).
    pub shift: f64,
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum Turn {
    Straight,
    Left,
    Right,
}

/// The usual rule: turns are allowed, straight on only into the lane ahead.
pub(super) fn standard(m: &Move) -> bool {
    m.turn != Turn::Straight || m.shift < 0.12
}

pub(super) struct Builder {
    pub track: Track,
    built: Vec<BuiltRoad>,
}

fn lane_pose_at_start(points: &[Point]) -> Pose {
    let d = points[1].minus(points[0]);
    Pose {
        at: points[0],
        heading: d.y.atan2(d.x),
    }
}

fn lane_pose_at_end(points: &[Point]) -> Pose {
    let n = points.len();
    let d = points[n - 1].minus(points[n - 2]);
    Pose {
        at: points[n - 1],
        heading: d.y.atan2(d.x),
    }
}

fn round_all(points: Vec<Point>) -> Vec<Point> {
    let mut out: Vec<Point> = points.into_iter().map(Point::rounded).collect();
    out.dedup();
    out
}

pub(super) fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
    [
        Point::new(x0, y0),
        Point::new(x1, y0),
        Point::new(x1, y1),
        Point::new(x0, y1),
    ]
    .map(Point::rounded)
    .to_vec()
}

impl Builder {
    /// An empty track called `name` on `platform`.
    pub(super) fn new(name: &str, platform: Rect) -> Builder {
        Builder {
            track: Track {
                name: name.into(),
                platform,
                zones: Vec::new(),
                roads: Vec::new(),
                junctions: Vec::new(),
                lanes: Vec::new(),
                lane_lines: Vec::new(),
                features: Vec::new(),
                bounds: Default::default(),
            },
            built: Vec::new(),
        }
    }

    fn add_lane(&mut self, kind: LaneKind, on: usize, width_m: f64, centre: Vec<Point>) -> usize {
        self.track.lanes.push(Lane {
            kind,
            on,
            width_m,
            centre: round_all(centre),
            next: Vec::new(),
        });
        self.track.lanes.len() - 1
    }

    fn line(&mut self, style: LineStyle, centre_line: bool, points: Vec<Point>) {
        self.track.lane_lines.push(LaneLine {
            style,
            width_m: LINE_M,
            centre_line,
            points: round_all(points),
        });
    }

    /// Adds a road drawn by `pieces` from `start` and its lanes and lines.
    pub(super) fn road(
        &mut self,
        name: &str,
        zone: &str,
        start: Pose,
        pieces: &[Piece],
        layout: Layout,
    ) -> usize {
        let id = self.track.roads.len();
        let (n, lane_width) = match layout {
            Layout::TwoWay { .. } => (2, LANE_M),
            Layout::OneWay(n) => (n, LANE_M),
            Layout::Auxiliary => (2, 2.0 * LANE_M + LINE_M),
        };
        let width = road_width(n);
        let (centre, _) = geometry::trace(start, pieces, 0.0);
        self.track.roads.push(Road {
            name: name.into(),
            zone: zone.into(),
            width_m: width,
            centre: round_all(centre),
        });
        let line_offset =
            |k: usize| -width / 2.0 + MARGIN_M + LINE_M / 2.0 + k as f64 * (LANE_M + LINE_M);
        let lane_offset = |i: usize| {
            -width / 2.0 + MARGIN_M + LINE_M + LANE_M / 2.0 + i as f64 * (LANE_M + LINE_M)
        };
        let traced = |offset: f64| geometry::trace(start, pieces, offset).0;
        let mut built = BuiltRoad {
            forward: Vec::new(),
            backward: Vec::new(),
        };
        match layout {
            Layout::TwoWay { overtaking } => {
                built.forward.push(self.add_lane(
                    LaneKind::Road,
                    id,
                    lane_width,
                    traced(lane_offset(0)),
                ));
                let mut back = traced(lane_offset(1));
                back.reverse();
                built
                    .backward
                    .push(self.add_lane(LaneKind::Road, id, lane_width, back));
                let style = if overtaking {
                    LineStyle::Dashed
                } else {
                    LineStyle::Solid
                };
                self.line(style, true, traced(line_offset(1)));
            }
            Layout::OneWay(n) => {
                for i in 0..n {
                    built.forward.push(self.add_lane(
                        LaneKind::Road,
                        id,
                        lane_width,
                        traced(lane_offset(i)),
                    ));
                }
                for k in 1..n {
                    self.line(LineStyle::Dashed, false, traced(line_offset(k)));
                }
            }
            Layout::Auxiliary => {
                built
                    .forward
                    .push(self.add_lane(LaneKind::Road, id, lane_width, traced(0.0)));
            }
        }
        self.line(LineStyle::Solid, false, traced(line_offset(0)));
        self.line(LineStyle::Solid, false, traced(line_offset(n)));
        self.built.push(built);
        id
    }

    /// The lanes arriving at and leaving from one end of a road.
    pub(super) fn lanes_at(&self, road: usize, end: End) -> (Vec<usize>, Vec<usize>) {
        let b = &self.built[road];
        match end {
            End::Start => (b.backward.clone(), b.forward.clone()),
            End::Finish => (b.forward.clone(), b.backward.clone()),
        }
    }

    fn junction(&mut self, name: &str, zone: &str, area: Vec<Point>) -> usize {
        self.track.junctions.push(Junction {
            name: name.into(),
            zone: zone.into(),
            area,
        });
        self.track.junctions.len() - 1
    }

    /// Connects lane `from` to lane `to` through junction `junction` along `path`.
    fn connect(&mut self, junction: usize, from: usize, to: usize, path: Vec<Point>) {
        let c = self.add_lane(LaneKind::Junction, junction, LANE_M, path);
        self.track.lanes[from].next.push(c);
        self.track.lanes[c].next.push(to);
    }

    /// An intersection: every movement between its arms (each arm one or
    /// more road ends) that `rule` allows, except U-turns.
    pub(super) fn intersection(
        &mut self,
        name: &str,
        zone: &str,
        area: Vec<Point>,
        arms: &[&[(usize, End)]],
        rule: impl Fn(&Move) -> bool,
    ) -> usize {
        let j = self.junction(name, zone, area);
        for (ai, arm_in) in arms.iter().enumerate() {
            for &(road_in, end_in) in arm_in.iter() {
                let (incoming, _) = self.lanes_at(road_in, end_in);
                for a in incoming {
                    let pa = lane_pose_at_end(&self.track.lanes[a].centre);
                    for (bi, arm_out) in arms.iter().enumerate() {
                        if bi == ai {
                            continue;
                        }
                        for &(road_out, end_out) in arm_out.iter() {
                            let (_, outgoing) = self.lanes_at(road_out, end_out);
                            for b in outgoing {
                                let pb = lane_pose_at_start(&self.track.lanes[b].centre);
                                let delta = wrap_angle(pb.heading - pa.heading);
                                if delta.abs() > 2.6 {
                                    continue;
                                }
                                let turn = if delta.abs() < 0.5 {
                                    Turn::Straight
                                } else if delta > 0.0 {
                                    Turn::Left
                                } else {
                                    Turn::Right
                                };
                                let shift = Point::unit(pa.heading).cross(pb.at.minus(pa.at)).abs();
                                let m = Move {
                                    from_arm: ai,
                                    to_road: road_out,
                                    turn,
                                    shift,
                                };
                                if rule(&m) {
                                    self.connect(j, a, b, geometry::connection(pa, pb));
                                }
                            }
                        }
                    }
                }
            }
        }
        j
    }

    fn feature(&mut self, kind: FeatureKind, at: Point, heading: f64, size_m: f64) {
        self.track.features.push(Feature {
            kind,
            at: at.rounded(),
            heading: (heading * 1e4).round() / 1e4,
            size_m,
        });
    }

    /// A zebra crossing across road `road` at arc length fraction `t` of it.
    pub(super) fn zebra(&mut self, road: usize, t: f64) {
        let r = &self.track.roads[road];
        let s = geometry::length(&r.centre) * t;
        let p = geometry::slice(&r.centre, s, s + 0.01);
        let d = p[p.len() - 1].minus(p[0]);
        let (at, w) = (p[0], r.width_m);
        self.feature(FeatureKind::ZebraCrossing, at, d.y.atan2(d.x), w);
    }

    /// A traffic light for the traffic arriving on `lane`, beside its end.
    pub(super) fn light_for(&mut self, lane: usize) {
        let pose = lane_pose_at_end(&self.track.lanes[lane].centre);
        let at = pose.offset(-0.13);
        self.feature(FeatureKind::TrafficLight, at, pose.heading + PI, 0.05);
    }

    pub(super) fn zone(&mut self, id: &str, name: &str, min: Point, max: Point, label_at: Point) {
        self.track.zones.push(Zone {
            id: id.into(),
            name: name.into(),
            area: Rect {
                min: min.rounded(),
                max: max.rounded(),
            },
            label_at,
        });
    }
}

/// A two-lane roundabout, counter-clockwise.
pub(super) struct Ring<'a> {
    /// The ring road's name, and the name of each avenue's entry junction.
    pub road: &'a str,
    pub entry: &'a str,
    pub zone: &'a str,
    pub centre: Point,
    /// Centre-line radii of the lanes, outer first.
    pub lane_radii: [f64; 2],
    /// Radius of the ring road's centre line.
    pub road_radius: f64,
    /// Where the avenues start, measured from the centre.
    pub attach_m: f64,
}

/// The roundabout: ring lanes split where avenues join, entry and exit
/// connections, a junction area per avenue, traffic lights on the island and a
/// monument in its middle. `avenues` are roads that start at the ring and lead
/// away from it, with the direction they leave in.
pub(super) fn roundabout(b: &mut Builder, ring_at: &Ring, avenues: &[(usize, f64)]) {
    let c = ring_at.centre;
    let road_radius = ring_at.road_radius;
    let (ring_centre, _) = geometry::trace(
        Pose::new(c.x + road_radius, c.y, FRAC_PI_2),
        &[Piece::Arc {
            radius: road_radius,
            angle: 2.0 * PI,
        }],
        0.0,
    );
    let ring = b.track.roads.len();
    b.track.roads.push(Road {
        name: ring_at.road.into(),
        zone: ring_at.zone.into(),
        width_m: road_width(2),
        centre: round_all(ring_centre),
    });
    b.built.push(BuiltRoad {
        forward: Vec::new(),
        backward: Vec::new(),
    });
    let line_radii = [
        road_radius + LANE_M + LINE_M,
        road_radius,
        road_radius - LANE_M - LINE_M,
    ];
    for (k, r) in line_radii.into_iter().enumerate() {
        let style = if k == 1 {
            LineStyle::Dashed
        } else {
            LineStyle::Solid
        };
        b.line(style, false, geometry::arc(c, r, 0.0, 2.0 * PI));
    }
    // Entry and exit angles (from the avenue's direction) per ring lane.
    const ENTRY: [f64; 2] = [0.42, 0.75];
    const EXIT: [f64; 2] = [0.42, 0.75];
    let junctions: Vec<usize> = avenues
        .iter()
        .map(|&(_, phi)| {
            let u = Point::unit(phi);
            let n = u.left();
            let half = road_width(2) / 2.0;
            let mouth = c.plus(u.scale(ring_at.attach_m));
            let outer = road_radius + half;
            let area = vec![
                mouth.minus(n.scale(half)).rounded(),
                mouth.plus(n.scale(half)).rounded(),
                c.plus(Point::unit(phi + 0.45).scale(outer)).rounded(),
                c.plus(Point::unit(phi + 0.2).scale(outer - 0.05)).rounded(),
                c.plus(Point::unit(phi - 0.2).scale(outer - 0.05)).rounded(),
                c.plus(Point::unit(phi - 0.45).scale(outer)).rounded(),
            ];
            b.junction(ring_at.entry, ring_at.zone, area)
        })
        .collect();
    for (lane_index, &r) in ring_at.lane_radii.iter().enumerate() {
        // (angle, Some((avenue, is_entry))) sorted counter-clockwise.
        let mut cuts: Vec<(f64, usize, bool)> = Vec::new();
        for (k, &(_, phi)) in avenues.iter().enumerate() {
            cuts.push((wrap_angle(phi + ENTRY[lane_index]), k, true));
            cuts.push((wrap_angle(phi - EXIT[lane_index]), k, false));
        }
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = cuts.len();
        let segments: Vec<usize> = (0..n)
            .map(|i| {
                let from = cuts[i].0;
                let mut to = cuts[(i + 1) % n].0;
                if to <= from {
                    to += 2.0 * PI;
                }
                b.add_lane(LaneKind::Road, ring, LANE_M, geometry::arc(c, r, from, to))
            })
            .collect();
        for i in 0..n {
            b.track.lanes[segments[i]].next.push(segments[(i + 1) % n]);
        }
        for i in 0..n {
            let (angle, k, is_entry) = cuts[i];
            let (avenue, _) = avenues[k];
            let (incoming, outgoing) = b.lanes_at(avenue, End::Start);
            let ring_pose = Pose {
                at: c.plus(Point::unit(angle).scale(r)),
                heading: angle + FRAC_PI_2,
            };
            if is_entry {
                // Segment i starts at this angle.
                for a in incoming {
                    let pa = lane_pose_at_end(&b.track.lanes[a].centre);
                    let path = entry_path(pa, ring_pose);
                    let ring_start = b.track.lanes[segments[i]].centre[0];
                    let path = with_end(path, ring_start);
                    b.connect(junctions[k], a, segments[i], path);
                }
            } else {
                // Segment i − 1 ends at this angle.
                let prev = segments[(i + n - 1) % n];
                let from = *b.track.lanes[prev].centre.last().expect("arc");
                for o in outgoing {
                    let pb = lane_pose_at_start(&b.track.lanes[o].centre);
                    let path = with_start(entry_path(ring_pose, pb), from);
                    b.connect(junctions[k], prev, o, path);
                }
            }
        }
    }
    // Traffic lights on the island, facing the circulating traffic before
    // each entry; the monument in the middle.
    for &(_, phi) in avenues {
        let a = phi - 0.1;
        let at = c.plus(Point::unit(a).scale(0.095));
        b.feature(FeatureKind::TrafficLight, at, a - FRAC_PI_2, 0.05);
    }
    b.feature(FeatureKind::Monument, c, 0.0, 0.06);
}

/// Entry or exit path between an avenue lane and the ring (a smooth curve).
fn entry_path(from: Pose, to: Pose) -> Vec<Point> {
    geometry::bezier(
        from.at,
        Point::unit(from.heading),
        to.at,
        Point::unit(to.heading),
    )
}

fn with_end(mut path: Vec<Point>, end: Point) -> Vec<Point> {
    *path.last_mut().expect("non-empty path") = end;
    path
}

fn with_start(mut path: Vec<Point>, start: Point) -> Vec<Point> {
    path[0] = start;
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn road_widths_match_the_spec() {
        assert!((road_width(2) - 0.440).abs() < 1e-9);
        assert!((road_width(1) - 0.249).abs() < 1e-9);
    }
}
