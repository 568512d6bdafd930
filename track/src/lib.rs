//! The scaled Guatemala City track of the Robotat lab (SPEC §8): roads,
//! lanes, zones and features as data (`fixtures/track/guatemala.json`), the
//! directed lane graph, Dijkstra route planning, route measures and SVG maps.
//!
//! ```
//! use track::{Point, Route, Track};
//! let track = Track::builtin();
//! let route = track.plan_route(Point::new(-0.4545, -1.76), Point::new(0.12, -0.9645), 0.1).unwrap();
//! assert_eq!(route, Route::builtin(1).unwrap());
//! assert!(!track.lane_departure(route.points[10]));
//! ```

pub mod design;
mod fixture;
pub mod geometry;
mod model;
mod plan;
mod route;
mod svg;

pub use fixture::TrackError;
pub use geometry::Point;
pub use model::{
    Feature, FeatureKind, Junction, Lane, LaneKind, LaneLine, LineStyle, Rect, Road, Track, Zone,
};
pub use plan::{LanePosition, PlanError};
pub use route::{Route, RouteError, RADIUS_WINDOW_M};
pub use svg::{escape_xml, MapFrame, MapSvg, Marker, PathStyle};
