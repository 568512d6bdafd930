//! The Robotat 3pi agent port: the same CBOR wheel commands over TCP (default port 9090), as
//! the MATLAB/Python toolboxes send them. One client at a time: a new connection replaces the
//! current one. Reports (if the report mode is not `off`) go to the connected client; with no
//! client they are lost (counted in [`Running::lost_output_bytes`]).

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::poll::{poll, PollFd, PollFlags};

use super::{poll_ms, spawn, Input, Link, Running, SharedFake3pi};

/// A bound agent port, not yet running.
#[derive(Debug)]
pub struct AgentPort {
    listener: TcpListener,
    client: Option<(TcpStream, SocketAddr)>,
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
        })
    }

    /// The address actually bound.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Runs the adapter on its own thread.
    pub fn spawn(self, core: SharedFake3pi, start: Instant) -> io::Result<Running> {
        let location = self.local_addr()?.to_string();
        spawn("agent", location, self, core, start)
    }

    fn accept_new(&mut self) -> io::Result<()> {
        match self.listener.accept() {
            Ok((stream, peer)) => {
                stream.set_nonblocking(false)?;
                stream.set_nodelay(true)?;
                if let Some((_, old)) = &self.client {
                    tracing::info!("agent port: {peer} replaces {old}");
                }
                tracing::info!("agent port: client {peer} connected");
                self.client = Some((stream, peer));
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
        self.accept_new()?;
        let Some((stream, _)) = &mut self.client else {
            let mut fds = [PollFd::new(self.listener.as_fd(), PollFlags::POLLIN)];
            // Woken by a connection or the timeout; either way the next round accepts.
            let _ = poll(&mut fds, poll_ms(wait));
            return Ok(Input::Nothing);
        };
        stream.set_read_timeout(Some(wait.max(Duration::from_millis(1))))?;
        match stream.read(buf) {
            Ok(0) => {
                self.drop_client("disconnected");
                Ok(Input::Nothing)
            }
            Ok(n) => Ok(Input::Bytes(n)),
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
