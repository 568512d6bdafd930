//! The model layer: everything a run *is*, pure and deterministic. No networking code, no
//! processes, threads, files or timestamps from the OS: time comes in as a `Duration` of run
//! time, bytes come in and go out as values, randomness from the scenario's seed. What reads a
//! file takes the text from its caller (the input layer, `crate::io::input`); what needs an
//! upper layer takes a callback ([`observer::StepObserver`]).
//!
//! - the scenario and the run's inputs: [`scenario`] (the TOML format, parsing, validation,
//!   the library API's [`scenario::Scenario`]), [`target`] (firmware target, clock),
//!   [`setup`] (a scenario resolved), [`builtin`] (the shipped scenarios), [`seeds`];
//! - the world and its parts on the virtual clock: [`world`] (true poses, metrics),
//!   [`plant`] (fake-3pi, fake-robotat, the feeder and the monitor around a firmware),
//!   [`link`] (every delay between a controller and the rig), [`feeder`] (the route
//!   feeder), [`remote`] (the remote PC's sans-IO core and its in-process wires);
//! - what a run records and concludes: [`trace`], [`step_events`], [`recorder`],
//!   [`verdict`], [`timeline`] (every event in words), [`warnings`], [`failure`] (how a firmware failed), [`liveness`] (the hang rule), [`host`] (the host's scheduling on the real clock), [`summary`], [`record`], [`console`] (console lines, their limits and the
//!   expectations checked against them);
//! - what a search draws from: [`search_space`]; how a run or a search is split: [`shard`];
//!   runs of one scenario on several firmwares and clocks compared: [`compare`].

pub mod bodies;
pub mod builtin;
pub mod compare;
pub mod console;
pub mod failure;
pub mod feeder;
pub mod fleet_plan;
pub mod host;
pub mod link;
pub mod liveness;
pub mod observer;
pub mod plant;
pub mod record;
pub mod recorder;
pub mod remote;
pub mod scenario;
pub mod search_space;
pub mod seeds;
pub mod setup;
pub mod shard;
pub mod step_events;
pub mod summary;
pub mod target;
pub mod timeline;
pub mod trace;
pub mod verdict;
pub mod warnings;
pub mod world;
