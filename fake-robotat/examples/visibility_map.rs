//! Prints the tracked/untracked map of the platform (5 cm cells) and the dead areas for the
//! three- and four-marker layouts: `cargo run -p fake-robotat --example visibility_map [CAMERAS.toml]`.

use std::path::Path;

use fake_robotat::{AgentConfig, CameraLayout, MarkerLayout, VisibilityMap};

fn main() {
    let cameras = match std::env::args().nth(1) {
        Some(path) => match CameraLayout::load(Path::new(&path)) {
            Ok(layout) => layout,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        },
        None => CameraLayout::builtin(),
    };
    let height = AgentConfig::default().marker_height_m;
    for (name, markers) in [
        ("3 markers", MarkerLayout::Three),
        ("4 markers", MarkerLayout::Four),
    ] {
        let map = VisibilityMap::compute(&cameras, &markers, height, 0.05);
        println!(
            "{name}: dead area {:.3} m²\n{}",
            map.dead_area_m2(),
            map.to_ascii()
        );
    }
}
