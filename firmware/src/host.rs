//! Host adapters: the firmware's links on std non-blocking sockets and a
//! serial device (the `serialport` crate, or the raw file with termios when
//! it cannot open the device, e.g. some pseudo-terminals), and the real-time
//! loop that polls the core whenever bytes arrive or a task falls due.

use crate::{Firmware, RobotatLink, SerialLink, TelemetryLink, WaypointLink};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The UART's line rate (SPEC §4).
pub const BAUD_RATE: u32 = 115_200;
/// How long a connect to the Robotat server may block the loop.
const CONNECT_TIMEOUT: Duration = Duration::from_millis(200);
/// Serial reopen backoff.
const SERIAL_RETRY_INITIAL: Duration = Duration::from_millis(200);
const SERIAL_RETRY_MAX: Duration = Duration::from_secs(2);
/// Longest the loop sleeps in poll(2) without a due task.
const MAX_WAIT: Duration = Duration::from_millis(50);

/// Where the host links go.
#[derive(Debug, Clone)]
pub struct HostConfig {
    pub robotat: SocketAddr,
    pub serial: PathBuf,
    pub waypoints_bind: SocketAddr,
    pub telemetry: SocketAddr,
    /// The robot's own address, which its telemetry is sent from (the lab's monitor PC tells
    /// robots apart by it); `None`: any.
    pub source: Option<std::net::IpAddr>,
}

/// How the serial device was opened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SerialBackend {
    /// Through the `serialport` crate.
    SerialPort,
    /// As a raw non-blocking file with termios set raw.
    RawFile,
}

/// An open serial device.
enum SerialDevice {
    Port(serialport::TTYPort),
    Raw(File),
}

impl SerialDevice {
    /// Opens the device at 115200 8N1 with `serialport`, or as a raw
    /// non-blocking file with termios set raw when `serialport` refuses it.
    fn open(path: &Path) -> io::Result<SerialDevice> {
        let name = path.to_string_lossy();
        match serialport::new(name.as_ref(), BAUD_RATE)
            .timeout(Duration::ZERO)
            .open_native()
        {
            Ok(port) => Ok(SerialDevice::Port(port)),
            Err(port_error) => open_raw(path).map(SerialDevice::Raw).map_err(|raw_error| {
                io::Error::new(
                    raw_error.kind(),
                    format!(
                        "cannot open serial device {}: {port_error}; as a raw file: {raw_error}",
                        path.display()
                    ),
                )
            }),
        }
    }

    fn fd(&self) -> BorrowedFd<'_> {
        match self {
            // SAFETY: the descriptor stays open as long as the port, which outlives the borrow.
            SerialDevice::Port(port) => unsafe { BorrowedFd::borrow_raw(port.as_raw_fd()) },
            SerialDevice::Raw(file) => file.as_fd(),
        }
    }
}

fn open_raw(path: &Path) -> io::Result<File> {
    use nix::sys::termios::{cfmakeraw, cfsetspeed, tcgetattr, tcsetattr, BaudRate, SetArg};
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc_flags())
        .open(path)?;
    let mut termios = tcgetattr(&file).map_err(io::Error::from)?;
    cfmakeraw(&mut termios);
    // A pty ignores the speed; a real port needs it.
    let _ = cfsetspeed(&mut termios, BaudRate::B115200);
    tcsetattr(&file, SetArg::TCSANOW, &termios).map_err(io::Error::from)?;
    Ok(file)
}

fn libc_flags() -> i32 {
    (nix::fcntl::OFlag::O_NOCTTY | nix::fcntl::OFlag::O_NONBLOCK).bits()
}

