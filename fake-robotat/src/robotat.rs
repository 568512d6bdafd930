//! The server core (sans-IO): sessions turn received bytes into outcomes — replies with the
//! time they are due, dropped or silent replies, resets and closes — applying the mocap
//! model and the scenario's faults, and counting everything.
//!
//! Policy for input that is not a pose request (each counted):
//! - `EXIT`: close after the replies already due (`Close { Exit }`).
//! - malformed input (not JSON, not an object, missing or non-integer `dst`/`cmd`, bad
//!   `pld`, more than 256 ids): close after the replies to earlier requests, reading nothing
//!   more (`Close { Malformed }`) — a stream of undelimited objects cannot be resynchronised.
//! - more than `max_request_bytes` buffered without a complete request: `Close { Oversized }`.
//! - a well-formed request with another `dst`/`cmd`: no reply, the connection goes on
//!   (`Ignored`).
//! - ids the scenario does not define: the never-tracked row (`mocap.never_tracked`: seven
//!   zeros, or the lab's identity row) in their place, so the reply keeps the n × 7 shape
//!   clients reshape it to.
//!
//! A session opens with the lab server's greeting when `greeting` is on
//! ([`Session::greeting`]: the adapter sends it on accept).

use std::collections::BTreeMap;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, Framing, NeverTracked, RobotatConfig, RobotatFaults, GREETING};
use crate::mocap::{mix, Mocap, Observation};
use crate::pose::{tilted, PlanarPose, PoseSource};
use crate::protocol::{encode_reply, Request, RequestError, RequestParser};
use crate::visibility::Occlusion;

/// One body in a reply.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BodySample {
    pub id: u32,
    pub tracked: bool,
    /// x y z qw qx qy qz as sent.
    pub pose: [f64; 7],
}

/// What the adapter must do after some bytes arrived.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Write `bytes` in one write at `send_at` (never earlier than a previous reply's).
    Reply {
        send_at: Duration,
        bytes: Vec<u8>,
        samples: Vec<BodySample>,
    },
    /// Fault: the reply to this request is dropped.
    Dropped { ids: Vec<u32> },
    /// Fault: the request arrived inside a stall window; no reply.
    Stalled { ids: Vec<u32> },
    /// Some requested body is untracked in `silent` mode: no reply.
    Silent { ids: Vec<u32> },
    /// A well-formed request for another `dst`/`cmd`: no reply, the session goes on.
    Ignored { dst: i64, cmd: i64 },
    /// Fault: reset the connection (TCP RST) now.
    Reset,
    /// Close the connection after the replies already due.
    Close { reason: CloseReason },
}

/// Why a session ends.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CloseReason {
    /// The client sent `EXIT`.
    Exit,
    /// Input that is not a request (the text says what).
    Malformed(String),
    /// More than `max_request_bytes` without a complete request.
    Oversized { bytes: usize },
}

/// Everything the server counted since it started.
#[derive(Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    pub sessions: u64,
    /// Pose requests parsed.
    pub requests: u64,
    /// Replies handed to the adapter.
    pub replies: u64,
    /// Replies dropped by the drop fault.
    pub dropped: u64,
    /// Requests unanswered because of a stall window.
    pub stalled: u64,
    /// Connections reset by the reset fault.
    pub resets: u64,
    /// Requests unanswered because a body was untracked in `silent` mode.
    pub silent: u64,
    /// Untracked bodies in replies (or silenced).
    pub untracked: u64,
    /// Requested ids the scenario does not define.
    pub undefined_ids: u64,
    /// Requests for another `dst`/`cmd`.
    pub unknown_commands: u64,
    /// Sessions closed for malformed input.
    pub malformed: u64,
    /// Sessions closed for oversized input.
    pub oversized: u64,
    /// Sessions ended by `EXIT`.
    pub exits: u64,
    /// Clients the adapter dropped because they did not read their replies.
    pub slow_clients: u64,
    /// Connections closed at once: the connection cap was reached with every client active,
    /// or the server was out of file descriptors.
    pub refused: u64,
    /// Clients disconnected after `idle_timeout_ms` without a byte.
    pub timed_out: u64,
    /// Idle clients disconnected to make room for a new one (cap reached or out of
    /// file descriptors).
    pub evicted: u64,
    /// Bodies in replies that carried another body's pose (identity swap fault).
    #[serde(default)]
    pub swaps: u64,
    /// Rows of frozen garbage answered while the motion-capture software was down.
    #[serde(default)]
    pub garbage: u64,
    /// Rows of tracked bodies drawn tilted by the tilt fault (a reply then dropped counts too).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tilted: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// Every field in order, as `#[derive(Debug)]` would print them, except that `swaps` is left
