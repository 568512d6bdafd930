//! Soft-AP (tests/apps/softap) on both clocks: ESP-IDF's `wifi_ap_config_t`, the event structs'
//! layout, AP_START with the chip's mode line and esp_netif's DHCP server line, the AP's address,
//! what `esp_wifi_set_config` refuses, AP_STOP, no station ever joining; then APSTA.

mod common;

use std::time::Duration;

const EXPECTED: &[&str] = &[
    // ESP-IDF's layout: mac[6], aid, is_mesh_child (, reason)
    "layout: staconnected 8 (aid at 6), stadisconnected 10 (reason at 8)",
    "password of 5: ESP_ERR_WIFI_PASSWORD",
    "channel 14: ESP_ERR_INVALID_ARG",
    "set config: ESP_OK",
    "I (0) wifi:mode : softAP (24:0a:c4:00:01:11)",
    // the default handler's (registered first) line, then the app's handler
    "I (0) esp_netif_lwip: DHCP server started on interface WIFI_AP_DEF with IP: 192.168.4.1",
    "0 event AP_START",
    "start: ESP_OK",
    "ap ip 192.168.4.1 gw 192.168.4.1 mask 255.255.255.0",
    "ssid robotat-ap channel 6 max 4 idle 292",
    "connect in AP mode: ESP_ERR_WIFI_MODE",
    // a second of nobody joining
    "sta list: ESP_OK",
    "100 stations: 0",
    "100 event AP_STOP",
    "stop: ESP_OK",
    "sta config: ESP_OK",
    "I (1000) wifi:mode : sta (24:0a:c4:00:01:10) + softAP (24:0a:c4:00:01:11)",
    "100 event STA_START",
    "I (1000) esp_netif_lwip: DHCP server started on interface WIFI_AP_DEF with IP: 192.168.4.1",
    "100 event AP_START",
    "start apsta: ESP_OK",
    "100 event STA_CONNECTED",
    "connect: ESP_OK",
    "110 event STA_DISCONNECTED",
    "110 event STA_STOP",
    "110 event AP_STOP",
    "stop apsta: ESP_OK",
    "I (1100) main_task: Returned from app_main()",
];

#[test]
fn soft_ap_starts_and_stops_with_no_station_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("softap", Vec::new());
    let (lines, said) = rig.run_to_exit();
    assert_eq!(common::after_start(lines), EXPECTED);
    // a soft-AP is nothing the rig hears of
    assert!(
        said.iter().all(|(_, m)| matches!(
            m,
            idf_host::vclock::AppMessage::Hello { .. } | idf_host::vclock::AppMessage::Idle { .. }
        )),
        "{said:?}"
    );
}

#[test]
fn soft_ap_starts_and_stops_with_no_station_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("softap");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    app.seen = common::after_start(app.seen);
    assert_eq!(app.seen.len(), EXPECTED.len(), "{:#?}", app.seen);
    // the same lines; the ticks at or after the virtual clock's, late within LATE_TICKS; the
    // log lines' ms are the host's
    let tick_of = |l: &str| -> Option<(u32, String)> {
        let (n, rest) = l.split_once(' ')?;
        Some((n.parse().ok()?, rest.to_string()))
    };
    let without_ms = |l: &str| match l.split_once(") ") {
        Some((head, rest)) if head.starts_with("I (") => rest.to_string(),
        _ => l.to_string(),
    };
    for (seen, want) in app.seen.iter().zip(EXPECTED) {
        match (tick_of(seen), tick_of(want)) {
            (Some((tick, got)), Some((want_tick, wanted))) => {
                assert_eq!(got, wanted);
                assert!(
                    (want_tick..=want_tick + common::LATE_TICKS).contains(&tick),
                    "{seen:?}: tick {want_tick} expected"
                );
            }
            _ => assert_eq!(without_ms(seen), without_ms(want)),
        }
    }
}
