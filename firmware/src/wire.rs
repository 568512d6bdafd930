//! Byte formats of the firmware's serial, waypoint and telemetry links:
//! the CBOR wheel command to the 32U4, the odometry report lines from it, the
//! 8-byte waypoint records on TCP 5005 and the UDP telemetry JSON. Encoders
//! write into fixed buffers and decoders keep fixed state, so nothing here
//! allocates.

use crate::control::Point;
use crate::json::{JsonError, Scanner};
use core::fmt::Write as _;

/// Length of a wheel command: `0x82`, then two `0xFA` + big-endian float32.
pub const WHEEL_COMMAND_LEN: usize = 11;

/// CBOR `[left_rpm, right_rpm]` as two float32 (SPEC §4).
pub fn encode_wheel_command(left_rpm: f32, right_rpm: f32) -> [u8; WHEEL_COMMAND_LEN] {
    let mut out = [0u8; WHEEL_COMMAND_LEN];
    out[0] = 0x82;
    out[1] = 0xFA;
    out[2..6].copy_from_slice(&left_rpm.to_be_bytes());
    out[6] = 0xFA;
    out[7..11].copy_from_slice(&right_rpm.to_be_bytes());
    out
}

/// One report of the 32U4 (SPEC §4): its own dead-reckoned pose since power-on
/// (mm, mm, rad) and the motion since the previous report (m, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryReport {
    pub x_mm: f64,
    pub y_mm: f64,
    pub theta: f64,
    pub drho: f64,
    pub dtheta: f64,
}

/// Why a report line was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ReportError {
    #[error("odometry line is not a JSON object")]
    Malformed,
    #[error("odometry report lacks drho or dtheta")]
    MissingKey,
    #[error("odometry report step is implausible")]
    Implausible,
    #[error("odometry line longer than the line buffer")]
    TooLong,
}

/// A report moving more than this per step is refused (the 3pi+ tops at 1.5 m/s).
const MAX_STEP_M: f64 = 1.0;
const MAX_STEP_RAD: f64 = 2.0 * core::f64::consts::PI;

/// Reads one report object from the start of `bytes`; drho and dtheta are
/// required, the pose keys optional (0 when absent), other keys ignored.
pub fn parse_odometry_report(bytes: &[u8]) -> Result<OdometryReport, ReportError> {
    let mut fields = [None::<f64>; 5];
    let mut scanner = Scanner::new(bytes);
    scanner
        .object(|key, s| {
            let slot = match key {
                b"x" => 0,
                b"y" => 1,
                b"theta" => 2,
                b"drho" => 3,
                b"dtheta" => 4,
                _ => return s.skip_value(),
            };
            fields[slot] = Some(s.number()?);
            Ok(())
        })
        .map_err(|_: JsonError| ReportError::Malformed)?;
    let [x_mm, y_mm, theta, drho, dtheta] = fields;
    let (Some(drho), Some(dtheta)) = (drho, dtheta) else {
        return Err(ReportError::MissingKey);
    };
    if drho.abs() > MAX_STEP_M || dtheta.abs() > MAX_STEP_RAD {
        return Err(ReportError::Implausible);
    }
    Ok(OdometryReport {
        x_mm: x_mm.unwrap_or(0.0),
        y_mm: y_mm.unwrap_or(0.0),
        theta: theta.unwrap_or(0.0),
        drho,
        dtheta,
    })
}

/// Longest odometry line kept (the field reports are ≤ 90 bytes).
pub const LINE_CAPACITY: usize = 256;

/// Splits the serial byte stream into lines and reads the report at the first
/// `{` of each. A line that overflows the buffer is dropped whole, up to its
/// newline; blank lines are skipped silently.
#[derive(Debug, Clone)]
pub struct OdometryReader {
    line: [u8; LINE_CAPACITY],
    len: usize,
    overflowed: bool,
}

impl Default for OdometryReader {
    fn default() -> OdometryReader {
        OdometryReader {
            line: [0; LINE_CAPACITY],
            len: 0,
            overflowed: false,
        }
    }
}

