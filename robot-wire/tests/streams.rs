//! Property tests of every stream decoder: what an encoder writes reads back,
//! and how the bytes are split into reads or run together never changes what
//! is decoded.

use std::time::Duration;

use minicbor::Encoder;
use proptest::prelude::*;
use robot_wire::robotat::{Request, RequestParser};
use robot_wire::{
    decode_telemetry, encode_pose_reply, encode_pose_request, encode_telemetry, encode_waypoint,
    parse_poses, Decoded, Framing, OdometryReader, OdometryReport, Point, Telemetry,
    WaypointDecoder, WheelCommand, WheelCommandDecoder, MAX_REPORT_BYTES,
};

/// `stream` cut into pieces at `cuts` (taken modulo its length).
fn pieces<'a>(stream: &'a [u8], cuts: &[usize]) -> Vec<&'a [u8]> {
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (stream.len() + 1)).collect();
    cuts.sort_unstable();
    let mut out = Vec::new();
    let mut from = 0;
    for cut in cuts.into_iter().chain([stream.len()]) {
        out.push(&stream[from..cut]);
        from = cut;
    }
    out
}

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

/// A frame as minicbor writes it (an independent encoder).
fn frame_bytes(left: Number, right: Number) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut e = Encoder::new(&mut bytes);
    e.array(2).unwrap();
    left.encode(&mut e);
    right.encode(&mut e);
    bytes
}

/// Decisions on `stream` fed in pieces: frames (commands and rejections) in
/// order, and garbage as (bytes, runs).
fn wheel_decisions(stream: &[u8], cuts: &[usize]) -> (Vec<Decoded>, (usize, usize)) {
    let mut decoder = WheelCommandDecoder::new(10_000.0, Duration::from_millis(50));
    let mut frames = Vec::new();
    let (mut garbage, mut runs) = (0, 0);
    for piece in pieces(stream, cuts) {
        decoder.feed(Duration::ZERO, piece, |decision| match decision {
            Decoded::Garbage { bytes, new_run } => {
                garbage += bytes;
                runs += usize::from(new_run);
            }
            frame => frames.push(frame),
        });
    }
    (frames, (garbage, runs))
}

fn commands(frames: &[(Number, Number)]) -> Vec<Decoded> {
    frames
        .iter()
        .map(|&(l, r)| {
            Decoded::Command(WheelCommand {
                left_rpm: l.value(),
                right_rpm: r.value(),
            })
        })
        .collect()
}

fn odometry_report() -> impl Strategy<Value = OdometryReport> {
    (
        -2e4..2e4f64,
        -2e4..2e4f64,
        -3.1..3.1f64,
        -0.5..0.5f64,
        -1.0..1.0f64,
    )
        .prop_map(|(x_mm, y_mm, theta, drho, dtheta)| OdometryReport {
            x_mm,
            y_mm,
            theta,
            drho,
            dtheta,
        })
}

fn pose() -> impl Strategy<Value = [f64; 7]> {
    prop::array::uniform7(-1e4..1e4f64)
}

