//! The wheel command, firmware to 32U4 (SPEC §4): a CBOR array of two numbers,
//! left and right wheel speed in rpm. The firmware sends two float32
//! (`0x82 0xFA <f32 BE> 0xFA <f32 BE>`, [`WheelCommand::encode`]); the
//! decoder takes any CBOR numeric type (half, single, double, integers).
//!
//! Framing policy of [`WheelCommandDecoder`]:
//! - a frame starts at a `0x82` byte (array of two); any other byte there is garbage and skipped;
//! - a frame whose items are not both numbers is malformed: its leading `0x82` is skipped as
//!   garbage and the search for a frame start resumes at the next byte (resynchronisation);
//! - a well-formed frame with a NaN, an infinity or a value beyond the decoder's limit is
//!   consumed whole and rejected;
//! - a partial frame older than the frame timeout when new bytes arrive is discarded as garbage.
//!
//! Decisions depend only on the bytes (and the frame timeout), never on how they were split.

use core::time::Duration;

/// Length of the firmware's wheel command: `0x82`, then two `0xFA` + big-endian float32.
pub const WHEEL_COMMAND_LEN: usize = 11;

/// Wheel speeds in rpm, as they go on the wire (before the 32U4's clamp).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WheelCommand {
    pub left_rpm: f32,
    pub right_rpm: f32,
}

impl WheelCommand {
    /// The 11-byte frame the firmware sends: `0x82 0xFA <f32 BE> 0xFA <f32 BE>`.
    pub fn encode(&self) -> [u8; WHEEL_COMMAND_LEN] {
        let mut frame = [0u8; WHEEL_COMMAND_LEN];
        frame[0] = FRAME_START;
        frame[1] = 0xFA;
        frame[2..6].copy_from_slice(&self.left_rpm.to_be_bytes());
        frame[6] = 0xFA;
        frame[7..11].copy_from_slice(&self.right_rpm.to_be_bytes());
        frame
    }
}

/// Why a well-formed command was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum RejectReason {
    /// NaN or an infinity.
    NotFinite,
    /// Beyond the decoder's limit.
    Absurd,
}

/// One decision of the decoder.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Decoded {
    /// A valid command.
    Command(WheelCommand),
    /// A well-formed frame with unusable values (consumed; the last good command stays).
    Rejected(RejectReason),
    /// Bytes skipped while looking for a frame start, adjacent ones as one. `new_run` is true
    /// when these bytes begin a run of garbage (the previous decision was not a skip).
    Garbage { bytes: usize, new_run: bool },
}

/// Longest possible frame: `0x82` and two 9-byte numbers.
pub const MAX_FRAME: usize = 19;
const FRAME_START: u8 = 0x82;

enum Attempt {
    Complete {
        consumed: usize,
        left: f64,
        right: f64,
    },
    Incomplete,
    Malformed,
}

/// Streaming decoder of wheel commands, in a fixed buffer.
#[derive(Debug, Clone)]
pub struct WheelCommandDecoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    max_abs_rpm: f64,
    frame_timeout: Duration,
    /// When the partial frame's first byte arrived.
    partial_since: Duration,
    in_garbage: bool,
    /// Skipped bytes not yet reported (adjacent skips are reported as one).
    unreported: usize,
    unreported_new_run: bool,
}

impl WheelCommandDecoder {
    /// `max_abs_rpm`: larger magnitudes are absurd; `frame_timeout`: age after which a partial
    /// frame is dropped when new bytes arrive.
    pub fn new(max_abs_rpm: f64, frame_timeout: Duration) -> WheelCommandDecoder {
        WheelCommandDecoder {
            buf: [0; MAX_FRAME],
            len: 0,
            max_abs_rpm,
            frame_timeout,
            partial_since: Duration::ZERO,
            in_garbage: false,
            unreported: 0,
            unreported_new_run: false,
        }
    }

