//! The rig's end of a host-built app's virtual clock: the control channel the runtime speaks
//! (`csrc/vlink.c`) — message types, a sans-IO frame codec, and [`ControlLink`], the blocking
//! link over the socket pair the app inherits as [`CHILD_FD`] (named by [`CONTROL_FD_ENV`]).
//!
//! The app runs until every task is blocked and says [`AppMessage::Idle`] with its next timeout;
//! everything it did before that (UART bytes, socket operations) came first, in order. The rig
//! then delivers what happens next ([`RigMessage`]s) and moves the clock with
//! [`RigMessage::Resume`]; the app readies every task due at that instant, by priority.
//!
//! Frames: `u32` length (little-endian, of what follows), `u8` type, payload. Integers are
//! little-endian; IPv4 addresses four bytes in network order, ports `u16`.

use std::io::{self, Read, Write};
use std::net::{Ipv4Addr, SocketAddrV4};
use std::os::fd::OwnedFd;
use std::os::unix::net::UnixStream;
use std::time::{Duration, Instant};

/// Environment variable naming the app's control descriptor; when set, the app runs on the
/// virtual clock.
pub const CONTROL_FD_ENV: &str = "HIL_VCLOCK_FD";
/// The descriptor number the control channel is given in the app.
pub const CHILD_FD: i32 = 3;
/// Protocol version the runtime says in its hello.
pub const VERSION: u32 = 1;
/// Longest frame either side accepts.
pub const MAX_FRAME: usize = 16 << 20;

mod kind {
    pub const HELLO: u8 = 0x01;
    pub const IDLE: u8 = 0x02;
    pub const UART_TX: u8 = 0x10;
    pub const TCP_CONNECT: u8 = 0x20;
    pub const TCP_LISTEN: u8 = 0x21;
    pub const TCP_SEND: u8 = 0x22;
    pub const CLOSE: u8 = 0x23;
    pub const UDP_SEND: u8 = 0x24;
    pub const UDP_BIND: u8 = 0x25;
    pub const WIFI_PS: u8 = 0x30;
    pub const RESUME: u8 = 0x81;
    pub const STOP: u8 = 0x82;
    pub const UART_RX: u8 = 0x90;
    pub const TCP_CONNECTED: u8 = 0xa0;
    pub const TCP_REFUSED: u8 = 0xa1;
    pub const TCP_ACCEPTED: u8 = 0xa2;
    pub const TCP_DATA: u8 = 0xa3;
    pub const TCP_EOF: u8 = 0xa4;
    pub const TCP_RESET: u8 = 0xa5;
    pub const UDP_DATA: u8 = 0xa6;
}

/// What the app tells the rig. Socket ids are the app's (its own counter), or the rig's for
/// connections it made to the app ([`RigMessage::TcpAccepted`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AppMessage {
    /// First words of the runtime: its protocol version.
    Hello {
        version: u32,
    },
    /// Every task is blocked; the earliest timeout (run time), if any.
    Idle {
        next_timeout: Option<Duration>,
    },
    UartTx {
        port: u8,
        bytes: Vec<u8>,
    },
    TcpConnect {
        sock: u32,
        to: SocketAddrV4,
    },
    TcpListen {
        sock: u32,
        port: u16,
    },
    TcpSend {
        sock: u32,
        bytes: Vec<u8>,
    },
    /// A socket closed (or a stream shut down for writing).
    Close {
        sock: u32,
    },
    UdpSend {
        sock: u32,
        to: SocketAddrV4,
        bytes: Vec<u8>,
    },
    UdpBind {
        sock: u32,
        port: u16,
    },
    /// The app called `esp_wifi_set_ps(mode)`: the station's power save from now on.
    WifiPowerSave {
        mode: WifiPs,
    },
}

