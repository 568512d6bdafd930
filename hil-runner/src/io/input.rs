//! Reading the rig's input files — scenarios, routes, tracks, and a recorded run's trace,
//! summary and report for the view — in one way: a regular file (after following links)
//! within its kind's size limit ([`InputKind::limit`]), or an error that names it. A device
//! (`/dev/zero`), a FIFO or a directory is refused before it is opened, so nothing blocks or
//! grows without bound. The model parses what this layer reads ([`Setup::resolve_with`],
//! [`parse_located`]); the view gets this reader from the command line.

use std::path::Path;

use crate::error::{KeyLocations, RunError, ScenarioError};
use crate::model::scenario::{parse_located, Scenario, ScenarioFile};
use crate::model::setup::{InputKind, Setup};

/// The text of the input file at `path`, a `kind` of file.
pub fn read_input(path: &Path, kind: InputKind) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a device, FIFO or socket)"
        };
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!("{what}; a {} file must be a regular file", kind.name()),
        ));
    }
    let too_big = |size: String| {
        Error::new(
            ErrorKind::InvalidData,
            format!(
                "{size} bytes; a {} file is read up to {} MiB",
                kind.name(),
                kind.limit() >> 20
            ),
        )
    };
    if meta.len() > kind.limit() {
        return Err(too_big(meta.len().to_string()));
    }
    // a file that grows while it is read is still cut at the limit
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(kind.limit() + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > kind.limit() {
        return Err(too_big(format!("more than {}", kind.limit())));
    }
    Ok(text)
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
    let text = read_input(path, InputKind::Scenario).map_err(|source| ScenarioError::Read {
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
        Setup::resolve_with(scenario, &read_input)
    }

    /// Resolves every robot of a `[[robots]]` scenario, reading their files.
    pub fn resolve_fleet(
        scenario: &Scenario,
    ) -> Result<Vec<crate::model::setup::FleetRobot>, RunError> {
        crate::model::setup::resolve_fleet(scenario, &read_input)
    }
}
