//! The Robotat client state machine (SPEC §3, §3a, §6): connect with doubling
//! backoff, pose requests in step with the odometry reports (see
//! [`RobotatClient::request_due`]), replies read into a fixed receive buffer,
//! bytes with no request outstanding dropped, and the link dropped and
//! reconnected on any error.
//!
//! A reply that has not come by its retry deadline (`robotat_retry_ms`, or
//! twice the slowest of the last round trips, whichever is longer) is asked
//! for again while the first request stays outstanding, up to
//! [`MAX_OUTSTANDING`] requests, each given up `robotat_timeout_ms` after it
//! went out. The server answers in order but may drop a reply, so a reply
//! with several requests outstanding answers one of them, and every older one
//! was dropped: which one is the caller's to say ([`RobotatClient::resolve`]),
//! from the reply's content. `robotat_retry_ms = 0` is the published firmware:
//! one request at a time, its reply awaited for the whole timeout.
//!
//! With car-following on ([`FirmwareConfig::car_following`]) one request names
//! the robot's own id and then its neighbours' (`"pld":[ID,N1,N2,…]`), and a
//! reply must hold exactly one row per id; otherwise it is the published
//! `{"dst":1,"cmd":1,"pld":ID}`, whose reply's first row is taken.
//!
//! The lab's server greets every connection with [`ROBOTAT_GREETING`] (SPEC §3a, no line
//! terminator). Bytes that come before the first request are drained before it goes out; a
//! greeting that comes later, glued in front of the first reply, is skipped there, so the
//! first query succeeds either way (the MATLAB toolbox flushes before every request).

use std::fmt::Write as _;
use std::io;
use std::time::Duration;

use robot_wire::robotat::{CMD_GET_POSE, DST_ROBOTAT};
use robot_wire::{encode_pose_request, parse_first_pose, parse_poses, FixedText, PoseReplyError};

use crate::alignment::RequestAnchor;
use crate::config::FirmwareConfig;
use crate::control::{wrap_angle, Pose};
use crate::counters::MocapCounters;
use crate::following::MAX_NEIGHBOURS;
use crate::links::RobotatLink;
use crate::schedule::ms;

/// Receive buffer of the Robotat reply (a one-agent reply is well under 256 bytes).
const REPLY_CAPACITY: usize = 512;
/// Receive buffer of a reply for the robot and its neighbours (fake-robotat's
/// 20 rows: 947 bytes; room for longer numbers).
const LIST_REPLY_CAPACITY: usize = 4096;
/// Ids one request names at most: the robot's own and its neighbours'.
const MAX_IDS: usize = 1 + MAX_NEIGHBOURS;
/// Longest list request: `{"dst":1,"cmd":1,"pld":[` 24 bytes, 20 ids of up to
/// 10 digits with their commas, `]}`.
const LIST_REQUEST_CAPACITY: usize = 256;

/// Chunk size for draining a link in one poll.
pub(crate) const READ_CHUNK: usize = 256;
/// Reads per link per poll, so one poll stays bounded whatever arrives.
pub(crate) const MAX_READS: usize = 64;
/// Requests outstanding at once at most (the first and its retries).
pub(crate) const MAX_OUTSTANDING: usize = 4;
/// Round trips remembered for the retry deadline.
const RTT_HISTORY: usize = 8;
/// Round trips shorter than this count as this when compared by ratio (s): below
/// the loopback's and the lab's fastest (SPEC §3a: p50 2.6 ms).
const MIN_RTT_S: f64 = 0.001;

/// What the lab's Robotat server sends on accept (SPEC §3a): 52 bytes, no terminator.
pub(crate) const ROBOTAT_GREETING: &[u8] = b"Connected to the Robotat server... Type EXIT to stop";

/// What the front of a connection's first reply holds of the greeting.
#[derive(Debug, PartialEq, Eq)]
enum Greeting {
    /// The whole greeting: skip it.
    Whole,
    /// Only a beginning of it so far: wait for more bytes.
    Partial,
    /// Not the greeting.
    Absent,
}

