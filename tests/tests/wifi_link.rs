//! The Wi-Fi link model (hil-runner/src/link.rs) as the trace shows it: per `network.profile`,
//! the delays of the pose requests and replies between the firmware and fake-robotat have the
//! distribution hil-runner/README.md ("Wi-Fi link model") promises — median and p95 within its
//! bands — and an ESP-IDF app's `esp_wifi_set_ps(WIFI_PS_NONE)` switches the link at run time,
//! on the virtual clock and on the real one (where fake-robotat's server and the run loop hold
//! each packet, hil-runner/src/realtime/wifi.rs).

use hil_runner::trace::{MocapRecord, TraceStep};
use hil_runner::{ClockKind, FirmwareTarget};
use rig_tests::{root, scenario};

/// The link's delays of each reply in a trace (ms): request (firmware → fake-robotat), reply
/// (fake-robotat → firmware), both with the run time of the request's arrival.
fn link_delays(trace: &[TraceStep]) -> Vec<(f64, f64, f64)> {
    trace
        .iter()
        .flat_map(|s| s.mocap.iter().map(move |m| (s.t, m)))
        .filter_map(|(t, m)| match m {
            MocapRecord::Reply {
                request_link_s: Some(up),
                reply_link_s: Some(down),
                ..
            } => Some((t, up * 1000.0, down * 1000.0)),
            _ => None,
        })
        .collect()
}

fn replies(trace: &[TraceStep]) -> usize {
    trace
        .iter()
        .flat_map(|s| &s.mocap)
        .filter(|m| matches!(m, MocapRecord::Reply { .. }))
        .count()
}

/// Median and 95th percentile.
fn median_p95(mut v: Vec<f64>) -> (f64, f64) {
    assert!(v.len() >= 20, "enough samples: {}", v.len());
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.95))
}

fn within(what: &str, v: f64, (lo, hi): (f64, f64)) {
    eprintln!("{what} = {v:.2} ms (band [{lo}, {hi}] ms)");
    assert!(
        (lo..=hi).contains(&v),
        "{what} = {v:.2} ms, documented band [{lo}, {hi}] ms"
    );
}

#[test]
fn ideal_network_adds_no_delay_and_records_none() {
    let out = scenario("route1", &["network.profile=ideal"])
        .run_full()
        .unwrap();
    assert_eq!(out.summary.network, "ideal");
    assert!(replies(&out.record.trace) > 50);
    assert!(
        link_delays(&out.record.trace).is_empty(),
        "no link fields on an ideal network"
    );
    let line = serde_json::to_string(&out.record.trace).unwrap();
    assert!(!line.contains("reply_link_s"));
    // the scenario says ideal: the same run as without the override
    let plain = scenario("route1", &[]).run().unwrap();
    assert_eq!(plain.cross_track_error_m, out.summary.cross_track_error_m);
}

#[test]
fn no_sleep_is_a_few_ms_each_way() {
    let out = scenario("route1", &["network.profile=esp32-no-sleep"])
        .run_full()
        .unwrap();
    assert_eq!(out.summary.network, "esp32-no-sleep");
    let d = link_delays(&out.record.trace);
    assert_eq!(
        d.len(),
        replies(&out.record.trace),
        "every reply carries it"
    );
    let (up_median, up_p95) = median_p95(d.iter().map(|x| x.1).collect());
    let (down_median, down_p95) = median_p95(d.iter().map(|x| x.2).collect());
    // a request queued behind a telemetry datagram of the same instant follows it (one radio)
    within("no-sleep request median", up_median, (2.5, 4.0));
    within("no-sleep request p95", up_p95, (3.9, 4.5));
    within("no-sleep reply median", down_median, (2.5, 3.5));
    within("no-sleep reply p95", down_p95, (3.9, 4.5));
    let line = serde_json::to_string(&out.record.trace).unwrap();
    assert!(line.contains("\"request_link_s\"") && line.contains("\"reply_link_s\""));
}

#[test]
fn modem_sleep_holds_replies_until_a_dtim_beacon() {
    let out = scenario("route1", &["network.profile=esp32-modem-sleep"])
        .run_full()
        .unwrap();
    let d = link_delays(&out.record.trace);
    assert_eq!(d.len(), replies(&out.record.trace));
    let (up_median, up_p95) = median_p95(d.iter().map(|x| x.1).collect());
    let (down_median, down_p95) = median_p95(d.iter().map(|x| x.2).collect());
    within("modem-sleep request median", up_median, (3.0, 5.5));
    within("modem-sleep request p95", up_p95, (5.0, 6.0));
    within("modem-sleep reply median", down_median, (35.0, 70.0));
    within("modem-sleep reply p95", down_p95, (85.0, 108.0));
    let longest = d.iter().map(|x| x.2).fold(0.0, f64::max);
    within("modem-sleep longest reply", longest, (85.0, 102.4 + 5.5));
    // a longer DTIM period stretches the wait (3 beacons: up to 307 ms)
    let out = scenario(
        "route1",
        &["network.profile=esp32-modem-sleep", "network.dtim_period=3"],
    )
    .run_full()
    .unwrap();
    let (median, p95) = median_p95(link_delays(&out.record.trace).iter().map(|x| x.2).collect());
    within("DTIM 3 reply median", median, (102.4, 307.2));
    within("DTIM 3 reply p95", p95, (205.0, 307.2 + 5.5));
    // an awake window after each packet lets replies to the station's requests through
    let out = scenario(
        "route1",
        &[
            "network.profile=esp32-modem-sleep",
            "network.awake_after_packet_ms=50",
        ],
    )
    .run_full()
    .unwrap();
    let (median, p95) = median_p95(link_delays(&out.record.trace).iter().map(|x| x.2).collect());
    // most replies go straight on; one queued at the AP behind a waypoint that came while the
    // station dozed waits with it for the beacon
    within("awake window reply median", median, (2.0, 5.0));
    within("awake window reply p95", p95, (2.0, 102.4 + 5.5));
}

