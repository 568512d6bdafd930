//! The UART VFS and select() (tests/apps/uart_select), on both clocks: /dev/uart/2 through the
//! driver, esp_vfs_select's timeouts and readiness for a UART alone and for a UART with a socket,
//! poll() on the UART, line endings both ways, a UART without its driver. Virtual clock: the test
//! is the rig and every wait is exact; real clock: a pty and a loopback server in its place.

mod common;

use std::io::{Read, Write};
use std::net::TcpListener;
use std::time::Duration;

use common::rig::{ms, uart_rx, ScriptedRig};
use idf_host::vclock::AppMessage;

/// What the peer sends on UART 2 after the app's prompts "step 1" … "step 3".
const REPLIES: [&[u8]; 3] = [b"hi\r", b"u\r", b"p\r"];

/// The app's output on the virtual clock, where every wait is exact.
const EXPECTED: &[&str] = &[
    "open /dev/uart/2: ok",
    "open /dev/uart/7: -1 ENOENT",
    // UARTs only: ceil(300 ms / 10 ms) + 1 ticks
    "quiet uart: select 0 after 31 ticks",
    // readable at the chunk's instant; one character read, the rest keeps it readable at once
    "uart: select 1 readable 1 after 5 ticks",
    "read 1 'h'",
    "still buffered: select 1 readable 1 after 0 ticks",
    // the read stops at the newline, the CR received is LF (NEWLINE_STDIN_LINE_ENDING_CR)
    "read 2 'i\\n'",
    "non-blocking read -1 EWOULDBLOCK, flags nonblock 1",
    "write 3",
    "connect 0",
    // with a socket in the set, lwIP's select waits: 250 ms = 25 ticks
    "quiet both: select 0 after 25 ticks",
    "both: select 1 uart 1 socket 0 after 5 ticks",
    "read 2 'u\\n'",
    "both: select 1 uart 0 socket 1",
    "recv 4 'pong'",
    // poll is select underneath: ceil(100 / 10) + 1
    "quiet poll 0 after 11 ticks",
    "poll 1 revents POLLIN 1 after 5 ticks",
    "read 2 'p\\n'",
    "no driver: select -1 EINTR",
    // no TX ring buffer: the driver never tells select a UART is writable; ceil(50 / 10) + 1
    "writable: select 0 after 6 ticks",
    "close 0",
    "done",
];

fn printed(lines: &[String]) -> Vec<&str> {
    lines
        .iter()
        .map(String::as_str)
        .filter(|l| !l.starts_with("I (") && !l.starts_with("E ("))
        .collect()
}

#[test]
fn vfs_and_select_on_the_virtual_clock() {
    // the app prompts at ticks 100, 200, 300; the replies come 5 ticks later
    let script = REPLIES
        .iter()
        .enumerate()
        .map(|(k, r)| uart_rx(1000.0 * (k + 1) as f64 + 50.0, r))
        .collect();
    let (lines, said) = ScriptedRig::start("uart_select", script).run_to_exit();
    assert_eq!(printed(&lines), EXPECTED);
    let tx: Vec<(Duration, Vec<u8>)> = said
        .iter()
        .filter_map(|(t, m)| match m {
            AppMessage::UartTx { port: 2, bytes } => Some((*t, bytes.clone())),
            _ => None,
        })
        .collect();
    // the VFS's write: LF sent as CRLF (NEWLIB_STDOUT_LINE_ENDING_CRLF), at the read's instant
    assert_eq!(
        tx,
        [
            (ms(1000.0), b"step 1\n".to_vec()),
            (ms(1050.0), b"ok\r\n".to_vec()),
            (ms(2000.0), b"step 2\n".to_vec()),
            (ms(3000.0), b"step 3\n".to_vec()),
        ]
    );
}

/// The count of ticks before " ticks" in `line`.
fn ticks_in(line: &str) -> u32 {
    line.rsplit("after ")
        .next()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no tick count in {line:?}"))
}

#[test]
fn vfs_and_select_on_a_pty_and_a_loopback_socket() {
    let _turn = realtime_turn::take();
    let exe = common::build("uart_select");
    let pty = common::pty();
    let robotat = TcpListener::bind("127.0.0.1:0").unwrap();
    let map = idf_host::net_map(&[(
        "192.168.50.200:1883".parse().unwrap(),
        robotat.local_addr().unwrap().to_string().parse().unwrap(),
    )]);
    let server = std::thread::spawn(move || {
        let (mut conn, _) = robotat.accept().unwrap();
        conn.set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        let mut ping = [0u8; 4];
        conn.read_exact(&mut ping).unwrap();
        assert_eq!(&ping, b"ping");
        conn.write_all(b"pong").unwrap();
        conn // held open until the app is done
    });
    let mut app = common::spawn(
        &exe,
        &[
            ("HIL_UART_2", pty.path.clone()),
            (idf_host::NET_MAP_ENV, map),
        ],
    );
    let from_app = pty.lines();
    let mut to_app = pty.master.try_clone().unwrap();
    let t = Duration::from_secs(10);
    let mut tx = Vec::new();
    for (k, reply) in REPLIES.iter().enumerate() {
        from_app.until(&format!("step {}", k + 1), t, &mut tx);
        to_app.write_all(reply).unwrap();
    }
    app.expect_line("done", t);
    assert_eq!(tx, ["step 1", "ok\r", "step 2", "step 3"]);
    let _conn = server.join().unwrap();

    // the same lines; timeouts in real time (a tick or two late under load), readiness before them
    let lines = printed(&app.seen);
    assert_eq!(lines.len(), EXPECTED.len(), "{lines:#?}");
    for (got, want) in lines.iter().zip(EXPECTED) {
        if !want.contains(" ticks") {
            assert_eq!(got, want);
            continue;
        }
        let (got_n, want_n) = (ticks_in(got), ticks_in(want));
        let head = |l: &str| l[..l.rfind("after ").unwrap()].to_string();
        assert_eq!(head(got), head(want), "{got}");
        if want_n == 5 {
            // woken by the reply, long before the 2 s timeout
            assert!(got_n < 100, "{got}");
        } else {
            assert_eq!(
                common::ticks_about(got, " ticks", want_n),
                common::ticks_about(want, " ticks", want_n)
            );
        }
    }
}