fn greeting_at_front(bytes: &[u8]) -> Greeting {
    let common = bytes
        .iter()
        .zip(ROBOTAT_GREETING)
        .take_while(|(a, b)| a == b)
        .count();
    if common == ROBOTAT_GREETING.len() {
        Greeting::Whole
    } else if common == bytes.len() && common > 0 {
        Greeting::Partial
    } else {
        Greeting::Absent
    }
}

/// A pose request naming several ids in a fixed buffer.
type PoseListRequest = FixedText<LIST_REQUEST_CAPACITY>;

/// Exactly `{"dst":1,"cmd":1,"pld":[ID,…]}`, the ids in order.
fn encode_pose_list_request(ids: &[u32]) -> PoseListRequest {
    let mut request = PoseListRequest::new();
    // 245 bytes at the most for MAX_IDS ids.
    let _ = write!(
        request,
        r#"{{"dst":{DST_ROBOTAT},"cmd":{CMD_GET_POSE},"pld":["#
    );
    for (i, id) in ids.iter().take(MAX_IDS).enumerate() {
        let _ = write!(request, "{}{id}", if i > 0 { "," } else { "" });
    }
    let _ = request.write_str("]}");
    request
}

/// What one [`RobotatClient::service`] came to.
pub(crate) struct Serviced {
    /// A complete (or refused) reply to one of the outstanding requests; say
    /// which with [`RobotatClient::resolve`] before the next service.
    pub reply: Option<Result<[f64; 7], PoseReplyError>>,
}

/// The client of one Robotat connection.
pub(crate) struct RobotatClient {
    /// The ids asked for, the robot's own first; one id: the published request.
    ids: [u32; MAX_IDS],
    ids_len: usize,
    /// The rows of the latest complete list reply, one per id.
    rows: [[f64; 7]; MAX_IDS],
    period: Duration,
    timeout: Duration,
    /// 0: the published one-request-at-a-time client.
    retry: Duration,
    reconnect_initial: Duration,
    reconnect_max: Duration,
    /// Disconnected until this time (`None`: connected).
    retry_connect_at: Option<Duration>,
    backoff: Duration,
    reply: [u8; LIST_REPLY_CAPACITY],
    /// How much of `reply` is used: [`REPLY_CAPACITY`] for the published request.
    reply_limit: usize,
    reply_len: usize,
    /// The requests awaiting a reply, oldest first.
    outstanding: [Option<RequestAnchor>; MAX_OUTSTANDING],
    outstanding_len: usize,
    /// The request the latest reply answered.
    answered: Option<RequestAnchor>,
    /// When the latest request went out.
    last_sent_at: Option<Duration>,
    /// Round trips of the latest replies: a ring, its next slot and how many are filled.
    rtts: [Duration; RTT_HISTORY],
    rtt_next: usize,
    rtt_len: usize,
    /// Connected, and no reply read yet: the greeting may still be at the front.
    greeting_possible: bool,
}

impl RobotatClient {
    pub(crate) fn new(config: &FirmwareConfig) -> RobotatClient {
        let mut ids = [config.agent; MAX_IDS];
        let mut ids_len = 1;
        if config.car_following() {
            for (slot, &id) in ids[1..].iter_mut().zip(&config.neighbours) {
                *slot = id;
                ids_len += 1;
            }
        }
        RobotatClient {
            ids,
            ids_len,
            rows: [[0.0; 7]; MAX_IDS],
            period: ms(config.robotat_period_ms),
            timeout: ms(config.robotat_timeout_ms),
            retry: ms(config.robotat_retry_ms),
            reconnect_initial: ms(config.reconnect_initial_ms),
            reconnect_max: ms(config.reconnect_max_ms),
            retry_connect_at: Some(Duration::ZERO),
            backoff: ms(config.reconnect_initial_ms),
            reply: [0; LIST_REPLY_CAPACITY],
            reply_limit: if ids_len > 1 {
                LIST_REPLY_CAPACITY
            } else {
                REPLY_CAPACITY
            },
            reply_len: 0,
            outstanding: [None; MAX_OUTSTANDING],
            outstanding_len: 0,
            answered: None,
            last_sent_at: None,
            rtts: [Duration::ZERO; RTT_HISTORY],
            rtt_next: 0,
            rtt_len: 0,
            greeting_possible: false,
        }
    }

