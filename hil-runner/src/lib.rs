//! hil-runner: takes a firmware around a route of the scaled Guatemala City
//! track with the fake Robotat and the fake 3pi wired to it, and says how well
//! it drove (cross-track error, lane departures, completion).
//!
//! The library API runs a scenario from your own tests:
//!
//! ```no_run
//! use hil_runner::{FirmwareTarget, Scenario};
//!
//! let summary = Scenario::builtin("route1")?
//!     .firmware(FirmwareTarget::Reference)
//!     .run()?;
//! assert!(summary.cross_track_error_m.mean < 0.05);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The crate is in layers, each importing only its own and those below (a test checks it;
//! docs/architecture.md draws it): [`error`] < [`model`] (pure, deterministic) < [`io`]
//! (processes, sockets, servers, terminal) and [`out`] (files, plots, report, JUnit, view) <
//! [`drive`] (the two loops, run, search) < `cli` (one file per subcommand). The modules
//! below re-export the public names under the paths they have always had.

#[cfg(feature = "cli")]
pub mod cli;
pub mod drive;
pub mod error;
pub mod io;
pub mod model;
pub mod out;

pub use error::{RunError, ScenarioError};
pub use model::record::{exit_code, RunOutput};
pub use model::scenario::Scenario;
pub use model::setup::Setup;
pub use model::summary::Summary;
pub use model::target::{ClockKind, FirmwareTarget};

pub use drive::sim;
pub use io::{bench, idf_app, process, progress, signals};
pub use model::{
    builtin, feeder, link, plant, recorder, remote, seeds, step_events, summary, trace, verdict,
    world,
};
#[cfg(feature = "cli")]
pub use out::view;
pub use out::{junit, plots, report, report_html};

/// The scenario file's format, parsing and checks ([`model::scenario`]) and reading it from a
/// file ([`io::input`]).
pub mod scenario {
    pub use crate::io::input::{load_file, load_located};
    pub use crate::model::scenario::*;
}

/// Console expectations and lines ([`model::console`]) and the bench ESP32's USB console
/// ([`io::serial_console`]).
pub mod console {
    pub use crate::io::serial_console::SerialConsole;
    pub use crate::model::console::*;
}

/// The fault search: its space and plans ([`model::search_space`], a fleet's in
/// [`model::fleet_plan`]) and the search itself ([`drive::search`]).
pub mod search {
    pub use crate::drive::search::*;
    pub use crate::model::fleet_plan::*;
    pub use crate::model::search_space::*;
}

/// The real clock: its loop ([`drive::realtime`], [`drive::run_loop`]) and adapters
/// ([`io::realtime`]).
pub mod realtime {
    pub use crate::drive::realtime::*;
    pub use crate::drive::run_loop;
    pub use crate::io::realtime::*;
}

/// A scenario run and what it leaves ([`model::record`], [`drive::run`]).
pub mod run {
    pub use crate::error::RunError;
    pub use crate::model::record::*;
    pub use crate::model::scenario::Scenario;
    pub use crate::model::setup::*;
    pub use crate::model::target::*;
    pub use crate::model::verdict::verdict_name;
}
