//! The real clock's adapters around a firmware outside the runner's process: the rig's
//! servers and the telemetry monitor ([`servers`]), the route feeder's TCP client
//! ([`links`]), the true poses the Robotat serves ([`poses`]), the Wi-Fi link on real sockets
//! ([`wifi`]), what the firmware process is told ([`wiring`]) and the hang watchdog
//! ([`watchdog`]). The real-clock loop that drives them is `crate::drive::realtime`.

pub mod links;
pub mod poses;
pub mod servers;
pub mod watchdog;
pub mod wifi;
pub mod wiring;
