//! The Robotat pose protocol as the firmware speaks it (SPEC §3): the request
//! `{"dst":1,"cmd":1,"pld":ID}`, replies in either framing (bare array or
//! `{"data":[…]}`), the yaw the field firmware extracts from the quaternion,
//! and the screening of stale or untracked poses before they reach the EKF.

use crate::control::{wrap_angle, Pose};
use crate::json::{JsonError, Scanner};

/// Longest request: `{"dst":1,"cmd":1,"pld":4294967295}`.
pub const POSE_REQUEST_CAPACITY: usize = 40;

/// A pose request in a fixed buffer.
#[derive(Debug, Clone)]
pub struct PoseRequest {
    buf: [u8; POSE_REQUEST_CAPACITY],
    len: usize,
}

impl PoseRequest {
    /// Exactly `{"dst":1,"cmd":1,"pld":ID}`.
    pub fn new(id: u32) -> PoseRequest {
        let mut buf = [0u8; POSE_REQUEST_CAPACITY];
        let head = br#"{"dst":1,"cmd":1,"pld":"#;
        buf[..head.len()].copy_from_slice(head);
        let mut len = head.len();
        let mut digits = [0u8; 10];
        let mut n = id;
        let mut count = 0;
        loop {
            digits[count] = b'0' + (n % 10) as u8;
            count += 1;
            n /= 10;
            if n == 0 {
                break;
            }
        }
        for &d in digits[..count].iter().rev() {
            buf[len] = d;
            len += 1;
        }
        buf[len] = b'}';
        PoseRequest { buf, len: len + 1 }
    }

    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

/// The request bytes for agent `id`.
pub fn encode_pose_request(id: u32) -> Vec<u8> {
    PoseRequest::new(id).as_bytes().to_vec()
}

/// Why a reply could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PoseReplyError {
    #[error("pose reply is truncated")]
    Incomplete,
    #[error("pose reply is not a JSON number array or an object with a data array")]
    Malformed,
    #[error("pose reply holds fewer than 7 numbers or not a multiple of 7")]
    WrongLength,
}

impl From<JsonError> for PoseReplyError {
    fn from(e: JsonError) -> PoseReplyError {
        match e {
            JsonError::Incomplete => PoseReplyError::Incomplete,
            JsonError::Invalid => PoseReplyError::Malformed,
        }
    }
}

/// Walks the numbers of a reply in either framing, calling `number(index, value)`;
/// returns how many there were and how many bytes the reply took.
fn scan_reply(
    bytes: &[u8],
    mut number: impl FnMut(usize, f64),
) -> Result<(usize, usize), PoseReplyError> {
    let mut scanner = Scanner::new(bytes);
    let mut count = 0;
    let mut data_seen = false;
    let mut read_array = |s: &mut Scanner| {
        s.array(|item| {
            number(count, item.number()?);
            count += 1;
            Ok(())
        })
    };
    match scanner.peek()? {
        b'[' => read_array(&mut scanner)?,
        b'{' => scanner.object(|key, s| {
            if key == b"data" && !data_seen {
                data_seen = true;
                read_array(s)
            } else {
                s.skip_value()
            }
        })?,
        _ => return Err(PoseReplyError::Malformed),
    }
    if count < 7 || count % 7 != 0 {
        return Err(PoseReplyError::WrongLength);
    }
    Ok((count, scanner.position()))
}

/// The first body's `[x, y, z, qw, qx, qy, qz]` and the reply's length in
/// bytes, without allocating.
pub fn parse_first_pose(bytes: &[u8]) -> Result<([f64; 7], usize), PoseReplyError> {
    let mut pose = [0.0; 7];
    let (_, used) = scan_reply(bytes, |i, v| {
        if i < 7 {
            pose[i] = v;
        }
    })?;
    Ok((pose, used))
}

/// Every body's `[x, y, z, qw, qx, qy, qz]`, in request order.
pub fn parse_pose_reply(bytes: &[u8]) -> Result<Vec<[f64; 7]>, PoseReplyError> {
    let mut numbers = Vec::new();
    scan_reply(bytes, |_, v| numbers.push(v))?;
    Ok(numbers
        .chunks_exact(7)
        .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5], c[6]])
        .collect())
}

/// yaw = atan2(qz − qx, qw − qy) + atan2(qx + qz, qy + qw), wrapped to (−π, π]:
/// the field firmware's formula (for a pure z-rotation, the rotation angle).
pub fn yaw_from_quaternion(qw: f64, qx: f64, qy: f64, qz: f64) -> f64 {
    wrap_angle((qz - qx).atan2(qw - qy) + (qx + qz).atan2(qy + qw))
}

/// What a mocap sample is worth to the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MocapVerdict {
    /// A new pose of the robot (heading = body yaw − marker offset).
    Fresh(Pose),
    /// Identical to the previous sample: the server is repeating a lost body.
    Frozen,
    /// All zeros: the server's untracked body.
    Untracked,
    /// Not a usable pose (a quaternion far from unit length).
    Invalid,
}

/// Screens samples: remembers the previous one to spot frozen poses.
#[derive(Debug, Clone)]
pub struct MocapScreen {
    marker_offset_rad: f64,
    previous: Option<[f64; 7]>,
}

impl MocapScreen {
    pub fn new(marker_offset_rad: f64) -> MocapScreen {
        MocapScreen {
            marker_offset_rad,
            previous: None,
        }
    }

    pub fn judge(&mut self, sample: [f64; 7]) -> MocapVerdict {
        let previous = self.previous.replace(sample);
        if sample.iter().all(|&v| v == 0.0) {
            return MocapVerdict::Untracked;
        }
        if previous == Some(sample) {
            return MocapVerdict::Frozen;
        }
        let [x, y, _z, qw, qx, qy, qz] = sample;
        let norm = (qw * qw + qx * qx + qy * qy + qz * qz).sqrt();
        if !(0.5..=1.5).contains(&norm) {
            return MocapVerdict::Invalid;
        }
        MocapVerdict::Fresh(Pose {
            x,
            y,
            theta: wrap_angle(yaw_from_quaternion(qw, qx, qy, qz) - self.marker_offset_rad),
        })
    }
}
