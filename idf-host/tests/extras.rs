//! ESP-IDF calls and behaviours of issue 24 (tests/apps/extras) on both clocks: `esp_types.h`;
//! `fcntl`/`F_GETFL`/`O_NONBLOCK` through lwIP's `sys/socket.h`; `esp_iface_mac_addr_set` with
//! ESP-IDF's MAC table (a MAC read once is kept); an unconnected UART as a quiet line (real clock:
//! no `HIL_UART_1`); `uart_set_loop_back`; and `main_task: Returned from app_main()`.

mod common;

use std::time::Duration;

use idf_host::vclock::AppMessage;

/// `E (123) tag:` becomes `E (T) tag:`; a log line naming a C source line keeps its text only.
fn untimed(line: &str) -> String {
    let line = match (line.find(" ("), line.find(") ")) {
        (Some(1), Some(b)) if line[3..b].bytes().all(|c| c.is_ascii_digit()) => {
            format!("{} (T){}", &line[..1], &line[b + 1..])
        }
        _ => line.to_string(),
    };
    match line.split_once("uart_set_loop_back(") {
        Some((head, rest)) => format!(
            "{head}uart_set_loop_back(L{}",
            &rest[rest.find(')').unwrap()..]
        ),
        None => line,
    }
}

/// What both clocks print; `uart1` is the unconnected line's own log (real clock only).
fn expected(uart1: Option<&str>) -> Vec<String> {
    let mut lines: Vec<String> = [
        "I (T) main_task: Started on CPU0",
        "I (T) main_task: Calling app_main()",
        "esp_types: 7 1 4",
        "fcntl: nonblocking before 0, F_SETFL 0, after 1",
        "recv on a nonblocking socket: -1, EAGAIN",
        "inet_ntoa_r: 192.168.50.200",
        "sta ESP_OK 24:0a:c4:00:01:10",
        "set base: ESP_OK",
        "sta (read before: kept) ESP_OK 24:0a:c4:00:01:10",
        "eth (from the new base) ESP_OK 24:0a:c4:12:34:53",
        "set eth: ESP_OK",
        "eth ESP_OK 02:00:00:00:00:01",
        "E (T) system_api: Base MAC must be a unicast MAC",
        "set multicast base: ESP_ERR_INVALID_ARG",
        "E (T) system_api: EFUSE MAC can not be set using this API",
        "set factory: ESP_ERR_INVALID_ARG",
        "E (T) system_api: 4 mac type is incorrect (not found)",
        "set 802.15.4: ESP_ERR_NOT_SUPPORTED",
        "E (T) system_api: mac address param is NULL",
        "set NULL: ESP_ERR_INVALID_ARG",
    ]
    .map(String::from)
    .to_vec();
    lines.extend(uart1.map(String::from));
    lines.extend(
        [
            "uart1 install: ESP_OK",
            "uart1 read: 0 bytes after 5 ticks, write: 9",
            "loop back: ESP_OK",
            "looped read: 6 bytes \"looped\" after 0 ticks",
            "loop back off: 0 bytes after 5 ticks",
            "E (T) uart: uart_set_loop_back(L): uart_num error",
            "loop back of UART 3: ESP_ERR_INVALID_ARG",
            "I (T) main_task: Returned from app_main()",
        ]
        .map(String::from),
    );
    lines
}

#[test]
fn extras_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("extras", Vec::new());
    let (lines, said) = rig.run_to_exit();
    let lines: Vec<String> = lines.iter().map(|l| untimed(l)).collect();
    assert_eq!(lines, expected(None));
    // UART 1 is the rig's wire there: what it wrote with loop back off reached the rig, the looped
    // bytes did not
    let sent: Vec<&[u8]> = said
        .iter()
        .filter_map(|(_, m)| match m {
            AppMessage::UartTx { port: 1, bytes } => Some(bytes.as_slice()),
            _ => None,
        })
        .collect();
    assert_eq!(sent, [b"to nobody".as_slice(), b"out"]);
}

#[test]
fn extras_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("extras");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    let status = app.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "{status:?}");
    let lines: Vec<String> = app
        .seen
        .iter()
        .map(|l| match l {
            l if l.starts_with("uart1 read:") => common::ticks_about(l, " ticks,", 5),
            l if l.starts_with("loop back off:") => common::ticks_about(l, " ticks", 5),
            l => untimed(l),
        })
        .collect();
    let mut want = expected(Some(
        "W (T) uart: UART1 has no device (HIL_UART_1 is unset): an unconnected line, reads time out, writes go nowhere",
    ));
    for l in &mut want {
        *l = l.replace("after 5 ticks", "after ~5  ticks");
    }
    assert_eq!(lines, want);
}
