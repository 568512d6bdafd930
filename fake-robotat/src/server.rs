//! The real-time tokio adapter: accepts connections and runs one task per client around a
//! [`Session`], writing each reply at its `send_at` (relative to the run's start `Instant`),
//! and the session's greeting (if any) on accept.
//! Between the server and its clients sits a [`ClientLink`](crate::link::ClientLink) ([`serve_over`]): each read is
//! handled when the link says it reaches the server, each reply written when it reaches the
//! client; [`serve`] has none ([`Direct`](crate::link::Direct)).
//!
//! Isolation: the core and pose-source mutexes are held only while a read's bytes are
//! handled, never across an await; each connection buffers at most one read chunk of input
//! plus the parser's cap, and at most [`MAX_PENDING_REPLIES`] delayed replies; a write that
//! does not finish within [`WRITE_TIMEOUT`] (a client that does not read fills the socket
//! buffers), or a queue over that bound, drops the client (counted as `slow_clients`). So slow, silent or abusive clients cannot delay the others.
//!
//! Limits: at most `max_connections` clients at once and `idle_timeout_ms` of silence per
//! client (`RobotatConfig`). A connection over the cap takes the place of the client idle the
//! longest (idle ≥ [`EVICT_AFTER_IDLE`]; counted as `evicted`), or is closed at once when
//! every client is active (`refused`). Running out of file descriptors (EMFILE) is handled the
//! same way: the idlest client makes room, or the waiting connection is accepted on a spare
//! descriptor kept for that and closed (`refused`), so the accept loop never spins or stalls
//! and idle sockets cannot lock good clients out.

use std::collections::{HashMap, VecDeque};
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Notify};
use tokio::task::JoinSet;
use tracing::{debug, info, warn};

use crate::link::{direct, Passage, SharedLink};
use crate::pose::PoseSource;
use crate::robotat::{CloseReason, Outcome, Robotat, Session};

/// Bytes read from a client at a time.
pub const READ_CHUNK: usize = 4096;
/// Replies waiting for their `send_at` (latency faults) on one connection before the client is
/// dropped: a client pipelining faster than the latency lets replies drain.
pub const MAX_PENDING_REPLIES: usize = 1024;
/// Requests of one client answered in a turn before the other clients get theirs: a client
/// that pipelines many requests in one read (or never reads its replies) holds the server no
/// longer than one that asks and waits.
pub const ANSWERS_PER_TURN: usize = 4;
/// Reads on their way across the link on one connection before the client is dropped.
pub const MAX_READS_IN_FLIGHT: usize = 1024;
/// Longest a single reply write may take before the client is dropped.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// How long shutdown waits for connections to finish.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(1);
/// Pause after a failed accept that freed nothing before trying again (shutdown and
/// finished connections are still handled meanwhile).
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);
/// Pause after an idle client was evicted to free a descriptor: time for its task to close it.
const EVICT_PAUSE: Duration = Duration::from_millis(5);
/// A client must have been silent this long to be evicted in favour of a new one: a polling
/// client (the firmware asks every 100 ms, the toolboxes in loops) never is.
pub const EVICT_AFTER_IDLE: Duration = Duration::from_secs(1);

/// One served connection, as the accept loop sees it.
struct Slot {
    /// When the client last sent a byte, in ms since the server started.
    last_active_ms: AtomicU64,
    /// Set once the accept loop has asked the connection to go.
    evicted: AtomicBool,
    evict: Notify,
}

impl Slot {
    fn new(now_ms: u64) -> Slot {
        Slot {
            last_active_ms: AtomicU64::new(now_ms),
            evicted: AtomicBool::new(false),
            evict: Notify::new(),
        }
    }
}

/// The connections being served.
#[derive(Default)]
struct Slots {
    by_task: HashMap<tokio::task::Id, Arc<Slot>>,
}

impl Slots {
    /// Connections not yet asked to go.
    fn live(&self) -> usize {
        self.by_task
            .values()
            .filter(|s| !s.evicted.load(Ordering::Relaxed))
            .count()
    }

    /// Asks the client idle the longest (at least [`EVICT_AFTER_IDLE`]) to go; false when
    /// every client is active.
    fn evict_idlest(&self, now_ms: u64) -> bool {
        let idlest = self
            .by_task
            .values()
            .filter(|s| !s.evicted.load(Ordering::Relaxed))
            .min_by_key(|s| s.last_active_ms.load(Ordering::Relaxed));
        match idlest {
            Some(slot)
                if now_ms.saturating_sub(slot.last_active_ms.load(Ordering::Relaxed))
                    >= EVICT_AFTER_IDLE.as_millis() as u64 =>
            {
                slot.evicted.store(true, Ordering::Relaxed);
                slot.evict.notify_one();
                true
            }
            _ => false,
        }
    }
}