/// The round-trip medians the wifi_ps app timed itself (ms): in modem sleep, after
/// `WIFI_PS_NONE`.
fn app_round_trips(console: &str) -> (f64, f64) {
    let line = console
        .lines()
        .find_map(|l| l.strip_prefix("round trip median: modem sleep "))
        .unwrap_or_else(|| panic!("no round-trip line: {console}"));
    let us: Vec<f64> = line
        .split(|c: char| !c.is_ascii_digit() && c != '-')
        .filter_map(|w| w.parse().ok())
        .collect();
    let [sleeping, awake] = us[..] else {
        panic!("two medians in {line:?}");
    };
    (sleeping / 1000.0, awake / 1000.0)
}

/// The wifi_ps app on `clock`: it switches the link at its 30th request, the trace's link
/// times follow the switch, and the round trips the app timed itself do too (what the
/// firmware meets, not only what the rig wrote down). `switch_window`: when the switch may be
/// seen (s); `awake_round_trip`: the band of the app's median after it (ms).
fn app_switches_the_link(
    clock: ClockKind,
    switch_window: std::ops::Range<f64>,
    awake_round_trip: (f64, f64),
) {
    let app = FirmwareTarget::Idf(root().join("idf-host/tests/apps/wifi_ps"));
    // 60 requests from 0.5 s; the run ends before the 2 s of silence after them would be a hang.
    // No greeting: the test app does one recv per request without draining (the greeting would
    // make it read each reply a request late, and the link's timing is what it measures)
    let out = scenario("idf-route1", &["duration=7.0", "mocap.greeting=false"])
        .firmware(app)
        .clock(clock)
        .run_full()
        .unwrap();
    assert!(out.summary.firmware_failure.is_none(), "{:?}", out.summary);
    // the profile the link started with (the app switches it later)
    assert_eq!(out.summary.network, "esp32-modem-sleep");
    let switched: Vec<f64> = out
        .record
        .trace
        .iter()
        .filter(|s| {
            s.events
                .iter()
                .any(|e| e.contains("WIFI_PS_NONE; the link follows it"))
        })
        .map(|s| s.t)
        .collect();
    assert_eq!(switched.len(), 1, "one switch: {switched:?}");
    let at = switched[0];
    // request 30 of one per 100 ms from t = 0.5 s
    assert!(switch_window.contains(&at), "switched at {at}");
    let d = link_delays(&out.record.trace);
    let before: Vec<f64> = d.iter().filter(|x| x.0 < at).map(|x| x.2).collect();
    let after: Vec<f64> = d.iter().filter(|x| x.0 > at).map(|x| x.2).collect();
    // the app sends its next request right after it read a reply: its requests lock to the
    // beacons, just after one, and each reply waits for most of an interval
    let (median, p95) = median_p95(before);
    within(
        "app in modem sleep: reply median",
        median,
        (35.0, 102.4 + 5.5),
    );
    within("app in modem sleep: reply p95", p95, (85.0, 102.4 + 5.5));
    let (median, p95) = median_p95(after);
    within("app after WIFI_PS_NONE: reply median", median, (2.5, 3.5));
    within("app after WIFI_PS_NONE: reply p95", p95, (3.9, 4.5));
    let console = out.record.console.clone().unwrap_or_default();
    assert!(
        console.contains("esp_wifi_set_ps(WIFI_PS_NONE) = 0"),
        "{console}"
    );
    assert!(
        console.contains("invalid mode: 258"),
        "ESP_ERR_INVALID_ARG: {console}"
    );
    // each way takes 1.5–4.5 ms awake; asleep, the reply waits for a beacon
    let (sleeping, awake) = app_round_trips(&console);
    within(
        "app's own round trip in modem sleep",
        sleeping,
        (35.0, 150.0),
    );
    within(
        "app's own round trip after WIFI_PS_NONE",
        awake,
        awake_round_trip,
    );
}

#[test]
fn an_apps_wifi_ps_none_switches_the_link() {
    app_switches_the_link(ClockKind::Virtual, 3.3..3.7, (3.0, 9.0));
}

#[test]
fn an_apps_wifi_ps_none_switches_the_link_on_the_real_clock() {
    let _turn = realtime_turn::take();
    // the lower bound is the link's (loopback alone answers in well under 1 ms); above it,
    // room for a loaded machine's scheduling
    app_switches_the_link(ClockKind::Real, 3.2..4.5, (3.0, 40.0));
}

#[test]
fn a_reference_scenario_on_an_ideal_network_is_explicit_and_idf_ones_sleep() {
    for name in ["route1", "route2", "route3", "faulted-route1"] {
        let s = scenario(name, &[]);
        assert_eq!(
            s.file.network.profile,
            Some(hil_runner::link::Profile::Ideal),
            "{name}"
        );
    }
    for name in ["idf-route1", "idf-route2", "idf-route3"] {
        let s = scenario(name, &[]);
        assert_eq!(
            s.file.network.profile,
            Some(hil_runner::link::Profile::Esp32ModemSleep),
            "{name}"
        );
    }
}
