//! The links between a controller (the firmware, or the remote PC) and the rig: the one
//! place where the delay of a packet between them is modelled (ARCHITECTURE principle 8).
//!
//! - [`WifiLink`]: the firmware's ESP32 station and the lab's access point (behind it the
//!   Robotat server, the route sender and the monitor PC). The plant ([`crate::model::plant`])
//!   passes every packet between the firmware and the rig through it — Robotat requests
//!   and replies, waypoints, telemetry — for the in-process reference firmware and ESP-IDF
//!   apps alike, on the virtual clock; on the real clock fake-robotat's server and the run
//!   loop do ([`crate::io::realtime::wifi`]).
//! - [`FixedDelay`]: the remote PC's wheel commands to the robot (`remote.command_latency_ms`),
//!   on either clock ([`crate::model::remote::RemotePc`]).
//! - [`InFlight`]: the packets on their way, each with its arrival, that the plant, the
//!   real-time loop and the PC hand on when their time comes.
//!
//! Sans-IO and seeded: [`WifiLink::arrival`] takes when a packet was sent and which way it
//! goes and returns when it arrives; nothing here owns a socket or a clock. What is not a
//! link stays with its part: fake-robotat's own reply latency (`faults.robotat`, request in
//! → reply out) is the server's, the PC's `pose_read_ms` is when it reads
//! ([`crate::model::remote::PcSchedule`]). On the bench the radio is the real one and no model
//! applies.
//!
//! The profiles (figures and sources: hil-runner/README.md, "Wi-Fi link model"):
//!
//! - [`Profile::Ideal`]: no delay at all, no draws (the rig before this model).
//! - [`Profile::Esp32NoSleep`] (`WIFI_PS_NONE`): the radio is always on; each packet takes
//!   [`NO_SLEEP_MS`] each way, drawn uniformly.
//! - [`Profile::Esp32ModemSleep`] (`WIFI_PS_MIN_MODEM`, ESP-IDF's default for a station):
//!   uplink packets wake the radio and go out after [`UPLINK_MS`]; downlink packets reach the
//!   access point after [`AP_MS`] and wait there (the AP buffers unicast frames for a dozing
//!   station) until the station wakes for the next DTIM beacon, then take [`WAKE_MS`] more
//!   (beacon, TIM, the station's poll, the frame). `WIFI_PS_MAX_MODEM` wakes every
//!   [`MAX_MODEM_LISTEN_INTERVAL`] beacons instead. The beacons' phase against the run's
//!   clock is drawn once per run.
//!
//! With `network.awake_after_packet_ms` > 0 the station stays awake that long after each
//! packet it sends or receives (ESP-IDF's `CONFIG_ESP_WIFI_SLP_DEFAULT_MIN_ACTIVE_TIME`, applied
//! when `CONFIG_ESP_WIFI_SLP_IRAM_OPT` is set); a downlink packet reaching the AP inside that
//! window goes straight on. Default 0: the station dozes again at once.
//!
//! Packets in one direction keep their order (one radio, one AP queue): an arrival is never
//! earlier than the previous one in the same direction.

use std::collections::VecDeque;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One way through the radio and the station's stack, always-on radio (ms, uniform).
pub const NO_SLEEP_MS: (f64, f64) = (1.5, 4.5);
/// Uplink in modem sleep: the radio wakes to transmit, then the frame goes as with the radio
/// on (ms, uniform).
pub const UPLINK_MS: (f64, f64) = (2.0, 6.0);
/// Downlink: from the rig to the access point's buffer (wired LAN and the AP, ms, uniform).
pub const AP_MS: (f64, f64) = (0.5, 1.5);
/// Downlink in modem sleep: from the station's wake-up at a DTIM beacon to the frame in its
/// stack (beacon, TIM, the station's poll, the frame; ms, uniform).
pub const WAKE_MS: (f64, f64) = (1.0, 4.0);
/// Beacons between wake-ups in `WIFI_PS_MAX_MODEM` (ESP-IDF's `listen_interval` default, 3).
pub const MAX_MODEM_LISTEN_INTERVAL: u32 = 3;

