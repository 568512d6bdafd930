//! The firmware's outside world as traits, one per link: the serial port to
//! the 32U4, the Robotat TCP connection, the waypoint stream and the telemetry
//! socket. The host adapter ([`crate::host`]) implements them on real sockets,
//! [`crate::memory::MemoryIo`] in memory.

use std::io;

/// Bytes to the 32U4 and back. Non-blocking: a read returns `Ok(0)` when
/// nothing is there; an error means the port failed (the adapter reopens it).
pub trait SerialLink {
    fn serial_write(&mut self, bytes: &[u8]) -> io::Result<()>;
    fn serial_read(&mut self, buf: &mut [u8]) -> io::Result<usize>;
}

/// The TCP connection to the Robotat server. Non-blocking: `robotat_recv`
/// returns `Ok(0)` when nothing is there and an error when the connection is
/// closed or broken (an adapter turns end-of-stream into an error).
pub trait RobotatLink {
    fn robotat_connect(&mut self) -> io::Result<()>;
    fn robotat_send(&mut self, bytes: &[u8]) -> io::Result<()>;
    fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize>;
    fn robotat_disconnect(&mut self);
}

/// The waypoint server's byte stream (one client at a time). Non-blocking:
/// `Ok(0)` when nothing is there; an error when the client went away (a
/// partial record is then dropped).
pub trait WaypointLink {
    fn waypoint_recv(&mut self, buf: &mut [u8]) -> io::Result<usize>;
}

/// Telemetry datagrams to the monitor.
pub trait TelemetryLink {
    fn telemetry_send(&mut self, bytes: &[u8]) -> io::Result<()>;
}

/// The whole outside world of the firmware.
pub trait FirmwareIo: SerialLink + RobotatLink + WaypointLink + TelemetryLink {}
impl<T: SerialLink + RobotatLink + WaypointLink + TelemetryLink> FirmwareIo for T {}
