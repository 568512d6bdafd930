//! The camera model reproduces the observed dead zones (SPEC §2) on a 5 cm map of the
//! platform, and the fourth marker shrinks them.

use fake_robotat::{
    map_fingerprint, AgentConfig, CameraLayout, MarkerLayout, PlanarPose, Visibility, VisibilityMap,
};

const CELL_M: f64 = 0.05;

fn map(markers: MarkerLayout) -> VisibilityMap {
    VisibilityMap::compute(
        &CameraLayout::builtin(),
        &markers,
        AgentConfig::default().marker_height_m,
        CELL_M,
    )
}

/// Depth of the dead band below the top edge (y = +2.4) and above the bottom edge, at `x`.
fn dead_depths(map: &VisibilityMap, x: f64) -> (f64, f64) {
    let steps = (4.8 / CELL_M) as usize;
    let depth = |sign: f64| {
        let dead = (0..steps)
            .take_while(|k| !map.is_tracked(x, sign * (2.4 - (*k as f64 + 0.5) * CELL_M)))
            .count();
        dead as f64 * CELL_M
    };
    (depth(1.0), depth(-1.0))
}

#[test]
fn four_markers_dead_zones_are_the_corners_and_the_top_and_bottom_edges() {
    let map = map(MarkerLayout::Four);
    // Every column: a dead band about 0.5 m deep under the top and above the bottom edge.
    for column in 0..76 {
        let x = -1.875 + column as f64 * CELL_M;
        let (top, bottom) = dead_depths(&map, x);
        for depth in [top, bottom] {
            assert!(
                (0.45..=0.55).contains(&depth),
                "dead band at x = {x:.3} is {depth} m deep"
            );
        }
    }
    // The middle of the bands is exactly the strip beyond |y| = 1.9.
    for x in [-1.0, -0.5, 0.0, 0.5, 1.0] {
        assert_eq!(dead_depths(&map, x), (0.5, 0.5), "at x = {x}");
    }
    // The corner cells are dead (their depth is checked with the other columns above).
    for (x, y) in [(-1.85, 2.35), (1.85, 2.35), (-1.85, -2.35), (1.85, -2.35)] {
        assert!(!map.is_tracked(x, y), "corner ({x}, {y})");
    }
    // Everything else is tracked, the lateral edges included (no dead cell for |y| < 1.85).
    for (x, y, tracked) in map.cells() {
        if y.abs() < 1.85 {
            assert!(tracked, "({x:.3}, {y:.3}) should be tracked");
        }
    }
    let area = map.dead_area_m2();
    assert!((3.75..3.95).contains(&area), "dead area {area} m²");
}

#[test]
fn a_fourth_marker_noticeably_shrinks_the_dead_zones() {
    let three = map(MarkerLayout::Three);
    let four = map(MarkerLayout::Four);
    let (three_area, four_area) = (three.dead_area_m2(), four.dead_area_m2());
    assert!(
        four_area * 1.5 < three_area,
        "3 markers: {three_area} m², 4 markers: {four_area} m²"
    );
    // The fourth marker only adds: wherever three markers are tracked, four are too.
    for (with_three, with_four) in three.cells().zip(four.cells()) {
        assert!(
            !with_three.2 || with_four.2,
            "({:.3}, {:.3}) tracked with 3 markers but not with 4",
            with_three.0,
            with_three.1
        );
    }
    // Three markers lose the sides of the bands' edges: there the near high camera sees the
    // robot steeply, every other camera at a low elevation, from one side, so the electronics
    // stack hides the same marker from all of them; four markers keep three counted.
    for (x, y) in [(-1.2, 1.6), (1.2, -1.6), (1.85, 1.7), (-1.85, -1.7)] {
        assert!(
            four.is_tracked(x, y) && !three.is_tracked(x, y),
            "({x}, {y})"
        );
    }
}

#[test]
fn visibility_maps_snapshot() {
    let three = map(MarkerLayout::Three);
    let four = map(MarkerLayout::Four);
    let text = format!(
        "'.' tracked at every heading, '#' dead; 5 cm cells, top row y = +2.4, left column x = -1.9\n\n\
         3 markers: dead area {:.3} m²\n{}\n4 markers: dead area {:.3} m²\n{}",
        three.dead_area_m2(),
        three.to_ascii(),
        four.dead_area_m2(),
        four.to_ascii()
    );
    insta::assert_snapshot!(text);
    // the pictures and the figures agree: 76 × 96 cells of 5 cm over the 3.8 × 4.8 m platform,
    // the '#' cells the dead area; a fourth marker only ever helps
    for m in [&three, &four] {
        let ascii = m.to_ascii();
        let rows: Vec<&str> = ascii.lines().collect();
        assert_eq!(rows.len(), 96);
        assert!(rows.iter().all(|r| r.len() == 76));
        let dead = rows.iter().map(|r| r.matches('#').count()).sum::<usize>();
        assert!((dead as f64 * CELL_M * CELL_M - m.dead_area_m2()).abs() < 1e-9);
    }
    assert!(four.dead_area_m2() < three.dead_area_m2());
    assert!(four
        .cells()
        .all(|(x, y, tracked)| tracked || !three.is_tracked(x, y)));
}

