//! In-memory links for running the firmware in-process (the runner's virtual
//! time mode, and tests): the same bytes as on the real links, held in queues
//! the caller fills and drains.

use crate::{RobotatLink, SerialLink, TelemetryLink, WaypointLink};
use std::collections::VecDeque;
use std::io;

/// The firmware's outside world as byte queues. Fill the `*_to_firmware`
/// queues, call [`crate::Firmware::poll`], then take what the firmware wrote.
#[derive(Debug, Default)]
pub struct MemoryIo {
    /// Bytes from the 32U4 waiting to be read.
    pub serial_to_firmware: VecDeque<u8>,
    /// Bytes the firmware wrote to the 32U4.
    pub serial_from_firmware: Vec<u8>,
    /// When set, the next serial read or write fails once with this error.
    pub serial_fault: Option<io::ErrorKind>,
    /// Whether a connect to the Robotat server succeeds (the server is up).
    pub robotat_reachable: bool,
    /// Whether the firmware holds a connection.
    pub robotat_connected: bool,
    /// Connects made.
    pub robotat_connects: u64,
    /// Bytes from the Robotat server waiting to be read.
    pub robotat_to_firmware: VecDeque<u8>,
    /// Bytes the firmware sent to the Robotat server (since the last take).
    pub robotat_from_firmware: Vec<u8>,
    /// Bytes from the waypoint client waiting to be read.
    pub waypoints_to_firmware: VecDeque<u8>,
    /// When set, the next waypoint read reports that the client went away.
    pub waypoint_client_dropped: bool,
    /// Telemetry datagrams sent, oldest first.
    pub telemetry: Vec<Vec<u8>>,
}

impl MemoryIo {
    /// Links with the Robotat server reachable.
    pub fn new() -> MemoryIo {
        MemoryIo {
            robotat_reachable: true,
            ..MemoryIo::default()
        }
    }

    /// The server closes the connection: the firmware's next read fails.
    pub fn close_robotat(&mut self) {
        self.robotat_connected = false;
        self.robotat_to_firmware.clear();
    }

    /// Takes the bytes the firmware wrote to the 32U4.
    pub fn take_serial(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.serial_from_firmware)
    }

    /// Takes the bytes the firmware sent to the Robotat server.
    pub fn take_robotat(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.robotat_from_firmware)
    }

    /// Takes the telemetry datagrams.
    pub fn take_telemetry(&mut self) -> Vec<Vec<u8>> {
        std::mem::take(&mut self.telemetry)
    }
}

fn drain_into(queue: &mut VecDeque<u8>, buf: &mut [u8]) -> usize {
    let n = queue.len().min(buf.len());
    for (slot, byte) in buf.iter_mut().zip(queue.drain(..n)) {
        *slot = byte;
    }
    n
}

fn not_connected() -> io::Error {
    io::Error::new(io::ErrorKind::NotConnected, "robotat connection closed")
}

impl SerialLink for MemoryIo {
    fn serial_write(&mut self, bytes: &[u8]) -> io::Result<()> {
        if let Some(kind) = self.serial_fault.take() {
            return Err(kind.into());
        }
        self.serial_from_firmware.extend_from_slice(bytes);
        Ok(())
    }

    fn serial_read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if let Some(kind) = self.serial_fault.take() {
            return Err(kind.into());
        }
        Ok(drain_into(&mut self.serial_to_firmware, buf))
    }
}

impl RobotatLink for MemoryIo {
    fn robotat_connect(&mut self) -> io::Result<()> {
        if !self.robotat_reachable {
            return Err(io::ErrorKind::ConnectionRefused.into());
        }
        self.robotat_connected = true;
        self.robotat_connects += 1;
        Ok(())
    }

    fn robotat_send(&mut self, bytes: &[u8]) -> io::Result<()> {
        if !self.robotat_connected {
            return Err(not_connected());
        }
        self.robotat_from_firmware.extend_from_slice(bytes);
        Ok(())
    }

    fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if !self.robotat_connected {
            return Err(not_connected());
        }
        Ok(drain_into(&mut self.robotat_to_firmware, buf))
    }

    fn robotat_disconnect(&mut self) {
        self.robotat_connected = false;
    }
}

impl WaypointLink for MemoryIo {
    fn waypoint_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if std::mem::take(&mut self.waypoint_client_dropped) {
            return Err(io::ErrorKind::ConnectionReset.into());
        }
        Ok(drain_into(&mut self.waypoints_to_firmware, buf))
    }
}

impl TelemetryLink for MemoryIo {
    fn telemetry_send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.telemetry.push(bytes.to_vec());
        Ok(())
    }
}