/// out while it is 0, and so are `garbage` and `tilted`: transcripts recorded before these faults stay as
/// they were.
impl std::fmt::Debug for Counters {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("Counters");
        s.field("sessions", &self.sessions)
            .field("requests", &self.requests)
            .field("replies", &self.replies)
            .field("dropped", &self.dropped)
            .field("stalled", &self.stalled)
            .field("resets", &self.resets)
            .field("silent", &self.silent)
            .field("untracked", &self.untracked)
            .field("undefined_ids", &self.undefined_ids)
            .field("unknown_commands", &self.unknown_commands)
            .field("malformed", &self.malformed)
            .field("oversized", &self.oversized)
            .field("exits", &self.exits)
            .field("slow_clients", &self.slow_clients)
            .field("refused", &self.refused)
            .field("timed_out", &self.timed_out)
            .field("evicted", &self.evicted);
        if self.swaps != 0 {
            s.field("swaps", &self.swaps);
        }
        if self.garbage != 0 {
            s.field("garbage", &self.garbage);
        }
        if self.tilted != 0 {
            s.field("tilted", &self.tilted);
        }
        s.finish()
    }
}

impl Counters {
    /// Input that was not a valid pose request.
    pub fn bad_input(&self) -> u64 {
        self.unknown_commands + self.malformed + self.oversized
    }
}

/// The server core: mocap model, faults, counters. Shared by all sessions.
#[derive(Debug)]
pub struct Robotat {
    framing: Framing,
    max_request_bytes: usize,
    max_connections: usize,
    idle_timeout: Duration,
    greeting: bool,
    never_tracked: NeverTracked,
    faults: RobotatFaults,
    mocap: Mocap,
    fault_rng: ChaCha8Rng,
    /// The tilt fault's draws, a stream of their own: drawn only while the fault is on, so
    /// every other fault's draws are the same with it on or off.
    tilt_rng: ChaCha8Rng,
    counters: Counters,
    /// The counters of each tag's sessions ([`Robotat::session_tagged`]), beside the totals.
    by_tag: BTreeMap<u32, Counters>,
    /// Every session's outcomes with their tag and arrival time, when kept
    /// ([`Robotat::keep_journal`]).
    journal: Option<Vec<(u32, Duration, Outcome)>>,
}

/// Outcomes the journal holds at most before it drops the oldest (nobody is reading it).
const JOURNAL_MAX: usize = 10_000;

/// The tilt fault's stream, split from the server's seed (1: the mocap, 2: the other faults).
const TILT_STREAM: u64 = 3;

impl Robotat {
    pub fn new(config: RobotatConfig, seed: u64) -> Result<Robotat, ConfigError> {
        config.validate()?;
        Ok(Robotat {
            framing: config.framing,
            max_request_bytes: config.max_request_bytes,
            max_connections: config.max_connections,
            idle_timeout: Duration::from_millis(config.idle_timeout_ms),
            greeting: config.greeting,
            never_tracked: config.mocap.never_tracked,
            mocap: Mocap::new(&config.mocap, mix(seed, 1)).with_faults(&config.faults),
            fault_rng: ChaCha8Rng::seed_from_u64(mix(seed, 2)),
            tilt_rng: ChaCha8Rng::seed_from_u64(mix(seed, TILT_STREAM)),
            faults: config.faults,
            counters: Counters::default(),
            by_tag: BTreeMap::new(),
            journal: None,
        })
    }