    /// The neighbours' rows of the latest reply (after the robot's own, in
    /// request order); none for the published one-id request.
    pub(crate) fn neighbour_rows(&self) -> &[[f64; 7]] {
        &self.rows[1..self.ids_len]
    }

    pub(crate) fn connected(&self) -> bool {
        self.retry_connect_at.is_none()
    }

    /// The request the latest reply answers.
    pub(crate) fn answered(&self) -> Option<&RequestAnchor> {
        self.answered.as_ref()
    }

    /// The requests awaiting a reply, oldest first.
    pub(crate) fn outstanding(&self) -> impl Iterator<Item = &RequestAnchor> {
        self.outstanding[..self.outstanding_len].iter().flatten()
    }

    /// How long a reply is waited for before the pose is asked for again:
    /// `robotat_retry_ms`, or twice the slowest recent round trip when that is
    /// longer, never beyond the timeout; the timeout itself when retries are off.
    pub(crate) fn retry_deadline(&self) -> Duration {
        if self.retry.is_zero() {
            return self.timeout;
        }
        let slowest = self.rtts[..self.rtt_len]
            .iter()
            .max()
            .copied()
            .unwrap_or(Duration::ZERO);
        self.retry.max(slowest * 2).min(self.timeout)
    }

    /// Of the outstanding requests marked in `candidates` (oldest first), the
    /// one a reply arriving at `now` would have the round trip most like the
    /// recent ones' for (their median, compared by ratio); the oldest of
    /// equals. `None` before any round trip is known.
    pub(crate) fn most_typical(&self, now: Duration, candidates: &[bool]) -> Option<usize> {
        let mut recent = self.rtts;
        let recent = &mut recent[..self.rtt_len];
        recent.sort_unstable();
        let typical = recent.get(recent.len() / 2)?.as_secs_f64().max(MIN_RTT_S);
        let unlikeness = |anchor: &RequestAnchor| {
            let rtt = now
                .saturating_sub(anchor.sent_at)
                .as_secs_f64()
                .max(MIN_RTT_S);
            (rtt / typical).ln().abs()
        };
        let mut best: Option<(usize, f64)> = None;
        for (i, (anchor, _)) in self
            .outstanding()
            .zip(candidates)
            .enumerate()
            .filter(|(_, (_, &candidate))| candidate)
        {
            let u = unlikeness(anchor);
            if best.is_none() || best.is_some_and(|(_, b)| u < b) {
                best = Some((i, u));
            }
        }
        best.map(|(i, _)| i)
    }

    /// Connects when a retry is due and reads what has arrived of a reply
    /// while requests are outstanding.
    pub(crate) fn service(
        &mut self,
        now: Duration,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) -> Serviced {
        let mut serviced = Serviced { reply: None };
        if let Some(retry_at) = self.retry_connect_at {
            if now < retry_at {
                return serviced;
            }
            match io.robotat_connect() {
                Ok(()) => {
                    counters.connects += 1;
                    self.backoff = self.reconnect_initial;
                    self.retry_connect_at = None;
                    self.greeting_possible = true;
                }
                Err(_) => {
                    counters.connect_failures += 1;
                    self.schedule_reconnect(now);
                    return serviced;
                }
            }
        }
        if self.outstanding_len > 0 {
            match self.receive_reply(io, counters) {
                Ok(reply) => serviced.reply = reply,
                Err(_) => self.drop_link(now, io, counters),
            }
        }
        serviced
    }

    /// The request the latest reply was taken for, while the requests are
    /// pipelined (retries on) and it is younger than the timeout: a later reply
    /// may turn out to be its own ([`RobotatClient::answered_again`]).
    pub(crate) fn answered_recently(&self, now: Duration) -> Option<&RequestAnchor> {
        self.answered
            .as_ref()
            .filter(|a| !self.retry.is_zero() && now < a.sent_at + self.timeout)
    }

