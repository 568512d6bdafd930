//! The scaled Guatemala City track (SPEC §8), built with the road builder.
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

use std::f64::consts::{FRAC_PI_2, PI};

use super::builder::{rect, road_width, roundabout, standard, Builder, End, Layout, Ring, Turn};
use crate::geometry::{Piece, Point, Pose};
use crate::model::{Rect, Track};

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

/// Builds the track.
pub fn guatemala() -> Track {
    let mut b = Builder::new(
        "Guatemala City, 1:18.75",
        Rect {
            min: Point::new(-1.9, -2.4),
            max: Point::new(1.9, 2.4),
        },
    );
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
        &Ring {
            road: "Obelisco roundabout",
            entry: "Obelisco entry",
            zone: "obelisco",
            centre: RING_CENTRE,
            lane_radii: RING_LANE_RADII,
            road_radius: RING_ROAD_RADIUS,
            attach_m: RING_ATTACH_M,
        },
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