/// Which way a packet goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the firmware to the rig (pose requests, telemetry).
    Uplink,
    /// From the rig to the firmware (pose replies, waypoints).
    Downlink,
}

/// `network.profile`: what the station's Wi-Fi does to each packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Profile {
    /// No latency: the rig's network as it was (the reference firmware's scenarios).
    #[serde(rename = "ideal")]
    Ideal,
    /// ESP-IDF's default station power save (`WIFI_PS_MIN_MODEM`): downlink waits for the
    /// next DTIM beacon.
    #[serde(rename = "esp32-modem-sleep")]
    Esp32ModemSleep,
    /// `esp_wifi_set_ps(WIFI_PS_NONE)`: a few ms each way.
    #[serde(rename = "esp32-no-sleep")]
    Esp32NoSleep,
}

impl Profile {
    /// The name a scenario spells.
    pub fn name(self) -> &'static str {
        match self {
            Profile::Ideal => "ideal",
            Profile::Esp32ModemSleep => "esp32-modem-sleep",
            Profile::Esp32NoSleep => "esp32-no-sleep",
        }
    }
}

/// The station's power-save mode as the app set it (`esp_wifi_set_ps`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PowerSave {
    /// `WIFI_PS_NONE`.
    None,
    /// `WIFI_PS_MIN_MODEM`: wakes at every DTIM beacon.
    MinModem,
    /// `WIFI_PS_MAX_MODEM`: wakes every [`MAX_MODEM_LISTEN_INTERVAL`] beacons.
    MaxModem,
}

/// The `[network]` section: the profile and the access point's beacon timing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetworkSection {
    /// Default: `esp32-modem-sleep` for ESP-IDF apps, `exec:` and bench runs, `ideal` for the
    /// reference firmware.
    pub profile: Option<Profile>,
    /// The AP's beacon interval (ms): 100 TU = 102.4 ms, the usual default.
    pub beacon_interval_ms: f64,
    /// Beacons per DTIM (the AP's DTIM period); a modem-sleeping station wakes at each DTIM.
    pub dtim_period: u32,
    /// How long a modem-sleeping station stays awake after a packet it sent or received (ms).
    pub awake_after_packet_ms: f64,
}

impl Default for NetworkSection {
    fn default() -> Self {
        NetworkSection {
            profile: None,
            beacon_interval_ms: 102.4,
            dtim_period: 1,
            awake_after_packet_ms: 0.0,
        }
    }
}

/// The link's configuration, resolved for a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkConfig {
    pub profile: Profile,
    pub beacon_interval: Duration,
    pub dtim_period: u32,
    pub awake_after_packet: Duration,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            profile: Profile::Ideal,
            beacon_interval: Duration::from_micros(102_400),
            dtim_period: 1,
            awake_after_packet: Duration::ZERO,
        }
    }
}

/// The station's link to the access point: when each packet arrives.
pub struct WifiLink {
    config: LinkConfig,
    /// What the radio does now: `None` for the ideal network.
    mode: Option<PowerSave>,
    rng: ChaCha8Rng,
    /// Time of the first beacon (within one beacon interval of t = 0).
    beacon_phase: Duration,
    last_uplink: Duration,
    last_downlink: Duration,
    /// A modem-sleeping station is awake until then (its last packet plus the awake window).
    awake_until: Option<Duration>,
}

impl WifiLink {
    /// A link with `config`, drawing from its own stream seeded with `seed`
    /// ([`crate::model::seeds::Seeds::link`]).
    pub fn new(config: LinkConfig, seed: u64) -> WifiLink {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let interval = config.beacon_interval.as_secs_f64();
        let beacon_phase = Duration::from_secs_f64(rng.random_range(0.0..interval.max(1e-9)));
        WifiLink {
            config,
            mode: match config.profile {
                Profile::Ideal => None,
                Profile::Esp32ModemSleep => Some(PowerSave::MinModem),
                Profile::Esp32NoSleep => Some(PowerSave::None),
            },
            rng,
            beacon_phase,
            last_uplink: Duration::ZERO,
            last_downlink: Duration::ZERO,
            awake_until: None,
        }
    }

    /// The profile the link started with.
    pub fn profile(&self) -> Profile {
        self.config.profile
    }

