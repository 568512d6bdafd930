//! The rig's end of a host-built app's virtual clock: the control channel the runtime speaks
//! (`csrc/vlink.c`) — message types and a sans-IO frame codec ([`codec`]), [`ControlLink`], the
//! blocking turn-taking over the socket pair the app inherits as [`CHILD_FD`] (named by
//! [`CONTROL_FD_ENV`]) ([`link`]), and which task holds a running app's CPU ([`running_task`]).
//!
//! The app runs until every task is blocked and says [`AppMessage::Idle`] with its next timeout;
//! everything it did before that (UART bytes, socket operations) came first, in order. The rig
//! then delivers what happens next ([`RigMessage`]s) and moves the clock with
//! [`RigMessage::Resume`]; the app readies every task due at that instant, by priority.
//!
//! Frames: `u32` length (little-endian, of what follows), `u8` type, payload. Integers are
//! little-endian; IPv4 addresses four bytes in network order, ports `u16`.

pub mod codec;
pub mod link;
mod running;

pub use codec::{AppMessage, FrameReader, LedStrip, ProtocolError, RigMessage, WifiPs};
pub use link::{attach, ControlLink, LinkError, Turn, TurnEnd};
pub use running::running_task;

/// Environment variable naming the app's control descriptor; when set, the app runs on the
/// virtual clock.
pub const CONTROL_FD_ENV: &str = "HIL_VCLOCK_FD";
/// The descriptor number the control channel is given in the app.
pub const CHILD_FD: i32 = 3;
/// Protocol version the runtime says in its hello.
pub const VERSION: u32 = 1;
/// Longest frame either side accepts.
pub const MAX_FRAME: usize = 16 << 20;
