//! The 32U4's wheel command decoder (sans-IO): bytes in, [`Decoded`] items out.
//!
//! A command is a CBOR array of two numbers (left, right wheel speed in rpm) of any CBOR
//! numeric type: half, single or double floats, or integers. Frames may be split across
//! reads. Framing policy:
//! - a frame starts at a `0x82` byte (array of two); any other byte there is garbage and skipped;
//! - a frame whose items are not both numbers is malformed: its leading `0x82` is skipped as
//!   garbage and the search for a frame start resumes at the next byte (resynchronisation);
//! - a well-formed frame with a NaN, an infinity or a value beyond ±`max_command_rpm` is
//!   consumed whole and rejected;
//! - a partial frame older than the frame timeout when new bytes arrive is discarded as garbage.
//!
//! Decisions depend only on the bytes (and the frame timeout), never on how they were split.

use std::time::Duration;

use minicbor::data::Type;
use minicbor::Decoder;
use serde::{Deserialize, Serialize};

/// Wheel speeds in rpm, as they arrived (before the 32U4's clamp).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelCommand {
    pub left_rpm: f32,
    pub right_rpm: f32,
}

impl WheelCommand {
    /// The 11-byte frame the firmware sends: `0x82 0xFA <f32 BE> 0xFA <f32 BE>`.
    pub fn encode(&self) -> [u8; 11] {
        let mut frame = [0u8; 11];
        frame[0] = 0x82;
        frame[1] = 0xFA;
        frame[2..6].copy_from_slice(&self.left_rpm.to_be_bytes());
        frame[6] = 0xFA;
        frame[7..11].copy_from_slice(&self.right_rpm.to_be_bytes());
        frame
    }
}

/// Why a well-formed command was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// NaN or an infinity.
    NotFinite,
    /// Beyond ±`max_command_rpm`.
    Absurd,
}

/// One decision of the decoder.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Decoded {
    /// A valid command.
    Command(WheelCommand),
    /// A well-formed frame with unusable values (consumed; the last good command stays).
    Rejected(RejectReason),
    /// Bytes skipped while looking for a frame start. `new_run` is true when these bytes
    /// begin a run of garbage (the previous decision was not a skip).
    Garbage { bytes: usize, new_run: bool },
}

/// Longest possible frame: `0x82` and two 9-byte numbers.
const MAX_FRAME: usize = 19;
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

/// Streaming decoder of wheel commands.
#[derive(Debug, Clone)]
pub struct CommandDecoder {
    buf: Vec<u8>,
    max_abs_rpm: f64,
    frame_timeout: Duration,
    partial_since: Duration,
    in_garbage: bool,
}

impl CommandDecoder {
    /// `max_abs_rpm`: larger magnitudes are absurd; `frame_timeout`: age after which a partial
    /// frame is dropped when new bytes arrive.
    pub fn new(max_abs_rpm: f64, frame_timeout: Duration) -> Self {
        CommandDecoder {
            buf: Vec::with_capacity(MAX_FRAME),
            max_abs_rpm,
            frame_timeout,
            partial_since: Duration::ZERO,
            in_garbage: false,
        }
    }

    /// Bytes of an unfinished frame held back, waiting for the rest.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// Feeds bytes received at `now`; returns every decision they complete, in order.
    pub fn push(&mut self, now: Duration, bytes: &[u8]) -> Vec<Decoded> {
        let mut out = Vec::new();
        if !self.buf.is_empty() && now.saturating_sub(self.partial_since) > self.frame_timeout {
            let stale = self.buf.len();
            self.buf.clear();
            self.skip(stale, &mut out);
        }
        for &byte in bytes {
            if self.buf.is_empty() {
                if byte != FRAME_START {
                    self.skip(1, &mut out);
                    continue;
                }
                self.partial_since = now;
            }
            self.buf.push(byte);
            self.settle(&mut out);
        }
        merge_garbage(out)
    }

    /// Decides on the buffered bytes until they are an incomplete frame or empty.
    fn settle(&mut self, out: &mut Vec<Decoded>) {
        while let Some(&first) = self.buf.first() {
            if first != FRAME_START {
                let skipped = self.buf.iter().take_while(|&&b| b != FRAME_START).count();
                self.buf.drain(..skipped);
                self.skip(skipped, out);
                continue;
            }
            match self.attempt() {
                Attempt::Incomplete => return,
                Attempt::Malformed => {
                    // Skip the frame start; the rest is rescanned for the next one.
                    self.buf.remove(0);
                    self.skip(1, out);
                }
                Attempt::Complete {
                    consumed,
                    left,
                    right,
                } => {
                    self.buf.drain(..consumed);
                    self.in_garbage = false;
                    out.push(self.judge(left, right));
                }
            }
        }
    }

    fn skip(&mut self, bytes: usize, out: &mut Vec<Decoded>) {
        out.push(Decoded::Garbage {
            bytes,
            new_run: !self.in_garbage,
        });
        self.in_garbage = true;
    }

    fn judge(&self, left: f64, right: f64) -> Decoded {
        if !(left.is_finite() && right.is_finite()) {
            Decoded::Rejected(RejectReason::NotFinite)
        } else if left.abs() > self.max_abs_rpm || right.abs() > self.max_abs_rpm {
            Decoded::Rejected(RejectReason::Absurd)
        } else {
            Decoded::Command(WheelCommand {
                left_rpm: left as f32,
                right_rpm: right as f32,
            })
        }
    }