/// ESP-IDF's `wifi_ps_type_t`, as `esp_wifi_set_ps` takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WifiPs {
    /// `WIFI_PS_NONE` (0): the radio stays on.
    None,
    /// `WIFI_PS_MIN_MODEM` (1, ESP-IDF's default for a station): wakes at every DTIM beacon.
    MinModem,
    /// `WIFI_PS_MAX_MODEM` (2): wakes every `listen_interval` beacons.
    MaxModem,
}

impl WifiPs {
    /// The C enum's value.
    pub fn code(self) -> u8 {
        match self {
            WifiPs::None => 0,
            WifiPs::MinModem => 1,
            WifiPs::MaxModem => 2,
        }
    }

    /// The mode of a C enum value, if it is one.
    pub fn from_code(code: u8) -> Option<WifiPs> {
        match code {
            0 => Some(WifiPs::None),
            1 => Some(WifiPs::MinModem),
            2 => Some(WifiPs::MaxModem),
            _ => None,
        }
    }
}

/// What the rig tells the app.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RigMessage {
    /// The clock moves to `now` (run time); the app runs until it is idle again.
    Resume {
        now: Duration,
    },
    /// The run is over: the app exits (status 0).
    Stop,
    UartRx {
        port: u8,
        bytes: Vec<u8>,
    },
    TcpConnected {
        sock: u32,
    },
    /// The connect failed with `errno` (the host's numbers: `libc::ECONNREFUSED`, …).
    TcpRefused {
        sock: u32,
        errno: i32,
    },
    /// A peer connected to the app's listener: the new connection is `sock`.
    TcpAccepted {
        listener: u32,
        sock: u32,
        peer: SocketAddrV4,
    },
    TcpData {
        sock: u32,
        bytes: Vec<u8>,
    },
    /// The peer closed its end.
    TcpEof {
        sock: u32,
    },
    TcpReset {
        sock: u32,
    },
    UdpData {
        sock: u32,
        from: SocketAddrV4,
        bytes: Vec<u8>,
    },
}

/// A frame that breaks the protocol.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("control channel: {0}")]
pub struct ProtocolError(pub String);

fn malformed(what: &str) -> ProtocolError {
    ProtocolError(format!("malformed {what} message"))
}