    /// A new connection's protocol state (tag 0).
    pub fn session(&mut self) -> Session {
        self.session_tagged(0)
    }

    /// A new connection's protocol state, its counts and journal entries under `tag`: how
    /// one server core tells apart the clients of several listeners (the runner's robots,
    /// each on a port of its own, all seen by one camera model).
    pub fn session_tagged(&mut self, tag: u32) -> Session {
        self.count(tag, |c| &mut c.sessions);
        Session {
            parser: RequestParser::new(self.max_request_bytes),
            last_send_at: Duration::ZERO,
            closed: false,
            greeting: self.greeting,
            tag,
        }
    }

    /// Every session's counts.
    pub fn counters(&self) -> Counters {
        self.counters.clone()
    }

    /// The counts of the sessions tagged `tag` (zero if it has none).
    pub fn counters_of(&self, tag: u32) -> Counters {
        self.by_tag.get(&tag).cloned().unwrap_or_default()
    }

    /// `pose` as the tilt fault leaves it: with probability `tilt_probability`, tilted by
    /// `tilt_deg` about a horizontal axis of uniform direction (counted); else as it was.
    fn maybe_tilted(&mut self, tag: u32, pose: [f64; 7]) -> [f64; 7] {
        if self.faults.tilt_probability == 0.0 {
            return pose;
        }
        let hit = self.tilt_rng.random::<f64>() < self.faults.tilt_probability;
        let axis = self.tilt_rng.random::<f64>() * std::f64::consts::TAU;
        if !hit {
            return pose;
        }
        self.count(tag, |c| &mut c.tilted);
        tilted(pose, self.faults.tilt_deg.to_radians(), axis)
    }

    /// Adds one to a counter, in the totals and in `tag`'s.
    fn count(&mut self, tag: u32, counter: impl Fn(&mut Counters) -> &mut u64) {
        *counter(&mut self.counters) += 1;
        *counter(self.by_tag.entry(tag).or_default()) += 1;
    }

    /// Keeps every session's outcomes, with the time their request arrived, for
    /// [`Robotat::take_journal`]: how a runner whose server answers on its own thread sees each
    /// reply. At most 10 000 are held; older ones are dropped.
    pub fn keep_journal(&mut self) {
        self.journal.get_or_insert_with(Vec::new);
    }

    /// The outcomes journaled since the last take, oldest first.
    pub fn take_journal(&mut self) -> Vec<(Duration, Outcome)> {
        self.journal
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
            .into_iter()
            .map(|(_, at, outcome)| (at, outcome))
            .collect()
    }

    /// The outcomes of the sessions tagged `tag` journaled since the last take, oldest first;
    /// the other tags' stay.
    pub fn take_journal_of(&mut self, tag: u32) -> Vec<(Duration, Outcome)> {
        let Some(journal) = self.journal.as_mut() else {
            return Vec::new();
        };
        let (mine, others) = std::mem::take(journal)
            .into_iter()
            .partition(|(t, _, _)| *t == tag);
        *journal = others;
        mine.into_iter()
            .map(|(_, at, outcome)| (at, outcome))
            .collect()
    }

    /// Whether body `id` (if defined) would be tracked at this true pose.
    pub fn is_tracked(&self, id: u32, pose: PlanarPose) -> Option<bool> {
        self.mocap.is_tracked(id, pose)
    }

    /// The lines of sight to body `id`'s markers that other bodies hide at the latest frame at
    /// `now`: marker index, camera index (into the layout's `cameras`), the body in the way.
    /// Empty when `mocap.occlusion` is off, with one body, or for an undefined or absent body.
    /// For drawing them; asking changes no reply.
    pub fn occlusions(
        &mut self,
        source: &mut dyn PoseSource,
        now: Duration,
        id: u32,
    ) -> Vec<Occlusion> {
        self.mocap.occlusions(source, now, id)
    }