    /// The radio's power-save mode now (`None`: ideal network).
    pub fn power_save(&self) -> Option<PowerSave> {
        self.mode
    }

    /// The app called `esp_wifi_set_ps(mode)`. Returns whether the link changed: the ideal
    /// network models no radio and stays ideal.
    pub fn set_power_save(&mut self, mode: PowerSave) -> bool {
        match self.mode {
            None => false,
            Some(now) => {
                self.mode = Some(mode);
                now != mode
            }
        }
    }

    /// The app called `esp_wifi_set_ps(mode)`: the link follows it (an ideal network stays
    /// ideal); the event that says what it did.
    pub fn follow_app(&mut self, mode: idf_host::vclock::WifiPs) -> String {
        use idf_host::vclock::WifiPs;
        let (to, name) = match mode {
            WifiPs::None => (PowerSave::None, "WIFI_PS_NONE"),
            WifiPs::MinModem => (PowerSave::MinModem, "WIFI_PS_MIN_MODEM"),
            WifiPs::MaxModem => (PowerSave::MaxModem, "WIFI_PS_MAX_MODEM"),
        };
        if self.set_power_save(to) {
            format!("wifi: firmware set {name}; the link follows it")
        } else if self.power_save().is_none() {
            format!(
                "wifi: firmware set {name}; the network is ideal (network.profile) and stays so"
            )
        } else {
            format!("wifi: firmware set {name} (unchanged)")
        }
    }

    /// When a packet sent at `sent` in direction `dir` arrives.
    pub fn arrival(&mut self, sent: Duration, dir: Direction) -> Duration {
        let Some(mode) = self.mode else {
            return sent;
        };
        let at = match (mode, dir) {
            (PowerSave::None, _) => sent + self.draw(NO_SLEEP_MS),
            (_, Direction::Uplink) => {
                let at = sent + self.draw(UPLINK_MS);
                self.stay_awake(sent);
                at
            }
            (PowerSave::MinModem | PowerSave::MaxModem, Direction::Downlink) => {
                let buffered = sent + self.draw(AP_MS);
                let every = match mode {
                    PowerSave::MaxModem => MAX_MODEM_LISTEN_INTERVAL,
                    _ => self.config.dtim_period,
                };
                let at = if self.awake_until.is_some_and(|until| buffered <= until) {
                    buffered + self.draw(NO_SLEEP_MS)
                } else {
                    self.next_wake(buffered, every) + self.draw(WAKE_MS)
                };
                self.stay_awake(at);
                at
            }
        };
        let last = match dir {
            Direction::Uplink => &mut self.last_uplink,
            Direction::Downlink => &mut self.last_downlink,
        };
        *last = at.max(*last);
        *last
    }

    /// The station handled a packet at `t`: awake for the window after it, if it has one.
    fn stay_awake(&mut self, t: Duration) {
        let window = self.config.awake_after_packet;
        if !window.is_zero() {
            let until = t + window;
            self.awake_until = Some(self.awake_until.map_or(until, |u| u.max(until)));
        }
    }

    /// The first wake-up beacon (every `every` beacons from the first) at or after `t`.
    fn next_wake(&self, t: Duration, every: u32) -> Duration {
        let period = self.config.beacon_interval * every.max(1);
        let Some(since) = t.checked_sub(self.beacon_phase) else {
            return self.beacon_phase;
        };
        let n = since.as_nanos().div_ceil(period.as_nanos().max(1));
        self.beacon_phase + Duration::from_nanos((n * period.as_nanos()) as u64)
    }

    fn draw(&mut self, (lo, hi): (f64, f64)) -> Duration {
        Duration::from_secs_f64(self.rng.random_range(lo..hi) / 1000.0)
    }
}

/// Packets on their way across a link, each with when it arrives, handed on in the order
/// they arrive (a packet arriving at the same instant as another goes after it).
#[derive(Debug)]
pub struct InFlight<T> {
    packets: VecDeque<(Duration, T)>,
}

impl<T> Default for InFlight<T> {
    fn default() -> Self {
        InFlight {
            packets: VecDeque::new(),
        }
    }
}

