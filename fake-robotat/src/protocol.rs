//! The Robotat pose protocol on one connection (SPEC §3), sans-IO: the
//! receive buffer with its cap, cut into requests by robot-wire's
//! [`RequestFramer`]; the formats themselves (requests, both reply framings)
//! are [`robot_wire::robotat`]'s.

use robot_wire::robotat::{Framed, RequestFramer};

pub use robot_wire::robotat::{
    Malformed, PoseIds, Request, RequestError, CMD_GET_POSE, DST_ROBOTAT, MAX_IDS_PER_REQUEST,
};

/// The request parser of one connection.
#[derive(Clone, Debug)]
pub struct RequestParser {
    buffer: Vec<u8>,
    framer: RequestFramer,
    failed: bool,
}

impl RequestParser {
    /// A parser that buffers at most `max_bytes` of one request.
    pub fn new(max_bytes: usize) -> RequestParser {
        RequestParser {
            buffer: Vec::new(),
            framer: RequestFramer::new(max_bytes),
            failed: false,
        }
    }

    /// Appends received bytes (call [`next_request`](Self::next_request) until `None` after
    /// each read, so the buffer never holds more than the cap plus one read). After a fatal
    /// error, input is ignored.
    pub fn feed(&mut self, bytes: &[u8]) {
        if !self.failed {
            self.buffer.extend_from_slice(bytes);
        }
    }

    /// Bytes buffered and not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buffer.len()
    }

    /// The next complete request, or `None` when more bytes are needed.
    pub fn next_request(&mut self) -> Option<Result<Request, RequestError>> {
        if self.failed {
            return None;
        }
        match self.framer.next(&self.buffer) {
            Framed::Incomplete { skip } => {
                self.buffer.drain(..skip);
                None
            }
            Framed::Done { len, outcome } => {
                self.buffer.drain(..len);
                if matches!(&outcome, Err(e) if e.is_fatal()) {
                    self.failed = true;
                    self.buffer = Vec::new();
                }
                Some(outcome)
            }
        }
    }
}

/// One reply's bytes: 7 numbers per body, in order, in the given framing.
pub fn encode_reply(framing: robot_wire::Framing, poses: &[[f64; 7]]) -> Vec<u8> {
    let mut out = String::with_capacity(16 + poses.len() * 72);
    robot_wire::encode_pose_reply(framing, poses, &mut out)
        .expect("a String takes any number of bytes");
    out.into_bytes()
}