/// Reads the little-endian fields of one payload.
struct Fields<'a>(&'a [u8]);

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if self.0.len() < n {
            return None;
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Some(head)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }
    fn u16(&mut self) -> Option<u16> {
        self.take(2).map(|b| u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn endpoint(&mut self) -> Option<SocketAddrV4> {
        let ip = self.take(4)?;
        let port = self.u16()?;
        Some(SocketAddrV4::new(
            Ipv4Addr::new(ip[0], ip[1], ip[2], ip[3]),
            port,
        ))
    }
    fn rest(self) -> Vec<u8> {
        self.0.to_vec()
    }
    fn done(self) -> Option<()> {
        self.0.is_empty().then_some(())
    }
}

impl AppMessage {
    /// Decodes one frame's type and payload.
    pub fn decode(kind: u8, payload: &[u8]) -> Result<AppMessage, ProtocolError> {
        let mut f = Fields(payload);
        let msg = match kind {
            kind::HELLO => f.u32().map(|version| AppMessage::Hello { version }),
            kind::IDLE => f.u64().map(|ns| AppMessage::Idle {
                next_timeout: (ns != u64::MAX).then(|| Duration::from_nanos(ns)),
            }),
            kind::UART_TX => f.u8().map(|port| AppMessage::UartTx {
                port,
                bytes: f.rest(),
            }),
            kind::TCP_CONNECT => (|| {
                let sock = f.u32()?;
                let to = f.endpoint()?;
                Some(AppMessage::TcpConnect { sock, to })
            })(),
            kind::TCP_LISTEN => (|| {
                let sock = f.u32()?;
                let port = f.u16()?;
                Some(AppMessage::TcpListen { sock, port })
            })(),
            kind::TCP_SEND => f.u32().map(|sock| AppMessage::TcpSend {
                sock,
                bytes: f.rest(),
            }),
            kind::CLOSE => f.u32().map(|sock| AppMessage::Close { sock }),
            kind::UDP_SEND => (|| {
                let sock = f.u32()?;
                let to = f.endpoint()?;
                Some(AppMessage::UdpSend {
                    sock,
                    to,
                    bytes: f.rest(),
                })
            })(),
            kind::UDP_BIND => (|| {
                let sock = f.u32()?;
                let port = f.u16()?;
                Some(AppMessage::UdpBind { sock, port })
            })(),
            kind::WIFI_PS => (|| {
                let mode = WifiPs::from_code(f.u8()?)?;
                f.done()?;
                Some(AppMessage::WifiPowerSave { mode })
            })(),
            other => return Err(ProtocolError(format!("unknown message type 0x{other:02x}"))),
        };
        msg.ok_or_else(|| malformed(&format!("0x{kind:02x}")))
    }

    /// Appends this message as one frame (the runtime's side; for tests and fakes).
    pub fn encode(&self, out: &mut Vec<u8>) {
        let mut p = Vec::new();
        let kind = match self {
            AppMessage::Hello { version } => {
                p.extend(version.to_le_bytes());
                kind::HELLO
            }
            AppMessage::Idle { next_timeout } => {
                let ns = next_timeout.map_or(u64::MAX, |d| d.as_nanos() as u64);
                p.extend(ns.to_le_bytes());
                kind::IDLE
            }
            AppMessage::UartTx { port, bytes } => {
                p.push(*port);
                p.extend(bytes);
                kind::UART_TX
            }
            AppMessage::TcpConnect { sock, to } => {
                p.extend(sock.to_le_bytes());
                put_endpoint(&mut p, *to);
                kind::TCP_CONNECT
            }
            AppMessage::TcpListen { sock, port } => {
                p.extend(sock.to_le_bytes());
                p.extend(port.to_le_bytes());
                kind::TCP_LISTEN
            }
            AppMessage::TcpSend { sock, bytes } => {
                p.extend(sock.to_le_bytes());
                p.extend(bytes);
                kind::TCP_SEND
            }
            AppMessage::Close { sock } => {
                p.extend(sock.to_le_bytes());
                kind::CLOSE
            }
            AppMessage::UdpSend { sock, to, bytes } => {
                p.extend(sock.to_le_bytes());
                put_endpoint(&mut p, *to);
                p.extend(bytes);
                kind::UDP_SEND
            }
            AppMessage::UdpBind { sock, port } => {
                p.extend(sock.to_le_bytes());
                p.extend(port.to_le_bytes());
                kind::UDP_BIND
            }
            AppMessage::WifiPowerSave { mode } => {
                p.push(mode.code());
                kind::WIFI_PS
            }
        };
        frame(out, kind, &p);
    }
}

impl RigMessage {
    /// Appends this message as one frame.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let mut p = Vec::new();
        let kind = match self {
            RigMessage::Resume { now } => {
                p.extend((now.as_nanos() as u64).to_le_bytes());
                kind::RESUME
            }
            RigMessage::Stop => kind::STOP,
            RigMessage::UartRx { port, bytes } => {
                p.push(*port);
                p.extend(bytes);
                kind::UART_RX
            }
            RigMessage::TcpConnected { sock } => {
                p.extend(sock.to_le_bytes());
                kind::TCP_CONNECTED
            }
            RigMessage::TcpRefused { sock, errno } => {
                p.extend(sock.to_le_bytes());
                p.extend(errno.to_le_bytes());
                kind::TCP_REFUSED
            }
            RigMessage::TcpAccepted {
                listener,
                sock,
                peer,
            } => {
                p.extend(listener.to_le_bytes());
                p.extend(sock.to_le_bytes());
                put_endpoint(&mut p, *peer);
                kind::TCP_ACCEPTED
            }
            RigMessage::TcpData { sock, bytes } => {
                p.extend(sock.to_le_bytes());
                p.extend(bytes);
                kind::TCP_DATA
            }
            RigMessage::TcpEof { sock } => {
                p.extend(sock.to_le_bytes());
                kind::TCP_EOF
            }
            RigMessage::TcpReset { sock } => {
                p.extend(sock.to_le_bytes());
                kind::TCP_RESET
            }
            RigMessage::UdpData { sock, from, bytes } => {
                p.extend(sock.to_le_bytes());
                put_endpoint(&mut p, *from);
                p.extend(bytes);
                kind::UDP_DATA
            }
        };
        frame(out, kind, &p);
    }

    /// Decodes one frame's type and payload (the runtime's side; for tests and fakes).
    pub fn decode(kind: u8, payload: &[u8]) -> Result<RigMessage, ProtocolError> {
        let mut f = Fields(payload);
        let msg = match kind {
            kind::RESUME => f.u64().map(|ns| RigMessage::Resume {
                now: Duration::from_nanos(ns),
            }),
            kind::STOP => f.done().map(|()| RigMessage::Stop),
            kind::UART_RX => f.u8().map(|port| RigMessage::UartRx {
                port,
                bytes: f.rest(),
            }),
            kind::TCP_CONNECTED => f.u32().map(|sock| RigMessage::TcpConnected { sock }),
            kind::TCP_REFUSED => (|| {
                let sock = f.u32()?;
                let errno = f.u32()? as i32;
                Some(RigMessage::TcpRefused { sock, errno })
            })(),
            kind::TCP_ACCEPTED => (|| {
                let listener = f.u32()?;
                let sock = f.u32()?;
                let peer = f.endpoint()?;
                Some(RigMessage::TcpAccepted {
                    listener,
                    sock,
                    peer,
                })
            })(),
            kind::TCP_DATA => f.u32().map(|sock| RigMessage::TcpData {
                sock,
                bytes: f.rest(),
            }),
            kind::TCP_EOF => f.u32().map(|sock| RigMessage::TcpEof { sock }),
            kind::TCP_RESET => f.u32().map(|sock| RigMessage::TcpReset { sock }),
            kind::UDP_DATA => (|| {
                let sock = f.u32()?;
                let from = f.endpoint()?;
                Some(RigMessage::UdpData {
                    sock,
                    from,
                    bytes: f.rest(),
                })
            })(),
            other => return Err(ProtocolError(format!("unknown message type 0x{other:02x}"))),
        };
        msg.ok_or_else(|| malformed(&format!("0x{kind:02x}")))
    }
}