    fn attempt(&self) -> Attempt {
        let mut d = Decoder::new(&self.buf);
        let parsed = (|| {
            d.array()?;
            let left = number(&mut d)?;
            let right = number(&mut d)?;
            Ok::<_, minicbor::decode::Error>(Some((left, right)))
        })();
        match parsed {
            Ok(Some((left, right))) => match (left, right) {
                (Some(left), Some(right)) => Attempt::Complete {
                    consumed: d.position(),
                    left,
                    right,
                },
                _ => Attempt::Malformed,
            },
            Ok(None) => Attempt::Malformed,
            Err(e) if e.is_end_of_input() => Attempt::Incomplete,
            Err(_) => Attempt::Malformed,
        }
    }
}

/// The next item as a number, `None` if it is not one.
fn number(d: &mut Decoder<'_>) -> Result<Option<f64>, minicbor::decode::Error> {
    Ok(match d.datatype()? {
        Type::F16 | Type::F32 | Type::F64 => Some(d.f64()?),
        Type::U8
        | Type::U16
        | Type::U32
        | Type::U64
        | Type::I8
        | Type::I16
        | Type::I32
        | Type::I64
        | Type::Int => Some(i128::from(d.int()?) as f64),
        _ => None,
    })
}

/// Joins adjacent garbage decisions into one (a run keeps its `new_run` flag).
fn merge_garbage(decisions: Vec<Decoded>) -> Vec<Decoded> {
    let mut merged: Vec<Decoded> = Vec::with_capacity(decisions.len());
    for decision in decisions {
        match (merged.last_mut(), decision) {
            (
                Some(Decoded::Garbage { bytes, new_run: _ }),
                Decoded::Garbage {
                    bytes: more,
                    new_run: false,
                },
            ) => *bytes += more,
            _ => merged.push(decision),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(bytes: &[u8]) -> Vec<Decoded> {
        CommandDecoder::new(10_000.0, Duration::from_millis(50)).push(Duration::ZERO, bytes)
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
    fn nan_infinity_and_absurd_values_are_rejected() {
        let nan = [0x82, 0xF9, 0x7E, 0x00, 0x00];
        let inf = [0x82, 0x00, 0xFA, 0x7F, 0x80, 0x00, 0x00];
        let huge = [
            0x82, 0x1B, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x00,
        ];
        let big_negative = [
            0x82, 0x3B, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x00,
        ];
        assert_eq!(
            decode(&nan),
            vec![Decoded::Rejected(RejectReason::NotFinite)]
        );
        assert_eq!(
            decode(&inf),
            vec![Decoded::Rejected(RejectReason::NotFinite)]
        );
        assert_eq!(decode(&huge), vec![Decoded::Rejected(RejectReason::Absurd)]);
        assert_eq!(
            decode(&big_negative),
            vec![Decoded::Rejected(RejectReason::Absurd)]
        );
    }

    #[test]
    fn malformed_frame_resynchronises_on_the_next_frame_start() {
        // 0x82 then a text string: malformed; the following real frame still decodes.
        let mut bytes = vec![0x82, 0x61, b'a', 0x10];
        bytes.extend_from_slice(&[0x82, 0x01, 0x02]);
        assert_eq!(
            decode(&bytes),
            vec![
                Decoded::Garbage {
                    bytes: 4,
                    new_run: true
                },
                cmd(1.0, 2.0)
            ]
        );
        // A frame start inside garbage whose second item is the real frame's start.
        let bytes = [0x82, 0x05, 0x82, 0x01, 0x02];
        assert_eq!(
            decode(&bytes),
            vec![
                Decoded::Garbage {
                    bytes: 2,
                    new_run: true
                },
                cmd(1.0, 2.0)
            ]
        );
    }

    #[test]
    fn frame_inside_a_late_malformed_frame_is_found() {
        // Malformed only at its 7th byte (text where the second number should be); inside it
        // a complete frame [1, 2] starts, followed by two garbage bytes.
        let bytes = [0x82, 0xFA, 0x82, 0x01, 0x02, 0x00, 0x61, 0x82, 0x03, 0x04];
        assert_eq!(
            decode(&bytes),
            vec![
                Decoded::Garbage {
                    bytes: 2,
                    new_run: true
                },
                cmd(1.0, 2.0),
                Decoded::Garbage {
                    bytes: 2,
                    new_run: true
                },
                cmd(3.0, 4.0)
            ]
        );
    }

    #[test]
    fn stale_partial_frame_is_dropped() {
        let mut decoder = CommandDecoder::new(10_000.0, Duration::from_millis(50));
        assert_eq!(decoder.push(Duration::ZERO, &[0x82, 0xFA, 0x00]), vec![]);
        assert_eq!(decoder.pending(), 3);
        let frame = WheelCommand {
            left_rpm: 1.0,
            right_rpm: 2.0,
        }
        .encode();
        assert_eq!(
            decoder.push(Duration::from_millis(100), &frame),
            vec![
                Decoded::Garbage {
                    bytes: 3,
                    new_run: true
                },
                cmd(1.0, 2.0)
            ]
        );
    }
}