proptest! {
    #[test]
    fn wheel_commands_decode_however_split(
        frames in prop::collection::vec((number(), number()), 1..20),
        cuts in prop::collection::vec(any::<usize>(), 0..40),
    ) {
        let stream: Vec<u8> = frames.iter().flat_map(|&(l, r)| frame_bytes(l, r)).collect();
        prop_assert_eq!(wheel_decisions(&stream, &cuts), (commands(&frames), (0, 0)));
    }

    #[test]
    fn the_firmware_frame_round_trips(left in any::<f32>(), right in any::<f32>()) {
        let command = WheelCommand { left_rpm: left, right_rpm: right };
        let (frames, garbage) = wheel_decisions(&command.encode(), &[]);
        prop_assert_eq!(garbage, (0, 0));
        let expected = if !(left.is_finite() && right.is_finite()) {
            Decoded::Rejected(robot_wire::RejectReason::NotFinite)
        } else if left.abs() > 10_000.0 || right.abs() > 10_000.0 {
            Decoded::Rejected(robot_wire::RejectReason::Absurd)
        } else {
            Decoded::Command(command)
        };
        prop_assert_eq!(frames, vec![expected]);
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
        let (mut garbage, mut runs) = (0, 0);
        for (l, r, noise) in &frames {
            stream.extend_from_slice(noise);
            garbage += noise.len();
            runs += usize::from(!noise.is_empty());
            stream.extend(frame_bytes(*l, *r));
        }
        let pairs: Vec<_> = frames.iter().map(|&(l, r, _)| (l, r)).collect();
        prop_assert_eq!(wheel_decisions(&stream, &cuts), (commands(&pairs), (garbage, runs)));
    }

    #[test]
    fn arbitrary_bytes_decode_the_same_however_split(
        bytes in prop::collection::vec(
            prop_oneof![3 => Just(0x82u8), 1 => Just(0xFAu8), 1 => Just(0xF9u8), 8 => any::<u8>()],
            0..200,
        ),
        cuts in prop::collection::vec(any::<usize>(), 0..30),
    ) {
        prop_assert_eq!(wheel_decisions(&bytes, &cuts), wheel_decisions(&bytes, &[]));
    }

    #[test]
    fn odometry_lines_read_back_however_split(
        reports in prop::collection::vec(odometry_report(), 1..12),
        cuts in prop::collection::vec(any::<usize>(), 0..30),
    ) {
        let lines: Vec<_> = reports.iter().map(OdometryReport::encode).collect();
        let stream: Vec<u8> = lines.iter().flat_map(|l| l.as_bytes().to_vec()).collect();
        let mut reader = OdometryReader::default();
        let mut got = Vec::new();
        for piece in pieces(&stream, &cuts) {
            reader.feed(piece, |outcome, len| got.push((outcome.expect("a valid line"), len)));
        }
        prop_assert_eq!(got.len(), reports.len());
        for ((report, len), (sent, line)) in got.iter().zip(reports.iter().zip(&lines)) {
            prop_assert!(line.len() <= MAX_REPORT_BYTES);
            prop_assert_eq!(*len, line.len());
            prop_assert!((report.x_mm - sent.x_mm).abs() <= 0.05 + 1e-9);
            prop_assert!((report.theta - sent.theta).abs() <= 5e-5 + 1e-12);
            prop_assert!((report.drho - sent.drho).abs() <= 5e-6 + 1e-12);
            prop_assert!((report.dtheta - sent.dtheta).abs() <= 5e-6 + 1e-12);
        }
    }

    #[test]
    fn waypoints_read_back_however_split(
        points in prop::collection::vec((-5.0..5.0f64, -5.0..5.0f64), 1..20),
        cuts in prop::collection::vec(any::<usize>(), 0..30),
    ) {
        let stream: Vec<u8> = points.iter().flat_map(|&(x, y)| encode_waypoint(Point { x, y })).collect();
        let mut decoder = WaypointDecoder::default();
        let mut got = Vec::new();
        for piece in pieces(&stream, &cuts) {
            decoder.feed(piece, |p| got.push(p));
        }
        let expected: Vec<_> = points
            .iter()
            .map(|&(x, y)| Some(Point { x: f64::from(x as f32), y: f64::from(y as f32) }))
            .collect();
        prop_assert_eq!(got, expected);
    }

    #[test]
    fn telemetry_reads_back(x in -10.0..10.0f64, y in -10.0..10.0f64, theta_k in -3.2..3.2f64, xg in -10.0..10.0f64, yg in -10.0..10.0f64) {
        let sent = Telemetry { x, y, theta_k, xg, yg };
        let got = decode_telemetry(encode_telemetry(&sent).as_bytes()).expect("telemetry");
        for (a, b) in [(got.x, x), (got.y, y), (got.theta_k, theta_k), (got.xg, xg), (got.yg, yg)] {
            prop_assert!((a - b).abs() <= 5e-5 + 1e-12, "{} vs {}", a, b);
        }
    }

    #[test]
    fn pose_replies_read_back_in_both_framings(
        bodies in prop::collection::vec(pose(), 1..5),
        object in any::<bool>(),
    ) {
        let framing = if object { Framing::Object } else { Framing::Array };
        let mut text = String::new();
        encode_pose_reply(framing, &bodies, &mut text).unwrap();
        let mut got = [[0.0; 7]; 5];
        let extent = parse_poses(text.as_bytes(), &mut got).expect("a reply");
        prop_assert_eq!(extent.bodies, bodies.len());
        prop_assert_eq!(extent.len, text.len());
        for (read, sent) in got.iter().zip(&bodies) {
            for (a, b) in read.iter().zip(sent) {
                prop_assert!((a - b).abs() <= 5e-7 + 1e-12, "{} vs {}", a, b);
            }
        }
        // Every proper prefix is a truncated reply, never a wrong one.
        for cut in 0..text.len() {
            prop_assert_eq!(
                parse_poses(&text.as_bytes()[..cut], &mut got),
                Err(robot_wire::PoseReplyError::Incomplete)
            );
        }
    }

    #[test]
    fn requests_frame_the_same_however_split(
        ids in prop::collection::vec(any::<u32>(), 1..10),
        gaps in prop::collection::vec(prop::sample::select(vec!["", " ", "\n", "\r\n", "\t "]), 10),
        cuts in prop::collection::vec(any::<usize>(), 0..30),
    ) {
        let mut stream = Vec::new();
        for (id, gap) in ids.iter().zip(gaps.iter().cycle()) {
            stream.extend_from_slice(encode_pose_request(*id).as_bytes());
            stream.extend_from_slice(gap.as_bytes());
        }
        stream.extend_from_slice(b"EXIT");
        let mut parser = RequestParser::new(1024);
        let mut got = Vec::new();
        for piece in pieces(&stream, &cuts) {
            parser.feed(piece);
            while let Some(outcome) = parser.next_request() {
                got.push(outcome.expect("a valid request"));
            }
        }
        let mut expected: Vec<Option<u32>> = ids.iter().copied().map(Some).collect();
        expected.push(None);
        let got: Vec<Option<u32>> = got
            .iter()
            .map(|r| match r {
                Request::Pose(ids) => Some(ids.as_slice()[0]),
                Request::Exit => None,
            })
            .collect();
        prop_assert_eq!(got, expected);
        prop_assert_eq!(parser.buffered(), 0);
    }
}
