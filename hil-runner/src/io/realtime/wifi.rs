//! The Wi-Fi link on the real clock: the virtual clock's model ([`WifiLink`]) between a
//! host-run firmware's real sockets and the rig, so `exec:` and `idf:` runs on the real clock
//! meet the same radio as on the virtual one.
//!
//! - Pose requests and replies: fake-robotat's server holds each read until the model says it
//!   reaches the server, and each reply until it reaches the firmware ([`RealLink`] is its
//!   [`ClientLink`]); the link times of every reply go into the trace as on the virtual clock.
//! - Waypoints: the run loop holds each write in flight ([`crate::model::link::InFlight`]) until
//!   it arrives, to the loop's tick.
//! - Telemetry: the monitor's reader thread puts each datagram on the link as it comes
//!   ([`super::servers::TelemetryMonitor`]).
//! - An ESP-IDF app's `esp_wifi_set_ps(mode)` reaches the link over a loopback datagram
//!   ([`PowerSaveSocket`], the address in [`WIFI_PS_ENV`]).
//!
//! On the bench the radio is the real one: no model ([`RealLink::for_run`]).

use std::collections::VecDeque;
use std::net::{SocketAddr, UdpSocket};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use fake_robotat::link::{ClientLink, Passage};
use idf_host::vclock::WifiPs;

use crate::model::link::{Direction, WifiLink};
use crate::model::setup::Setup;
use crate::model::trace::MocapRecord;

/// The variable that tells a host-built ESP-IDF app where to report `esp_wifi_set_ps`
/// (`127.0.0.1:PORT`; one datagram, the mode's byte).
pub const WIFI_PS_ENV: &str = "HIL_WIFI_PS_ADDR";

/// Reply link records kept for the run loop at most (it takes them every tick).
const MAX_UNRECORDED: usize = 4096;

/// What the link did to one pose reply and its request.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ReplyLink {
    /// When the request reached fake-robotat (its journal's time for the reply).
    request_at: Duration,
    request_link: Duration,
    reply_link: Duration,
}

/// The model on the real clock, shared by fake-robotat's server thread and the run loop.
pub struct RealLink {
    link: WifiLink,
    replies: VecDeque<ReplyLink>,
}

/// A [`RealLink`] to share.
pub type SharedRealLink = Arc<Mutex<RealLink>>;

impl RealLink {
    pub fn new(link: WifiLink) -> RealLink {
        RealLink {
            link,
            replies: VecDeque::new(),
        }
    }

    /// The link of a real-clock run: the scenario's model for a host-run firmware (an ideal
    /// network delays nothing); `None` on the bench, whose radio is real.
    pub fn for_run(setup: &Setup, bench: bool) -> Option<SharedRealLink> {
        (!bench).then(|| {
            Arc::new(Mutex::new(RealLink::new(WifiLink::new(
                setup.link,
                setup.seeds.link,
            ))))
        })
    }

    /// When a packet sent at `sent` in direction `dir` arrives (waypoints, telemetry).
    pub fn arrival(&mut self, sent: Duration, dir: Direction) -> Duration {
        self.link.arrival(sent, dir)
    }

    /// The app called `esp_wifi_set_ps(mode)`: the event that says what the link did.
    pub fn follow_app(&mut self, mode: WifiPs) -> String {
        self.link.follow_app(mode)
    }

    /// The reply the journal recorded at `at` (a request's arrival at fake-robotat) gets the
    /// link's times for it. Every reply is recorded here under fake-robotat's core lock, in
    /// the journal's order, before the journal can be read.
    pub fn annotate(&mut self, at: Duration, record: Option<&mut MocapRecord>) {
        while self.replies.front().is_some_and(|r| r.request_at < at) {
            self.replies.pop_front();
        }
        if self.replies.front().is_some_and(|r| r.request_at == at) {
            let r = self.replies.pop_front().expect("front exists");
            if let Some(record) = record {
                record.set_link_times(r.request_link, r.reply_link);
            }
        }
    }
}

impl ClientLink for RealLink {
    fn request_arrival(&mut self, read_at: Duration) -> Duration {
        self.link.arrival(read_at, Direction::Uplink)
    }

    fn reply_arrival(&mut self, request: Passage, send_at: Duration) -> Duration {
        let at = self.link.arrival(send_at, Direction::Downlink);
        if self.link.power_save().is_none() {
            // an ideal network: no link times, as on the virtual clock
            return at;
        }
        if self.replies.len() == MAX_UNRECORDED {
            self.replies.pop_front();
        }
        self.replies.push_back(ReplyLink {
            request_at: request.arrival,
            request_link: request.arrival.saturating_sub(request.read_at),
            reply_link: at.saturating_sub(send_at),
        });
        at
    }
}

/// The loopback socket an ESP-IDF app reports `esp_wifi_set_ps` to.
pub struct PowerSaveSocket {
    socket: UdpSocket,
}

