//! The route feeder's end of the waypoint link on the real clock: a TCP client of the
//! firmware's waypoint server (TCP_NODELAY, one waypoint per write) that connects, and
//! after a failed write connects again, every [`CONNECT_RETRY`] until the route is sent.

use std::io::Write;
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

/// How often the feeder retries connecting to the waypoint port.
pub const CONNECT_RETRY: Duration = Duration::from_millis(50);

/// The feeder's connection to the waypoint port.
pub struct WaypointClient {
    addr: SocketAddr,
    stream: Option<TcpStream>,
    next_connect: Duration,
}

impl WaypointClient {
    pub fn new(addr: SocketAddr) -> WaypointClient {
        WaypointClient {
            addr,
            stream: None,
            next_connect: Duration::ZERO,
        }
    }

    /// Tries to connect if there is no connection and a try is due at `now`; whether it
    /// just connected.
    pub fn connect_if_due(&mut self, now: Duration, events: &mut Vec<String>) -> bool {
        if self.stream.is_some() || now < self.next_connect {
            return false;
        }
        self.next_connect = now + CONNECT_RETRY;
        let Ok(s) = TcpStream::connect_timeout(&self.addr, CONNECT_RETRY) else {
            return false;
        };
        let _ = s.set_nodelay(true);
        events.push(format!("feeder: connected to {}", self.addr));
        self.stream = Some(s);
        true
    }

    pub fn is_connected(&self) -> bool {
        self.stream.is_some()
    }

    /// Writes one waypoint; a failed write drops the connection (it is made again).
    pub fn send(&mut self, bytes: [u8; 8], events: &mut Vec<String>) {
        let Some(s) = self.stream.as_mut() else {
            return;
        };
        if let Err(e) = s.write_all(&bytes) {
            events.push(format!("feeder: write failed ({e}); reconnecting"));
            self.stream = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;
    use std::net::TcpListener;

    #[test]
    fn connects_when_due_and_writes_one_waypoint_a_write() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let mut client = WaypointClient::new(listener.local_addr().unwrap());
        let mut events = Vec::new();
        assert!(client.connect_if_due(Duration::ZERO, &mut events));
        assert!(!client.connect_if_due(Duration::from_secs(1), &mut events));
        assert_eq!(events.len(), 1, "{events:?}");
        let (mut server, _) = listener.accept().unwrap();
        client.send([1, 2, 3, 4, 5, 6, 7, 8], &mut events);
        let mut got = [0u8; 8];
        server.read_exact(&mut got).unwrap();
        assert_eq!(got, [1, 2, 3, 4, 5, 6, 7, 8]);
    }

    #[test]
    fn a_closed_port_is_retried_only_after_the_retry_period() {
        let addr = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap();
        let mut client = WaypointClient::new(addr);
        let mut events = Vec::new();
        assert!(!client.connect_if_due(Duration::ZERO, &mut events));
        assert!(!client.is_connected());
        let listener = TcpListener::bind(addr).unwrap();
        assert!(
            !client.connect_if_due(CONNECT_RETRY / 2, &mut events),
            "not yet due"
        );
        assert!(client.connect_if_due(CONNECT_RETRY, &mut events));
        drop(listener);
    }
}