/// A read that found nothing.
fn is_idle(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// The firmware's links on the host.
pub struct HostIo {
    config: HostConfig,
    serial: Option<SerialDevice>,
    serial_retry_at: Instant,
    serial_backoff: Duration,
    robotat: Option<TcpStream>,
    waypoints: TcpListener,
    waypoint_client: Option<TcpStream>,
    /// The waypoint client changed: tell the firmware once (it drops a partial record).
    waypoint_client_changed: bool,
    telemetry: UdpSocket,
    /// Problems since the last [`HostIo::take_log`], for the operator.
    log: Vec<String>,
}

impl HostIo {
    /// Binds the waypoint server and the telemetry socket, and opens the
    /// serial device (a failure there is retried in the loop, not fatal).
    pub fn new(config: HostConfig) -> io::Result<HostIo> {
        let waypoints = TcpListener::bind(config.waypoints_bind).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!(
                    "cannot bind the waypoint server to {}: {e}",
                    config.waypoints_bind
                ),
            )
        })?;
        waypoints.set_nonblocking(true)?;
        let from: SocketAddr = match config.source {
            Some(address) => (address, 0).into(),
            None if config.telemetry.is_ipv4() => ([0, 0, 0, 0], 0).into(),
            None => (std::net::Ipv6Addr::UNSPECIFIED, 0).into(),
        };
        let telemetry = UdpSocket::bind(from).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!("cannot bind the telemetry socket to {from}: {e}"),
            )
        })?;
        telemetry.set_nonblocking(true)?;
        let mut io = HostIo {
            config,
            serial: None,
            serial_retry_at: Instant::now(),
            serial_backoff: SERIAL_RETRY_INITIAL,
            robotat: None,
            waypoints,
            waypoint_client: None,
            waypoint_client_changed: false,
            telemetry,
            log: Vec::new(),
        };
        io.reopen_serial_if_due();
        Ok(io)
    }

    /// The address the waypoint server listens on (useful with port 0).
    pub fn waypoints_addr(&self) -> io::Result<SocketAddr> {
        self.waypoints.local_addr()
    }

    /// How the serial device is open, if it is.
    pub fn serial_backend(&self) -> Option<SerialBackend> {
        self.serial.as_ref().map(|device| match device {
            SerialDevice::Port(_) => SerialBackend::SerialPort,
            SerialDevice::Raw(_) => SerialBackend::RawFile,
        })
    }

    /// Messages about link problems since the last call.
    pub fn take_log(&mut self) -> Vec<String> {
        std::mem::take(&mut self.log)
    }

    fn serial_failed(&mut self, e: &io::Error) {
        if self.serial.take().is_some() {
            self.log.push(format!(
                "serial {}: {e}; reopening",
                self.config.serial.display()
            ));
            self.serial_retry_at = Instant::now() + self.serial_backoff;
        }
    }

    fn reopen_serial_if_due(&mut self) {
        if self.serial.is_some() || Instant::now() < self.serial_retry_at {
            return;
        }
        match SerialDevice::open(&self.config.serial) {
            Ok(device) => {
                let backend = match device {
                    SerialDevice::Port(_) => "serialport",
                    SerialDevice::Raw(_) => "raw termios",
                };
                self.log.push(format!(
                    "serial {} open ({backend})",
                    self.config.serial.display()
                ));
                self.serial = Some(device);
                self.serial_backoff = SERIAL_RETRY_INITIAL;
            }
            Err(e) => {
                self.log
                    .push(format!("{e}; retrying in {:?}", self.serial_backoff));
                self.serial_retry_at = Instant::now() + self.serial_backoff;
                self.serial_backoff = (self.serial_backoff * 2).min(SERIAL_RETRY_MAX);
            }
        }
    }

    fn accept_waypoint_client(&mut self) {
        match self.waypoints.accept() {
            Ok((stream, peer)) => {
                if stream.set_nonblocking(true).is_err() {
                    return;
                }
                if self.waypoint_client.replace(stream).is_some() {
                    self.waypoint_client_changed = true;
                }
                self.log.push(format!("waypoint client {peer} connected"));
            }
            Err(e) if is_idle(&e) => {}
            Err(e) => self.log.push(format!("waypoint server accept: {e}")),
        }
    }

    /// Waits until a link has bytes, a device hangs up, or `timeout` passes.
    pub fn wait(&mut self, timeout: Duration) {
        let readable = PollFlags::POLLIN;
        // A fixed set, no allocation: an absent link is stood in for by the listener.
        let listener = self.waypoints.as_fd();
        let mut fds = [
            PollFd::new(
                self.serial.as_ref().map_or(listener, SerialDevice::fd),
                readable,
            ),
            PollFd::new(
                self.robotat.as_ref().map_or(listener, |s| s.as_fd()),
                readable,
            ),
            PollFd::new(listener, readable),
            PollFd::new(
                self.waypoint_client
                    .as_ref()
                    .map_or(listener, |c| c.as_fd()),
                readable,
            ),
        ];
        // Rounded up, so a task is never polled for before it is due.
        let ms = u16::try_from(timeout.as_micros().div_ceil(1000)).unwrap_or(u16::MAX);
        let failed = PollFlags::POLLHUP | PollFlags::POLLERR | PollFlags::POLLNVAL;
        let woke = poll(&mut fds, PollTimeout::from(ms)).is_ok();
        let hung_up =
            woke && self.serial.is_some() && fds[0].revents().is_some_and(|r| r.intersects(failed));
        if hung_up {
            self.serial_failed(&io::Error::new(
                io::ErrorKind::BrokenPipe,
                "the other end hung up",
            ));
        }
        self.reopen_serial_if_due();
    }
}

impl SerialLink for HostIo {
    fn serial_write(&mut self, bytes: &[u8]) -> io::Result<()> {
        let Some(device) = &mut self.serial else {
            return Err(io::ErrorKind::NotConnected.into());
        };
        let result = match device {
            SerialDevice::Port(port) => port.write_all(bytes),
            SerialDevice::Raw(file) => file.write_all(bytes),
        };
        if let Err(e) = &result {
            if !is_idle(e) {
                self.serial_failed(e);
            }
        }
        result
    }