    /// Counts a client the adapter dropped for not reading.
    pub fn record_slow_client(&mut self, tag: u32) {
        self.count(tag, |c| &mut c.slow_clients);
    }

    /// Counts a connection the adapter refused (cap reached, or out of descriptors).
    pub fn record_refused(&mut self, tag: u32) {
        self.count(tag, |c| &mut c.refused);
    }

    /// Counts a client the adapter disconnected for being idle too long.
    pub fn record_timed_out(&mut self, tag: u32) {
        self.count(tag, |c| &mut c.timed_out);
    }

    /// Counts an idle client the adapter disconnected to make room for a new one.
    pub fn record_evicted(&mut self, tag: u32) {
        self.count(tag, |c| &mut c.evicted);
    }

    /// The adapter's connection cap and idle timeout.
    pub fn connection_limits(&self) -> (usize, Duration) {
        (self.max_connections, self.idle_timeout)
    }

    /// Answers one pose request received at `now`; `earliest` keeps replies in order.
    fn answer(
        &mut self,
        source: &mut dyn PoseSource,
        now: Duration,
        ids: Vec<u32>,
        earliest: Duration,
        tag: u32,
    ) -> Outcome {
        self.count(tag, |c| &mut c.requests);
        let now_s = now.as_secs_f64();
        if self
            .faults
            .stalls
            .iter()
            .any(|s| s.start_s <= now_s && now_s < s.end_s)
        {
            self.count(tag, |c| &mut c.stalled);
            return Outcome::Stalled { ids };
        }
        // Both draws happen for every request, so one fault's setting does not shift the other's.
        let reset = self.fault_rng.random::<f64>() < self.faults.reset_probability;
        let drop = self.fault_rng.random::<f64>() < self.faults.drop_probability;
        let jitter_ms = self.faults.jitter_ms * self.fault_rng.random::<f64>();
        // The profile's three draws come after, and only with a profile: without one the
        // stream is as it always was.
        let profile_ms = self.faults.latency_profile.model().map_or(0.0, |model| {
            let normal: f64 = self.fault_rng.sample(StandardNormal);
            let tail = self.fault_rng.random::<f64>();
            let tail_size = self.fault_rng.random::<f64>();
            model.delay_ms(ids.len(), normal, tail, tail_size)
        });
        if reset {
            self.count(tag, |c| &mut c.resets);
            return Outcome::Reset;
        }
        let mut samples = Vec::with_capacity(ids.len());
        let mut silenced = Vec::new();
        let down = self
            .faults
            .mocap_down
            .iter()
            .position(|w| w.start_s <= now_s && now_s < w.end_s);
        for &id in &ids {
            if let Some(window) = down {
                self.count(tag, |c| &mut c.garbage);
                let pose = self.mocap.garbage(window, id);
                samples.push(BodySample {
                    id,
                    tracked: false,
                    pose,
                });
                continue;
            }
            let (tracked, pose) = match self.mocap.observe(source, now, id) {
                Observation::Tracked(pose) => (true, Some(pose)),
                Observation::Swapped { pose, .. } => {
                    self.count(tag, |c| &mut c.swaps);
                    (true, Some(pose))
                }
                Observation::Untracked(pose) => {
                    self.count(tag, |c| &mut c.untracked);
                    (false, pose)
                }
                Observation::Undefined => {
                    self.count(tag, |c| &mut c.undefined_ids);
                    (false, Some(self.never_tracked.row()))
                }
            };
            let pose = match pose {
                Some(pose) if tracked => Some(self.maybe_tilted(tag, pose)),
                other => other,
            };
            match pose {
                Some(pose) => samples.push(BodySample { id, tracked, pose }),
                None => silenced.push(id),
            }
        }
        if !silenced.is_empty() {
            self.count(tag, |c| &mut c.silent);
            return Outcome::Silent { ids: silenced };
        }
        if drop {
            self.count(tag, |c| &mut c.dropped);
            return Outcome::Dropped { ids };
        }
        self.count(tag, |c| &mut c.replies);
        let poses: Vec<[f64; 7]> = samples.iter().map(|s| s.pose).collect();
        let delay =
            Duration::from_secs_f64((profile_ms + self.faults.latency_ms + jitter_ms) / 1000.0);
        Outcome::Reply {
            send_at: (now + delay).max(earliest),
            bytes: encode_reply(self.framing, &poses),
            samples,
        }
    }
}

