//! The waypoint record, route sender to firmware on TCP 5005: two
//! little-endian float32, x then y, in metres in the mocap frame; no framing,
//! so [`WaypointDecoder`] cuts the stream into 8-byte records however the
//! packets were split or coalesced.

use crate::{math, Point};

/// Length of one waypoint record: two little-endian float32 (xg, yg).
pub const WAYPOINT_LEN: usize = 8;

/// A waypoint further than this from the origin on either axis is refused (the platform is
/// 3.8 × 4.8 m).
pub const MAX_WAYPOINT_M: f32 = 10.0;

/// One waypoint record.
pub fn encode_waypoint(point: Point) -> [u8; WAYPOINT_LEN] {
    let mut out = [0u8; WAYPOINT_LEN];
    out[..4].copy_from_slice(&(point.x as f32).to_le_bytes());
    out[4..].copy_from_slice(&(point.y as f32).to_le_bytes());
    out
}

/// The point of a record, or `None` when a coordinate is not finite or off any platform.
pub fn decode_waypoint(record: &[u8; WAYPOINT_LEN]) -> Option<Point> {
    let x = f32::from_le_bytes([record[0], record[1], record[2], record[3]]);
    let y = f32::from_le_bytes([record[4], record[5], record[6], record[7]]);
    let plausible = |v: f32| v.is_finite() && math::abs(f64::from(v)) <= f64::from(MAX_WAYPOINT_M);
    (plausible(x) && plausible(y)).then_some(Point {
        x: f64::from(x),
        y: f64::from(y),
    })
}

/// Cuts the waypoint stream into 8-byte records.
#[derive(Debug, Clone, Default)]
pub struct WaypointDecoder {
    pending: [u8; WAYPOINT_LEN],
    len: usize,
}

impl WaypointDecoder {
    /// Feeds received bytes; `on_record` gets each complete record's
    /// [`decode_waypoint`].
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
