//! The scenarios built into the crate are exactly the one-robot files of
//! `fixtures/scenarios/`, and each resolves (its track and route load) from any directory;
//! the fleets (`[[robots]]`, which name route files of their own) resolve from the file.

use hil_runner::{builtin, Scenario, Setup};

#[test]
fn every_fixture_scenario_is_built_in_and_resolves() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/scenarios");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            e.ok()?
                .file_name()
                .to_str()?
                .strip_suffix(".toml")
                .map(String::from)
        })
        .collect();
    files.sort();
    let is_fleet = |name: &str| {
        let path = format!("{dir}/{name}.toml");
        std::fs::read_to_string(&path)
            .unwrap()
            .contains("[[robots]]")
    };
    let (fleets, files): (Vec<String>, Vec<String>) =
        files.into_iter().partition(|name| is_fleet(name));
    assert!(fleets.len() >= 3, "{fleets:?}");
    for name in &fleets {
        let s = Scenario::load(format!("{dir}/{name}.toml")).unwrap();
        Setup::resolve_fleet(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    assert_eq!(
        files,
        builtin::NAMES,
        "fixtures/scenarios and the built-in list differ"
    );
    for name in builtin::NAMES {
        let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        Setup::resolve(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
