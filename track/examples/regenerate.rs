//! Writes the track fixtures from the generator in `track::design`:
//! `fixtures/track/guatemala.json` and the three validation routes
//! `fixtures/routes/route{1,2,3}.csv`, planned on it with Dijkstra.
//!
//! Run from anywhere: `cargo run -p track --example regenerate`.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("fixtures");
    let track = track::design::guatemala();
    let json = track.to_json();
    std::fs::write(root.join("track/guatemala.json"), json)?;
    for (n, route) in track::design::validation_routes(&track)?.iter().enumerate() {
        let path = root.join(format!("routes/route{}.csv", n + 1));
        std::fs::write(&path, route.to_csv())?;
        let (r, at) = route.tightest_radius();
        println!(
            "route {}: {} points, {:.2} m, tightest radius {:.3} m at ({:.2}, {:.2})",
            n + 1,
            route.points.len(),
            route.length(),
            r,
            at.x,
            at.y
        );
    }
    Ok(())
}
