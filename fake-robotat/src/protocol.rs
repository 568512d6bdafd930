//! The Robotat pose protocol on one connection (SPEC §3), sans-IO: the formats (requests,
//! both reply framings) and the connection's request parser (its receive buffer with its
//! cap) are [`robot_wire::robotat`]'s; the reply encoder here writes into a `Vec`.

pub use robot_wire::robotat::{
    Malformed, PoseIds, Request, RequestError, RequestParser, CMD_GET_POSE, DST_ROBOTAT,
    MAX_IDS_PER_REQUEST,
};

/// One reply's bytes: 7 numbers per body, in order, in the given framing.
pub fn encode_reply(framing: robot_wire::Framing, poses: &[[f64; 7]]) -> Vec<u8> {
    let mut out = String::with_capacity(16 + poses.len() * 72);
    robot_wire::encode_pose_reply(framing, poses, &mut out)
        .expect("a String takes any number of bytes");
    out.into_bytes()
}
