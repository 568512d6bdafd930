//! The I/O layer: the rig's adapters to the outside world, each around a model core —
//! reading input files ([`input`]), the firmware process and its supervision ([`process`], its
//! cgroup [`cgroup`] or, without one, its tag [`tagged`], [`signals`]), an ESP-IDF app on the virtual clock's control link ([`idf_app`]), forked from its fork server ([`fork_server`]) on its loop's CPU ([`affinity`]), the bench
//! ESP32's USB console ([`serial_console`]), both read by one bounded line reader
//! ([`line_reader`]), the remote PC over TCP ([`remote_tcp`]), the
//! real clock's servers, links, poses, wiring and watchdog ([`realtime`]), the bench checks
//! ([`bench`]), real-time scheduling of the real clock's firmware and serial thread ([`scheduling`]) and progress on the terminal ([`progress`]). It imports the model and the
//! errors below it, never the output layer beside it.

pub mod affinity;
pub mod bench;
pub mod cgroup;
pub mod fork_server;
pub mod idf_app;
pub mod input;
pub mod line_reader;
pub mod process;
pub mod progress;
pub mod realtime;
pub mod remote_tcp;
pub mod scheduling;
pub mod serial_console;
pub mod signals;
pub mod tagged;