impl<T> InFlight<T> {
    pub fn new() -> InFlight<T> {
        InFlight::default()
    }

    /// `packet` arrives at `at`.
    pub fn send(&mut self, at: Duration, packet: T) {
        let i = self.packets.partition_point(|(t, _)| *t <= at);
        self.packets.insert(i, (at, packet));
    }

    /// Packets on their way.
    pub fn len(&self) -> usize {
        self.packets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.packets.is_empty()
    }

    /// When the next packet arrives.
    pub fn next_arrival(&self) -> Option<Duration> {
        self.packets.front().map(|(t, _)| *t)
    }

    /// The next packet that has arrived by `now`, if any: call until `None`.
    pub fn arrived(&mut self, now: Duration) -> Option<T> {
        if self.next_arrival()? > now {
            return None;
        }
        self.packets.pop_front().map(|(_, p)| p)
    }

    /// Forgets every packet (the connection they were on is gone).
    pub fn clear(&mut self) {
        self.packets.clear();
    }
}

/// A path with one fixed delay: the remote PC's wheel commands to the robot
/// (`remote.command_latency_ms`: TCP to the agent port, Wi-Fi, the robot's serial link).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FixedDelay(pub Duration);

impl FixedDelay {
    /// When a packet sent at `sent` arrives.
    pub fn arrival(&self, sent: Duration) -> Duration {
        sent + self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(profile: Profile) -> WifiLink {
        WifiLink::new(
            LinkConfig {
                profile,
                ..LinkConfig::default()
            },
            7,
        )
    }

    fn ms(d: Duration) -> f64 {
        d.as_secs_f64() * 1000.0
    }

    /// Delays (ms) of `n` packets sent every 107 ms (to sweep the beacon phase), from the
    /// last arrival on.
    fn delays(link: &mut WifiLink, dir: Direction, n: u64) -> Vec<f64> {
        let from = link.last_uplink.max(link.last_downlink);
        let mut out: Vec<f64> = (1..=n)
            .map(|k| {
                let sent = from + Duration::from_millis(k * 107);
                ms(link.arrival(sent, dir) - sent)
            })
            .collect();
        out.sort_by(f64::total_cmp);
        out
    }

    #[test]
    fn ideal_delays_nothing() {
        let mut l = link(Profile::Ideal);
        let t = Duration::from_millis(1234);
        assert_eq!(l.arrival(t, Direction::Uplink), t);
        assert_eq!(l.arrival(t, Direction::Downlink), t);
        assert!(!l.set_power_save(PowerSave::None), "ideal stays ideal");
        assert_eq!(l.arrival(t, Direction::Downlink), t);
    }

    #[test]
    fn no_sleep_is_a_few_ms_each_way() {
        let mut l = link(Profile::Esp32NoSleep);
        for dir in [Direction::Uplink, Direction::Downlink] {
            let d = delays(&mut l, dir, 500);
            assert!(
                d[0] >= NO_SLEEP_MS.0 && d[499] <= NO_SLEEP_MS.1,
                "{dir:?}: {d:?}"
            );
        }
    }

    #[test]
    fn modem_sleep_holds_downlink_until_a_beacon() {
        let mut l = link(Profile::Esp32ModemSleep);
        let down = delays(&mut l, Direction::Downlink, 1000);
        let median = down[500];
        // uniform over one beacon interval, plus the AP and the wake-up
        assert!((40.0..65.0).contains(&median), "median {median}");
        assert!(
            down[950] > 90.0 && down[999] <= 102.4 + 1.5 + 4.0,
            "{down:?}"
        );
        // every arrival is a wake-up plus the retrieval: on the beacon grid
        let up = delays(&mut l, Direction::Uplink, 500);
        assert!(up[0] >= UPLINK_MS.0 && up[499] <= UPLINK_MS.1, "{up:?}");
    }

    #[test]
    fn arrivals_lie_on_the_beacon_grid() {
        let mut l = link(Profile::Esp32ModemSleep);
        let beacon = 0.1024;
        let phase = l.beacon_phase.as_secs_f64();
        for k in 0..200u64 {
            let sent = Duration::from_micros(k * 33_333);
            let at = l.arrival(sent, Direction::Downlink).as_secs_f64();
            let after_beacon = ((at - phase) % beacon) * 1000.0;
            assert!(
                (WAKE_MS.0 - 1e-6..=WAKE_MS.1 + 1e-6).contains(&after_beacon),
                "{at} is {after_beacon} ms after a beacon"
            );
        }
    }

    #[test]
    fn dtim_period_and_max_modem_stretch_the_wait() {
        let mut dtim3 = WifiLink::new(
            LinkConfig {
                profile: Profile::Esp32ModemSleep,
                dtim_period: 3,
                ..LinkConfig::default()
            },
            7,
        );
        let d = delays(&mut dtim3, Direction::Downlink, 1000);
        assert!(d[500] > 120.0 && d[999] <= 3.0 * 102.4 + 5.5, "{}", d[500]);
        let mut l = link(Profile::Esp32ModemSleep);
        assert!(l.set_power_save(PowerSave::MaxModem));
        let d = delays(&mut l, Direction::Downlink, 1000);
        assert!(d[500] > 120.0, "{}", d[500]);
        assert!(l.set_power_save(PowerSave::None));
        let d = delays(&mut l, Direction::Downlink, 100);
        assert!(d[99] <= NO_SLEEP_MS.1 + 1e-9, "WIFI_PS_NONE: {d:?}");
    }

    #[test]
    fn an_awake_window_lets_a_prompt_reply_through() {
        let mut l = WifiLink::new(
            LinkConfig {
                profile: Profile::Esp32ModemSleep,
                awake_after_packet: Duration::from_millis(50),
                ..LinkConfig::default()
            },
            7,
        );
        for k in 1..=200u64 {
            let sent = Duration::from_millis(k * 107);
            let request = l.arrival(sent, Direction::Uplink);
            // the server answers 1 ms after the request arrived: inside the window
            let reply_sent = request + Duration::from_millis(1);
            let reply = ms(l.arrival(reply_sent, Direction::Downlink) - reply_sent);
            assert!(reply <= AP_MS.1 + NO_SLEEP_MS.1, "reply {k}: {reply} ms");
        }
        // a packet from the rig long after the station's last one waits for a beacon
        let late = Duration::from_secs(100);
        let d = ms(l.arrival(late, Direction::Downlink) - late);
        assert!(d >= AP_MS.0 + WAKE_MS.0, "{d}");
    }

    #[test]
    fn order_is_kept_and_the_seed_decides() {
        let mut a = link(Profile::Esp32ModemSleep);
        let mut b = link(Profile::Esp32ModemSleep);
        let mut last = Duration::ZERO;
        for k in 0..300u64 {
            let sent = Duration::from_millis(k * 3);
            let at = a.arrival(sent, Direction::Downlink);
            assert!(at >= last, "order kept");
            last = at;
            assert_eq!(
                b.arrival(sent, Direction::Downlink),
                at,
                "same seed, same run"
            );
        }
        let mut c = WifiLink::new(
            LinkConfig {
                profile: Profile::Esp32ModemSleep,
                ..LinkConfig::default()
            },
            8,
        );
        let t = Duration::from_secs(1);
        let mut a = link(Profile::Esp32ModemSleep);
        assert_ne!(
            a.arrival(t, Direction::Downlink),
            c.arrival(t, Direction::Downlink)
        );
    }

    #[test]
    fn in_flight_hands_on_in_arrival_order() {
        let mut q = InFlight::new();
        let ms = Duration::from_millis;
        q.send(ms(5), "b");
        q.send(ms(3), "a");
        q.send(ms(5), "c");
        assert_eq!(q.next_arrival(), Some(ms(3)));
        assert_eq!(q.arrived(ms(2)), None);
        assert_eq!(q.arrived(ms(5)), Some("a"));
        assert_eq!(q.arrived(ms(5)), Some("b"));
        assert_eq!(q.arrived(ms(5)), Some("c"));
        assert_eq!(q.arrived(ms(9)), None);
        q.send(ms(7), "d");
        q.clear();
        assert_eq!(q.next_arrival(), None);
        assert_eq!(FixedDelay(ms(50)).arrival(ms(10)), ms(60));
    }
}