    /// Bytes of an unfinished frame held back, waiting for the rest.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Feeds bytes received at `now`; `decision` gets every decision they complete, in order.
    pub fn feed(&mut self, now: Duration, bytes: &[u8], mut decision: impl FnMut(Decoded)) {
        if self.len > 0 && now.saturating_sub(self.partial_since) > self.frame_timeout {
            let stale = self.len;
            self.len = 0;
            self.skip(stale);
        }
        for &byte in bytes {
            if self.len == 0 {
                if byte != FRAME_START {
                    self.skip(1);
                    continue;
                }
                self.partial_since = now;
            }
            self.buf[self.len] = byte;
            self.len += 1;
            self.settle(&mut decision);
        }
        self.report_garbage(&mut decision);
    }

    /// Decides on the buffered bytes until they are an incomplete frame or empty.
    fn settle(&mut self, decision: &mut impl FnMut(Decoded)) {
        while self.len > 0 {
            if self.buf[0] != FRAME_START {
                let skipped = self.buf[..self.len]
                    .iter()
                    .take_while(|&&b| b != FRAME_START)
                    .count();
                self.consume(skipped);
                self.skip(skipped);
                continue;
            }
            match self.attempt() {
                Attempt::Incomplete => return,
                Attempt::Malformed => {
                    // Skip the frame start; the rest is rescanned for the next one.
                    self.consume(1);
                    self.skip(1);
                }
                Attempt::Complete {
                    consumed,
                    left,
                    right,
                } => {
                    self.consume(consumed);
                    self.report_garbage(decision);
                    self.in_garbage = false;
                    decision(self.judge(left, right));
                }
            }
        }
    }

    fn consume(&mut self, n: usize) {
        self.buf.copy_within(n..self.len, 0);
        self.len -= n;
    }

    fn skip(&mut self, bytes: usize) {
        if self.unreported == 0 {
            self.unreported_new_run = !self.in_garbage;
        }
        self.unreported += bytes;
        self.in_garbage = true;
    }

    fn report_garbage(&mut self, decision: &mut impl FnMut(Decoded)) {
        if self.unreported > 0 {
            decision(Decoded::Garbage {
                bytes: self.unreported,
                new_run: self.unreported_new_run,
            });
            self.unreported = 0;
        }
    }

    fn judge(&self, left: f64, right: f64) -> Decoded {
        if !(left.is_finite() && right.is_finite()) {
            Decoded::Rejected(RejectReason::NotFinite)
        } else if crate::math::abs(left) > self.max_abs_rpm
            || crate::math::abs(right) > self.max_abs_rpm
        {
            Decoded::Rejected(RejectReason::Absurd)
        } else {
            Decoded::Command(WheelCommand {
                left_rpm: left as f32,
                right_rpm: right as f32,
            })
        }
    }

    fn attempt(&self) -> Attempt {
        let frame = &self.buf[..self.len];
        let mut at = 1;
        let mut items = [0.0; 2];
        for item in &mut items {
            match number(&frame[at..]) {
                Item::Number { value, len } => {
                    *item = value;
                    at += len;
                }
                Item::Incomplete => return Attempt::Incomplete,
                Item::NotANumber => return Attempt::Malformed,
            }
        }
        Attempt::Complete {
            consumed: at,
            left: items[0],
            right: items[1],
        }
    }
}

/// One CBOR data item read as a number.
enum Item {
    Number { value: f64, len: usize },
    Incomplete,
    NotANumber,
}

