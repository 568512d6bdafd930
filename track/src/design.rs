//! The generator of the scaled Guatemala City track (SPEC §8), the source of
//! `fixtures/track/guatemala.json`, and the end points of the three
//! validation routes planned on it.
//!
//! Layout on the 3.8 × 4.8 m platform (x ∈ [−1.9, 1.9], y ∈ [−2.4, 2.4]):
//! - **Avenida Reforma** across the top (y ∈ [−0.38, 1.97], x ∈ [−1.9, 0.84]):
//!   from south to north an eastbound auxiliary lane two lanes wide, three
//!   eastbound lanes, a 15 cm planted median, three westbound lanes and the
//!   westbound auxiliary lane. Its ends are junctions with the west side road
//!   and with the street that rises from the 4-way intersection; the
//!   Obelisco's north avenue meets it in the middle. All three have traffic
//!   lights.
//! - **Obelisco** below it: a two-lane roundabout (lane centre-line radii
//!   0.45 m and 0.259 m, counter-clockwise) with traffic lights on its island,
//!   four avenues meeting it (zebra crossings on them) and a 4-way
//!   intersection on its east avenue.
//! - **Carretera a Muxbal** up the east side: one lane each way, no
//!   overtaking, five hairpins of 0.25 m centre-line radius (lane radii
//!   0.1545 m and 0.3455 m) from the 4-way intersection to Reforma.
//! - **Zona 1** in the south-east corner: narrow one-lane one-way streets in a
//!   grid, entered by the 4-way's southbound street and left by a one-way
//!   street along the bottom and up the west side.
//!
//! Traffic drives on the right. Lanes are 183 mm, lines 8 mm, 25 mm from a
//! lane's outer line to the road edge: a two-lane road is 440 mm wide, a
//! one-lane road 249 mm.
//!
//! Regenerate the fixtures with `cargo run -p track --example regenerate`;
//! a test checks the committed files equal this generator's output.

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

/// Sample spacing of the validation routes.
pub const ROUTE_SPACING_M: f64 = 0.10;

/// Start and end of the three validation routes (fixtures/routes/routeN.csv).
pub const ROUTE_ENDS: [(Point, Point); 3] = [
    // 1: on the south avenue just before the roundabout, round it (out west),
    // up the west side, east along Reforma, down through the 4-way
    // intersection, to just before entering the roundabout from the east.
    (Point::new(-0.4545, -1.76), Point::new(0.12, -0.9645)),
    // 2: on the east avenue before the Muxbal curves, up the five hairpins, to
    // just before the Reforma junction.
    (Point::new(0.12, -1.1555), Point::new(0.95, 1.5355)),
    // 3: from the last Muxbal hairpin into Reforma's westbound auxiliary
    // lane, along it, across all of Reforma at its west end and away down the
    // west side.
    (Point::new(1.7655, 1.19), Point::new(-1.7755, -0.75)),
];

// Layout constants (metres).
const RING_CENTRE: Point = Point::new(-0.55, -1.06);
const RING_LANE_RADII: [f64; 2] = [0.45, 0.259];
const RING_ROAD_RADIUS: f64 = 0.3545;
/// Where the avenues start, measured from the ring's centre.
const RING_ATTACH_M: f64 = 0.62;
const REFORMA_TOP: f64 = 1.97;
const SEPARATOR_M: f64 = 0.03;
const MEDIAN_M: f64 = 0.15;
const X_WEST_END: f64 = -1.46;
const X_A: f64 = -0.55;
const X_B: f64 = 0.62;
const X_WEST_SIDE: f64 = -1.68;
const Y_ZONA1_TOP: f64 = -1.58;
const Y_ZONA1_BOTTOM: f64 = -2.08;
const X_ZONA1_STREET: f64 = 1.15;
const MUXBAL_RADIUS: f64 = 0.25;
const MUXBAL_X_EAST: f64 = 1.42;
const MUXBAL_X_WEST: f64 = 1.36;

