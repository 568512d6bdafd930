//! Draws the built-in track with the three validation routes to an SVG file;
//! `--lanes` also draws every lane and junction movement of the lane graph.
//!
//! `cargo run -p track --example map -- OUT.svg [--lanes]`

use track::{LaneKind, MapSvg, PathStyle, Route, Track};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .ok_or("usage: map OUT.svg [--lanes]")?;
    let track = Track::builtin();
    let mut map = MapSvg::new(&track);
    if args.iter().any(|a| a == "--lanes") {
        for kind in [LaneKind::Road, LaneKind::Junction] {
            let style = PathStyle {
                colour: if kind == LaneKind::Road {
                    "#00e5ff"
                } else {
                    "#ffab00"
                }
                .into(),
                width_px: 0.8,
                dashed: false,
            };
            let label = if kind == LaneKind::Road {
                "lane centre line"
            } else {
                "junction movement"
            };
            let mut first = true;
            for lane in track.lanes.iter().filter(|l| l.kind == kind) {
                map = map.polyline(&lane.centre, style.clone(), if first { label } else { "" });
                first = false;
            }
        }
    }
    let colours = ["#1f4fd1", "#c2185b", "#6a1b9a"];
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
