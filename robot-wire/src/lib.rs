//! Every byte format between the Robotat rig's parts, in one place, for the
//! firmware and for the emulators and runner that talk to it:
//!
//! | link | format | module |
//! |---|---|---|
//! | firmware → 32U4 (serial) | CBOR `[left_rpm, right_rpm]` | [`wheel`] |
//! | 32U4 → firmware (serial) | odometry JSON line | [`odometry`] |
//! | route sender → firmware (TCP 5005) | 8-byte waypoint record | [`waypoint`] |
//! | firmware → monitor (UDP 8888) | telemetry JSON | [`telemetry`] |
//! | firmware ↔ Robotat (TCP 1883) | pose request, reply in two framings | [`robotat`] |
//!
//! Besides: the JSON scanner they read with ([`json`]), angle maths
//! ([`wrap_angle`], [`yaw_from_quaternion`]), the platform [`Point`] and its
//! `X,Y` text form, and stable hashing and seed mixing ([`hash`]).
//!
//! `no_std` without the `std` feature; encoders write into fixed buffers and
//! decoders keep fixed state, so nothing here allocates. The `serde` feature
//! derives Serialize/Deserialize for the decoded values.

#![cfg_attr(not(feature = "std"), no_std)]

pub mod angle;
pub mod hash;
pub mod json;
mod math;
pub mod odometry;
pub mod point;
pub mod robotat;
pub mod telemetry;
pub mod waypoint;
pub mod wheel;

pub use angle::{wrap_angle, yaw_from_quaternion};
pub use odometry::{
    parse_odometry_report, parse_whole_odometry_report, OdometryLine, OdometryReader,
    OdometryReport, ReportError, MAX_REPORT_BYTES,
};
pub use point::{parse_point, Point, PointError};
pub use robotat::{
    encode_pose_reply, encode_pose_request, parse_first_pose, parse_poses, Framing, PoseReplyError,
    PoseRequest,
};
pub use telemetry::{decode_telemetry, encode_telemetry, Telemetry, TelemetryPacket};
pub use waypoint::{decode_waypoint, encode_waypoint, WaypointDecoder, WAYPOINT_LEN};
pub use wheel::{Decoded, RejectReason, WheelCommand, WheelCommandDecoder, WHEEL_COMMAND_LEN};

use core::fmt;

/// UTF-8 text in a fixed buffer of `N` bytes: what the encoders write into.
/// A write that does not fit fails whole and leaves the text as it was.
#[derive(Clone)]
pub struct FixedText<const N: usize> {
    buf: [u8; N],
    len: usize,
}

impl<const N: usize> FixedText<N> {
    pub fn new() -> FixedText<N> {
        FixedText {
            buf: [0; N],
            len: 0,
        }
    }

    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    pub fn as_str(&self) -> &str {
        // Only whole `str`s are ever written.
        core::str::from_utf8(self.as_bytes()).unwrap_or_default()
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<const N: usize> Default for FixedText<N> {
    fn default() -> FixedText<N> {
        FixedText::new()
    }
}

impl<const N: usize> fmt::Write for FixedText<N> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        if end > N {
            return Err(fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl<const N: usize> fmt::Debug for FixedText<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl<const N: usize> PartialEq for FixedText<N> {
    fn eq(&self, other: &FixedText<N>) -> bool {
        self.as_bytes() == other.as_bytes()
    }
}
