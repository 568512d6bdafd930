//! The network between the Robotat server and its clients, as whoever runs the server models
//! it: when the bytes a client sent reach the server, and when a reply reaches its client.
//!
//! The TCP adapter ([`crate::server`]) asks a [`ClientLink`] for both and holds each read and
//! each reply until then. [`Direct`] is the wire itself (no delay: what `fake-robotat` serves
//! standalone); a runner that puts a radio between the robot and the lab passes its own model.
//! The model only answers "when": it owns no socket and reads no clock.

use std::sync::{Arc, Mutex};
use std::time::Duration;

/// When the bytes of one read left the client (as the server read them) and when they
/// reached the server.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Passage {
    pub read_at: Duration,
    pub arrival: Duration,
}

/// The link between the server and its clients. Times are run time since the server's start.
pub trait ClientLink: Send {
    /// When bytes the server read at `read_at` reach it (never before `read_at`).
    fn request_arrival(&mut self, read_at: Duration) -> Duration;
    /// When a reply the server sends at `send_at` reaches its client; `request` is the
    /// passage of the read that asked for it.
    fn reply_arrival(&mut self, request: Passage, send_at: Duration) -> Duration;
}

/// A link shared by the server's connections (and whoever else sends over the same radio).
pub type SharedLink = Arc<Mutex<dyn ClientLink>>;

/// No link: bytes reach the server when it reads them, replies their client when sent.
#[derive(Clone, Copy, Debug, Default)]
pub struct Direct;

impl ClientLink for Direct {
    fn request_arrival(&mut self, read_at: Duration) -> Duration {
        read_at
    }

    fn reply_arrival(&mut self, _request: Passage, send_at: Duration) -> Duration {
        send_at
    }
}

/// A [`Direct`] link to share.
pub fn direct() -> SharedLink {
    Arc::new(Mutex::new(Direct))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direct_adds_nothing() {
        let mut link = Direct;
        let t = Duration::from_millis(7);
        assert_eq!(link.request_arrival(t), t);
        let request = Passage {
            read_at: t,
            arrival: t,
        };
        assert_eq!(link.reply_arrival(request, t * 3), t * 3);
    }
}
