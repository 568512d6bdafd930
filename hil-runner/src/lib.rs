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
//! Modules: [`bench`](mod@bench) (bench set-up checks), [`scenario`] (the TOML format), [`run`] (the API and outputs),
//! [`sim`] (virtual time), [`plant`] (the world around a firmware on the virtual clock),
//! [`link`] (every delay between a controller and the rig), [`idf_app`] (an ESP-IDF app on the virtual clock),
//! [`realtime`] (the real clock: servers, links, poses, watchdog, wiring, the loop), [`process`] (the firmware
//! process), [`signals`], [`search`] (fault search and shrinking), [`recorder`] and
//! [`step_events`] (what both loops record), [`world`] (true poses and metrics), [`feeder`],
//! [`remote`] (the PC controller, on either clock), [`trace`], [`summary`], [`console`] (console expectations), [`plots`],
//! [`report_html`] (the run's page), [`junit`], `view` (the browser view, feature `cli`).

pub mod bench;
pub mod builtin;
#[cfg(feature = "cli")]
pub mod cli;
pub mod console;
pub mod feeder;
pub mod idf_app;
pub mod junit;
pub mod link;
pub mod plant;
pub mod plots;
pub mod process;
pub mod progress;
pub mod realtime;
pub mod recorder;
pub mod remote;
pub mod report;
pub mod report_html;
pub mod run;
pub mod scenario;
pub mod search;
pub mod seeds;
pub mod signals;
pub mod sim;
pub mod step_events;
pub mod summary;
pub mod trace;
pub mod verdict;
#[cfg(feature = "cli")]
pub mod view;
pub mod world;

pub use run::{exit_code, ClockKind, FirmwareTarget, RunError, RunOutput, Scenario, Setup};
pub use scenario::ScenarioError;
pub use summary::Summary;
