//! The generator of the track fixtures: the scaled Guatemala City track (SPEC §8) and its
//! three validation routes. The Rust here is the source; `fixtures/track/guatemala.json`
//! and `fixtures/routes/route{1,2,3}.csv` are its output, written with
//! `cargo run -p track --example regenerate`, and a test checks the committed files equal
//! it (`track/tests/track.rs`). The built-in track ([`crate::Track::builtin`]) is the
//! embedded JSON, so nothing at run time depends on this generator.
//!
//! - `builder.rs`: the generic road builder (roads, lanes, lines, junctions, roundabouts).
//! - `guatemala.rs`: the city's layout, built with it.
//! - `routes.rs`: the validation routes' end points, planned on the track.

mod builder;
mod guatemala;
mod routes;

pub use builder::{road_width, LANE_M, LINE_M, MARGIN_M};
pub use guatemala::guatemala;
pub use routes::{validation_routes, ROUTE_ENDS, ROUTE_SPACING_M};