    /// The reply from the last [`RobotatClient::service`] answers the request
    /// the previous one was taken for (that one answered an older request,
    /// given up as dropped): the outstanding requests stay, the round trip
    /// counts, and the counter of replies taken for the wrong request goes up.
    pub(crate) fn answered_again(&mut self, now: Duration, counters: &mut MocapCounters) {
        let Some(anchor) = self.answered else {
            return;
        };
        counters.rematched += 1;
        self.record_round_trip(now.saturating_sub(anchor.sent_at));
    }

    fn record_round_trip(&mut self, rtt: Duration) {
        self.rtts[self.rtt_next] = rtt;
        self.rtt_next = (self.rtt_next + 1) % RTT_HISTORY;
        self.rtt_len = (self.rtt_len + 1).min(RTT_HISTORY);
    }

    /// Says which outstanding request (index into [`RobotatClient::outstanding`])
    /// the reply from the last [`RobotatClient::service`] answers: it and every
    /// older one (dropped by the server) are done with. The round trip that
    /// counts for the retry deadline is the one of `newest_fitting`, the newest
    /// request the reply could equally answer (at or after `index`): when the
    /// robot stands, every request fits alike and the reply is taken for the
    /// oldest, but timing it from the oldest would read a drop and its retry
    /// as one slow round trip — twice that is the whole timeout, and retries
    /// would be off for the next [`RTT_HISTORY`] replies.
    pub(crate) fn resolve(
        &mut self,
        now: Duration,
        index: usize,
        newest_fitting: usize,
        counters: &mut MocapCounters,
    ) {
        let last = self.outstanding_len.saturating_sub(1);
        let index = index.min(last);
        let Some(anchor) = self.outstanding[index] else {
            return;
        };
        let timed = self.outstanding[newest_fitting.clamp(index, last)].unwrap_or(anchor);
        counters.timeouts += index as u64;
        self.answered = Some(anchor);
        self.record_round_trip(now.saturating_sub(timed.sent_at));
        self.remove_oldest(index + 1);
    }

    /// After the reply (if any) is resolved: gives up requests at their
    /// timeout, drops bytes nobody asked for, and says whether a new request
    /// may go out (connected, and nothing outstanding or the newest one past
    /// its retry deadline).
    pub(crate) fn settle(
        &mut self,
        now: Duration,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) -> bool {
        if !self.connected() {
            return false;
        }
        let expired = self.outstanding[..self.outstanding_len]
            .iter()
            .take_while(|a| a.is_some_and(|a| now >= a.sent_at + self.timeout))
            .count();
        counters.timeouts += expired as u64;
        self.remove_oldest(expired);
        if self.outstanding_len == 0 {
            if discard_unsolicited(io).is_err() {
                self.drop_link(now, io, counters);
                return false;
            }
            return true;
        }
        !self.retry.is_zero()
            && self.outstanding_len < MAX_OUTSTANDING
            && self
                .last_sent_at
                .is_some_and(|sent| now >= sent + self.retry_deadline())
    }

    /// A pose request is due once per period, sent in the poll that handles an
    /// odometry report (`fresh_report`) so the mocap pose and the
    /// odometry-predicted estimate describe the same moment (the field
    /// firmware's free-running tasks compare poses up to a period apart, and
    /// the EKF then double-counts that motion). Without reports it goes out on
    /// a slightly longer fallback period.
    pub(crate) fn request_due(
        &self,
        now: Duration,
        fresh_report: bool,
        last_report_at: Duration,
    ) -> bool {
        let Some(last) = self.last_sent_at else {
            return true;
        };
        (fresh_report && now >= last + self.period * 4 / 5)
            || now >= self.fallback_at(last_report_at)
    }

    /// When a request goes out without a report: 1.2 periods after the last
    /// request, and only once reports have stopped for a period (while they
    /// flow, the next one is waited for).
    fn fallback_at(&self, last_report_at: Duration) -> Duration {
        self.last_sent_at.map_or(Duration::ZERO, |sent| {
            (sent + self.period * 6 / 5).max(last_report_at + self.period)
        })
    }

