//! The errors that cross layers, at the bottom of hil-runner: [`RunError`] (a run that could
//! not be carried out) and the scenario's own [`ScenarioError`] with the [`KeyLocations`] that
//! place it in its file. Adapters return `std::io::Error` or their own small errors; the
//! drive layer maps them into these.

pub mod scenario;

use std::path::PathBuf;

pub use scenario::{KeyLocations, ScenarioError};

/// A run that could not be carried out (exit code 2), as opposed to a run
/// whose assertions failed (1) or whose firmware crashed (3): those still
/// give a summary.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{0}")]
    Config(String),
    #[error("{0}")]
    Setup(String),
    #[error("simulation stalled: {0}")]
    Stalled(String),
    #[error("writing outputs to {path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}