fn put_endpoint(p: &mut Vec<u8>, a: SocketAddrV4) {
    p.extend(a.ip().octets());
    p.extend(a.port().to_le_bytes());
}

fn frame(out: &mut Vec<u8>, kind: u8, payload: &[u8]) {
    out.extend((payload.len() as u32 + 1).to_le_bytes());
    out.push(kind);
    out.extend(payload);
}

/// Splits a byte stream into frames (sans-IO): push what arrived, take whole frames.
#[derive(Default)]
pub struct FrameReader {
    buf: Vec<u8>,
}

impl FrameReader {
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// The next whole frame as (type, payload), if one has arrived.
    pub fn next_frame(&mut self) -> Result<Option<(u8, Vec<u8>)>, ProtocolError> {
        if self.buf.len() < 4 {
            return Ok(None);
        }
        let len = u32::from_le_bytes(self.buf[..4].try_into().expect("4 bytes")) as usize;
        if len == 0 || len > MAX_FRAME {
            return Err(ProtocolError(format!("frame length {len}")));
        }
        if self.buf.len() < 4 + len {
            return Ok(None);
        }
        let kind = self.buf[4];
        let payload = self.buf[5..4 + len].to_vec();
        self.buf.drain(..4 + len);
        Ok(Some((kind, payload)))
    }
}

