//! Reading the rig's input files — scenarios, routes, tracks — in one place: the text of a
//! file, or the error that names it. The model parses what this layer reads
//! ([`Setup::resolve_with`], [`parse_located`]).

use std::path::Path;

use crate::error::{KeyLocations, RunError, ScenarioError};
use crate::model::scenario::{parse_located, Scenario, ScenarioFile};
use crate::model::setup::Setup;

/// The text of the input file at `path`.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    std::fs::read_to_string(path)
}

/// Reads and parses the scenario at `path`, then applies `overrides` (`key=value`, dotted
/// keys, TOML values; a value that is not TOML is taken as a string).
pub fn load_file(path: &Path, overrides: &[String]) -> Result<ScenarioFile, ScenarioError> {
    load_located(path, overrides).map(|(file, _)| file)
}

/// [`load_file`], also giving where each key was written.
pub fn load_located(
    path: &Path,
    overrides: &[String],
) -> Result<(ScenarioFile, KeyLocations), ScenarioError> {
    let text = read_text(path).map_err(|source| ScenarioError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_located(path, &text, overrides)
}

impl Scenario {
    /// Loads a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        Scenario::load_with(path, &[])
    }

    /// Loads a scenario file and applies `--set key=value` overrides.
    pub fn load_with(
        path: impl AsRef<Path>,
        overrides: &[String],
    ) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let located = load_located(path, overrides)?;
        Ok(Scenario::from_located(path, located, overrides))
    }
}

impl Setup {
    /// Resolves `scenario`: reads its track and route files and assembles and checks the
    /// components' configurations.
    pub fn resolve(scenario: &Scenario) -> Result<Setup, RunError> {
        Setup::resolve_with(scenario, &read_text)
    }
}