/// The CBOR item at the start of `bytes`, if it is a number: an unsigned or
/// negative integer of any width, or a half, single or double float.
fn number(bytes: &[u8]) -> Item {
    let Some(&initial) = bytes.first() else {
        return Item::Incomplete;
    };
    let (major, info) = (initial >> 5, initial & 0x1F);
    let width = match info {
        0..=23 => 0,
        24 => 1,
        25 => 2,
        26 => 4,
        27 => 8,
        _ => return Item::NotANumber,
    };
    let is_float = major == 7 && width >= 2;
    if !(major <= 1 || is_float) {
        return Item::NotANumber;
    }
    let Some(argument) = bytes.get(1..1 + width) else {
        return Item::Incomplete;
    };
    let raw = argument
        .iter()
        .fold(u64::from(if width == 0 { info } else { 0 }), |acc, &b| {
            (acc << 8) | u64::from(b)
        });
    let value = match (major, width) {
        (0, _) => raw as f64,
        (1, _) => (-1 - i128::from(raw)) as f64,
        (_, 2) => f16_to_f64(raw as u16),
        (_, 4) => f64::from(f32::from_bits(raw as u32)),
        _ => f64::from_bits(raw),
    };
    Item::Number {
        value,
        len: 1 + width,
    }
}

/// An IEEE 754 half-precision float, exactly.
fn f16_to_f64(bits: u16) -> f64 {
    let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exponent = i32::from((bits >> 10) & 0x1F);
    let fraction = f64::from(bits & 0x3FF);
    let magnitude = match exponent {
        0 => fraction * pow2(-24),
        31 if fraction == 0.0 => f64::INFINITY,
        31 => f64::NAN,
        e => (1024.0 + fraction) * pow2(e - 25),
    };
    sign * magnitude
}