/// Why the app did not answer.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The app closed the channel: it exited or crashed.
    #[error("the app closed its control channel")]
    Closed,
    /// The app said nothing for the wall-clock limit: a task that never blocks.
    #[error("the app did not become idle within {0:?} of wall time")]
    TimedOut(Duration),
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
    #[error("control channel: {0}")]
    Io(#[from] io::Error),
}

/// The rig's end of an app's control channel.
pub struct ControlLink {
    stream: UnixStream,
    reader: FrameReader,
    out: Vec<u8>,
}

impl ControlLink {
    /// A connected pair: the rig's end, and the app's (close-on-exec; give it to the app as
    /// [`CHILD_FD`] and set [`CONTROL_FD_ENV`], e.g. with [`attach`]).
    pub fn pair() -> io::Result<(ControlLink, OwnedFd)> {
        let (rig, app) = UnixStream::pair()?;
        Ok((
            ControlLink {
                stream: rig,
                reader: FrameReader::default(),
                out: Vec::new(),
            },
            app.into(),
        ))
    }

    /// Sends `messages` in one write.
    pub fn send(&mut self, messages: &[RigMessage]) -> Result<(), LinkError> {
        self.out.clear();
        for m in messages {
            m.encode(&mut self.out);
        }
        match self.stream.write_all(&self.out) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Err(LinkError::Closed),
            Err(e) => Err(LinkError::Io(e)),
        }
    }

    /// The next message, waiting at most `limit` of wall time (`None`: no limit).
    pub fn recv(&mut self, limit: Option<Duration>) -> Result<AppMessage, LinkError> {
        let deadline = limit.map(|l| Instant::now() + l);
        let mut buf = [0u8; 64 * 1024];
        loop {
            if let Some((kind, payload)) = self.reader.next_frame()? {
                return Ok(AppMessage::decode(kind, &payload)?);
            }
            let wait = match deadline {
                Some(d) => Some(
                    d.checked_duration_since(Instant::now())
                        .filter(|w| !w.is_zero())
                        .ok_or(LinkError::TimedOut(limit.unwrap_or_default()))?,
                ),
                None => None,
            };
            self.stream.set_read_timeout(wait)?;
            match self.stream.read(&mut buf) {
                Ok(0) => return Err(LinkError::Closed),
                Ok(n) => self.reader.push(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(LinkError::TimedOut(limit.unwrap_or_default()))
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) if e.kind() == io::ErrorKind::ConnectionReset => {
                    return Err(LinkError::Closed)
                }
                Err(e) => return Err(LinkError::Io(e)),
            }
        }
    }

    /// Everything the app says until it is idle, exits, or keeps the CPU past `limit` (wall
    /// time; `None`: no limit).
    pub fn until_idle(&mut self, limit: Option<Duration>) -> Result<Turn, LinkError> {
        let mut said = Vec::new();
        loop {
            let end = match self.recv(limit) {
                Ok(AppMessage::Idle { next_timeout }) => TurnEnd::Idle { next_timeout },
                Ok(AppMessage::Hello { version }) if version != VERSION => {
                    return Err(ProtocolError(format!(
                        "the app speaks version {version}, the rig {VERSION}: rebuild it"
                    ))
                    .into())
                }
                Ok(AppMessage::Hello { .. }) => continue,
                Ok(other) => {
                    said.push(other);
                    continue;
                }
                Err(LinkError::Closed) => TurnEnd::Closed,
                Err(LinkError::TimedOut(limit)) => TurnEnd::TimedOut(limit),
                Err(e) => return Err(e),
            };
            return Ok(Turn { said, end });
        }
    }

    /// Delivers `events`, moves the clock to `now` and collects what the app says until it is
    /// idle again.
    pub fn resume(
        &mut self,
        now: Duration,
        mut events: Vec<RigMessage>,
        limit: Option<Duration>,
    ) -> Result<Turn, LinkError> {
        events.push(RigMessage::Resume { now });
        match self.send(&events) {
            Ok(()) => {}
            Err(LinkError::Closed) => {
                return Ok(Turn {
                    said: Vec::new(),
                    end: TurnEnd::Closed,
                })
            }
            Err(e) => return Err(e),
        }
        self.until_idle(limit)
    }
}

