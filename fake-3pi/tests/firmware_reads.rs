//! The field firmware's way of reading odometry (SPEC §4): `uart_read_bytes` of up to 199 bytes
//! with a 100 ms timeout, then only the first JSON object is parsed. These tests show that the
//! default never makes a read begin mid-object, and that the documented scenarios provoke it on
//! purpose: reports split with a gap longer than the read timeout, and periodic reports that
//! queue more than 199 bytes per read.

use std::time::Duration;

use fake_3pi::{Fake3pi, Fake3piConfig, ReportMode, SerialFaults, TruePose, WheelCommand};

const READ_MAX: usize = 199;
const READ_TIMEOUT_MS: u64 = 100;

/// Runs the firmware's loop for `seconds` on a virtual clock (1 ms resolution): a wheel command
/// every 100 ms (at 5, 105, …), reads back to back. Returns each non-empty read.
fn firmware_reads(config: Fake3piConfig, seconds: u64) -> Vec<String> {
    let mut robot = Fake3pi::new(config, TruePose::default(), 9);
    let frame = WheelCommand {
        left_rpm: 300.0,
        right_rpm: 320.0,
    }
    .encode();
    let mut uart_buffer: Vec<u8> = Vec::new();
    let mut reads = Vec::new();
    let mut read_started = 0;
    for t in 0..seconds * 1000 {
        let now = Duration::from_millis(t);
        if t % 100 == 5 {
            robot.receive(now, &frame);
        }
        while let Some(bytes) = robot.poll_transmit(now) {
            uart_buffer.extend_from_slice(&bytes);
        }
        let full = uart_buffer.len() >= READ_MAX;
        if full || t - read_started >= READ_TIMEOUT_MS {
            let n = uart_buffer.len().min(READ_MAX);
            let read: Vec<u8> = uart_buffer.drain(..n).collect();
            if !read.is_empty() {
                reads.push(String::from_utf8_lossy(&read).into_owned());
            }
            read_started = t;
        }
    }
    reads
}

fn mid_object_reads(reads: &[String]) -> usize {
    reads.iter().filter(|r| !r.starts_with('{')).count()
}

#[test]
fn default_reply_mode_never_starts_a_read_mid_object() {
    let reads = firmware_reads(Fake3piConfig::default(), 5);
    assert!(reads.len() >= 45, "{} reads", reads.len());
    assert_eq!(mid_object_reads(&reads), 0, "{reads:#?}");
    assert!(reads.iter().all(|r| r.matches('{').count() == 1));
}

#[test]
fn split_with_a_gap_beyond_the_read_timeout_provokes_the_crash() {
    let config = Fake3piConfig {
        faults: SerialFaults {
            split_probability: 1.0,
            split_gap_ms: 150.0,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::default()
    };
    let reads = firmware_reads(config, 3);
    assert!(mid_object_reads(&reads) >= 5, "{reads:#?}");
}

#[test]
fn fast_periodic_reports_queue_past_one_read_and_provoke_the_crash() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 20 },
        ..Fake3piConfig::default()
    };
    let reads = firmware_reads(config, 3);
    assert!(mid_object_reads(&reads) >= 5, "{reads:#?}");
}
