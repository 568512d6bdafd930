//! The serial-device adapter (bench): the ESP32's UART2 wired to a USB-UART adapter, e.g.
//! `/dev/ttyUSB0` at 115200 8N1, opened through `serialport`.

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use serialport::SerialPort;

use super::{spawn, Input, Link, Running, SharedFake3pi};

/// An open serial device, not yet running.
pub struct SerialDevice {
    port: Box<dyn SerialPort>,
    path: String,
}

impl std::fmt::Debug for SerialDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialDevice")
            .field("path", &self.path)
            .finish()
    }
}

impl SerialDevice {
    /// Opens `path` at `baud`, 8N1, no flow control.
    pub fn open(path: &str, baud: u32) -> io::Result<SerialDevice> {
        let port = serialport::new(path, baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(Duration::from_millis(10))
            .open()
            .map_err(|e| {
                io::Error::new(
                    io::Error::from(e.clone()).kind(),
                    format!("serial device {path}: {e}"),
                )
            })?;
        Ok(SerialDevice {
            port,
            path: path.to_string(),
        })
    }

    /// Runs the adapter on its own thread.
    pub fn spawn(self, core: SharedFake3pi, start: Instant) -> io::Result<Running> {
        let location = self.path.clone();
        spawn("serial", location, self, core, start)
    }
}

impl Link for SerialDevice {
    fn read_wait(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<Input> {
        self.port
            .set_timeout(wait.max(Duration::from_millis(1)))
            .map_err(io::Error::from)?;
        match self.port.read(buf) {
            Ok(0) => Ok(Input::Nothing),
            Ok(n) => Ok(Input::Bytes(n)),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(Input::Nothing)
            }
            Err(e) => Err(io::Error::new(
                e.kind(),
                format!("serial device {}: {e}", self.path),
            )),
        }
    }

    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        match self.port.write_all(bytes) {
            Ok(()) => Ok(0),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(bytes.len()),
            Err(e) => Err(io::Error::new(
                e.kind(),
                format!("serial device {}: {e}", self.path),
            )),
        }
    }
}
