//! API surface without scheduler changes: chip info, flash size and MAC as an ESP32-D0WD reports
//! them, the log buffer macros in ESP-IDF's formats, lwIP's in6_addr field names, and
//! protocol_examples_common's example_connect() over the rig's Wi-Fi events.

mod common;

use std::net::UdpSocket;
use std::process::Command;
use std::time::Duration;

use idf_host::{build_with, BuildOptions};

/// Log timestamps vary: `I (123) tag:` becomes `I (T) tag:`.
fn untimed(line: &str) -> String {
    match (line.find(" ("), line.find(") ")) {
        (Some(a), Some(b))
            if a == 1 && b > a && line[a + 2..b].bytes().all(|c| c.is_ascii_digit()) =>
        {
            format!("{} (T){}", &line[..1], &line[b + 1..])
        }
        _ => line.to_string(),
    }
}

fn chipinfo(config: &[(&str, &str)]) -> Vec<String> {
    let options = BuildOptions {
        config: config
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    };
    let exe = build_with(&common::app_dir("chipinfo"), &options).unwrap_or_else(|e| panic!("{e}"));
    let out = Command::new(exe).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    // lines as printed, trailing spaces kept (ESP_LOG_BUFFER_HEX ends each byte with one)
    common::app_lines(
        String::from_utf8(out.stdout)
            .unwrap()
            .split('\n')
            .map(str::to_string)
            .collect(),
    )
    .iter()
    .map(|l| untimed(l))
    .collect()
}

#[test]
fn chip_flash_mac_log_buffers_and_in6_as_esp_idf_reports_them() {
    let lines = chipinfo(&[]);
    let addr = lines
        .iter()
        .find_map(|l| l.strip_prefix("buffer at 0x"))
        .expect("buffer address");
    let addr = u64::from_str_radix(addr, 16).unwrap();
    let pad = " ".repeat(28);
    let expected = [
        "This is esp32 chip with 2 CPU core(s), WiFi/BTBLE, silicon revision v3.0, 2MB external flash".to_string(),
        "model=1 physical=4MB legacy=2MB".into(),
        "base mac 24:0a:c4:00:01:10".into(),
        "softap mac 24:0a:c4:00:01:11".into(),
        format!("buffer at {addr:#x}"),
        "I (T) chip: 52 6f 62 6f 74 61 74 20 61 67 65 6e 74 20 37 0a ".into(),
        "I (T) chip: 09 70 6f 73 ".into(),
        "I (T) chip: Robotat agent 7".into(),
        format!("I (T) chip: {addr:#x}   52 6f 62 6f 74 61 74 20  61 67 65 6e 74 20 37 0a  |Robotat agent 7.|"),
        format!("I (T) chip: {:#x}   09 70 6f 73 65 3f 00{pad}  |.pose?.|", addr + 16),
        "W (T) chip: Robotat".into(),
        "in6 ::1 by u32_addr: ::1, u8_addr[15]=1, s6_addr[15]=1, sizeof=16".into(),
        "in6 round trip: fe80::1:2".into(),
        String::new(),
    ];
    assert_eq!(lines, expected);

    // the image header's size is configurable; the chip's (physical) size too
    let lines = chipinfo(&[
        ("CONFIG_ESPTOOLPY_FLASHSIZE_4MB", "y"),
        ("CONFIG_HIL_CHIP_REVISION", "101"),
        ("CONFIG_HIL_BASE_MAC", "24:6f:28:aa:bb:0c"),
    ]);
    assert!(
        lines[0].ends_with("silicon revision v1.1, 4MB external flash"),
        "{lines:?}"
    );
    assert_eq!(lines[1], "model=1 physical=4MB legacy=4MB");
    assert_eq!(lines[3], "softap mac 24:6f:28:aa:bb:0d");
    let lines = chipinfo(&[
        ("CONFIG_ESPTOOLPY_FLASHSIZE_16MB", "y"),
        ("CONFIG_HIL_FLASH_CHIP_SIZE_MB", "8"),
    ]);
    assert_eq!(lines[1], "model=1 physical=8MB legacy=8MB");
}

#[test]
fn example_connect_joins_the_rig_wifi_and_the_network_works() {
    let monitor = UdpSocket::bind("127.0.0.1:0").unwrap();
    monitor
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let port = monitor.local_addr().unwrap().port();
    let options = BuildOptions {
        config: vec![("CONFIG_EXAMPLE_WIFI_PASSWORD".into(), "from-option".into())],
    };
    let exe = build_with(&common::app_dir("connect"), &options).unwrap_or_else(|e| panic!("{e}"));
    let mut app = common::spawn(
        &exe,
        &[(
            idf_host::NET_MAP_ENV,
            format!("192.168.50.116:8888=127.0.0.1:{port}"),
        )],
    );
    let mut buf = [0u8; 64];
    let (n, _) = monitor.recv_from(&mut buf).expect("datagram from the app");
    assert_eq!(&buf[..n], b"hello from example_connect");
    // the event loop task lives on after app_main returns, as on the chip
    app.expect_line("connect_app: done", Duration::from_secs(10));
    let lines: Vec<String> = app
        .seen
        .iter()
        .filter(|l| l.contains("example_connect:") || l.contains("connect_app:"))
        .map(|l| untimed(l))
        .collect();
    assert_eq!(
        lines,
        [
            "I (T) example_connect: Start example_connect.",
            "I (T) example_connect: Connecting to robotat...",
            "I (T) connect_app: event: connected",
            "I (T) example_connect: Got IPv4 event: Interface \"example_netif_sta\" address: 192.168.50.100",
            "I (T) example_connect: Waiting for IP(s)",
            "I (T) example_connect: Connected to example_netif_sta",
            "I (T) example_connect: - IPv4 address: 192.168.50.100,",
            "I (T) connect_app: ssid=robotat password=from-option",
            "I (T) connect_app: ip=192.168.50.100",
            "I (T) connect_app: sent 26",
            "I (T) connect_app: event: disconnected",
            "I (T) connect_app: done",
        ],
        "{:#?}",
        app.seen
    );
}
