//! Prints, for the three- and four-marker layouts, the tracked/untracked map of the platform
//! (5 cm cells, tracked at every heading), its dead area, the depth of the dead bands under the
//! top and above the bottom edge across the width, and how much of each given route (CSV `x,y`
//! with a header line, e.g. `fixtures/routes/route1.csv`) is tracked:
//!
//!     cargo run -p fake-robotat --example visibility_map -- [CAMERAS.toml] [ROUTE.csv …]
//!
//! An argument ending in `.toml` is the camera layout (default: the built-in fixture); every
//! other argument is a route.

use std::path::Path;
use std::process::ExitCode;

use fake_robotat::{
    AgentConfig, CameraLayout, MarkerLayout, PlanarPose, Visibility, VisibilityMap,
};

const CELL_M: f64 = 0.05;
/// Headings tried per route point (every 5°, as the map does).
const HEADINGS: usize = 72;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("visibility_map: {message}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let (layouts, route_paths): (Vec<String>, Vec<String>) =
        std::env::args().skip(1).partition(|a| a.ends_with(".toml"));
    let cameras = match layouts.as_slice() {
        [] => CameraLayout::builtin(),
        [path] => CameraLayout::load(Path::new(path)).map_err(|e| e.to_string())?,
        _ => return Err("give at most one camera layout (.toml)".into()),
    };
    let routes = route_paths
        .iter()
        .map(|path| read_route(path).map(|points| (path.as_str(), points)))
        .collect::<Result<Vec<_>, _>>()?;
    let height = AgentConfig::default().marker_height_m;
    let visibility = Visibility::new(&cameras);
    let (half_x, _) = cameras.half_platform();
    for (name, markers) in [
        ("3 markers", MarkerLayout::Three),
        ("4 markers", MarkerLayout::Four),
    ] {
        let map = VisibilityMap::compute(&cameras, &markers, height, CELL_M);
        println!(
            "{name}: dead area {:.3} m²\n{}",
            map.dead_area_m2(),
            map.to_ascii()
        );
        println!("{name}: dead band depth (m) under the top / above the bottom edge");
        let columns = (2.0 * half_x / CELL_M).ceil() as usize;
        let last = (columns - 1) % 5 != 0;
        for column in (0..columns).step_by(5).chain(last.then_some(columns - 1)) {
            let x = -half_x + (column as f64 + 0.5) * CELL_M;
            let (top, bottom) = dead_depths(&map, &cameras, x);
            println!("  x = {x:+.3}: {top:.2} / {bottom:.2}");
        }
        let positions = markers.positions();
        for (path, points) in &routes {
            let tracked = |pose: PlanarPose| visibility.is_tracked(&positions, height, pose);
            let share = |count: usize| count as f64 / points.len() as f64;
            let every = points
                .iter()
                .filter(|p| {
                    headings().all(|yaw| {
                        tracked(PlanarPose {
                            x: p[0],
                            y: p[1],
                            yaw,
                        })
                    })
                })
                .count();
            let worst = headings()
                .map(|yaw| {
                    points
                        .iter()
                        .filter(|p| {
                            tracked(PlanarPose {
                                x: p[0],
                                y: p[1],
                                yaw,
                            })
                        })
                        .count()
                })
                .min()
                .unwrap_or(0);
            let along = points
                .iter()
                .zip(points.iter().skip(1))
                .filter(|(p, next)| {
                    let yaw = (next[1] - p[1]).atan2(next[0] - p[0]);
                    tracked(PlanarPose {
                        x: p[0],
                        y: p[1],
                        yaw,
                    })
                })
                .count();
            println!(
                "{name}: {path} ({} points) tracked at every heading {:.3}, at the worst single \
                 heading {:.3}, facing along the route {:.3}",
                points.len(),
                share(every),
                share(worst),
                along as f64 / (points.len() - 1).max(1) as f64,
            );
        }
        println!();
    }
    Ok(())
}

fn headings() -> impl Iterator<Item = f64> {
    (0..HEADINGS).map(|k| k as f64 * std::f64::consts::TAU / HEADINGS as f64)
}

/// Depth of the dead cells under the top edge and above the bottom edge, at `x`.
fn dead_depths(map: &VisibilityMap, cameras: &CameraLayout, x: f64) -> (f64, f64) {
    let (_, half_y) = cameras.half_platform();
    let rows = (2.0 * half_y / CELL_M).ceil() as usize;
    let depth = |sign: f64| {
        let dead = (0..rows)
            .take_while(|k| !map.is_tracked(x, sign * (half_y - (*k as f64 + 0.5) * CELL_M)))
            .count();
        dead as f64 * CELL_M
    };
    (depth(1.0), depth(-1.0))
}

/// Points of a route CSV: a header line, then `x,y` per line (metres).
fn read_route(path: &str) -> Result<Vec<[f64; 2]>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let points = text
        .lines()
        .enumerate()
        .skip(1)
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(index, line)| {
            let fields: Vec<f64> = line
                .split(',')
                .map(|f| f.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{path}:{}: {e}", index + 1))?;
            match fields.as_slice() {
                [x, y, ..] => Ok([*x, *y]),
                _ => Err(format!("{path}:{}: expected x,y", index + 1)),
            }
        })
        .collect::<Result<Vec<_>, String>>()?;
    if points.is_empty() {
        return Err(format!("{path}: no points"));
    }
    Ok(points)
}
