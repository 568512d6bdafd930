//! Every scenario shipped in fixtures/scenarios/ loads: a typo in a fixture is
//! caught here rather than by the first user who runs it.

use hil_runner::Scenario;

#[test]
fn every_fixture_scenario_loads() {
    let dir = rig_tests::root().join("fixtures/scenarios");
    let mut loaded = Vec::new();
    for entry in std::fs::read_dir(&dir).expect("fixtures/scenarios is readable") {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            if let Err(e) = Scenario::load(&path) {
                panic!("{}: {e}", path.display());
            }
            loaded.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    loaded.sort();
    for name in [
        "route1",
        "route2",
        "route3",
        "remote-route1",
        "remote-route2",
        "remote-route3",
    ] {
        assert!(
            loaded.iter().any(|n| n == name),
            "{name}.toml is missing: {loaded:?}"
        );
    }
}

/// The firmware's robustness settings are checked at load, with the key and its range named:
/// both sides of each bound.
#[test]
fn the_firmware_robustness_settings_are_range_checked() {
    let path = rig_tests::scenario_path("route1");
    let load = |set: &str| Scenario::load_with(&path, &[set.to_string()]);
    for ok in [
        "firmware.stale_pose_stop_m=0",
        "firmware.stale_pose_stop_m=10",
        "firmware.robotat_retry_ms=0",
        "firmware.robotat_retry_ms=60000",
    ] {
        assert!(load(ok).is_ok(), "{ok}: {:?}", load(ok).err());
    }
    for (bad, range) in [
        ("firmware.stale_pose_stop_m=-0.01", "[0, 10] m"),
        ("firmware.stale_pose_stop_m=10.01", "[0, 10] m"),
        ("firmware.robotat_retry_ms=60001", "ms"),
    ] {
        let e = load(bad).expect_err(bad).to_string();
        let key = bad.split('=').next().unwrap();
        assert!(e.contains(key) && e.contains(range), "{bad}: {e}");
    }
}