    /// The earliest time the client has something to do.
    pub(crate) fn next_wakeup(&self, last_report_at: Duration) -> Duration {
        if let Some(retry_at) = self.retry_connect_at {
            return retry_at;
        }
        match self.outstanding[0] {
            None => self.fallback_at(last_report_at),
            Some(oldest) => {
                let expiry = oldest.sent_at + self.timeout;
                if self.retry.is_zero() || self.outstanding_len >= MAX_OUTSTANDING {
                    return expiry;
                }
                let retry_at = self
                    .last_sent_at
                    .map_or(Duration::ZERO, |sent| sent + self.retry_deadline());
                expiry.min(retry_at.max(self.fallback_at(last_report_at)))
            }
        }
    }

    /// Sends one pose request; `anchor` is the estimate it is sent against.
    pub(crate) fn send_request(
        &mut self,
        anchor: RequestAnchor,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) {
        let now = anchor.sent_at;
        if self.outstanding_len == 0 {
            self.reply_len = 0;
        }
        let sent = if self.ids_len > 1 {
            io.robotat_send(encode_pose_list_request(&self.ids[..self.ids_len]).as_bytes())
        } else {
            io.robotat_send(encode_pose_request(self.ids[0]).as_bytes())
        };
        if sent.is_err() {
            self.drop_link(now, io, counters);
            return;
        }
        counters.requests += 1;
        if self.outstanding_len > 0 {
            counters.retries += 1;
        }
        self.last_sent_at = Some(now);
        if self.outstanding_len == MAX_OUTSTANDING {
            counters.timeouts += 1;
            self.remove_oldest(1);
        }
        self.outstanding[self.outstanding_len] = Some(anchor);
        self.outstanding_len += 1;
    }

    /// The estimate jumped from `before` to `after` (a correction): the
    /// requests still outstanding (and the one last answered) are moved with it, so that what the estimate
    /// moves from one of them to its reply stays the odometry's motion alone.
    pub(crate) fn shift_outstanding(&mut self, before: Pose, after: Pose) {
        for anchor in self.outstanding[..self.outstanding_len]
            .iter_mut()
            .flatten()
            .chain(self.answered.as_mut())
        {
            anchor.estimate = carried(anchor.estimate, before, after);
        }
    }

    fn remove_oldest(&mut self, n: usize) {
        let n = n.min(self.outstanding_len);
        self.outstanding.rotate_left(n);
        self.outstanding_len -= n;
        for slot in &mut self.outstanding[self.outstanding_len..] {
            *slot = None;
        }
    }

    fn schedule_reconnect(&mut self, now: Duration) {
        self.retry_connect_at = Some(now + self.backoff);
        self.backoff = (self.backoff * 2).min(self.reconnect_max);
    }

    fn drop_link(
        &mut self,
        now: Duration,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) {
        io.robotat_disconnect();
        counters.disconnects += 1;
        self.reply_len = 0;
        self.remove_oldest(MAX_OUTSTANDING);
        self.answered = None;
        self.schedule_reconnect(now);
    }

    /// Reads what has arrived of the next reply; the reply once it is complete.
    /// Bytes after it stay for the next outstanding request's reply.
    fn receive_reply(
        &mut self,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) -> io::Result<Option<Result<[f64; 7], PoseReplyError>>> {
        for read in 0..=MAX_READS {
            if self.reply_len == self.reply_limit {
                counters.malformed += 1;
                self.reply_len = 0;
                self.remove_oldest(1);
                return Ok(None);
            }
            // What is already buffered (after a reply that came with the next one) first.
            if read > 0 || self.reply_len == 0 {
                if read == MAX_READS {
                    break;
                }
                let n = io.robotat_recv(&mut self.reply[self.reply_len..self.reply_limit])?;
                if n == 0 {
                    return Ok(None);
                }
                self.reply_len = (self.reply_len + n).min(self.reply_limit);
            }
            if self.greeting_possible {
                match greeting_at_front(&self.reply[..self.reply_len]) {
                    Greeting::Partial => continue,
                    Greeting::Whole => {
                        let skip = ROBOTAT_GREETING.len();
                        self.reply.copy_within(skip..self.reply_len, 0);
                        self.reply_len -= skip;
                        self.greeting_possible = false;
                        if self.reply_len == 0 {
                            continue;
                        }
                    }
                    Greeting::Absent => self.greeting_possible = false,
                }
            }
            match self.parse_reply() {
                Err(PoseReplyError::Incomplete) => continue,
                Ok((pose, len)) if self.outstanding_len > 1 => {
                    self.reply
                        .copy_within(len.min(self.reply_len)..self.reply_len, 0);
                    self.reply_len -= len.min(self.reply_len);
                    return Ok(Some(Ok(pose)));
                }
                outcome => {
                    self.reply_len = 0;
                    return Ok(Some(outcome.map(|(pose, _)| pose)));
                }
            }
        }
        Ok(None)
    }

