//! WiFi, netif and event APIs of host-built apps: STA_START, STA_CONNECTED, GOT_IP in order to
//! the registered handlers, the static IP in the event and in get_ip_info, ESP-IDF log lines.

mod common;

use std::time::Duration;

#[test]
fn wifi_events_arrive_in_order_with_the_static_ip() {
    let exe = common::build("wifi");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line("done", Duration::from_secs(10));
    let seen = common::after_start(app.seen.clone());
    let lines: Vec<&str> = seen.iter().map(String::as_str).collect();
    let log = lines
        .iter()
        .position(|l| l.ends_with(") wifi-test: info 1"))
        .expect("ESP_LOGI line");
    assert!(lines[log].starts_with("I ("), "{}", lines[log]);
    let without_log: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, l)| *i != log && !l.starts_with("D ("))
        .map(|(_, l)| *l)
        .collect();
    assert_eq!(
        without_log,
        [
            "second loop: ESP_ERR_INVALID_STATE",
            "handle from ifkey: 1",
            // the event task (priority 20) runs the handlers before esp_wifi_start returns
            "event WIFI_EVENT 2 arg wifi",
            "event WIFI_EVENT 4 arg wifi",
            "connected to lab",
            "event IP_EVENT 0 arg ip",
            "got ip 192.168.50.42",
            "started",
            "bits 0x1",
            "ip_info 192.168.50.42 gw 192.168.50.1 mask 255.255.255.0",
            "name ESP_ERR_NVS_NO_FREE_PAGES",
            "done",
        ]
    );
    let debug: Vec<&&str> = lines.iter().filter(|l| l.starts_with("D (")).collect();
    assert_eq!(
        debug.len(),
        1,
        "ESP_LOGD shows only after esp_log_level_set: {debug:?}"
    );
    assert!(debug[0].ends_with(") wifi-test: debug shown"));
}
