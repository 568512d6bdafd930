//! The UART event queue and pattern detection of ESP-IDF 5.2 (tests/apps/uart_events), on both
//! clocks: the same bursts give the same events, pattern positions, lines and losses on the rig's
//! wire (virtual clock, the test as the rig) and on a pty (real clock, a line thread reading it).

mod common;

use std::io::Write;
use std::time::Duration;

use common::rig::{ms, uart_rx, ScriptedRig};
use idf_host::vclock::AppMessage;

/// The peer's burst for each of the app's steps, in order.
fn bursts() -> Vec<Vec<u8>> {
    let mut b: Vec<Vec<u8>> = [
        &b"hello+++"[..],
        b"ab+++cd+++",
        b"xyz",
        b"w+++",
        b"a+++b+++c+++",
        b"line one\nline two\n",
        b"+++",
        b"x+++y",
        b"+++",
    ]
    .iter()
    .map(|s| s.to_vec())
    .collect();
    b.push(common::flood());
    b.push(b"again".to_vec());
    b
}

/// What the app prints, log lines aside: the same on both clocks.
const EXPECTED: &[&str] = &[
    "pop before any pattern: -1",
    "bad pattern: ESP_FAIL",
    "step 1",
    // the pattern's chunk: its event instead of UART_DATA, the position from the read end
    "event UART_PATTERN_DET size 8 buffered 8 next at 5",
    "line 'hello' at 5, pattern 3 bytes",
    "step 2",
    // two patterns in one burst: two chunks; the second position moves with the first line read
    "event UART_PATTERN_DET size 5 buffered 10 next at 2",
    "line 'ab' at 2, pattern 3 bytes",
    "event UART_PATTERN_DET size 5 buffered 5 next at 2",
    "line 'cd' at 2, pattern 3 bytes",
    "step 3",
    "event UART_DATA size 3 timeout 1",
    "buffered after data: 3",
    "step 4",
    "event UART_PATTERN_DET size 4 buffered 7 next at 4",
    "line 'xyzw' at 4, pattern 3 bytes",
    "counts: 1 data, 4 pattern, 0 full, 0 overflow",
    "step 5",
    // a queue of length 3 holds two positions: the third pattern's is lost (and logged)
    "event UART_PATTERN_DET size 4 buffered 12 next at 1",
    "line 'a' at 1, pattern 3 bytes",
    "event UART_PATTERN_DET size 4 buffered 8 next at 1",
    "line 'b' at 1, pattern 3 bytes",
    "event UART_PATTERN_DET size 4 buffered 4 next at -1",
    "pattern position lost: flushed 4 bytes",
    "counts: 1 data, 7 pattern, 0 full, 0 overflow",
    "step 6",
    "event UART_PATTERN_DET size 9 buffered 18 next at 8",
    "line 'line one' at 8, pattern 1 bytes",
    "event UART_PATTERN_DET size 9 buffered 9 next at 8",
    "line 'line two' at 8, pattern 1 bytes",
    "step 7",
    // pre- and post-idle of 20 bit times: the idle before the burst and after its end count
    "event UART_PATTERN_DET size 3 buffered 3 next at 0",
    "line '' at 0, pattern 3 bytes",
    "step 8",
    // 'x' and 'y' are back to back with the '+'s: no pattern
    "event UART_DATA size 5 timeout 1",
    "buffered without a pattern: 5",
    "step 9",
    // a post-idle of 500 bit times outlasts the RX timeout (100): the data first, then the
    // pattern's interrupt with an empty FIFO, its position in the bytes already buffered
    "event UART_DATA size 3 timeout 1",
    "event UART_PATTERN_DET size 0 buffered 3 next at 0",
    "line '' at 0, pattern 3 bytes",
    "counts: 3 data, 11 pattern, 0 full, 0 overflow",
    "step 10",
    // 600 bytes into 256: two chunks in, the third held back (UART_BUFFER_FULL instead of its
    // UART_DATA), the FIFO overflows; nothing more while the chunk is held
    "event UART_DATA size 120 timeout 0",
    "event UART_DATA size 120 timeout 0",
    "event UART_BUFFER_FULL size 120 buffered 240",
    "event UART_FIFO_OVF",
    "held: buffered 240, events waiting 0",
    "flushed: buffered 0",
    "step 11",
    "event UART_DATA size 5 timeout 1",
    "read 5 'again'",
    "counts: 6 data, 11 pattern, 1 full, 1 overflow",
    "done",
];