/// What the app did in one turn on the CPU.
#[derive(Debug)]
pub struct Turn {
    /// Its messages, in order.
    pub said: Vec<AppMessage>,
    pub end: TurnEnd,
}

/// How a turn ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnEnd {
    /// Every task is blocked; the earliest timeout (run time), if any.
    Idle { next_timeout: Option<Duration> },
    /// The app closed the channel: it exited or crashed.
    Closed,
    /// The app kept the CPU for this much wall time: a task that never blocks.
    TimedOut(Duration),
}

/// Makes `cmd` run its app on the virtual clock, with `app_end` as its control channel.
pub fn attach(cmd: &mut std::process::Command, app_end: OwnedFd) {
    use std::os::fd::AsRawFd;
    use std::os::unix::process::CommandExt;
    cmd.env(CONTROL_FD_ENV, CHILD_FD.to_string());
    let fd = app_end.as_raw_fd();
    // SAFETY: dup2 and fcntl are async-signal-safe; `app_end` outlives the spawn (moved in).
    unsafe {
        cmd.pre_exec(move || {
            let _keep = &app_end;
            if fd == CHILD_FD {
                let flags = libc::fcntl(fd, libc::F_GETFD);
                if flags == -1 || libc::fcntl(fd, libc::F_SETFD, flags & !libc::FD_CLOEXEC) == -1 {
                    return Err(io::Error::last_os_error());
                }
            } else if libc::dup2(fd, CHILD_FD) == -1 {
                return Err(io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

/// The task that holds the CPU of a running app `pid`, read from `/proc`: the thread (named
/// after its task) found running most often over a few samples. `None` when no thread runs.
pub fn running_task(pid: u32) -> Option<String> {
    let mut seen: Vec<(String, u32)> = Vec::new();
    for _ in 0..5 {
        for name in running_threads(pid) {
            match seen.iter_mut().find(|(n, _)| *n == name) {
                Some((_, count)) => *count += 1,
                None => seen.push((name, 1)),
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    seen.into_iter().max_by_key(|(_, c)| *c).map(|(n, _)| n)
}

fn running_threads(pid: u32) -> Vec<String> {
    let dir = format!("/proc/{pid}/task");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| {
            let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
            // "tid (comm) S …": the state follows the last ')'
            let close = stat.rfind(')')?;
            let open = stat.find('(')?;
            let state = stat[close + 1..].trim_start().chars().next()?;
            (state == 'R').then(|| stat[open + 1..close].to_string())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip_app(m: AppMessage) {
        let mut out = Vec::new();
        m.encode(&mut out);
        let mut r = FrameReader::default();
        // split at every byte boundary: frames come whole only once all their bytes are in
        for b in &out[..out.len() - 1] {
            r.push(std::slice::from_ref(b));
            assert_eq!(r.next_frame().unwrap(), None);
        }
        r.push(&out[out.len() - 1..]);
        let (kind, payload) = r.next_frame().unwrap().unwrap();
        assert_eq!(AppMessage::decode(kind, &payload).unwrap(), m);
    }

    fn round_trip_rig(m: RigMessage) {
        let mut out = Vec::new();
        m.encode(&mut out);
        let mut r = FrameReader::default();
        r.push(&out);
        let (kind, payload) = r.next_frame().unwrap().unwrap();
        assert_eq!(RigMessage::decode(kind, &payload).unwrap(), m);
        assert_eq!(r.next_frame().unwrap(), None);
    }

    #[test]
    fn every_message_round_trips() {
        let lab = SocketAddrV4::new(Ipv4Addr::new(192, 168, 50, 200), 1883);
        for m in [
            AppMessage::Hello { version: VERSION },
            AppMessage::Idle { next_timeout: None },
            AppMessage::Idle {
                next_timeout: Some(Duration::from_millis(120)),
            },
            AppMessage::UartTx {
                port: 2,
                bytes: vec![0x82, 0xfa],
            },
            AppMessage::TcpConnect { sock: 7, to: lab },
            AppMessage::TcpListen {
                sock: 8,
                port: 5005,
            },
            AppMessage::TcpSend {
                sock: 7,
                bytes: b"{}".to_vec(),
            },
            AppMessage::Close { sock: 7 },
            AppMessage::UdpSend {
                sock: 9,
                to: lab,
                bytes: vec![1, 2, 3],
            },
            AppMessage::UdpBind {
                sock: 9,
                port: 8888,
            },
            AppMessage::WifiPowerSave { mode: WifiPs::None },
            AppMessage::WifiPowerSave {
                mode: WifiPs::MinModem,
            },
            AppMessage::WifiPowerSave {
                mode: WifiPs::MaxModem,
            },
        ] {
            round_trip_app(m);
        }
        for m in [
            RigMessage::Resume {
                now: Duration::from_nanos(1_234_567_890),
            },
            RigMessage::Stop,
            RigMessage::UartRx {
                port: 2,
                bytes: b"{\"x\":1}\n".to_vec(),
            },
            RigMessage::TcpConnected { sock: 7 },
            RigMessage::TcpRefused {
                sock: 7,
                errno: libc::ECONNREFUSED,
            },
            RigMessage::TcpAccepted {
                listener: 8,
                sock: 0x8000_0001,
                peer: lab,
            },
            RigMessage::TcpData {
                sock: 7,
                bytes: vec![0; 300],
            },
            RigMessage::TcpEof { sock: 7 },
            RigMessage::TcpReset { sock: 7 },
            RigMessage::UdpData {
                sock: 9,
                from: lab,
                bytes: vec![4],
            },
        ] {
            round_trip_rig(m);
        }
    }

    #[test]
    fn bad_frames_are_errors_not_panics() {
        let mut r = FrameReader::default();
        r.push(&0u32.to_le_bytes());
        assert!(r.next_frame().is_err());
        let mut r = FrameReader::default();
        r.push(&(MAX_FRAME as u32 + 1).to_le_bytes());
        assert!(r.next_frame().is_err());
        assert!(AppMessage::decode(0x7f, &[]).is_err());
        assert!(AppMessage::decode(kind::IDLE, &[1, 2, 3]).is_err());
        assert!(AppMessage::decode(kind::TCP_CONNECT, &[1, 0, 0, 0, 127]).is_err());
        assert!(RigMessage::decode(kind::STOP, &[1]).is_err());
        // a power-save mode ESP-IDF does not have, or trailing bytes
        assert!(AppMessage::decode(kind::WIFI_PS, &[3]).is_err());
        assert!(AppMessage::decode(kind::WIFI_PS, &[]).is_err());
        assert!(AppMessage::decode(kind::WIFI_PS, &[0, 0]).is_err());
        assert!(RigMessage::decode(kind::RESUME, &[]).is_err());
    }

    #[test]
    fn frames_in_one_chunk_come_out_one_by_one() {
        let mut out = Vec::new();
        AppMessage::Close { sock: 1 }.encode(&mut out);
        AppMessage::Idle { next_timeout: None }.encode(&mut out);
        let mut r = FrameReader::default();
        r.push(&out);
        assert_eq!(r.next_frame().unwrap().unwrap().0, kind::CLOSE);
        assert_eq!(r.next_frame().unwrap().unwrap().0, kind::IDLE);
        assert_eq!(r.next_frame().unwrap(), None);
    }
}
