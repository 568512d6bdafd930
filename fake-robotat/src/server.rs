//! The real-time tokio adapter: accepts connections and runs one task per client around a
//! [`Session`], writing each reply at its `send_at` (relative to the run's start `Instant`).
//!
//! Isolation: the core and pose-source mutexes are held only while a read's bytes are
//! handled, never across an await; each connection buffers at most one read chunk of input
//! plus the parser's cap, and at most [`MAX_PENDING_REPLIES`] delayed replies; a write that
//! does not finish within [`WRITE_TIMEOUT`] (a client that does not read fills the socket
//! buffers), or a queue over that bound, drops the client (counted as `slow_clients`). So slow, silent or abusive clients cannot delay the others.

use std::collections::VecDeque;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio::task::JoinSet;
use tracing::{debug, info, warn};

use crate::pose::PoseSource;
use crate::robotat::{CloseReason, Outcome, Robotat, Session};

/// Bytes read from a client at a time.
pub const READ_CHUNK: usize = 4096;
/// Replies waiting for their `send_at` (latency faults) on one connection before the client is
/// dropped: a client pipelining faster than the latency lets replies drain.
pub const MAX_PENDING_REPLIES: usize = 1024;
/// Longest a single reply write may take before the client is dropped.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// How long shutdown waits for connections to finish.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(1);
/// Pause after a failed accept (e.g. out of file descriptors) before trying again.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);

/// Serves the core on `listener` until `shutdown` completes, then closes every connection.
///
/// Lock order: a request locks `core`, then `source`, and releases both before any I/O.
/// A caller that holds both (for example a runner reading counters while its world moves)
/// must take them in the same order; a `source` that locks other state must never be
/// held while that state's owner waits for `core`.
pub async fn serve(
    listener: TcpListener,
    core: Arc<Mutex<Robotat>>,
    source: Arc<Mutex<dyn PoseSource>>,
    start: Instant,
    shutdown: impl Future<Output = ()>,
) -> io::Result<()> {
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut connections = JoinSet::new();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => {
                    let session = lock(&core).session();
                    info!(%peer, "client connected");
                    let client = Client { stream, peer, session, core: core.clone(), source: source.clone(), start };
                    connections.spawn(client.run(stop_rx.clone()));
                }
                Err(e) => {
                    warn!(error = %e, "accept failed");
                    tokio::time::sleep(ACCEPT_BACKOFF).await;
                }
            },
            Some(_) = connections.join_next(), if !connections.is_empty() => {}
        }
    }
    info!(clients = connections.len(), "shutting down");
    let _ = stop_tx.send(true);
    let drained = tokio::time::timeout(SHUTDOWN_GRACE, async {
        while connections.join_next().await.is_some() {}
    });
    if drained.await.is_err() {
        connections.abort_all();
    }
    Ok(())
}

/// Locks a mutex, carrying on if another task panicked while holding it.
fn lock<T: ?Sized>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// What the connection does next, in order.
enum Action {
    Write { at: Duration, bytes: Vec<u8> },
    Reset,
    Close(CloseReason),
}

struct Client {
    stream: TcpStream,
    peer: SocketAddr,
    session: Session,
    core: Arc<Mutex<Robotat>>,
    source: Arc<Mutex<dyn PoseSource>>,
    start: Instant,
}

impl Client {
    async fn run(mut self, mut stop: watch::Receiver<bool>) {
        let peer = self.peer;
        if let Err(e) = self.stream.set_nodelay(true) {
            debug!(%peer, error = %e, "set_nodelay failed");
        }
        let mut buf = vec![0u8; READ_CHUNK];
        let mut pending: VecDeque<Action> = VecDeque::new();
        let mut reading = true;
        'connection: loop {
            // Everything already due goes out now, in order, one write per reply.
            while let Some(due) = pending.front().map(|action| self.due(action)) {
                if due > Instant::now() {
                    break;
                }
                let action = pending.pop_front().expect("front exists");
                if !self.perform(action).await {
                    break 'connection;
                }
            }
            if !reading && pending.is_empty() {
                break;
            }
            let next_due = pending.front().map(|action| self.due(action));
            tokio::select! {
                _ = stop.changed() => {
                    debug!(%peer, "closed by shutdown");
                    break;
                }
                _ = tokio::time::sleep_until(next_due.unwrap_or(self.start).into()), if next_due.is_some() => {}
                read = self.stream.read(&mut buf), if reading => match read {
                    Ok(0) => {
                        debug!(%peer, "client closed its side");
                        reading = false;
                    }
                    Ok(n) => {
                        let now = self.start.elapsed();
                        let outcomes = {
                            let mut core = lock(&self.core);
                            let mut source = lock(&self.source);
                            self.session.receive(&mut core, &mut *source, now, &buf[..n])
                        };
                        for outcome in outcomes {
                            match outcome {
                                Outcome::Reply { send_at, bytes, .. } => pending.push_back(Action::Write { at: send_at, bytes }),
                                Outcome::Reset => pending.push_back(Action::Reset),
                                Outcome::Close { reason } => pending.push_back(Action::Close(reason)),
                                other => debug!(%peer, outcome = ?other, "no reply"),
                            }
                        }
                        if self.session.is_closed() {
                            reading = false;
                        }
                        if pending.len() > MAX_PENDING_REPLIES {
                            warn!(%peer, queued = pending.len(), "too many replies waiting for this client; dropping it");
                            lock(&self.core).record_slow_client();
                            break;
                        }
                    }
                    Err(e) => {
                        debug!(%peer, error = %e, "read failed");
                        break;
                    }
                },
            }
        }
        info!(%peer, "client disconnected");
    }

    /// When an action is due: replies at their `send_at`, resets and closes after them.
    fn due(&self, action: &Action) -> Instant {
        match action {
            Action::Write { at, .. } => self.start + *at,
            Action::Reset | Action::Close(_) => self.start,
        }
    }

    /// Carries out one action; false when the connection is over.
    async fn perform(&mut self, action: Action) -> bool {
        let peer = self.peer;
        match action {
            Action::Write { bytes, .. } => {
                match tokio::time::timeout(WRITE_TIMEOUT, self.stream.write_all(&bytes)).await {
                    Ok(Ok(())) => true,
                    Ok(Err(e)) => {
                        debug!(%peer, error = %e, "write failed");
                        false
                    }
                    Err(_) => {
                        warn!(%peer, "reply write timed out; dropping the client");
                        lock(&self.core).record_slow_client();
                        false
                    }
                }
            }
            Action::Reset => {
                info!(%peer, "fault: resetting the connection");
                // SO_LINGER 0: closing sends RST instead of FIN.
                if let Err(e) = socket_linger_zero(&self.stream) {
                    debug!(%peer, error = %e, "could not set SO_LINGER");
                }
                false
            }
            Action::Close(reason) => {
                match &reason {
                    CloseReason::Exit => info!(%peer, "client sent EXIT"),
                    CloseReason::Malformed(why) => warn!(%peer, %why, "malformed request; closing"),
                    CloseReason::Oversized { bytes } => {
                        warn!(%peer, bytes, "request too large; closing")
                    }
                }
                let _ = self.stream.shutdown().await;
                false
            }
        }
    }
}

#[allow(deprecated)]
fn socket_linger_zero(stream: &TcpStream) -> io::Result<()> {
    stream.set_linger(Some(Duration::ZERO))
}