#[test]
fn a_camera_sees_nothing_behind_it_and_a_lost_body_is_untracked() {
    let layout = CameraLayout::builtin();
    let visibility = Visibility::new(&layout);
    let markers = MarkerLayout::Four.positions();
    let centre = PlanarPose {
        x: 0.0,
        y: 0.0,
        yaw: 0.3,
    };
    assert!(visibility.is_tracked(&markers, 0.06, centre));
    let corner = PlanarPose {
        x: 1.85,
        y: 2.35,
        yaw: 0.3,
    };
    assert!(!visibility.is_tracked(&markers, 0.06, corner));
    // A body far off the platform, below every camera's view.
    let away = PlanarPose {
        x: 30.0,
        y: 0.0,
        yaw: 0.0,
    };
    assert!(!visibility.is_tracked(&markers, 0.06, away));
}

#[test]
fn map_queries_off_the_platform_are_untracked() {
    let map = map(MarkerLayout::Four);
    assert!(!map.is_tracked(2.0, 0.0));
    assert!(!map.is_tracked(0.0, -2.5));
    assert!(map.is_tracked(0.0, 0.0));
    assert_eq!(map.cells().count(), 76 * 96);
}

#[test]
fn a_map_at_one_heading_is_tracked_wherever_the_every_heading_map_is() {
    let every = map(MarkerLayout::Four);
    let layout = CameraLayout::builtin();
    for heading in [0.0, std::f64::consts::FRAC_PI_2] {
        let one =
            VisibilityMap::compute_at_heading(&layout, &MarkerLayout::Four, 0.06, CELL_M, heading);
        assert!(every.cells().zip(one.cells()).all(|(e, o)| !e.2 || o.2));
        assert!(one.dead_area_m2() < every.dead_area_m2());
    }
}

/// The maps kept in fixtures/visibility/ are what the camera model computes today, and
/// `compute` gives them: a change to the model (a camera, the mast, the marker rules) shows
/// here first. When one differs, the fresh map is written beside it as `NAME.txt.new`:
/// review it (`diff`), then move it over the old one.
#[test]
fn the_stored_maps_are_what_the_model_computes() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/visibility");
    let cameras = CameraLayout::builtin();
    let height = AgentConfig::default().marker_height_m;
    let mut stale = Vec::new();
    for (name, markers, cell_m) in [
        ("builtin-4-markers-10cm", MarkerLayout::Four, 0.1),
        ("builtin-3-markers-10cm", MarkerLayout::Three, 0.1),
        ("builtin-4-markers-5cm", MarkerLayout::Four, 0.05),
        ("builtin-3-markers-5cm", MarkerLayout::Three, 0.05),
    ] {
        let fresh = VisibilityMap::compute_fresh(&cameras, &markers, height, cell_m);
        let text = format!(
            "# fingerprint {:016x}\n{}",
            map_fingerprint(&cameras, &markers, height, cell_m),
            fresh.to_ascii()
        );
        let path = dir.join(format!("{name}.txt"));
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            std::fs::write(dir.join(format!("{name}.txt.new")), &text).unwrap();
            stale.push(name);
            continue;
        }
        assert_eq!(
            VisibilityMap::compute(&cameras, &markers, height, cell_m),
            fresh,
            "{name}: the stored map is the one computed"
        );
    }
    assert!(
        stale.is_empty(),
        "stored maps out of date: {stale:?} (fresh ones written beside them as .txt.new)"
    );
}

#[test]
fn a_map_of_other_inputs_is_computed_not_stored() {
    let cameras = CameraLayout::builtin();
    let lower = VisibilityMap::compute(&cameras, &MarkerLayout::Four, 0.045, 0.1);
    assert_eq!(
        lower,
        VisibilityMap::compute_fresh(&cameras, &MarkerLayout::Four, 0.045, 0.1)
    );
    assert_ne!(
        map_fingerprint(&cameras, &MarkerLayout::Four, 0.045, 0.1),
        map_fingerprint(&cameras, &MarkerLayout::Four, 0.06, 0.1),
        "another marker height is another map"
    );
    assert!(VisibilityMap::from_ascii(&cameras, 0.1, "..#\n").is_none());
}