impl PowerSaveSocket {
    /// Binds 127.0.0.1:0 (non-blocking).
    pub fn bind() -> std::io::Result<PowerSaveSocket> {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_nonblocking(true)?;
        Ok(PowerSaveSocket { socket })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The modes reported since the last call, in order; an event for each datagram that is
    /// not one mode's byte.
    pub fn receive(&self, events: &mut Vec<String>) -> Vec<WifiPs> {
        let mut modes = Vec::new();
        let mut datagram = [0u8; 16];
        for _ in 0..16 {
            let Ok((n, _)) = self.socket.recv_from(&mut datagram) else {
                break;
            };
            match (n, WifiPs::from_code(datagram[0])) {
                (1, Some(mode)) => modes.push(mode),
                _ => events.push(format!(
                    "wifi: undecodable power-save report ({n} bytes: {:02x?})",
                    &datagram[..n.min(datagram.len())]
                )),
            }
        }
        modes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::link::{LinkConfig, Profile};
    use crate::model::trace::MocapBody;

    fn modem_sleep() -> RealLink {
        RealLink::new(WifiLink::new(
            LinkConfig {
                profile: Profile::Esp32ModemSleep,
                ..LinkConfig::default()
            },
            7,
        ))
    }

    fn reply() -> MocapRecord {
        MocapRecord::Reply {
            bodies: Vec::<MocapBody>::new(),
            latency_s: 0.0,
            request_link_s: None,
            reply_link_s: None,
        }
    }

    fn link_times(r: &MocapRecord) -> Option<(f64, f64)> {
        match r {
            MocapRecord::Reply {
                request_link_s: Some(a),
                reply_link_s: Some(b),
                ..
            } => Some((*a, *b)),
            _ => None,
        }
    }

    #[test]
    fn each_reply_gets_the_times_of_its_own_request() {
        let mut link = modem_sleep();
        let ms = Duration::from_millis;
        let first = link.request_arrival(ms(100));
        let second = link.request_arrival(ms(200));
        assert!(first > ms(100) && second > ms(200));
        let at_first = link.reply_arrival(
            Passage {
                read_at: ms(100),
                arrival: first,
            },
            first,
        );
        let at_second = link.reply_arrival(
            Passage {
                read_at: ms(200),
                arrival: second,
            },
            second + ms(10),
        );
        assert!(at_first >= first && at_second >= second + ms(10));
        // the first request's reply was never journalled (say, a connection reset): skipped
        let mut record = reply();
        link.annotate(second, Some(&mut record));
        let (up, down) = link_times(&record).expect("annotated");
        assert!((up - (second - ms(200)).as_secs_f64()).abs() < 1e-12);
        assert!((down - (at_second - second - ms(10)).as_secs_f64()).abs() < 1e-12);
        // nothing is left to give
        let mut again = reply();
        link.annotate(second, Some(&mut again));
        assert_eq!(link_times(&again), None);
    }

    #[test]
    fn a_reply_recorded_later_is_not_given_away_early() {
        let mut link = modem_sleep();
        let t = Duration::from_millis(300);
        let arrival = link.request_arrival(t);
        link.reply_arrival(
            Passage {
                read_at: t,
                arrival,
            },
            arrival,
        );
        let mut earlier = reply();
        link.annotate(arrival - Duration::from_millis(1), Some(&mut earlier));
        assert_eq!(link_times(&earlier), None);
        let mut its_own = reply();
        link.annotate(arrival, Some(&mut its_own));
        assert!(link_times(&its_own).is_some());
    }

    #[test]
    fn an_ideal_network_delays_nothing_and_records_nothing() {
        let mut link = RealLink::new(WifiLink::new(LinkConfig::default(), 7));
        let t = Duration::from_millis(40);
        assert_eq!(link.request_arrival(t), t);
        let passage = Passage {
            read_at: t,
            arrival: t,
        };
        assert_eq!(link.reply_arrival(passage, t), t);
        assert_eq!(link.arrival(t, Direction::Downlink), t);
        assert!(link.replies.is_empty());
    }

    #[test]
    fn a_host_run_firmware_gets_the_scenarios_link_the_bench_none() {
        let scenario = crate::model::scenario::Scenario::builtin("idf-route1").unwrap();
        let setup = Setup::resolve(&scenario).unwrap();
        let link = RealLink::for_run(&setup, false).expect("a link for a host-run app");
        let power_save = link.lock().unwrap().link.power_save();
        assert_eq!(power_save, Some(crate::model::link::PowerSave::MinModem));
        assert!(RealLink::for_run(&setup, true).is_none());
    }

    #[test]
    fn the_link_follows_the_apps_power_save() {
        let mut link = modem_sleep();
        let event = link.follow_app(WifiPs::None);
        assert!(
            event.contains("WIFI_PS_NONE; the link follows it"),
            "{event}"
        );
        // awake now: a reply goes straight on, no beacon to wait for
        let t = Duration::from_millis(500);
        let at = link.arrival(t, Direction::Downlink);
        assert!(at - t <= Duration::from_micros(4500), "{:?}", at - t);
        assert!(link.follow_app(WifiPs::None).contains("(unchanged)"));
    }

    #[test]
    fn the_record_is_bounded() {
        let mut link = modem_sleep();
        for k in 0..(MAX_UNRECORDED as u64 + 10) {
            let t = Duration::from_millis(k);
            link.reply_arrival(
                Passage {
                    read_at: t,
                    arrival: t,
                },
                t,
            );
        }
        assert_eq!(link.replies.len(), MAX_UNRECORDED);
    }

    #[test]
    fn power_save_reports_are_read_and_garbage_is_named() {
        let socket = PowerSaveSocket::bind().unwrap();
        let to = socket.local_addr().unwrap();
        let app = UdpSocket::bind("127.0.0.1:0").unwrap();
        app.send_to(&[0], to).unwrap();
        app.send_to(&[9], to).unwrap();
        app.send_to(&[2, 2], to).unwrap();
        app.send_to(&[1], to).unwrap();
        let mut modes = Vec::new();
        let mut events = Vec::new();
        // loopback datagrams are queued on send; read until all four are in (bounded)
        for _ in 0..1000 {
            modes.extend(socket.receive(&mut events));
            if modes.len() + events.len() == 4 {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        assert_eq!(modes, vec![WifiPs::None, WifiPs::MinModem]);
        assert_eq!(events.len(), 2, "{events:?}");
        assert!(events[0].contains("undecodable"), "{events:?}");
    }
}
