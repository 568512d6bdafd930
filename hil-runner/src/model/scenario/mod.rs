//! Scenario files: the TOML that says what a run is (track, route, speed,
//! robot, firmware, mocap, faults, duration, seed, assertions), how it is
//! loaded with `--set key=value` overrides, and how a bad one is reported
//! (file, line and column).
//!
//! - `format.rs`: [`ScenarioFile`] and its sections, with their defaults.
//!   Sections embed the components' own serde config structs, so every key a
//!   component documents is a scenario key.
//! - `load.rs`: parsing a scenario's text ([`parse`], [`parse_located`],
//!   [`overridden_table`]), deserialising it with its errors placed (reading the file is the
//!   input layer's, `crate::io::input`).
//! - `loaded.rs`: [`Scenario`], a loaded scenario and how to run it (the library API).
//! - `overrides.rs`: placing one `--set key=value` into the TOML document.
//! - `fleet.rs`: `[[robots]]` ([`RobotEntry`]), `[world]` and one robot's view of a scenario.
//! - `validation.rs`: the value ranges ([`limits`]) and the checks against
//!   them ([`check`], [`check_route`]).
//! - [`ScenarioError`] and the [`KeyLocations`] that place a problem at its key's line and
//!   column or its `--set` sit at the bottom, in `crate::error::scenario`.

mod fleet;
mod format;
mod load;
mod loaded;
mod overrides;
mod validation;

pub use crate::error::scenario::{KeyLocations, ScenarioError};
pub use fleet::{
    default_address, sdkconfig_value, RobotEntry, RobotFaults, WorldSection, MAX_ROBOTS,
};
pub use format::{
    Assertions, BenchSection, Control, FaultsSection, MocapSection, RemoteSection, RobotSection,
    ScenarioFile, StartPose, VerdictRules,
};
pub use load::{overridden_table, parse, parse_located};
pub use loaded::Scenario;
pub use validation::{check, check_route, limits, within_box, Problem};

/// Loading a scenario text named `s.toml`, for the unit tests of every file here.
#[cfg(test)]
mod testing {
    use std::path::Path;

    use super::{parse, ScenarioError, ScenarioFile};

    pub(super) fn place(text: &str, overrides: &[&str]) -> Result<ScenarioFile, ScenarioError> {
        let sets: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        parse(Path::new("s.toml"), text, &sets)
    }

    /// The line and column of the error `text` must give.
    pub(super) fn line_col(text: &str) -> (usize, usize) {
        match place(text, &[]) {
            Err(ScenarioError::Syntax { line, column, .. }) => (line, column),
            other => panic!("{text:?}: expected a placed error, got {other:?}"),
        }
    }
}