/// Out of file descriptors (per process or system-wide).
fn out_of_descriptors(e: &io::Error) -> bool {
    matches!(e.raw_os_error(), Some(code) if code == EMFILE || code == ENFILE)
}
const EMFILE: i32 = 24;
const ENFILE: i32 = 23;

/// Serves the core on `listener` until `shutdown` completes, then closes every connection;
/// no link between the server and its clients ([`Direct`](crate::link::Direct)).
pub async fn serve(
    listener: TcpListener,
    core: Arc<Mutex<Robotat>>,
    source: Arc<Mutex<dyn PoseSource>>,
    start: Instant,
    shutdown: impl Future<Output = ()>,
) -> io::Result<()> {
    serve_over(listener, core, source, direct(), start, shutdown).await
}

/// Serves the core on `listener`, each client behind `link`, until `shutdown` completes,
/// then closes every connection.
///
/// Lock order: a request locks `core`, then `source`; it releases `source`, takes `link`
/// for its replies' arrivals while `core` is still held (so whoever reads the core's
/// journal finds the link's record of every reply in it), and releases both before any
/// I/O. A read's own arrival locks `link` alone. A caller that holds two of them must take
/// them in the same order; a `source` that locks other state must never be held while that
/// state's owner waits for `core`.
pub async fn serve_over(
    listener: TcpListener,
    core: Arc<Mutex<Robotat>>,
    source: Arc<Mutex<dyn PoseSource>>,
    link: SharedLink,
    start: Instant,
    shutdown: impl Future<Output = ()>,
) -> io::Result<()> {
    serve_tagged(listener, core, source, link, start, 0, shutdown).await
}

