//! The scenarios shipped in `fixtures/scenarios/`, embedded in the crate so
//! that [`Scenario::builtin`](Scenario::builtin) works from a user's
//! own crate, whatever its working directory. They name only built-in
//! parts (`track = "builtin"`, routes `route1`…`route3`, the built-in camera
//! layout), so nothing in them resolves against a directory.

use std::path::PathBuf;

use crate::model::scenario::ScenarioError;

/// Each built-in scenario: its name (the file stem) and its text.
const SCENARIOS: &[(&str, &str)] = &[
    (
        "faulted-route1",
        include_str!("../../../fixtures/scenarios/faulted-route1.toml"),
    ),
    (
        "idf-route1",
        include_str!("../../../fixtures/scenarios/idf-route1.toml"),
    ),
    (
        "idf-route2",
        include_str!("../../../fixtures/scenarios/idf-route2.toml"),
    ),
    (
        "idf-route3",
        include_str!("../../../fixtures/scenarios/idf-route3.toml"),
    ),
    (
        "remote-route1",
        include_str!("../../../fixtures/scenarios/remote-route1.toml"),
    ),
    (
        "remote-route1-slow",
        include_str!("../../../fixtures/scenarios/remote-route1-slow.toml"),
    ),
    (
        "remote-route2",
        include_str!("../../../fixtures/scenarios/remote-route2.toml"),
    ),
    (
        "remote-route2-slow",
        include_str!("../../../fixtures/scenarios/remote-route2-slow.toml"),
    ),
    (
        "remote-route3",
        include_str!("../../../fixtures/scenarios/remote-route3.toml"),
    ),
    (
        "remote-route3-slow",
        include_str!("../../../fixtures/scenarios/remote-route3-slow.toml"),
    ),
    (
        "route1",
        include_str!("../../../fixtures/scenarios/route1.toml"),
    ),
    (
        "route2",
        include_str!("../../../fixtures/scenarios/route2.toml"),
    ),
    (
        "route3",
        include_str!("../../../fixtures/scenarios/route3.toml"),
    ),
];

/// The names of the built-in scenarios.
pub const NAMES: &[&str] = &[
    "faulted-route1",
    "idf-route1",
    "idf-route2",
    "idf-route3",
    "remote-route1",
    "remote-route1-slow",
    "remote-route2",
    "remote-route2-slow",
    "remote-route3",
    "remote-route3-slow",
    "route1",
    "route2",
    "route3",
];

/// The text of built-in scenario `name`, and the path its errors name
/// (`<builtin>/NAME.toml`).
pub fn scenario(name: &str) -> Result<(PathBuf, &'static str), ScenarioError> {
    let path = PathBuf::from(format!("<builtin>/{name}.toml"));
    SCENARIOS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| (path.clone(), *text))
        .ok_or_else(|| ScenarioError::Invalid {
            path,
            message: format!(
                "no built-in scenario `{name}` (built in: {})",
                NAMES.join(", ")
            ),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::scenario::Scenario;

    #[test]
    fn the_list_and_the_texts_agree() {
        assert_eq!(SCENARIOS.len(), NAMES.len());
        for (name, (n, _)) in NAMES.iter().zip(SCENARIOS) {
            assert_eq!(name, n);
            let s = Scenario::builtin(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(&s.name, name);
        }
    }

    #[test]
    fn unknown_names_list_the_built_in_ones() {
        let e = Scenario::builtin("route9").unwrap_err().to_string();
        assert!(
            e.contains("no built-in scenario `route9`") && e.contains("remote-route2-slow"),
            "{e}"
        );
        let s = Scenario::builtin_with("route1", &["speed=0.2".into()]).unwrap();
        assert_eq!(s.file.speed, 0.2);
    }
}
