//! The three validation routes (`fixtures/routes/route{1,2,3}.csv`): where each
//! starts and ends, planned on the track with Dijkstra at a fixed spacing.

use crate::geometry::Point;
use crate::model::Track;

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

/// The three validation routes planned on `track` from [`ROUTE_ENDS`].
pub fn validation_routes(track: &Track) -> Result<Vec<crate::Route>, crate::PlanError> {
    ROUTE_ENDS
        .iter()
        .map(|&(from, to)| track.plan_route(from, to, ROUTE_SPACING_M))
        .collect()
}
