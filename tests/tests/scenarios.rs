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