/// What the app writes to UART 2: its prompts and the lines it echoes.
const EXPECTED_TX: &[&str] = &[
    "step 1",
    "echo 'hello' after 0 data, 1 pattern events",
    "step 2",
    "echo 'ab' after 0 data, 2 pattern events",
    "echo 'cd' after 0 data, 3 pattern events",
    "step 3",
    "step 4",
    "echo 'xyzw' after 1 data, 4 pattern events",
    "step 5",
    "echo 'a' after 1 data, 5 pattern events",
    "echo 'b' after 1 data, 6 pattern events",
    "step 6",
    "echo 'line one' after 1 data, 8 pattern events",
    "echo 'line two' after 1 data, 9 pattern events",
    "step 7",
    "echo '' after 1 data, 10 pattern events",
    "step 8",
    "step 9",
    "echo '' after 3 data, 11 pattern events",
    "step 10",
    "step 11",
];

/// A log line of the runtime or the app ("W (1234) uart: …"): its timestamp depends on the clock.
fn is_log(line: &str) -> bool {
    let b = line.as_bytes();
    b.len() > 3 && b"EWIDV".contains(&b[0]) && &b[1..3] == b" ("
}

fn check(lines: &[String]) {
    let printed: Vec<&str> = lines
        .iter()
        .map(String::as_str)
        .filter(|l| !is_log(l))
        .collect();
    assert_eq!(printed, EXPECTED);
    let logged = |needle: &str| lines.iter().any(|l| is_log(l) && l.contains(needle));
    assert!(
        logged("uart: Fail to enqueue pattern position, pattern queue is full."),
        "{lines:#?}"
    );
    assert!(logged("uart: queue free spaces: 16"), "{lines:#?}");
    assert!(logged("UART_FIFO_OVF, 129 bytes lost in all"), "{lines:#?}");
}

/// Step k's burst comes 5 ticks after the app's prompt at tick 50 k.
fn script() -> Vec<(Duration, idf_host::vclock::RigMessage)> {
    bursts()
        .iter()
        .enumerate()
        .map(|(k, b)| uart_rx(500.0 * (k + 1) as f64 + 50.0, b))
        .collect()
}

#[test]
fn events_and_patterns_on_the_virtual_clock() {
    let (lines, said) = ScriptedRig::start("uart_events", script()).run_to_exit();
    check(&lines);
    let tx: Vec<u8> = said
        .iter()
        .filter_map(|(_, m)| match m {
            AppMessage::UartTx { port: 2, bytes } => Some(bytes.clone()),
            _ => None,
        })
        .flatten()
        .collect();
    let tx = String::from_utf8(tx).unwrap();
    assert_eq!(tx.lines().collect::<Vec<_>>(), EXPECTED_TX);
    // the first prompt at tick 50, the first echo at the burst's instant, 5 ticks later
    let first_tx: Vec<Duration> = said
        .iter()
        .filter(|(_, m)| matches!(m, AppMessage::UartTx { .. }))
        .map(|(t, _)| *t)
        .take(2)
        .collect();
    assert_eq!(first_tx, [ms(500.0), ms(550.0)]);
    // and again, the same at the same instants
    let (again, said_again) = ScriptedRig::start("uart_events", script()).run_to_exit();
    assert_eq!(again, lines);
    assert_eq!(said_again, said);
}

#[test]
fn events_and_patterns_on_a_pty() {
    let _turn = realtime_turn::take();
    let exe = common::build("uart_events");
    let pty = common::pty();
    let mut app = common::spawn(&exe, &[("HIL_UART_2", pty.path.clone())]);
    let from_app = pty.lines();
    let mut to_app = pty.master.try_clone().unwrap();
    let t = Duration::from_secs(10);
    let mut tx = Vec::new();
    for (k, burst) in bursts().iter().enumerate() {
        from_app.until(&format!("step {}", k + 1), t, &mut tx);
        to_app.write_all(burst).unwrap(); // one write: one burst for the line thread
    }
    app.expect_line("done", t);
    assert_eq!(tx, EXPECTED_TX);
    check(&app.seen);
}
