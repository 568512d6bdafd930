//! `hil-runner route --from X,Y --to X,Y`: a route planned on the lane graph.

use std::path::PathBuf;

use track::{Point, Track};

use super::say;

pub(super) fn route(
    from: Point,
    to: Point,
    spacing: f64,
    csv: Option<PathBuf>,
) -> Result<i32, String> {
    let track = Track::builtin();
    let route = track
        .plan_route(from, to, spacing)
        .map_err(|e| e.to_string())?;
    let (radius, at) = route.tightest_radius();
    say(format!(
        "{} points, {:.2} m; tightest radius {:.3} m at ({:.2}, {:.2})",
        route.points.len(),
        route.length(),
        radius,
        at.x,
        at.y
    ));
    if let Some(path) = csv {
        std::fs::write(&path, route.to_csv()).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(0)
}
