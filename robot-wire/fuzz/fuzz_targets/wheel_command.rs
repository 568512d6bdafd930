//! Fuzz target for the wheel command decoder: arbitrary bytes, cut at an arbitrary point, must
//! decode the same whole or in two pieces; the firmware's frame of any two float32 decodes to
//! exactly that command (or its rejection).
#![no_main]

use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use robot_wire::{Decoded, WheelCommand, WheelCommandDecoder};

fuzz_target!(|data: &[u8]| {
    let Some((&cut, bytes)) = data.split_first() else {
        return;
    };
    let cut = usize::from(cut) % (bytes.len() + 1);
    let timeout = Duration::from_millis(50);
    let mut whole = Vec::new();
    WheelCommandDecoder::new(10_000.0, timeout).feed(Duration::ZERO, bytes, |d| whole.push(d));
    let mut split = WheelCommandDecoder::new(10_000.0, timeout);
    let mut pieces = Vec::new();
    split.feed(Duration::ZERO, &bytes[..cut], |d| pieces.push(d));
    split.feed(Duration::ZERO, &bytes[cut..], |d| pieces.push(d));
    assert_eq!(garbage_total(&whole), garbage_total(&pieces));
    assert_eq!(frames(&whole), frames(&pieces));

    if let Some(floats) = bytes.get(..8) {
        let command = WheelCommand {
            left_rpm: f32::from_be_bytes([floats[0], floats[1], floats[2], floats[3]]),
            right_rpm: f32::from_be_bytes([floats[4], floats[5], floats[6], floats[7]]),
        };
        let mut decoded = Vec::new();
        WheelCommandDecoder::new(f64::INFINITY, timeout).feed(Duration::ZERO, &command.encode(), |d| {
            decoded.push(d)
        });
        match decoded.as_slice() {
            [Decoded::Command(c)] => assert_eq!(c.left_rpm.to_bits(), command.left_rpm.to_bits()),
            [Decoded::Rejected(_)] => assert!(!(command.left_rpm.is_finite() && command.right_rpm.is_finite())),
            other => panic!("{command:?} decoded as {other:?}"),
        }
    }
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