impl OdometryReader {
    /// Feeds received bytes; `on_line` gets the outcome of each complete line
    /// and the line's length in bytes with its newline.
    pub fn feed(
        &mut self,
        bytes: &[u8],
        mut on_line: impl FnMut(Result<OdometryReport, ReportError>, usize),
    ) {
        for &byte in bytes {
            if byte == b'\n' {
                if self.overflowed {
                    on_line(Err(ReportError::TooLong), LINE_CAPACITY + 1);
                } else if let Some(outcome) = self.parse_line() {
                    on_line(outcome, self.len + 1);
                }
                self.len = 0;
                self.overflowed = false;
            } else if self.len < LINE_CAPACITY {
                self.line[self.len] = byte;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
        }
    }

    /// Forgets a partial line (after a serial error).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflowed = false;
    }

    fn parse_line(&self) -> Option<Result<OdometryReport, ReportError>> {
        let line = &self.line[..self.len];
        if line.iter().all(|b| b.is_ascii_whitespace()) {
            return None;
        }
        Some(match line.iter().position(|&b| b == b'{') {
            Some(start) => parse_odometry_report(&line[start..]),
            None => Err(ReportError::Malformed),
        })
    }
}

/// Length of one waypoint record: two little-endian float32 (xg, yg).
pub const WAYPOINT_LEN: usize = 8;

/// A waypoint further than this from the origin is refused (the platform is 3.8 × 4.8 m).
const MAX_WAYPOINT_M: f32 = 10.0;

/// Cuts the waypoint stream into 8-byte records, however the packets were
/// split or coalesced.
#[derive(Debug, Clone, Default)]
pub struct WaypointDecoder {
    pending: [u8; WAYPOINT_LEN],
    len: usize,
}

impl WaypointDecoder {
    /// Feeds received bytes; `on_record` gets each complete record: the point,
    /// or `None` when it is not finite or off any platform.
    pub fn feed(&mut self, bytes: &[u8], mut on_record: impl FnMut(Option<Point>)) {
        for &byte in bytes {
            self.pending[self.len] = byte;
            self.len += 1;
            if self.len == WAYPOINT_LEN {
                self.len = 0;
                on_record(decode_waypoint(&self.pending));
            }
        }
    }

    /// Drops a partial record (the client went away).
    pub fn reset(&mut self) {
        self.len = 0;
    }
}

fn decode_waypoint(record: &[u8; WAYPOINT_LEN]) -> Option<Point> {
    let x = f32::from_le_bytes([record[0], record[1], record[2], record[3]]);
    let y = f32::from_le_bytes([record[4], record[5], record[6], record[7]]);
    let plausible = |v: f32| v.is_finite() && v.abs() <= MAX_WAYPOINT_M;
    (plausible(x) && plausible(y)).then_some(Point {
        x: f64::from(x),
        y: f64::from(y),
    })
}

/// One waypoint record.
pub fn encode_waypoint(point: Point) -> [u8; WAYPOINT_LEN] {
    let mut out = [0u8; WAYPOINT_LEN];
    out[..4].copy_from_slice(&(point.x as f32).to_le_bytes());
    out[4..].copy_from_slice(&(point.y as f32).to_le_bytes());
    out
}

/// What the telemetry datagram carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    pub x: f64,
    pub y: f64,
    pub theta_k: f64,
    pub xg: f64,
    pub yg: f64,
}

/// Room for the telemetry JSON with five numbers of any size.
pub const TELEMETRY_CAPACITY: usize = 192;

/// An encoded telemetry datagram in a fixed buffer.
#[derive(Debug, Clone)]
pub struct TelemetryPacket {
    buf: [u8; TELEMETRY_CAPACITY],
    len: usize,
}

impl TelemetryPacket {
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

impl core::fmt::Write for TelemetryPacket {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        if end > TELEMETRY_CAPACITY {
            return Err(core::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// `{"x":…,"y":…,"thetaK":…,"xg":…,"yg":…}`, four decimals (0.1 mm, 0.1 mrad);
/// a non-finite value is written as 0 so the JSON stays valid.
pub fn encode_telemetry(t: &Telemetry) -> TelemetryPacket {
    let mut packet = TelemetryPacket {
        buf: [0; TELEMETRY_CAPACITY],
        len: 0,
    };
    let f = |v: f64| {
        if v.is_finite() {
            v.clamp(-1e9, 1e9)
        } else {
            0.0
        }
    };
    // Five clamped numbers of four decimals always fit the buffer.
    let _ = write!(
        packet,
        r#"{{"x":{:.4},"y":{:.4},"thetaK":{:.4},"xg":{:.4},"yg":{:.4}}}"#,
        f(t.x),
        f(t.y),
        f(t.theta_k),
        f(t.xg),
        f(t.yg)
    );
    packet
}