/// One connection's protocol state (sans-IO).
#[derive(Debug)]
pub struct Session {
    parser: RequestParser,
    last_send_at: Duration,
    closed: bool,
    greeting: bool,
    tag: u32,
}

impl Session {
    /// The bytes the server sends on accept, before anything is read: [`GREETING`] when the
    /// configuration's `greeting` is on, else nothing. The adapter (TCP, or a runner's virtual
    /// wire) writes them at the moment of the connection.
    pub fn greeting(&self) -> Option<&'static [u8]> {
        self.greeting.then_some(GREETING.as_slice())
    }

    /// The tag its counts and journal entries go under ([`Robotat::session_tagged`]).
    pub fn tag(&self) -> u32 {
        self.tag
    }

    /// Handles bytes received at `now`; returns what the adapter must do, in order.
    /// After a `Close` or `Reset` the session is over and further bytes are ignored.
    pub fn receive(
        &mut self,
        server: &mut Robotat,
        source: &mut dyn PoseSource,
        now: Duration,
        bytes: &[u8],
    ) -> Vec<Outcome> {
        self.feed(bytes);
        std::iter::from_fn(|| self.next_outcome(server, source, now)).collect()
    }

    /// Takes bytes received, to be answered by [`Session::next_outcome`] one request at a
    /// time (an adapter that serves many clients answers each a few requests per turn, so
    /// one that pipelines cannot hold up the others). Ignored once the session is over.
    pub fn feed(&mut self, bytes: &[u8]) {
        if !self.closed {
            self.parser.feed(bytes);
        }
    }

    /// What the adapter must do for the next complete request fed, received at `now`;
    /// `None` when no complete request is left or the session is over.
    pub fn next_outcome(
        &mut self,
        server: &mut Robotat,
        source: &mut dyn PoseSource,
        now: Duration,
    ) -> Option<Outcome> {
        if self.closed {
            return None;
        }
        let outcome = match self.parser.next_request()? {
            Ok(Request::Pose(ids)) => server.answer(
                source,
                now,
                ids.as_slice().to_vec(),
                self.last_send_at,
                self.tag,
            ),
            Ok(Request::Exit) => {
                server.count(self.tag, |c| &mut c.exits);
                Outcome::Close {
                    reason: CloseReason::Exit,
                }
            }
            Err(RequestError::UnknownCommand { dst, cmd }) => {
                server.count(self.tag, |c| &mut c.unknown_commands);
                Outcome::Ignored { dst, cmd }
            }
            Err(RequestError::Malformed(why)) => {
                server.count(self.tag, |c| &mut c.malformed);
                Outcome::Close {
                    reason: CloseReason::Malformed(why.to_string()),
                }
            }
            Err(RequestError::Oversized { bytes }) => {
                server.count(self.tag, |c| &mut c.oversized);
                Outcome::Close {
                    reason: CloseReason::Oversized { bytes },
                }
            }
        };
        if let Outcome::Reply { send_at, .. } = &outcome {
            self.last_send_at = *send_at;
        }
        if let Some(journal) = server.journal.as_mut() {
            if journal.len() == JOURNAL_MAX {
                journal.remove(0);
            }
            journal.push((self.tag, now, outcome.clone()));
        }
        if matches!(outcome, Outcome::Close { .. } | Outcome::Reset) {
            self.closed = true;
        }
        Some(outcome)
    }

    /// Whether the session has ended (closed or reset).
    pub fn is_closed(&self) -> bool {
        self.closed
    }
}
