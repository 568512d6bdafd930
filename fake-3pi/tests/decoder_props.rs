//! Property tests of the command decoder: any split of a valid command stream decodes the
//! same; garbage interleaved between frames is skipped and counted.

use std::time::Duration;

use fake_3pi::{CommandDecoder, Decoded, WheelCommand};
use minicbor::Encoder;
use proptest::prelude::*;

/// A wheel speed and the CBOR type it is sent as.
#[derive(Debug, Clone, Copy)]
enum Number {
    Half(i16),
    Single(f32),
    Double(f64),
    Int(i32),
}

impl Number {
    fn value(self) -> f32 {
        match self {
            Number::Half(v) => f32::from(v),
            Number::Single(v) => v,
            Number::Double(v) => v as f32,
            Number::Int(v) => v as f32,
        }
    }

    fn encode(self, e: &mut Encoder<&mut Vec<u8>>) {
        match self {
            Number::Half(v) => e.f16(f32::from(v)),
            Number::Single(v) => e.f32(v),
            Number::Double(v) => e.f64(v),
            Number::Int(v) => e.i64(i64::from(v)),
        }
        .unwrap();
    }
}

fn number() -> impl Strategy<Value = Number> {
    prop_oneof![
        (-850i16..=850).prop_map(Number::Half),
        (-850.0f32..850.0).prop_map(Number::Single),
        (-850.0f64..850.0).prop_map(Number::Double),
        (-9999i32..=9999).prop_map(Number::Int),
    ]
}

fn frame_bytes(left: Number, right: Number) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut e = Encoder::new(&mut bytes);
    e.array(2).unwrap();
    left.encode(&mut e);
    right.encode(&mut e);
    bytes
}

/// Decodes `stream` fed in pieces cut at `cuts`; returns commands, garbage bytes, garbage runs.
fn decode_in_pieces(stream: &[u8], cuts: &[usize]) -> (Vec<WheelCommand>, usize, usize) {
    let mut decoder = CommandDecoder::new(10_000.0, Duration::from_millis(50));
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (stream.len() + 1)).collect();
    cuts.sort_unstable();
    let mut decisions = Vec::new();
    let mut from = 0;
    for cut in cuts.into_iter().chain([stream.len()]) {
        decisions.extend(decoder.push(Duration::ZERO, &stream[from..cut]));
        from = cut;
    }
    let mut commands = Vec::new();
    let (mut garbage, mut runs) = (0, 0);
    for decision in decisions {
        match decision {
            Decoded::Command(c) => commands.push(c),
            Decoded::Rejected(r) => panic!("valid stream rejected: {r:?}"),
            Decoded::Garbage { bytes, new_run } => {
                garbage += bytes;
                runs += usize::from(new_run);
            }
        }
    }
    (commands, garbage, runs)
}

proptest! {
    #[test]
    fn any_split_decodes_identically(
        frames in prop::collection::vec((number(), number()), 1..20),
        cuts in prop::collection::vec(any::<usize>(), 0..40),
    ) {
        let stream: Vec<u8> = frames.iter().flat_map(|&(l, r)| frame_bytes(l, r)).collect();
        let expected: Vec<WheelCommand> = frames
            .iter()
            .map(|&(l, r)| WheelCommand { left_rpm: l.value(), right_rpm: r.value() })
            .collect();
        let (commands, garbage, _) = decode_in_pieces(&stream, &cuts);
        prop_assert_eq!(&commands, &expected);
        prop_assert_eq!(garbage, 0);
        // The same, whole.
        prop_assert_eq!(decode_in_pieces(&stream, &[]).0, expected);
    }

    #[test]
    fn interleaved_garbage_is_skipped_and_counted(
        frames in prop::collection::vec(
            (number(), number(), prop::collection::vec(any::<u8>().prop_filter("not a frame start", |b| *b != 0x82), 0..12)),
            1..15,
        ),
        cuts in prop::collection::vec(any::<usize>(), 0..40),
    ) {
        let mut stream = Vec::new();
        let mut expected = Vec::new();
        let (mut garbage, mut runs) = (0, 0);
        for (l, r, noise) in &frames {
            stream.extend_from_slice(noise);
            garbage += noise.len();
            runs += usize::from(!noise.is_empty());
            stream.extend(frame_bytes(*l, *r));
            expected.push(WheelCommand { left_rpm: l.value(), right_rpm: r.value() });
        }
        let decoded = decode_in_pieces(&stream, &cuts);
        prop_assert_eq!(decoded, (expected, garbage, runs));
    }
}

/// Decisions on `bytes` fed in pieces cut at `cuts`: frames (commands and rejections) in
/// order, and garbage as (bytes, runs).
fn decisions_in_pieces(bytes: &[u8], cuts: &[usize]) -> (Vec<Decoded>, (usize, usize)) {
    let mut decoder = CommandDecoder::new(10_000.0, Duration::from_millis(50));
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (bytes.len() + 1)).collect();
    cuts.sort_unstable();
    let mut frames = Vec::new();
    let (mut garbage, mut runs) = (0, 0);
    let mut from = 0;
    for cut in cuts.into_iter().chain([bytes.len()]) {
        for decision in decoder.push(Duration::ZERO, &bytes[from..cut]) {
            match decision {
                Decoded::Garbage { bytes, new_run } => {
                    garbage += bytes;
                    runs += usize::from(new_run);
                }
                frame => frames.push(frame),
            }
        }
        from = cut;
    }
    (frames, (garbage, runs))
}

proptest! {
    #[test]
    fn arbitrary_bytes_decode_the_same_however_split(
        bytes in prop::collection::vec(
            prop_oneof![3 => Just(0x82u8), 1 => Just(0xFAu8), 1 => Just(0xF9u8), 8 => any::<u8>()],
            0..200,
        ),
        cuts in prop::collection::vec(any::<usize>(), 0..30),
    ) {
        prop_assert_eq!(decisions_in_pieces(&bytes, &cuts), decisions_in_pieces(&bytes, &[]));
    }
}