    /// The robot's own row and the reply's length: the first row of a reply
    /// to the published request; for a list request, exactly one row per id
    /// (kept in `rows`), or the reply is refused as the wrong length.
    fn parse_reply(&mut self) -> Result<([f64; 7], usize), PoseReplyError> {
        let bytes = &self.reply[..self.reply_len];
        if self.ids_len == 1 {
            return parse_first_pose(bytes);
        }
        let extent = parse_poses(bytes, &mut self.rows[..self.ids_len])?;
        if extent.bodies != self.ids_len {
            return Err(PoseReplyError::WrongLength);
        }
        Ok((self.rows[0], extent.len))
    }
}

/// `pose` seen from `before`, seen the same way from `after` (a rigid move).
fn carried(pose: Pose, before: Pose, after: Pose) -> Pose {
    let (sin_b, cos_b) = before.theta.sin_cos();
    let (dx, dy) = (pose.x - before.x, pose.y - before.y);
    let (forward, left) = (cos_b * dx + sin_b * dy, -sin_b * dx + cos_b * dy);
    let (sin_a, cos_a) = after.theta.sin_cos();
    Pose {
        x: after.x + cos_a * forward - sin_a * left,
        y: after.y + sin_a * forward + cos_a * left,
        theta: wrap_angle(after.theta + wrap_angle(pose.theta - before.theta)),
    }
}

