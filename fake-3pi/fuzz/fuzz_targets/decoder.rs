//! Fuzz target for the command decoder and the 32U4 behind it: arbitrary bytes, cut at an
//! arbitrary point, must decode the same whole or in two pieces, and the core fed with them
//! must never panic nor send a report line longer than 90 bytes.

#![no_main]

use std::time::Duration;

use fake_3pi::{CommandDecoder, Decoded, DeviceEvent, Fake3pi, Fake3piConfig, TruePose};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&cut, bytes)) = data.split_first() else {
        return;
    };
    let cut = usize::from(cut) % (bytes.len() + 1);
    let timeout = Duration::from_millis(50);
    let whole = CommandDecoder::new(10_000.0, timeout).push(Duration::ZERO, bytes);
    let mut split = CommandDecoder::new(10_000.0, timeout);
    let mut pieces = split.push(Duration::ZERO, &bytes[..cut]);
    pieces.extend(split.push(Duration::ZERO, &bytes[cut..]));
    assert_eq!(garbage_total(&whole), garbage_total(&pieces));
    assert_eq!(frames(&whole), frames(&pieces));

    let mut robot = Fake3pi::new(Fake3piConfig::default(), TruePose::default(), 1);
    for (i, chunk) in bytes.chunks(7).enumerate() {
        robot.receive(Duration::from_millis(i as u64 * 30), chunk);
        while robot
            .poll_transmit(Duration::from_millis(i as u64 * 30))
            .is_some()
        {}
    }
    for event in robot.drain_events() {
        if let DeviceEvent::Report { line, .. } = event {
            assert!(line.len() <= 90, "{line}");
        }
    }
    let pose = robot.true_pose_at(Duration::from_secs(2));
    assert!(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite());
});

/// Commands and rejections, in order (NaN never reaches a command, so equality is exact).
fn frames(decisions: &[Decoded]) -> Vec<Decoded> {
    decisions
        .iter()
        .filter(|d| !matches!(d, Decoded::Garbage { .. }))
        .copied()
        .collect()
}

/// Garbage bytes and runs.
fn garbage_total(decisions: &[Decoded]) -> (usize, usize) {
    decisions.iter().fold((0, 0), |(bytes, runs), d| match d {
        Decoded::Garbage { bytes: b, new_run } => (bytes + b, runs + usize::from(*new_run)),
        _ => (bytes, runs),
    })
}
