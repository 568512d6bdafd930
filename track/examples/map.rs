//! Draws the built-in track with the three validation routes to an SVG file.
//!
//! `cargo run -p track --example map -- OUT.svg`

use track::{MapSvg, PathStyle, Route, Track};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).ok_or("usage: map OUT.svg")?;
    let track = Track::builtin();
    let colours = ["#1f4fd1", "#c2185b", "#6a1b9a"];
    let mut map = MapSvg::new(&track);
    for n in 1..=3u8 {
        let route = Route::builtin(n).ok_or("missing built-in route")?;
        let style = PathStyle {
            colour: colours[usize::from(n - 1)].into(),
            ..PathStyle::planned()
        };
        map = map.polyline(
            &route.points,
            style,
            &format!("route {n} ({:.1} m)", route.length()),
        );
    }
    std::fs::write(out, map.finish())?;
    Ok(())
}