/// 2^e for the small exponents of a half float.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;
    use std::vec;
    use std::vec::Vec;

    fn decoder() -> WheelCommandDecoder {
        WheelCommandDecoder::new(10_000.0, Duration::from_millis(50))
    }

    fn decode(bytes: &[u8]) -> Vec<Decoded> {
        let mut out = Vec::new();
        decoder().feed(Duration::ZERO, bytes, |d| out.push(d));
        out
    }

    fn cmd(left_rpm: f32, right_rpm: f32) -> Decoded {
        Decoded::Command(WheelCommand {
            left_rpm,
            right_rpm,
        })
    }

    #[test]
    fn firmware_frame_decodes() {
        let frame = WheelCommand {
            left_rpm: 123.5,
            right_rpm: -850.0,
        }
        .encode();
        assert_eq!(
            frame,
            [0x82, 0xFA, 0x42, 0xF7, 0, 0, 0xFA, 0xC4, 0x54, 0x80, 0]
        );
        assert_eq!(decode(&frame), vec![cmd(123.5, -850.0)]);
    }

    #[test]
    fn every_numeric_type_decodes() {
        // [half 1.5, double -2.25], [uint 300, negint -24], [uint64 7, negint8 -100]
        let bytes = [
            0x82, 0xF9, 0x3E, 0x00, 0xFB, 0xC0, 0x02, 0, 0, 0, 0, 0, 0, //
            0x82, 0x19, 0x01, 0x2C, 0x37, //
            0x82, 0x1B, 0, 0, 0, 0, 0, 0, 0, 7, 0x38, 99,
        ];
        assert_eq!(
            decode(&bytes),
            vec![cmd(1.5, -2.25), cmd(300.0, -24.0), cmd(7.0, -100.0)]
        );
    }

    #[test]
    fn half_floats_convert_exactly() {
        assert_eq!(f16_to_f64(0x3C00), 1.0);
        assert_eq!(f16_to_f64(0xC000), -2.0);
        assert_eq!(f16_to_f64(0x7BFF), 65504.0);
        assert_eq!(f16_to_f64(0x0001), 2f64.powi(-24));
        assert_eq!(f16_to_f64(0x0400), 2f64.powi(-14));
        assert_eq!(f16_to_f64(0xFC00), f64::NEG_INFINITY);
        assert!(f16_to_f64(0x7E00).is_nan());
    }

    #[test]
    fn nan_infinity_and_absurd_values_are_rejected() {
        let nan = [0x82, 0xF9, 0x7E, 0x00, 0x00];
        let inf = [0x82, 0x00, 0xFA, 0x7F, 0x80, 0x00, 0x00];
        let huge = [
            0x82, 0x1B, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x00,
        ];
        let big_negative = [
            0x82, 0x3B, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x00,
        ];
        let rejected = |r| vec![Decoded::Rejected(r)];
        assert_eq!(decode(&nan), rejected(RejectReason::NotFinite));
        assert_eq!(decode(&inf), rejected(RejectReason::NotFinite));
        assert_eq!(decode(&huge), rejected(RejectReason::Absurd));
        assert_eq!(decode(&big_negative), rejected(RejectReason::Absurd));
    }

    #[test]
    fn malformed_frame_resynchronises_on_the_next_frame_start() {
        // 0x82 then a text string: malformed; the following real frame still decodes.
        let mut bytes = vec![0x82, 0x61, b'a', 0x10];
        bytes.extend_from_slice(&[0x82, 0x01, 0x02]);
        let garbage = |bytes| Decoded::Garbage {
            bytes,
            new_run: true,
        };
        assert_eq!(decode(&bytes), vec![garbage(4), cmd(1.0, 2.0)]);
        // A frame start inside garbage whose second item is the real frame's start.
        let bytes = [0x82, 0x05, 0x82, 0x01, 0x02];
        assert_eq!(decode(&bytes), vec![garbage(2), cmd(1.0, 2.0)]);
        // Simple values, tags, reserved and indefinite items are not numbers: the frame start
        // and the item are skipped, and the next frame still decodes.
        for item in [0xF4, 0xF6, 0xF8, 0xC1, 0x1C, 0x3F, 0x9F] {
            assert_eq!(
                decode(&[0x82, item, 0x82, 0x01, 0x02]),
                vec![garbage(2), cmd(1.0, 2.0)],
                "{item:#x}"
            );
        }
    }

    #[test]
    fn frame_inside_a_late_malformed_frame_is_found() {
        // Malformed only at its 7th byte (text where the second number should be); inside it
        // a complete frame [1, 2] starts, followed by two garbage bytes.
        let bytes = [0x82, 0xFA, 0x82, 0x01, 0x02, 0x00, 0x61, 0x82, 0x03, 0x04];
        let garbage = |bytes| Decoded::Garbage {
            bytes,
            new_run: true,
        };
        assert_eq!(
            decode(&bytes),
            vec![garbage(2), cmd(1.0, 2.0), garbage(2), cmd(3.0, 4.0)]
        );
    }

    #[test]
    fn stale_partial_frame_is_dropped() {
        let mut decoder = decoder();
        let mut out = Vec::new();
        decoder.feed(Duration::ZERO, &[0x82, 0xFA, 0x00], |d| out.push(d));
        assert_eq!((out.len(), decoder.pending()), (0, 3));
        let frame = WheelCommand {
            left_rpm: 1.0,
            right_rpm: 2.0,
        }
        .encode();
        decoder.feed(Duration::from_millis(100), &frame, |d| out.push(d));
        assert_eq!(
            out,
            vec![
                Decoded::Garbage {
                    bytes: 3,
                    new_run: true
                },
                cmd(1.0, 2.0)
            ]
        );
    }

    #[test]
    fn a_frame_is_timed_from_its_own_first_byte() {
        let mut decoder = decoder();
        let mut out = Vec::new();
        let frame = WheelCommand {
            left_rpm: 3.0,
            right_rpm: -4.0,
        }
        .encode();
        // A frame completes at 40 ms and the next starts then: at 80 ms it is 40 ms old.
        let mut bytes = frame[..5].to_vec();
        decoder.feed(Duration::ZERO, &bytes, |d| out.push(d));
        bytes = frame[5..].to_vec();
        bytes.extend_from_slice(&frame[..5]);
        decoder.feed(Duration::from_millis(40), &bytes, |d| out.push(d));
        decoder.feed(Duration::from_millis(80), &frame[5..], |d| out.push(d));
        assert_eq!(out, vec![cmd(3.0, -4.0), cmd(3.0, -4.0)]);
    }
}