/// [`serve_over`] with every session, count and journal entry of this listener under `tag`
/// ([`Robotat::session_tagged`]): several listeners on one core, one camera model.
pub async fn serve_tagged(
    listener: TcpListener,
    core: Arc<Mutex<Robotat>>,
    source: Arc<Mutex<dyn PoseSource>>,
    link: SharedLink,
    start: Instant,
    tag: u32,
    shutdown: impl Future<Output = ()>,
) -> io::Result<()> {
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut connections = JoinSet::new();
    let mut slots = Slots::default();
    let (max_connections, idle_timeout) = lock(&core).connection_limits();
    // A descriptor kept spare: out of descriptors, it is given up to accept the waiting
    // connection and close it, so the backlog does not keep the listener ready for ever.
    let mut spare = std::fs::File::open("/dev/null").ok();
    let mut paused_until: Option<tokio::time::Instant> = None;
    let now_ms = || start.elapsed().as_millis() as u64;
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tokio::time::sleep_until(paused_until.unwrap_or_else(tokio::time::Instant::now)), if paused_until.is_some() => {
                paused_until = None;
            }
            accepted = listener.accept(), if paused_until.is_none() => match accepted {
                Ok((stream, peer)) => {
                    if slots.live() >= max_connections && !slots.evict_idlest(now_ms()) {
                        warn!(%peer, max_connections, "connection cap reached, every client active; refusing");
                        lock(&core).record_refused(tag);
                        drop(stream);
                        continue;
                    }
                    let session = lock(&core).session_tagged(tag);
                    info!(%peer, "client connected");
                    let slot = Arc::new(Slot::new(now_ms()));
                    let client = Client { stream, peer, session, core: core.clone(), source: source.clone(), link: link.clone(), start, slot: slot.clone(), idle_timeout, outcomes: Vec::new() };
                    let task = connections.spawn(client.run(stop_rx.clone()));
                    slots.by_task.insert(task.id(), slot);
                }
                Err(e) if out_of_descriptors(&e) => {
                    if slots.evict_idlest(now_ms()) {
                        warn!(error = %e, "out of file descriptors; evicted the idlest client");
                        paused_until = Some(tokio::time::Instant::now() + EVICT_PAUSE);
                    } else if let Some(file) = spare.take() {
                        drop(file);
                        if let Ok(Ok((stream, peer))) = tokio::time::timeout(EVICT_PAUSE, listener.accept()).await {
                            warn!(%peer, "out of file descriptors, every client active; refusing");
                            lock(&core).record_refused(tag);
                            drop(stream);
                        }
                        spare = std::fs::File::open("/dev/null").ok();
                    } else {
                        warn!(error = %e, "out of file descriptors");
                        paused_until = Some(tokio::time::Instant::now() + ACCEPT_BACKOFF);
                    }
                }
                Err(e) => {
                    warn!(error = %e, "accept failed");
                    paused_until = Some(tokio::time::Instant::now() + ACCEPT_BACKOFF);
                }
            },
            Some(done) = connections.join_next_with_id(), if !connections.is_empty() => {
                let id = match done {
                    Ok((id, ())) => id,
                    Err(e) => e.id(),
                };
                slots.by_task.remove(&id);
            }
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

/// Why a connection was ended from outside.
enum Ended {
    Shutdown,
    Evicted,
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
    link: SharedLink,
    start: Instant,
    slot: Arc<Slot>,
    idle_timeout: Duration,
    /// The outcomes of one turn's requests (kept: no allocation per request).
    outcomes: Vec<Outcome>,
}

impl Client {
    async fn run(mut self, mut stop: watch::Receiver<bool>) {
        let peer = self.peer;
        if let Err(e) = self.stream.set_nodelay(true) {
            debug!(%peer, error = %e, "set_nodelay failed");
        }
        let mut buf = vec![0u8; READ_CHUNK];
        let mut pending: VecDeque<Action> = VecDeque::new();
        if let Some(greeting) = self.session.greeting() {
            // Sent on accept, across the link as a reply would be.
            let now = self.start.elapsed();
            let passage = Passage {
                read_at: now,
                arrival: now,
            };
            let at = lock(&self.link).reply_arrival(passage, now).max(now);
            pending.push_back(Action::Write {
                at,
                bytes: greeting.to_vec(),
            });
        }
        // Reads on their way across the link, each with its passage.
        let mut incoming: VecDeque<(Passage, Vec<u8>)> = VecDeque::new();
        let mut reading = true;
        // The passage of the bytes fed to the session whose requests are not all answered.
        let mut backlog: Option<Passage> = None;
        let mut idle_since = Instant::now();
        // Futures kept across turns of the loop, so a request costs no new waiter and no new
        // timer: the end of the connection by shutdown or eviction, and the idle deadline,
        // re-armed only when it passes while the client was active since.
        let slot = self.slot.clone();
        let ended = async {
            tokio::select! {
                _ = stop.changed() => Ended::Shutdown,
                _ = slot.evict.notified() => Ended::Evicted,
            }
        };
        tokio::pin!(ended);
        let idle = tokio::time::sleep_until((idle_since + self.idle_timeout).into());
        tokio::pin!(idle);
        // The wake-up for the next due reply or read, armed only while one is waiting.
        let due = tokio::time::sleep_until(self.start.into());
        tokio::pin!(due);
        'connection: loop {
            // Requests read and not yet answered come first, a few a turn; then the reads that
            // reached the server by now, in order.
            loop {
                if let Some(passage) = backlog {
                    if self.answer(passage, &mut pending) {
                        break;
                    }
                    backlog = None;
                    if self.session.is_closed() {
                        reading = false;
                        incoming.clear();
                    }
                }
                match incoming.front() {
                    Some((passage, _)) if self.start + passage.arrival <= Instant::now() => {
                        let (passage, bytes) = incoming.pop_front().expect("front exists");
                        self.session.feed(&bytes);
                        backlog = Some(passage);
                    }
                    _ => break,
                }
            }
            if pending.len() > MAX_PENDING_REPLIES {
                warn!(%peer, queued = pending.len(), "too many replies waiting for this client; dropping it");
                lock(&self.core).record_slow_client(self.session.tag());
                break;
            }
            // Everything already due goes out now, in order, one write per reply.
            let mut now = None;
            while let Some(due) = pending.front().map(|action| self.due(action)) {
                if due > *now.get_or_insert_with(Instant::now) {
                    break;
                }
                let action = pending.pop_front().expect("front exists");
                if !self.perform(action).await {
                    break 'connection;
                }
            }
            if !reading && pending.is_empty() && incoming.is_empty() && backlog.is_none() {
                break;
            }
            if backlog.is_some() {
                // More requests of this client wait: the other clients' turn first.
                tokio::select! {
                    biased;
                    ended = &mut ended => {
                        self.ended(ended);
                        break;
                    }
                    _ = tokio::task::yield_now() => continue,
                }
            }
            let next_due = [
                pending.front().map(|action| self.due(action)),
                incoming.front().map(|(p, _)| self.start + p.arrival),
            ]
            .into_iter()
            .flatten()
            .min();
            if let Some(at) = next_due {
                due.as_mut().reset(at.into());
            }
            let quiet = reading && pending.is_empty() && incoming.is_empty();
            tokio::select! {
                ended = &mut ended => {
                    self.ended(ended);
                    break;
                }
                _ = &mut idle, if quiet => {
                    let deadline = idle_since + self.idle_timeout;
                    if deadline > Instant::now() {
                        // active since the timer was armed: wait for the rest
                        idle.as_mut().reset(deadline.into());
                        continue;
                    }
                    info!(%peer, timeout_ms = self.idle_timeout.as_millis() as u64, "idle too long; closing");
                    lock(&self.core).record_timed_out(self.session.tag());
                    break;
                }
                _ = &mut due, if next_due.is_some() => {}
                read = self.stream.read(&mut buf), if reading => match read {
                    Ok(0) => {
                        debug!(%peer, "client closed its side");
                        reading = false;
                    }
                    Ok(n) => {
                        let read_at = self.start.elapsed();
                        idle_since = Instant::now();
                        self.slot.last_active_ms.store(read_at.as_millis() as u64, Ordering::Relaxed);
                        let arrival = lock(&self.link).request_arrival(read_at).max(read_at);
                        let passage = Passage { read_at, arrival };
                        if arrival == read_at && incoming.is_empty() {
                            // nothing on the way: handled at once, without a copy
                            self.session.feed(&buf[..n]);
                            backlog = Some(passage);
                        } else if incoming.len() < MAX_READS_IN_FLIGHT {
                            incoming.push_back((passage, buf[..n].to_vec()));
                        } else {
                            warn!(%peer, queued = incoming.len(), "too many reads on their way from this client; dropping it");
                            lock(&self.core).record_slow_client(self.session.tag());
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

    /// Answers up to [`ANSWERS_PER_TURN`] of the requests fed, arrived as `passage` says, and
    /// queues what the session answers: each reply to be written when the link says it
    /// reaches the client. True when the turn's share ran out (requests may be left).
    fn answer(&mut self, passage: Passage, pending: &mut VecDeque<Action>) -> bool {
        let peer = self.peer;
        let mut core = lock(&self.core);
        let mut spent = true;
        {
            let mut source = lock(&self.source);
            for _ in 0..ANSWERS_PER_TURN {
                match self
                    .session
                    .next_outcome(&mut core, &mut *source, passage.arrival)
                {
                    Some(outcome) => self.outcomes.push(outcome),
                    None => {
                        spent = false;
                        break;
                    }
                }
            }
        }
        let mut link = lock(&self.link);
        for outcome in self.outcomes.drain(..) {
            match outcome {
                Outcome::Reply { send_at, bytes, .. } => {
                    let send_at = send_at.max(passage.arrival);
                    let at = link.reply_arrival(passage, send_at).max(send_at);
                    pending.push_back(Action::Write { at, bytes })
                }
                Outcome::Reset => pending.push_back(Action::Reset),
                Outcome::Close { reason } => pending.push_back(Action::Close(reason)),
                other => debug!(%peer, outcome = ?other, "no reply"),
            }
        }
        spent && !self.session.is_closed()
    }

    /// Logs and counts a connection ended from outside.
    fn ended(&self, ended: Ended) {
        let peer = self.peer;
        match ended {
            Ended::Shutdown => debug!(%peer, "closed by shutdown"),
            Ended::Evicted => {
                info!(%peer, "idle; closed to make room for a new client");
                lock(&self.core).record_evicted(self.session.tag());
            }
        }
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
                // Most replies fit the socket at once: written without a timer. What does not
                // (the socket full, or an error, which the write below meets again) waits for it.
                let written = self.stream.try_write(&bytes).unwrap_or(0);
                let rest = &bytes[written..];
                if rest.is_empty() {
                    return true;
                }
                match tokio::time::timeout(WRITE_TIMEOUT, self.stream.write_all(rest)).await {
                    Ok(Ok(())) => true,
                    Ok(Err(e)) => {
                        debug!(%peer, error = %e, "write failed");
                        false
                    }
                    Err(_) => {
                        warn!(%peer, "reply write timed out; dropping the client");
                        lock(&self.core).record_slow_client(self.session.tag());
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
