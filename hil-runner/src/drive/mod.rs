//! The drive layer: the loops that run a scenario — the virtual-clock loop ([`sim`]), the
//! real-clock loop ([`realtime`], its tick in [`run_loop`]), a whole run from scenario to
//! outputs ([`run`]) and the fault search with its shrinking ([`search`]). It wires the model
//! to the I/O and output layers below it.

pub mod realtime;
pub mod run;
pub mod run_loop;
pub mod search;
mod search_fleet;
pub mod sim;