    fn serial_read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let Some(device) = &mut self.serial else {
            return Ok(0);
        };
        let result = match device {
            SerialDevice::Port(port) => port.read(buf),
            SerialDevice::Raw(file) => file.read(buf),
        };
        match result {
            Ok(n) => Ok(n),
            Err(e) if is_idle(&e) => Ok(0),
            Err(e) => {
                self.serial_failed(&e);
                Err(e)
            }
        }
    }
}

impl RobotatLink for HostIo {
    fn robotat_connect(&mut self) -> io::Result<()> {
        let stream =
            TcpStream::connect_timeout(&self.config.robotat, CONNECT_TIMEOUT).map_err(|e| {
                self.log
                    .push(format!("robotat {}: {e}", self.config.robotat));
                e
            })?;
        stream.set_nonblocking(true)?;
        stream.set_nodelay(true)?;
        self.log
            .push(format!("robotat {} connected", self.config.robotat));
        self.robotat = Some(stream);
        Ok(())
    }

    fn robotat_send(&mut self, bytes: &[u8]) -> io::Result<()> {
        let stream = self.robotat.as_mut().ok_or(io::ErrorKind::NotConnected)?;
        stream.write_all(bytes)
    }

    fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let stream = self.robotat.as_mut().ok_or(io::ErrorKind::NotConnected)?;
        match stream.read(buf) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "robotat server closed the connection",
            )),
            Ok(n) => Ok(n),
            Err(e) if is_idle(&e) => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn robotat_disconnect(&mut self) {
        if self.robotat.take().is_some() {
            self.log.push(format!(
                "robotat {} disconnected; reconnecting",
                self.config.robotat
            ));
        }
    }
}

impl WaypointLink for HostIo {
    fn waypoint_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.accept_waypoint_client();
        if std::mem::take(&mut self.waypoint_client_changed) {
            return Err(io::Error::new(
                io::ErrorKind::ConnectionReset,
                "new waypoint client",
            ));
        }
        let Some(client) = &mut self.waypoint_client else {
            return Ok(0);
        };
        match client.read(buf) {
            Ok(0) => {
                self.waypoint_client = None;
                Err(io::Error::new(
                    io::ErrorKind::ConnectionReset,
                    "waypoint client left",
                ))
            }
            Ok(n) => Ok(n),
            Err(e) if is_idle(&e) => Ok(0),
            Err(e) => {
                self.waypoint_client = None;
                Err(e)
            }
        }
    }
}

impl TelemetryLink for HostIo {
    fn telemetry_send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.telemetry
            .send_to(bytes, self.config.telemetry)
            .map(|_| ())
    }
}

/// Runs the firmware in real time: polls it whenever a link has bytes or a
/// task falls due. After each poll `on_tick` sees the firmware, the links and
/// the time since `start`, and returns whether to go on.
pub fn run(
    firmware: &mut Firmware,
    io: &mut HostIo,
    start: Instant,
    mut on_tick: impl FnMut(&Firmware, &mut HostIo, Duration) -> bool,
) {
    loop {
        let now = start.elapsed();
        firmware.poll(now, io);
        if !on_tick(firmware, io, now) {
            return;
        }
        let wait = firmware
            .next_wakeup()
            .saturating_sub(start.elapsed())
            .min(MAX_WAIT);
        io.wait(wait);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nix::pty::openpty;

    /// The fallback path on its own: a pty slave opened as a raw file carries
    /// bytes both ways and reads nothing as "nothing there".
    #[test]
    fn a_pty_slave_opens_as_a_raw_file() {
        let pty = openpty(None, None).expect("openpty");
        let path = nix::unistd::ttyname(&pty.slave).expect("slave name");
        let mut master = File::from(pty.master);
        let mut file = open_raw(&path).expect("raw open");
        let mut buf = [0u8; 16];
        let idle = file.read(&mut buf).unwrap_err();
        assert!(is_idle(&idle), "{idle}");
        file.write_all(b"\x82\xfa\x00").unwrap();
        let n = master.read(&mut buf).unwrap();
        assert_eq!(&buf[..n], b"\x82\xfa\x00", "raw: no output processing");
        master.write_all(b"{\"drho\":0}\r\n").unwrap();
        let deadline = Instant::now() + Duration::from_secs(2);
        let mut got = Vec::new();
        while got.len() < 12 && Instant::now() < deadline {
            match file.read(&mut buf) {
                Ok(n) => got.extend_from_slice(&buf[..n]),
                Err(e) if is_idle(&e) => std::thread::sleep(Duration::from_millis(1)),
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(
            got, b"{\"drho\":0}\r\n",
            "raw: no input processing (CR kept)"
        );
    }
}