/// How the lanes of a road are laid out across it.
#[derive(Clone, Copy)]
enum Layout {
    /// One lane each way; `overtaking` paints the centre line dashed.
    TwoWay { overtaking: bool },
    /// `n` lanes in the road's direction.
    OneWay(usize),
    /// One lane two lanes wide, in the road's direction.
    Auxiliary,
}

/// Which end of a road meets a junction.
#[derive(Clone, Copy, PartialEq)]
enum End {
    Start,
    Finish,
}

/// The lanes of one built road, in road direction order (rightmost first).
struct BuiltRoad {
    forward: Vec<usize>,
    backward: Vec<usize>,
}

/// A movement through a junction, for the rule that allows or bans it.
struct Move {
    from_arm: usize,
    to_road: usize,
    turn: Turn,
    /// Sideways offset between the two lanes (for straight movements).
    shift: f64,
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Turn {
    Straight,
    Left,
    Right,
}

/// The usual rule: turns are allowed, straight on only into the lane ahead.
fn standard(m: &Move) -> bool {
    m.turn != Turn::Straight || m.shift < 0.12
}

struct Builder {
    track: Track,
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

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point> {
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
    fn new() -> Builder {
        Builder {
            track: Track {
                name: "Guatemala City, 1:18.75".into(),
                platform: Rect {
                    min: Point::new(-1.9, -2.4),
                    max: Point::new(1.9, 2.4),
                },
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
    fn road(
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
    fn lanes_at(&self, road: usize, end: End) -> (Vec<usize>, Vec<usize>) {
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
    fn intersection(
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
    fn zebra(&mut self, road: usize, t: f64) {
        let r = &self.track.roads[road];
        let s = geometry::length(&r.centre) * t;
        let p = geometry::slice(&r.centre, s, s + 0.01);
        let d = p[p.len() - 1].minus(p[0]);
        let (at, w) = (p[0], r.width_m);
        self.feature(FeatureKind::ZebraCrossing, at, d.y.atan2(d.x), w);
    }

    /// A traffic light for the traffic arriving on `lane`, beside its end.
    fn light_for(&mut self, lane: usize) {
        let pose = lane_pose_at_end(&self.track.lanes[lane].centre);
        let at = pose.offset(-0.13);
        self.feature(FeatureKind::TrafficLight, at, pose.heading + PI, 0.05);
    }

    fn zone(&mut self, id: &str, name: &str, min: Point, max: Point, label_at: Point) {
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

/// The roundabout: ring lanes split where avenues join, entry and exit
/// connections, a junction area per avenue. `avenues` are roads that start at
/// the ring and lead away from it, with the direction they leave in.
fn roundabout(b: &mut Builder, avenues: &[(usize, f64)]) {
    let c = RING_CENTRE;
    let (ring_centre, _) = geometry::trace(
        Pose::new(c.x + RING_ROAD_RADIUS, c.y, FRAC_PI_2),
        &[Piece::Arc {
            radius: RING_ROAD_RADIUS,
            angle: 2.0 * PI,
        }],
        0.0,
    );
    let ring = b.track.roads.len();
    b.track.roads.push(Road {
        name: "Obelisco roundabout".into(),
        zone: "obelisco".into(),
        width_m: road_width(2),
        centre: round_all(ring_centre),
    });
    b.built.push(BuiltRoad {
        forward: Vec::new(),
        backward: Vec::new(),
    });
    let line_radii = [
        RING_ROAD_RADIUS + LANE_M + LINE_M,
        RING_ROAD_RADIUS,
        RING_ROAD_RADIUS - LANE_M - LINE_M,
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
            let mouth = c.plus(u.scale(RING_ATTACH_M));
            let outer = RING_ROAD_RADIUS + half;
            let area = vec![
                mouth.minus(n.scale(half)).rounded(),
                mouth.plus(n.scale(half)).rounded(),
                c.plus(Point::unit(phi + 0.45).scale(outer)).rounded(),
                c.plus(Point::unit(phi + 0.2).scale(outer - 0.05)).rounded(),
                c.plus(Point::unit(phi - 0.2).scale(outer - 0.05)).rounded(),
                c.plus(Point::unit(phi - 0.45).scale(outer)).rounded(),
            ];
            b.junction("Obelisco entry", "obelisco", area)
        })
        .collect();
    for (lane_index, &r) in RING_LANE_RADII.iter().enumerate() {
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
    // each entry; the Obelisco in the middle.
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

/// Builds the track.
pub fn guatemala() -> Track {
    let mut b = Builder::new();
    let c = RING_CENTRE;
    let two_way = Layout::TwoWay { overtaking: true };
    let one_way = Layout::OneWay(1);

    // Reforma's carriageways, south to north: (layout, centre y, eastbound).
    let aux_w = road_width(2);
    let main_w = road_width(3);
    let y_aux_n = REFORMA_TOP - aux_w / 2.0;
    let y_main_n = REFORMA_TOP - aux_w - SEPARATOR_M - main_w / 2.0;
    let y_main_s = y_main_n - main_w - MEDIAN_M;
    let y_aux_s = y_main_s - main_w / 2.0 - SEPARATOR_M - aux_w / 2.0;
    let reforma_bottom = y_aux_s - aux_w / 2.0;
    let carriageways = [
        (
            "Reforma auxiliary lane eastbound",
            Layout::Auxiliary,
            y_aux_s,
            true,
        ),
        (
            "Avenida Reforma eastbound",
            Layout::OneWay(3),
            y_main_s,
            true,
        ),
        (
            "Avenida Reforma westbound",
            Layout::OneWay(3),
            y_main_n,
            false,
        ),
        (
            "Reforma auxiliary lane westbound",
            Layout::Auxiliary,
            y_aux_n,
            false,
        ),
    ];
    let half2 = road_width(2) / 2.0;
    let half1 = road_width(1) / 2.0;
    let a_west = X_A - half2;
    let a_east = X_A + half2;
    let b_west = X_B - half2;
    let b_east = X_B + half2;
    // Each carriageway in two parts: west end → A, A → B. Returns ends to
    // attach: (road, end at the west side of the part, end at its east side).
    let mut parts: Vec<[(usize, End); 2]> = Vec::new();
    for (x0, x1) in [(X_WEST_END, a_west), (a_east, b_west)] {
        for &(name, layout, y, eastbound) in &carriageways {
            let (start, ends) = if eastbound {
                (Pose::new(x0, y, 0.0), [End::Start, End::Finish])
            } else {
                (Pose::new(x1, y, PI), [End::Finish, End::Start])
            };
            let r = b.road(name, "reforma", start, &[Piece::Straight(x1 - x0)], layout);
            parts.push([(r, ends[0]), (r, ends[1])]);
        }
    }
    let west_part_west: Vec<(usize, End)> = parts[0..4].iter().map(|p| p[0]).collect();
    let west_part_east: Vec<(usize, End)> = parts[0..4].iter().map(|p| p[1]).collect();
    let east_part_west: Vec<(usize, End)> = parts[4..8].iter().map(|p| p[0]).collect();
    let east_part_east: Vec<(usize, End)> = parts[4..8].iter().map(|p| p[1]).collect();
    let aux_west_east_part = parts[7][0].0;

    // The Obelisco's avenues, leaving the ring.
    let attach = |phi: f64| {
        let p = c.plus(Point::unit(phi).scale(RING_ATTACH_M));
        Pose::new(p.x, p.y, phi)
    };
    let north_avenue = b.road(
        "Obelisco north avenue",
        "obelisco",
        attach(FRAC_PI_2),
        &[Piece::Straight(reforma_bottom - (c.y + RING_ATTACH_M))],
        two_way,
    );
    let south_avenue = b.road(
        "Obelisco south avenue",
        "obelisco",
        attach(-FRAC_PI_2),
        &[Piece::Straight(
            c.y - RING_ATTACH_M - (Y_ZONA1_BOTTOM + half1),
        )],
        two_way,
    );
    let east_avenue = b.road(
        "Obelisco east avenue",
        "obelisco",
        attach(0.0),
        &[Piece::Straight(b_west - (c.x + RING_ATTACH_M))],
        two_way,
    );
    let west_avenue = b.road(
        "Obelisco west avenue",
        "obelisco",
        attach(PI),
        &[Piece::Straight((c.x - RING_ATTACH_M) - X_WEST_END)],
        two_way,
    );
    roundabout(
        &mut b,
        &[
            (south_avenue, -FRAC_PI_2),
            (east_avenue, 0.0),
            (north_avenue, FRAC_PI_2),
            (west_avenue, PI),
        ],
    );

    // Streets around the 4-way intersection at (X_B, c.y).
    let four_top = c.y + half2;
    let four_bottom = c.y - half2;
    let b_middle = b.road(
        "4-way north street",
        "obelisco",
        Pose::new(X_B, four_top, FRAC_PI_2),
        &[Piece::Straight(reforma_bottom - four_top)],
        two_way,
    );
    let b_south1 = b.road(
        "4-way south street",
        "zona1",
        Pose::new(X_B, four_bottom, -FRAC_PI_2),
        &[Piece::Straight(four_bottom - (Y_ZONA1_TOP + half1))],
        one_way,
    );
    let b_south2 = b.road(
        "4-way south street",
        "zona1",
        Pose::new(X_B, Y_ZONA1_TOP - half1, -FRAC_PI_2),
        &[Piece::Straight(
            (Y_ZONA1_TOP - half1) - (Y_ZONA1_BOTTOM + half1),
        )],
        one_way,
    );
    let r = MUXBAL_RADIUS;
    let leg = MUXBAL_X_EAST - MUXBAL_X_WEST;
    let hairpin = |angle: f64| Piece::Arc { radius: r, angle };
    let muxbal = b.road(
        "Carretera a Muxbal",
        "muxbal",
        Pose::new(b_east, c.y, 0.0),
        &[
            Piece::Straight(MUXBAL_X_EAST - b_east),
            hairpin(PI),
            Piece::Straight(leg),
            hairpin(-PI),
            Piece::Straight(leg),
            hairpin(PI),
            Piece::Straight(leg),
            hairpin(-PI),
            Piece::Straight(leg),
            hairpin(PI),
            Piece::Straight(MUXBAL_X_EAST - b_east),
        ],
        Layout::TwoWay { overtaking: false },
    );

    // Zona 1: a one-way loop (east along the top street, down the east side,
    // west along the bottom) crossed by a northbound street.
    let zr = 0.2;
    let z_corner = 1.65 - zr;
    let z_street_w = X_ZONA1_STREET - half1;
    let z_street_e = X_ZONA1_STREET + half1;
    let zona_top = b.road(
        "Zona 1 street",
        "zona1",
        Pose::new(b_east, Y_ZONA1_TOP, 0.0),
        &[Piece::Straight(z_street_w - b_east)],
        one_way,
    );
    let zona_loop = b.road(
        "Zona 1 street",
        "zona1",
        Pose::new(z_street_e, Y_ZONA1_TOP, 0.0),
        &[
            Piece::Straight(z_corner - z_street_e),
            Piece::Arc {
                radius: zr,
                angle: -FRAC_PI_2,
            },
            Piece::Straight(Y_ZONA1_TOP - Y_ZONA1_BOTTOM - 2.0 * zr),
            Piece::Arc {
                radius: zr,
                angle: -FRAC_PI_2,
            },
            Piece::Straight(z_corner - z_street_e),
        ],
        one_way,
    );
    let zona_bottom = b.road(
        "Zona 1 street",
        "zona1",
        Pose::new(z_street_w, Y_ZONA1_BOTTOM, PI),
        &[Piece::Straight(z_street_w - b_east)],
        one_way,
    );
    let zona_cross = b.road(
        "Zona 1 street",
        "zona1",
        Pose::new(X_ZONA1_STREET, Y_ZONA1_BOTTOM + half1, FRAC_PI_2),
        &[Piece::Straight(Y_ZONA1_TOP - Y_ZONA1_BOTTOM - 2.0 * half1)],
        one_way,
    );
    // The one-way street along the bottom and up the west side.
    let bottom_east = b.road(
        "Zona 1 bottom street",
        "zona1",
        Pose::new(b_west, Y_ZONA1_BOTTOM, PI),
        &[Piece::Straight(b_west - (c.x + half2))],
        one_way,
    );
    let corner_r = 0.3;
    let west_t_bottom = c.y - half2;
    let bottom_west = b.road(
        "West side street",
        "obelisco",
        Pose::new(c.x - half2, Y_ZONA1_BOTTOM, PI),
        &[
            Piece::Straight((c.x - half2) - (X_WEST_SIDE + corner_r)),
            Piece::Arc {
                radius: corner_r,
                angle: -FRAC_PI_2,
            },
            Piece::Straight(west_t_bottom - (Y_ZONA1_BOTTOM + corner_r)),
        ],
        one_way,
    );
    let west_side = b.road(
        "West side street",
        "reforma",
        Pose::new(X_WEST_SIDE, c.y + half2, FRAC_PI_2),
        &[Piece::Straight(reforma_bottom - (c.y + half2))],
        two_way,
    );

    // Junctions.
    let x_west = -1.9;
    b.intersection(
        "Reforma west end",
        "reforma",
        rect(x_west, reforma_bottom, X_WEST_END, REFORMA_TOP),
        &[&west_part_west, &[(west_side, End::Finish)]],
        standard,
    );
    // The north avenue's right turn onto Reforma eastbound is banned: traffic
    // from the Obelisco heads west or goes round by the west side.
    b.intersection(
        "Reforma at the Obelisco avenue",
        "reforma",
        rect(a_west, reforma_bottom, a_east, REFORMA_TOP),
        &[
            &west_part_east,
            &east_part_west,
            &[(north_avenue, End::Finish)],
        ],
        |m| standard(m) && !(m.from_arm == 2 && m.turn == Turn::Right),
    );
    // Muxbal feeds the westbound auxiliary lane.
    b.intersection(
        "Reforma east end",
        "reforma",
        rect(b_west, reforma_bottom, b_east, REFORMA_TOP),
        &[
            &east_part_east,
            &[(b_middle, End::Finish)],
            &[(muxbal, End::Finish)],
        ],
        |m| match (m.from_arm, m.turn) {
            (2, Turn::Straight) => m.to_road == aux_west_east_part,
            _ => standard(m),
        },
    );
    b.intersection(
        "4-way intersection",
        "obelisco",
        rect(b_west, four_bottom, b_east, four_top),
        &[
            &[(east_avenue, End::Finish)],
            &[(b_middle, End::Start)],
            &[(muxbal, End::Start)],
            &[(b_south1, End::Start)],
        ],
        standard,
    );
    b.intersection(
        "Zona 1, 4-way south street",
        "zona1",
        rect(b_west, Y_ZONA1_TOP - half1, b_east, Y_ZONA1_TOP + half1),
        &[
            &[(b_south1, End::Finish)],
            &[(b_south2, End::Start)],
            &[(zona_top, End::Start)],
        ],
        standard,
    );
    b.intersection(
        "Zona 1, top street",
        "zona1",
        rect(
            z_street_w,
            Y_ZONA1_TOP - half1,
            z_street_e,
            Y_ZONA1_TOP + half1,
        ),
        &[
            &[(zona_top, End::Finish)],
            &[(zona_loop, End::Start)],
            &[(zona_cross, End::Finish)],
        ],
        standard,
    );
    b.intersection(
        "Zona 1, bottom street",
        "zona1",
        rect(
            z_street_w,
            Y_ZONA1_BOTTOM - half1,
            z_street_e,
            Y_ZONA1_BOTTOM + half1,
        ),
        &[
            &[(zona_loop, End::Finish)],
            &[(zona_bottom, End::Start)],
            &[(zona_cross, End::Start)],
        ],
        standard,
    );
    b.intersection(
        "Zona 1, bottom of the 4-way south street",
        "zona1",
        rect(
            b_west,
            Y_ZONA1_BOTTOM - half1,
            b_east,
            Y_ZONA1_BOTTOM + half1,
        ),
        &[
            &[(b_south2, End::Finish)],
            &[(zona_bottom, End::Finish)],
            &[(bottom_east, End::Start)],
        ],
        standard,
    );
    b.intersection(
        "Obelisco south avenue at the bottom street",
        "obelisco",
        rect(
            c.x - half2,
            Y_ZONA1_BOTTOM - half1,
            c.x + half2,
            Y_ZONA1_BOTTOM + half1,
        ),
        &[
            &[(bottom_east, End::Finish)],
            &[(bottom_west, End::Start)],
            &[(south_avenue, End::Finish)],
        ],
        standard,
    );
    b.intersection(
        "Obelisco west avenue at the west side street",
        "obelisco",
        rect(x_west, c.y - half2, X_WEST_END, c.y + half2),
        &[
            &[(bottom_west, End::Finish)],
            &[(west_side, End::Start)],
            &[(west_avenue, End::Finish)],
        ],
        standard,
    );

    // Traffic lights on the approaches of Reforma's junctions and the 4-way,
    // beside each approach's rightmost lane.
    let approaches = west_part_east
        .iter()
        .chain(&east_part_west)
        .chain(&east_part_east)
        .copied()
        .chain([
            (north_avenue, End::Finish),
            (b_middle, End::Finish),
            (muxbal, End::Finish),
            (east_avenue, End::Finish),
            (b_middle, End::Start),
            (muxbal, End::Start),
            (b_south1, End::Start),
        ])
        .collect::<Vec<_>>();
    for (road, end) in approaches {
        if let Some(&lane) = b.lanes_at(road, end).0.first() {
            b.light_for(lane);
        }
    }
    // Zebra crossings on the avenues and the streets by the Obelisco.
    for (road, t) in [
        (south_avenue, 0.4),
        (east_avenue, 0.5),
        (west_avenue, 0.5),
        (b_middle, 0.5),
        (west_side, 0.5),
        (b_south1, 0.5),
    ] {
        b.zebra(road, t);
    }

    b.zone(
        "reforma",
        "Avenida Reforma",
        Point::new(-1.9, reforma_bottom),
        Point::new(b_east, 2.4),
        Point::new(-0.95, 2.18),
    );
    b.zone(
        "obelisco",
        "Obelisco",
        Point::new(-1.9, -2.4),
        Point::new(b_east, reforma_bottom),
        Point::new(-1.05, -1.62),
    );
    b.zone(
        "muxbal",
        "Carretera a Muxbal",
        Point::new(b_east, four_bottom),
        Point::new(1.9, 2.4),
        Point::new(1.37, 1.95),
    );
    b.zone(
        "zona1",
        "Zona 1",
        Point::new(b_east, -2.4),
        Point::new(1.9, four_bottom),
        Point::new(1.3, -2.3),
    );
    b.track
}

/// The track as the fixture stores it: a JSON object with one field a line
/// and, in each list, one item a line (so diffs show which lane changed).
pub fn to_json(track: &Track) -> String {
    fn compact<T: serde::Serialize>(v: &T) -> String {
        serde_json::to_string(v).expect("track data serialises")
    }
    fn list<T: serde::Serialize>(key: &str, items: &[T]) -> String {
        let lines: Vec<String> = items.iter().map(compact).collect();
        format!("\"{key}\": [\n{}\n]", lines.join(",\n"))
    }
    let fields = [
        format!("\"name\": {}", compact(&track.name)),
        format!("\"platform\": {}", compact(&track.platform)),
        list("zones", &track.zones),
        list("roads", &track.roads),
        list("junctions", &track.junctions),
        list("lanes", &track.lanes),
        list("lane_lines", &track.lane_lines),
        list("features", &track.features),
    ];
    format!("{{\n{}\n}}\n", fields.join(",\n"))
}

/// The three validation routes planned on `track` from [`ROUTE_ENDS`].
pub fn validation_routes(track: &Track) -> Result<Vec<crate::Route>, crate::PlanError> {
    ROUTE_ENDS
        .iter()
        .map(|&(from, to)| track.plan_route(from, to, ROUTE_SPACING_M))
        .collect()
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
