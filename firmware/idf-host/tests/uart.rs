//! UART of host-built apps on a pty: the device comes from HIL_UART_<n>, uart_read_bytes ends at
//! the count or the timeout, the CPU goes to other tasks meanwhile, writes go straight out.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::time::Duration;

#[test]
fn uart_reads_wait_for_the_count_or_the_timeout() {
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

    assert_eq!(
        app.expect_line("uart1", t),
        "uart1 without device: ESP_ERR_NOT_FOUND"
    );
    assert!(
        app.seen
            .iter()
            .any(|l| l.contains("UART1 has no device: set HIL_UART_1")),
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
    assert!(
        (20..=22).contains(&ticks),
        "200 ms timeout = 20 ticks: {short}"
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