/// Drops bytes that arrive with no request outstanding (a late reply after a
/// timeout, or noise), so the next reply starts clean.
fn discard_unsolicited(io: &mut impl RobotatLink) -> io::Result<()> {
    let mut sink = [0u8; READ_CHUNK];
    for _ in 0..MAX_READS {
        if io.robotat_recv(&mut sink)? == 0 {
            break;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_anchor_is_carried_rigidly_with_the_estimate() {
        let before = Pose {
            x: 1.0,
            y: 0.0,
            theta: 0.0,
        };
        let after = Pose {
            x: 0.0,
            y: 2.0,
            theta: std::f64::consts::FRAC_PI_2,
        };
        // 0.1 m behind `before`: 0.1 m behind `after`, which faces +y
        let anchor = Pose {
            x: 0.9,
            y: 0.0,
            theta: 0.2,
        };
        let moved = carried(anchor, before, after);
        assert!(
            (moved.x - 0.0).abs() < 1e-12 && (moved.y - 1.9).abs() < 1e-12,
            "{moved:?}"
        );
        assert!((moved.theta - (std::f64::consts::FRAC_PI_2 + 0.2)).abs() < 1e-12);
        // both turned: an anchor 0.1 m behind and 0.05 m left of an estimate facing 0.5 rad,
        // carried to one facing −1.0 rad, is 0.1 m behind and 0.05 m left of that one
        let (b, a) = (
            Pose {
                x: 0.3,
                y: -0.2,
                theta: 0.5,
            },
            Pose {
                x: -1.0,
                y: 0.4,
                theta: -1.0,
            },
        );
        let at = |p: Pose, back: f64, left: f64, turn: f64| Pose {
            x: p.x - back * p.theta.cos() - left * p.theta.sin(),
            y: p.y - back * p.theta.sin() + left * p.theta.cos(),
            theta: p.theta + turn,
        };
        let moved = carried(at(b, 0.1, 0.05, 0.3), b, a);
        let expected = at(a, 0.1, 0.05, 0.3);
        assert!(
            (moved.x - expected.x).abs() < 1e-12
                && (moved.y - expected.y).abs() < 1e-12
                && (moved.theta - expected.theta).abs() < 1e-12,
            "{moved:?} against {expected:?}"
        );
        let same = carried(anchor, before, before);
        assert!(
            (same.x - anchor.x).abs() < 1e-12
                && (same.y - anchor.y).abs() < 1e-12
                && (same.theta - anchor.theta).abs() < 1e-12,
            "{same:?}"
        );
    }

    fn at(ms: u64) -> Duration {
        Duration::from_millis(ms)
    }

    fn anchor(sent_ms: u64) -> RequestAnchor {
        RequestAnchor {
            sent_at: at(sent_ms),
            estimate: Pose::default(),
            lead: (0.0, 0.0),
        }
    }

    /// A connected client of `config`, with one request sent and answered per `rtts_ms`
    /// (one after the other, from 0 ms); the time the last one was answered.
    fn answered(config: &FirmwareConfig, rtts_ms: &[u64]) -> (RobotatClient, Chunks, u64) {
        let mut client = RobotatClient::new(config);
        let mut io = Chunks::default();
        let mut counters = MocapCounters::default();
        client.service(at(0), &mut io, &mut counters);
        assert!(client.connected());
        let mut now = 0;
        for &rtt in rtts_ms {
            client.send_request(anchor(now), &mut io, &mut counters);
            now += rtt;
            client.resolve(at(now), 0, 0, &mut counters);
        }
        (client, io, now)
    }

    #[test]
    fn the_retry_deadline_follows_the_last_eight_round_trips() {
        let config = FirmwareConfig::default();
        let slow = [400; RTT_HISTORY];
        let (client, _, _) = answered(&config, &slow);
        assert_eq!(client.retry_deadline(), at(800), "twice the slowest");
        // eight fast ones after: the slow ones are forgotten, the floor is the setting
        let fast: Vec<u64> = slow.iter().chain(&[10; RTT_HISTORY]).copied().collect();
        let (client, _, _) = answered(&config, &fast);
        assert_eq!(client.retry_deadline(), at(150));
        // seven fast ones: one slow one is still among the last eight
        let (client, _, _) = answered(&config, &fast[..RTT_HISTORY * 2 - 1]);
        assert_eq!(client.retry_deadline(), at(800));
    }

    #[test]
    fn of_two_requests_the_one_with_the_usual_round_trip_is_taken() {
        let config = FirmwareConfig::default();
        let (mut client, mut io, now) = answered(&config, &[10, 10, 10]);
        assert_eq!(
            client.most_typical(at(now), &[]),
            None,
            "nothing outstanding"
        );
        let mut counters = MocapCounters::default();
        client.send_request(anchor(now), &mut io, &mut counters);
        client.send_request(anchor(now + 88), &mut io, &mut counters);
        // 100 ms after the first, 12 ms after the second: the second
        assert_eq!(client.most_typical(at(now + 100), &[true, true]), Some(1));
        assert_eq!(client.most_typical(at(now + 100), &[true, false]), Some(0));
        // 98 ms after the first, 10 ms (the usual) after the second: the second
        assert_eq!(client.most_typical(at(now + 98), &[true, true]), Some(1));
        // equally unlike (twice and half the usual 10 ms): the oldest
        let (mut client, mut io, now) = answered(&config, &[10, 10, 10]);
        client.send_request(anchor(now), &mut io, &mut counters);
        client.send_request(anchor(now + 15), &mut io, &mut counters);
        assert_eq!(client.most_typical(at(now + 20), &[true, true]), Some(0));
        // before any round trip is known: no opinion
        let (mut client, mut io, now) = answered(&config, &[]);
        client.send_request(anchor(now), &mut io, &mut counters);
        assert_eq!(client.most_typical(at(now + 5), &[true]), None);
    }

    #[test]
    fn the_request_last_answered_counts_while_pipelined_and_younger_than_the_timeout() {
        let config = FirmwareConfig::default();
        let (client, _, now) = answered(&config, &[10]);
        assert_eq!(now, 10);
        let sent = client.answered().expect("answered").sent_at;
        assert_eq!(sent, at(0));
        assert!(client.answered_recently(at(999)).is_some());
        assert!(
            client.answered_recently(at(1000)).is_none(),
            "at the timeout"
        );
        // the published client has one request at a time: no slip to catch
        let published = FirmwareConfig {
            robotat_retry_ms: 0,
            ..FirmwareConfig::default()
        };
        let (client, _, _) = answered(&published, &[10]);
        assert!(client.answered().is_some());
        assert!(client.answered_recently(at(20)).is_none());
    }

    /// A Robotat connection whose every read returns the next chunk queued.
    #[derive(Default)]
    struct Chunks {
        incoming: std::collections::VecDeque<Vec<u8>>,
        sent: Vec<Vec<u8>>,
    }

    impl RobotatLink for Chunks {
        fn robotat_connect(&mut self) -> io::Result<()> {
            Ok(())
        }
        fn robotat_send(&mut self, bytes: &[u8]) -> io::Result<()> {
            self.sent.push(bytes.to_vec());
            Ok(())
        }
        fn robotat_recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            let Some(chunk) = self.incoming.pop_front() else {
                return Ok(0);
            };
            buf[..chunk.len()].copy_from_slice(&chunk);
            Ok(chunk.len())
        }
        fn robotat_disconnect(&mut self) {}
    }

    const REPLY: &[u8] = b"[0.5,-0.25,0.06,1,0,0,0]";

    /// Connects, sends the first request, then the server's bytes come as `chunks` (after the
    /// request went out); the first service's reply.
    fn first_query(
        before_request: &[&[u8]],
        chunks: &[&[u8]],
    ) -> Option<Result<[f64; 7], PoseReplyError>> {
        let mut client = RobotatClient::new(&FirmwareConfig::default());
        let mut link = Chunks::default();
        let mut counters = MocapCounters::default();
        let now = Duration::from_millis(10);
        client.service(now, &mut link, &mut counters);
        link.incoming
            .extend(before_request.iter().map(|c| c.to_vec()));
        assert!(client.settle(now, &mut link, &mut counters));
        let anchor = RequestAnchor {
            sent_at: now,
            estimate: Pose::default(),
            lead: (0.0, 0.0),
        };
        client.send_request(anchor, &mut link, &mut counters);
        assert_eq!(link.sent.len(), 1);
        link.incoming.extend(chunks.iter().map(|c| c.to_vec()));
        let mut reply = None;
        for _ in 0..chunks.len().max(1) {
            reply = client.service(now, &mut link, &mut counters).reply;
            if reply.is_some() {
                break;
            }
        }
        reply
    }

    fn glued(split: usize) -> (Vec<u8>, Vec<u8>) {
        let mut whole = ROBOTAT_GREETING.to_vec();
        whole.extend_from_slice(REPLY);
        let rest = whole.split_off(split);
        (whole, rest)
    }

    #[test]
    fn the_greeting_is_the_lab_servers() {
        assert_eq!(ROBOTAT_GREETING, fake_robotat::GREETING.as_slice());
    }

    #[test]
    fn a_greeting_glued_to_the_first_reply_is_skipped_and_the_first_query_succeeds() {
        let pose = [0.5, -0.25, 0.06, 1.0, 0.0, 0.0, 0.0];
        // what a client that does not skip it reads: no pose
        let (whole, _) = glued(ROBOTAT_GREETING.len() + REPLY.len());
        assert!(parse_first_pose(&whole).is_err());
        // in one read, and split anywhere over two reads
        assert_eq!(first_query(&[], &[&whole]), Some(Ok(pose)));
        for split in [1, 20, 51, 52, 53, 60] {
            let (a, b) = glued(split);
            assert_eq!(first_query(&[], &[&a, &b]), Some(Ok(pose)), "split {split}");
        }
        // drained before the request, as the MATLAB toolbox flushes
        assert_eq!(first_query(&[ROBOTAT_GREETING], &[REPLY]), Some(Ok(pose)));
        // no greeting at all (the field firmware's server): unchanged
        assert_eq!(first_query(&[], &[REPLY]), Some(Ok(pose)));
        // other bytes in front are still refused
        assert_eq!(
            first_query(&[], &[b"Connected?[0.5,-0.25,0.06,1,0,0,0]"]),
            Some(Err(PoseReplyError::Malformed))
        );
    }
}
