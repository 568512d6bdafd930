//! `hil-runner map --out FILE`: the track with the mocap dead zones shaded.

use std::path::PathBuf;

use track::{MapSvg, Track};

use super::say;

pub(super) fn map(out: PathBuf, markers: u32, cell: f64) -> Result<i32, String> {
    let layout = match markers {
        3 => fake_robotat::MarkerLayout::Three,
        4 => fake_robotat::MarkerLayout::Four,
        n => return Err(format!("--markers {n}: expected 3 or 4")),
    };
    let track = Track::builtin();
    let height = fake_robotat::AgentConfig::default().marker_height_m;
    let visibility = fake_robotat::VisibilityMap::compute(
        &fake_robotat::CameraLayout::builtin(),
        &layout,
        height,
        cell,
    );
    let dead: Vec<(f64, f64, f64)> = visibility
        .cells()
        .filter(|(_, _, tracked)| !tracked)
        .map(|(x, y, _)| (x, y, cell))
        .collect();
    let svg = MapSvg::new(&track)
        .shade_cells(&dead, "mocap dead zone")
        .finish();
    std::fs::write(&out, svg).map_err(|e| format!("{}: {e}", out.display()))?;
    say(format!(
        "{}: dead zones {:.2} m² with {markers} markers",
        out.display(),
        visibility.dead_area_m2()
    ));
    Ok(0)
}
