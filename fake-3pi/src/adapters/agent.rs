//! The Robotat 3pi agent port: the same CBOR wheel commands over TCP (default port 9090), as
//! the MATLAB/Python toolboxes send them. One client at a time: a new connection replaces the
//! current one. Reports (if the report mode is not `off`) go to the connected client; with no
//! client they are lost (counted in [`Running::lost_output_bytes`]).
//!
//! Link faults ([`AgentLinkFaults`], SPEC §3a: links drop, idle links reset, reconnects took
//! 0.1 s to minutes): the port resets the client's connection at the scheduled drops and after
//! a stated silence, and refuses new connections (accepts and resets them at once) for the
//! reconnect delay after either. The core is told nothing: the robot keeps executing its last
//! wheel command, as the lab's robots drove on 0.3–0.6 m when their link dropped.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::sys::socket::{setsockopt, sockopt};

use super::{spawn, wait_readable, Input, Link, Running, SharedFake3pi};

/// Faults of the agent port's link; the default has none.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentLinkFaults {
    /// Run times (since the adapter's start) at which the link drops: the connected client's
    /// connection is reset (RST).
    pub link_drops: Vec<Duration>,
    /// A client that sends nothing for this long has its connection reset; `None`: never.
    pub idle_reset: Option<Duration>,
    /// After a drop or an idle reset, new connections are reset as soon as they are accepted
    /// for this long.
    pub reconnect_delay: Duration,
}

/// A bound agent port, not yet running.
#[derive(Debug)]
pub struct AgentPort {
    listener: TcpListener,
    client: Option<(TcpStream, SocketAddr)>,
    faults: AgentLinkFaults,
    start: Instant,
    /// Drops of `faults.link_drops` already made.
    drops_made: usize,
    /// When the client last sent a byte (or connected).
    last_input: Instant,
    /// Connections are refused until then.
    refuse_until: Option<Instant>,
}

impl AgentPort {
    /// Binds `addr` (e.g. `127.0.0.1:9090`; port 0 picks a free one).
    pub fn bind(addr: SocketAddr) -> io::Result<AgentPort> {
        let listener = TcpListener::bind(addr)
            .map_err(|e| io::Error::new(e.kind(), format!("agent port {addr}: {e}")))?;
        listener.set_nonblocking(true)?;
        Ok(AgentPort {
            listener,
            client: None,
            faults: AgentLinkFaults::default(),
            start: Instant::now(),
            drops_made: 0,
            last_input: Instant::now(),
            refuse_until: None,
        })
    }

    /// The port with these link faults.
    pub fn with_faults(self, faults: AgentLinkFaults) -> AgentPort {
        AgentPort { faults, ..self }
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Runs the adapter on its own thread; `start` is the run's start (the drops' clock).
    pub fn spawn(self, core: SharedFake3pi, start: Instant) -> io::Result<Running> {
        let location = self.local_addr()?.to_string();
        spawn("agent", location, AgentPort { start, ..self }, core, start)
    }

    /// Makes the scheduled drops and the idle reset that are due.
    fn apply_faults(&mut self) {
        let now = Instant::now();
        let drop_due = self
            .faults
            .link_drops
            .get(self.drops_made)
            .is_some_and(|&at| now >= self.start + at);
        if drop_due {
            self.drops_made += 1;
            self.reset_client("link drop (fault)", now);
        }
        let idle = self
            .faults
            .idle_reset
            .is_some_and(|idle| self.client.is_some() && now >= self.last_input + idle);
        if idle {
            self.reset_client("idle reset (fault)", now);
        }
    }

    /// Resets the client's connection (if any) and refuses connections for the reconnect delay.
    fn reset_client(&mut self, why: &str, now: Instant) {
        if let Some((stream, peer)) = self.client.take() {
            tracing::info!("agent port: client {peer}: {why}");
            reset(stream);
        }
        self.refuse_until = Some(now + self.faults.reconnect_delay);
    }

    fn accept_new(&mut self) -> io::Result<()> {
        match self.listener.accept() {
            Ok((stream, peer)) if self.refuse_until.is_some_and(|t| Instant::now() < t) => {
                tracing::info!("agent port: {peer} refused (reconnect delay)");
                reset(stream);
                Ok(())
            }
            Ok((stream, peer)) => {
                stream.set_nonblocking(false)?;
                stream.set_nodelay(true)?;
                if let Some((_, old)) = &self.client {
                    tracing::info!("agent port: {peer} replaces {old}");
                }
                tracing::info!("agent port: client {peer} connected");
                self.client = Some((stream, peer));
                self.last_input = Instant::now();
                Ok(())
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(()),
            Err(e) => {
                tracing::warn!("agent port: accept failed: {e}");
                Ok(())
            }
        }
    }

    fn drop_client(&mut self, why: &str) {
        if let Some((_, peer)) = self.client.take() {
            tracing::info!("agent port: client {peer} {why}");
        }
    }
}

impl Link for AgentPort {
    fn read_wait(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<Input> {
        self.apply_faults();
        self.accept_new()?;
        let Some((stream, _)) = &mut self.client else {
            // Woken by a connection or the timeout; either way the next round accepts.
            let _ = wait_readable(self.listener.as_fd(), wait);
            return Ok(Input::Nothing);
        };
        stream.set_read_timeout(Some(wait.max(Duration::from_millis(1))))?;
        match stream.read(buf) {
            Ok(0) => {
                self.drop_client("disconnected");
                Ok(Input::Nothing)
            }
            Ok(n) => {
                self.last_input = Instant::now();
                Ok(Input::Bytes(n))
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(Input::Nothing)
            }
            Err(e) => {
                self.drop_client(&format!("dropped: {e}"));
                Ok(Input::Nothing)
            }
        }
    }

    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        let Some((stream, _)) = &mut self.client else {
            return Ok(bytes.len());
        };
        match stream.write_all(bytes) {
            Ok(()) => Ok(0),
            Err(e) => {
                self.drop_client(&format!("dropped on write: {e}"));
                Ok(bytes.len())
            }
        }
    }
}

/// Closes `stream` with a TCP RST (SO_LINGER 0), as a dropped link looks to the client.
fn reset(stream: TcpStream) {
    let linger = nix::libc::linger {
        l_onoff: 1,
        l_linger: 0,
    };
    if let Err(e) = setsockopt(&stream, sockopt::Linger, &linger) {
        tracing::debug!("agent port: SO_LINGER: {e}");
    }
}
