//! The telemetry datagram, firmware to monitor on UDP 8888: one JSON object
//! `{"x":…,"y":…,"thetaK":…,"xg":…,"yg":…}`, the firmware's pose estimate and
//! its current goal, four decimals.

use core::fmt::Write as _;

use crate::json::{named_numbers, Scanner};
use crate::FixedText;

/// What the telemetry datagram carries.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Telemetry {
    pub x: f64,
    pub y: f64,
    #[cfg_attr(feature = "serde", serde(rename = "thetaK"))]
    pub theta_k: f64,
    pub xg: f64,
    pub yg: f64,
}

/// Room for the telemetry JSON with five numbers of any size.
pub const TELEMETRY_CAPACITY: usize = 192;

/// An encoded telemetry datagram in a fixed buffer.
pub type TelemetryPacket = FixedText<TELEMETRY_CAPACITY>;

/// `{"x":…,"y":…,"thetaK":…,"xg":…,"yg":…}`, four decimals (0.1 mm, 0.1 mrad);
/// a non-finite value is written as 0 so the JSON stays valid.
pub fn encode_telemetry(t: &Telemetry) -> TelemetryPacket {
    let mut packet = TelemetryPacket::new();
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

/// Reads one datagram: an object with the five keys, each once (others are
/// ignored), and nothing after it; `None` for anything that is not telemetry.
pub fn decode_telemetry(datagram: &[u8]) -> Option<Telemetry> {
    let keys: [&[u8]; 5] = [b"x", b"y", b"thetaK", b"xg", b"yg"];
    let mut scanner = Scanner::new(datagram);
    let (fields, repeated) = named_numbers(&mut scanner, keys).ok()?;
    scanner.end().ok()?;
    let [Some(x), Some(y), Some(theta_k), Some(xg), Some(yg)] = fields else {
        return None;
    };
    (!repeated).then_some(Telemetry {
        x,
        y,
        theta_k,
        xg,
        yg,
    })
}
