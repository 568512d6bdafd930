//! UART of host-built apps on a pty: the device comes from HIL_UART_<n>, uart_read_bytes ends at
//! the count or the timeout, the CPU goes to other tasks meanwhile, writes go straight out.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::time::Duration;

#[test]
fn uart_reads_wait_for_the_count_or_the_timeout() {
    let _turn = realtime_turn::take();
    let exe = common::build("uart");
    let pty = common::pty();
    let mut app = common::spawn(&exe, &[("HIL_UART_2", pty.path.clone())]);
    let mut from_app = BufReader::new(pty.master.try_clone().unwrap());
    let mut to_app = pty.master.try_clone().unwrap();
    let t = Duration::from_secs(10);
    let mut line = String::new();
    let mut next_line = |line: &mut String| {
        line.clear();
        from_app.read_line(line).expect("line from the app");
        line.trim_end().to_string()
    };

    assert_eq!(app.expect_line("uart1", t), "uart1 without device: ESP_OK");
    assert!(
        app.seen
            .iter()
            .any(|l| l.ends_with("UART1 has no device (HIL_UART_1 is unset): an unconnected line, reads time out, writes go nowhere")),
        "{:?}",
        app.seen
    );

    assert_eq!(next_line(&mut line), "ready");
    to_app.write_all(b"abc").unwrap();
    let short = app.expect_line("short read", t);
    let ticks: u32 = short
        .split(" in ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(short.starts_with("short read 3 bytes 'abc' in "), "{short}");
    assert!(ticks >= 20, "early: 200 ms timeout = 20 ticks: {short}");
    assert!(
        ticks <= 20 + common::LATE_TICKS,
        "200 ms timeout = 20 ticks (+{} for load): {short}",
        common::LATE_TICKS
    );
    let runs: u32 = short
        .rsplit("ran ")
        .next()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!(
        runs >= 10,
        "a lower-priority task runs while the read waits: {short}"
    );

    assert_eq!(next_line(&mut line), "send10");
    to_app.write_all(b"0123456789").unwrap();
    assert_eq!(
        app.expect_line("full read", t),
        "full read 10 bytes '0123456789' in less than the timeout"
    );

    assert_eq!(next_line(&mut line), "buffer");
    to_app.write_all(b"wxyz").unwrap();
    assert_eq!(app.expect_line("buffered", t), "buffered 4, after flush 0");
    assert_eq!(app.expect_line("non-blocking", t), "non-blocking read 0");
    app.expect_line("done", t);
}

/// The same rules as tests/vclock.rs's `uart_reads_follow_esp_idf_to_the_tick`, on a pty in real
/// time: the second chunk restarts the timeout (the read lasts ~30 ticks, not the 20 asked), the
/// count, the zero timeout, the overflow of a 256-byte ring buffer (the same bytes kept and lost:
/// the model is the same on both clocks), the flush.
#[test]
fn uart_reads_follow_esp_idf_on_a_pty() {
    let _turn = realtime_turn::take();
    let exe = common::build("uart_rules");
    let pty = common::pty();
    let mut app = common::spawn(&exe, &[("HIL_UART_2", pty.path.clone())]);
    let mut from_app = BufReader::new(pty.master.try_clone().unwrap());
    let mut to_app = pty.master.try_clone().unwrap();
    let t = Duration::from_secs(10);
    let mut prompt = |expected: &str| {
        let mut line = String::new();
        from_app.read_line(&mut line).expect("prompt from the app");
        assert_eq!(line.trim_end(), expected);
    };
    let flood = common::flood();
    let rest = |line: &str| line.split_once(' ').map(|(_, r)| r.to_string()).unwrap();

    assert_eq!(
        rest(&app.expect_line("install rx", t)),
        "install rx 128: ESP_FAIL"
    );
    assert_eq!(
        rest(&app.expect_line("install tx", t)),
        "install tx 64: ESP_FAIL"
    );

    prompt("chunks");
    // the gap between the chunks is made by sleeping (the stimulus), but measured, not
    // assumed: the assertion
    // below uses the gap the chunks really had (it must stay under the 20-tick timeout)
    to_app.write_all(b"ab").unwrap();
    let first_chunk = std::time::Instant::now();
    std::thread::sleep(Duration::from_millis(100));
    to_app.write_all(b"cd").unwrap();
    let gap_ticks = (first_chunk.elapsed().as_millis() / 10) as u32;
    assert!(
        gap_ticks < 20,
        "the host stalled the test {gap_ticks} ticks between the chunks: inconclusive"
    );
    let chunks = app.expect_line("chunks:", t);
    assert!(
        rest(&chunks).starts_with("chunks: 4 'abcd' in "),
        "{chunks}"
    );
    let ticks: u32 = chunks
        .rsplit(" in ")
        .next()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    // a timeout restarted by the second chunk ends ≥ gap + 20 ticks after the read began (a
    // total deadline would end at 20); the first chunk may reach the app up to a tick late
    assert!(
        ticks + 1 >= gap_ticks + 20,
        "{gap_ticks}-tick gap + a fresh 20-tick timeout (a total deadline would give 20): {chunks}"
    );
    assert!(
        ticks <= gap_ticks + 20 + common::LATE_TICKS,
        "{gap_ticks}-tick gap + 20 ticks (+{} for load): {chunks}",
        common::LATE_TICKS
    );

    prompt("count");
    to_app.write_all(b"123456").unwrap();
    let count = rest(&app.expect_line("count:", t));
    assert!(count.starts_with("count: 4 '1234' in "), "{count}");
    assert!(count.ends_with(", 2 left"), "{count}");
    // a zero timeout returns at once: 0 ticks, or a tick or two on a loaded host
    let zero = |line: String| common::ticks_about(&rest(&line), "ticks", 0);
    assert_eq!(
        zero(app.expect_line("zero:", t)),
        "zero: 2 '56' in ~0 ticks"
    );
    assert_eq!(zero(app.expect_line("zero:", t)), "zero: 0 '' in ~0 ticks");

    prompt("flood");
    to_app.write_all(&flood).unwrap();
    assert_eq!(rest(&app.expect_line("flood:", t)), "flood: 240 buffered");
    // the held-back chunk does not fit: the read waits one tick (+2 for load)
    let held = rest(&app.expect_line("held back", t));
    assert_eq!(
        common::ticks_about(&held, "ticks", 1),
        "zero read while a chunk is held back: 10 in ~1 ticks"
    );
    assert_eq!(
        rest(&app.expect_line("then", t)),
        "then 461 more: 471 in all, sequence breaks at 360 (byte 233), 0 left"
    );
    assert!(app
        .seen
        .iter()
        .any(|l| l.contains("UART_FIFO_OVF, 129 bytes lost in all")));

    prompt("flood2");
    to_app.write_all(&flood).unwrap();
    assert_eq!(
        rest(&app.expect_line("after flush", t)),
        "after flush: 0 buffered, read 0"
    );
    app.expect_line("done", t);
    assert!(app.wait_exit(t).success());
}
