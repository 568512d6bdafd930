//! The Robotat client state machine (SPEC §3, §6): connect with doubling
//! backoff, one pose request at a time, its reply awaited up to a timeout in a
//! fixed receive buffer, bytes with no request outstanding dropped, and the
//! link dropped and reconnected on any error. The requests go out in step with
//! the odometry reports (see [`RobotatClient::request_due`]).

use std::io;
use std::time::Duration;

use robot_wire::{encode_pose_request, parse_first_pose, PoseReplyError};

use crate::alignment::RequestAnchor;
use crate::config::FirmwareConfig;
use crate::counters::MocapCounters;
use crate::links::RobotatLink;
use crate::schedule::ms;

/// Receive buffer of the Robotat reply (a one-agent reply is well under 256 bytes).
const REPLY_CAPACITY: usize = 512;
/// Chunk size for draining a link in one poll.
pub(crate) const READ_CHUNK: usize = 256;
/// Reads per link per poll, so one poll stays bounded whatever arrives.
pub(crate) const MAX_READS: usize = 64;

/// Where the client stands.
enum Status {
    Disconnected { retry_at: Duration },
    Idle,
    Awaiting { deadline: Duration },
}

/// What one [`RobotatClient::service`] came to.
pub(crate) struct Serviced {
    /// The reply to the outstanding request, complete (or refused) in this poll.
    pub reply: Option<Result<[f64; 7], PoseReplyError>>,
    /// Connected with no request outstanding: a new one may go out.
    pub ready: bool,
}

/// The client of one Robotat connection.
pub(crate) struct RobotatClient {
    agent: u32,
    period: Duration,
    timeout: Duration,
    reconnect_initial: Duration,
    reconnect_max: Duration,
    status: Status,
    backoff: Duration,
    reply: [u8; REPLY_CAPACITY],
    reply_len: usize,
    /// The last pose request: when it went out and where the estimate stood.
    last_request: Option<RequestAnchor>,
}

impl RobotatClient {
    pub(crate) fn new(config: &FirmwareConfig) -> RobotatClient {
        RobotatClient {
            agent: config.agent,
            period: ms(config.robotat_period_ms),
            timeout: ms(config.robotat_timeout_ms),
            reconnect_initial: ms(config.reconnect_initial_ms),
            reconnect_max: ms(config.reconnect_max_ms),
            status: Status::Disconnected {
                retry_at: Duration::ZERO,
            },
            backoff: ms(config.reconnect_initial_ms),
            reply: [0; REPLY_CAPACITY],
            reply_len: 0,
            last_request: None,
        }
    }

    pub(crate) fn connected(&self) -> bool {
        !matches!(self.status, Status::Disconnected { .. })
    }

    /// The request the latest reply answers.
    pub(crate) fn last_request(&self) -> Option<&RequestAnchor> {
        self.last_request.as_ref()
    }

    /// Connects when a retry is due, reads what has arrived of the awaited
    /// reply, gives it up at its deadline and drops bytes nobody asked for.
    pub(crate) fn service(
        &mut self,
        now: Duration,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) -> Serviced {
        let mut serviced = Serviced {
            reply: None,
            ready: false,
        };
        if let Status::Disconnected { retry_at } = self.status {
            if now < retry_at {
                return serviced;
            }
            match io.robotat_connect() {
                Ok(()) => {
                    counters.connects += 1;
                    self.backoff = self.reconnect_initial;
                    self.status = Status::Idle;
                }
                Err(_) => {
                    counters.connect_failures += 1;
                    self.schedule_reconnect(now);
                    return serviced;
                }
            }
        }
        if let Status::Awaiting { deadline } = self.status {
            match self.receive_reply(io, counters) {
                Ok(reply) => serviced.reply = reply,
                Err(_) => {
                    self.drop_link(now, io, counters);
                    return serviced;
                }
            }
            if matches!(self.status, Status::Awaiting { .. }) && now >= deadline {
                counters.timeouts += 1;
                self.status = Status::Idle;
            }
        }
        if matches!(self.status, Status::Idle) {
            if discard_unsolicited(io).is_err() {
                self.drop_link(now, io, counters);
                return serviced;
            }
            serviced.ready = true;
        }
        serviced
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
        let Some(last) = self.last_request.as_ref().map(|r| r.sent_at) else {
            return true;
        };
        (fresh_report && now >= last + self.period * 4 / 5)
            || now >= self.fallback_at(last_report_at)
    }

    /// When a request goes out without a report: 1.2 periods after the last
    /// request, and only once reports have stopped for a period (while they
    /// flow, the next one is waited for).
    fn fallback_at(&self, last_report_at: Duration) -> Duration {
        self.last_request.as_ref().map_or(Duration::ZERO, |last| {
            (last.sent_at + self.period * 6 / 5).max(last_report_at + self.period)
        })
    }

    /// The earliest time the client has something to do.
    pub(crate) fn next_wakeup(&self, last_report_at: Duration) -> Duration {
        match self.status {
            Status::Disconnected { retry_at } => retry_at,
            Status::Idle => self.fallback_at(last_report_at),
            Status::Awaiting { deadline } => deadline,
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
        self.reply_len = 0;
        if io
            .robotat_send(encode_pose_request(self.agent).as_bytes())
            .is_err()
        {
            self.drop_link(now, io, counters);
            return;
        }
        counters.requests += 1;
        self.last_request = Some(anchor);
        self.status = Status::Awaiting {
            deadline: now + self.timeout,
        };
    }

    fn schedule_reconnect(&mut self, now: Duration) {
        self.status = Status::Disconnected {
            retry_at: now + self.backoff,
        };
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
        self.schedule_reconnect(now);
    }

    /// Reads what has arrived of the reply; the reply once it is complete.
    fn receive_reply(
        &mut self,
        io: &mut impl RobotatLink,
        counters: &mut MocapCounters,
    ) -> io::Result<Option<Result<[f64; 7], PoseReplyError>>> {
        for _ in 0..MAX_READS {
            if self.reply_len == REPLY_CAPACITY {
                counters.malformed += 1;
                self.reply_len = 0;
                self.status = Status::Idle;
                return Ok(None);
            }
            let n = io.robotat_recv(&mut self.reply[self.reply_len..])?;
            if n == 0 {
                return Ok(None);
            }
            self.reply_len = (self.reply_len + n).min(REPLY_CAPACITY);
            match parse_first_pose(&self.reply[..self.reply_len]) {
                Err(PoseReplyError::Incomplete) => continue,
                outcome => {
                    self.reply_len = 0;
                    self.status = Status::Idle;
                    return Ok(Some(outcome.map(|(pose, _)| pose)));
                }
            }
        }
        Ok(None)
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
