//! The remote PC's wires on the real clock: pose requests to the fake Robotat over TCP,
//! its replies read as they come (non-blocking), CBOR wheel commands to fake-3pi's agent
//! port over TCP. A connection the Robotat ends is opened again at the next request.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use crate::error::RunError;
use crate::model::link::InFlight;
use crate::model::remote::{Connection, PcWires};

/// How long the first connects may take.
const CONNECT: Duration = Duration::from_secs(2);
/// How long a reconnect to the Robotat may hold the run loop.
const RECONNECT: Duration = Duration::from_millis(50);
/// Reads of the Robotat socket in one poll, at most.
const MAX_READS: usize = 64;

/// The PC's two TCP connections.
pub struct TcpWires {
    robotat_addr: SocketAddr,
    robotat: Option<TcpStream>,
    agent: TcpStream,
}

impl TcpWires {
    /// Connects to the Robotat at `robotat` and to the agent port at `agent`.
    pub fn connect(robotat: SocketAddr, agent: SocketAddr) -> Result<TcpWires, RunError> {
        let robotat_stream = open(robotat, CONNECT)
            .map_err(|e| RunError::Setup(format!("PC to the Robotat at {robotat}: {e}")))?;
        let agent_stream = TcpStream::connect_timeout(&agent, CONNECT)
            .and_then(|s| s.set_nodelay(true).map(|()| s))
            .map_err(|e| RunError::Setup(format!("PC to the agent port at {agent}: {e}")))?;
        Ok(TcpWires {
            robotat_addr: robotat,
            robotat: Some(robotat_stream),
            agent: agent_stream,
        })
    }
}

/// A non-blocking TCP_NODELAY connection to the Robotat.
fn open(addr: SocketAddr, timeout: Duration) -> std::io::Result<TcpStream> {
    let s = TcpStream::connect_timeout(&addr, timeout)?;
    s.set_nodelay(true)?;
    s.set_nonblocking(true)?;
    Ok(s)
}

impl PcWires for TcpWires {
    fn ask(
        &mut self,
        _now: Duration,
        request: &[u8],
        _replies: &mut InFlight<Vec<u8>>,
        events: &mut Vec<String>,
    ) -> Connection {
        if self.robotat.is_none() {
            match open(self.robotat_addr, RECONNECT) {
                Ok(s) => self.robotat = Some(s),
                Err(e) => {
                    events.push(format!(
                        "remote: PC to the Robotat at {}: {e}",
                        self.robotat_addr
                    ));
                    return Connection::Open;
                }
            }
        }
        let Some(s) = self.robotat.as_mut() else {
            return Connection::Open;
        };
        match s.write_all(request) {
            Ok(()) => Connection::Open,
            Err(e) => {
                events.push(format!("remote: Robotat write failed: {e}"));
                self.robotat = None;
                Connection::Lost
            }
        }
    }

    fn receive(
        &mut self,
        now: Duration,
        replies: &mut InFlight<Vec<u8>>,
        events: &mut Vec<String>,
    ) -> Connection {
        let Some(s) = self.robotat.as_mut() else {
            return Connection::Open;
        };
        let mut buf = [0u8; 1024];
        for _ in 0..MAX_READS {
            match s.read(&mut buf) {
                Ok(0) => {
                    events.push("remote: the Robotat closed the connection".into());
                    self.robotat = None;
                    return Connection::Lost;
                }
                Ok(n) => replies.send(now, buf[..n].to_vec()),
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    events.push(format!("remote: Robotat read failed: {e}"));
                    self.robotat = None;
                    return Connection::Lost;
                }
            }
        }
        Connection::Open
    }

    fn command(&mut self, _now: Duration, command: &[u8], events: &mut Vec<String>) {
        if let Err(e) = self.agent.write_all(command) {
            events.push(format!("remote: agent port write failed: {e}"));
        }
    }
}
