//! The control channel's messages and frames, sans-IO: [`AppMessage`] (what the app tells the
//! rig) and [`RigMessage`] (what the rig tells the app), each encoded to and decoded from one
//! frame's type and payload, and [`FrameReader`], which splits a byte stream into frames.

use std::net::{Ipv4Addr, SocketAddrV4};
use std::time::Duration;

use super::MAX_FRAME;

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
    pub const LED_STRIP: u8 = 0x31;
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
    pub const UDP_MULTICAST: u8 = 0xa7;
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
    /// A `led_strip_refresh` (or `led_strip_clear`): the colours the strip shows from now on.
    LedStrip(LedStrip),
}

/// The colours of one LED strip (the host's `espressif/led_strip`) at a refresh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LedStrip {
    /// The strip's data pin (`strip_gpio_num`).
    pub gpio: u8,
    /// Colour components of a pixel: 3 (red, green, blue) or 4 (and white).
    pub components: u8,
    /// Bytes of one component: 1, or 2 for 16-bit strips (WS2816).
    pub bytes_per_color: u8,
    /// Each pixel's components in that order (red, green, blue, white), each big-endian.
    pub colors: Vec<u8>,
}

impl LedStrip {
    /// Each pixel as `#rrggbb` (`#rrggbbww` with white; four hex digits a component for 16-bit
    /// strips), first pixel first.
    pub fn hex_colors(&self) -> Vec<String> {
        let pixel = usize::from(self.components) * usize::from(self.bytes_per_color);
        self.colors
            .chunks(pixel.max(1))
            .map(|p| {
                let mut hex = String::from("#");
                for b in p {
                    hex.push_str(&format!("{b:02x}"));
                }
                hex
            })
            .collect()
    }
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
    /// A datagram to an IPv4 multicast group (`group`: its address and port): the app's sockets
    /// bound to that port that joined the group (`IP_ADD_MEMBERSHIP`) each receive it.
    UdpMulticast {
        group: SocketAddrV4,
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
            kind::LED_STRIP => (|| {
                let gpio = f.u8()?;
                let components = f.u8()?;
                let bytes_per_color = f.u8()?;
                let colors = f.rest();
                let pixel = usize::from(components) * usize::from(bytes_per_color);
                let valid = matches!(components, 3 | 4)
                    && matches!(bytes_per_color, 1 | 2)
                    && colors.len() % pixel == 0;
                valid.then_some(AppMessage::LedStrip(LedStrip {
                    gpio,
                    components,
                    bytes_per_color,
                    colors,
                }))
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
            AppMessage::LedStrip(strip) => {
                p.extend([strip.gpio, strip.components, strip.bytes_per_color]);
                p.extend(&strip.colors);
                kind::LED_STRIP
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
            RigMessage::UdpMulticast { group, from, bytes } => {
                put_endpoint(&mut p, *group);
                put_endpoint(&mut p, *from);
                p.extend(bytes);
                kind::UDP_MULTICAST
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
            kind::UDP_MULTICAST => (|| {
                let group = f.endpoint()?;
                let from = f.endpoint()?;
                Some(RigMessage::UdpMulticast {
                    group,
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

#[cfg(test)]
mod tests;
