//! Transcripts on a virtual clock: command bytes in, report lines out, with their times.
//! Each snapshot reads as the serial line would look to the firmware.

use std::fmt::Write as _;
use std::time::Duration;

use fake_3pi::{Fake3pi, Fake3piConfig, ReportMode, SerialFaults, TruePose, WheelCommand};

fn frame(left_rpm: f32, right_rpm: f32) -> Vec<u8> {
    WheelCommand {
        left_rpm,
        right_rpm,
    }
    .encode()
    .to_vec()
}

/// Feeds `inputs` (time in ms, bytes) and polls the output every millisecond up to `until_ms`;
/// returns one line per write: `t=…ms out …` (escaped), then the counters.
fn transcript(robot: &mut Fake3pi, inputs: &[(u64, Vec<u8>)], until_ms: u64) -> String {
    let mut out = String::new();
    for t in 0..=until_ms {
        let now = Duration::from_millis(t);
        for (_, bytes) in inputs.iter().filter(|(at, _)| *at == t) {
            writeln!(out, "t={t}ms in  {}", hex(bytes)).unwrap();
            robot.receive(now, bytes);
        }
        while let Some(bytes) = robot.poll_transmit(now) {
            writeln!(
                out,
                "t={t}ms out {}",
                String::from_utf8_lossy(&bytes).escape_debug()
            )
            .unwrap();
        }
    }
    writeln!(
        out,
        "counters {}",
        serde_json::to_string(&robot.counters()).unwrap()
    )
    .unwrap();
    out
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn reply_mode_answers_each_command() {
    let mut robot = Fake3pi::new(Fake3piConfig::ideal(), TruePose::default(), 1);
    let inputs = vec![
        (0, frame(300.0, 300.0)),
        (100, frame(300.0, 300.0)),
        (200, frame(200.0, 400.0)),
        (300, frame(-850.0, 850.0)),
        (400, frame(0.0, 0.0)),
        (500, frame(0.0, 0.0)),
    ];
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 600));
}

#[test]
fn split_frames_garbage_and_rejections() {
    let mut robot = Fake3pi::new(Fake3piConfig::ideal(), TruePose::default(), 1);
    let good = frame(400.0, 400.0);
    let nan = [0x82, 0xF9, 0x7E, 0x00, 0x00].to_vec();
    let inputs = vec![
        (0, good[..5].to_vec()),
        (1, good[5..].to_vec()),
        (100, [b"noise".to_vec(), frame(500.0, 500.0)].concat()),
        (200, nan),
        (300, [0x82, 0x19, 0x01, 0xF4, 0xF9, 0x5F, 0xD0].to_vec()), // [500, half 500.0]
    ];
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 400));
}

#[test]
fn periodic_mode_reports_without_commands() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 50 },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    let inputs = vec![(20, frame(600.0, 600.0))];
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 200));
}

#[test]
fn wire_timing_at_115200_baud() {
    let config = Fake3piConfig {
        wire_timing: true,
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    // 11 command bytes: complete after 0.955 ms, then the ~70-byte reply takes ~6 ms.
    let inputs = vec![(0, frame(100.0, 100.0)), (100, frame(100.0, 100.0))];
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 120));
}

#[test]
fn serial_faults_split_and_concatenate() {
    let config = Fake3piConfig {
        faults: SerialFaults {
            split_probability: 0.5,
            split_gap_ms: 30.0,
            concatenate_probability: 0.3,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 3);
    let inputs: Vec<_> = (0..8).map(|i| (i * 100, frame(300.0, 310.0))).collect();
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 850));
}

#[test]
fn serial_faults_drops_flips_delays() {
    let config = Fake3piConfig {
        faults: SerialFaults {
            byte_drop_probability: 0.02,
            bit_flip_probability: 0.02,
            delay_probability: 0.5,
            delay_ms: 40.0,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 5);
    let inputs: Vec<_> = (0..6).map(|i| (i * 100, frame(-200.0, 200.0))).collect();
    insta::assert_snapshot!(transcript(&mut robot, &inputs, 650));
}
