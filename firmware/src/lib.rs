//! The reference firmware of the Robotat 3pi+ robot: the field firmware's tasks
//! (SPEC §6) as one poll-driven, sans-IO state machine. [`Firmware::poll`] runs
//! every task that is due at the given time over the [`FirmwareIo`] links:
//!
//! - **uart_tx** every 100 ms: the last wheel command as CBOR float32, clamped;
//! - **uart_rx** on each complete odometry line: EKF predict, then the controller;
//! - **robotat** every 100 ms (right after an odometry report, so both describe
//!   the same moment): one pose request (with car-following on, for its
//!   neighbours too, [`following`]), asked again when no reply came within
//!   150 ms (each given up after 1 s), EKF correct with fresh poses; reconnect
//!   with backoff when the link drops;
//! - **waypoints**: every complete 8-byte record replaces the goal;
//! - **telemetry** every 100 ms: `{"x","y","thetaK","xg","yg"}` over UDP.
//!
//! The modules, by job: [`config`] (what it can be told, and the check),
//! [`links`] (its outside world as traits), [`counters`], `schedule` (when
//! the periodic tasks fall due), `robotat_client` (the Robotat client state
//! machine), `alignment` (mocap pose to the estimate's moment), [`screening`]
//! (what it trusts of its inputs), [`safety`] (the stop near a stale pose),
//! [`following`] (car-following and the roundabout yield, off by default),
//! [`control`], [`ekf`] and [`tasks`] (the
//! tasks themselves). The byte formats are [`robot_wire`]'s, re-exported as
//! [`wire`].
//!
//! All buffers are fixed: the loop does not touch the heap. The host binary
//! (`robotat-firmware`, [`host`]) runs it on sockets and a serial port; the
//! runner steps it in virtual time over [`memory::MemoryIo`].

mod alignment;
pub mod config;
pub mod control;
pub mod counters;
pub mod ekf;
pub mod following;
pub mod host;
pub mod links;
pub mod memory;
mod robotat_client;
pub mod safety;
mod schedule;
pub mod screening;
pub mod tasks;

/// The firmware's byte formats.
pub use robot_wire as wire;

pub use config::{ConfigError, ControllerKind, FirmwareConfig};
pub use counters::{FollowingCounters, LinkCounters, MocapCounters, SerialCounters};
pub use links::{FirmwareIo, RobotatLink, SerialLink, TelemetryLink, WaypointLink};
pub use tasks::{Firmware, FirmwareState};
