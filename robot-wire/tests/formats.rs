//! The byte formats, exactly: the pose request, both reply framings, the yaw
//! formula, the CBOR wheel command, the odometry lines, coalesced waypoint
//! packets, the telemetry JSON and the request decoder's verdicts.

use std::f64::consts::PI;
use std::fmt::Write as _;

use robot_wire::robotat::{
    decode_request, Framed, Malformed, Request, RequestError, RequestFramer,
};
use robot_wire::{
    decode_telemetry, decode_waypoint, encode_pose_reply, encode_pose_request, encode_telemetry,
    encode_waypoint, parse_first_pose, parse_odometry_report, parse_poses,
    parse_whole_odometry_report, yaw_from_quaternion, Framing, OdometryReader, OdometryReport,
    Point, PoseReplyError, ReportError, Telemetry, WaypointDecoder, WheelCommand,
};

#[test]
fn the_pose_request_is_exact() {
    assert_eq!(
        encode_pose_request(125).as_bytes(),
        br#"{"dst":1,"cmd":1,"pld":125}"#
    );
    assert_eq!(
        encode_pose_request(0).as_bytes(),
        br#"{"dst":1,"cmd":1,"pld":0}"#
    );
    assert_eq!(
        encode_pose_request(7).as_bytes(),
        br#"{"dst":1,"cmd":1,"pld":7}"#
    );
    assert_eq!(
        encode_pose_request(u32::MAX).as_bytes(),
        br#"{"dst":1,"cmd":1,"pld":4294967295}"#
    );
}

/// Every pose of a reply (at most 4 bodies).
fn poses(bytes: &[u8]) -> Result<Vec<[f64; 7]>, PoseReplyError> {
    let mut out = [[0.0; 7]; 4];
    let extent = parse_poses(bytes, &mut out)?;
    Ok(out[..extent.bodies].to_vec())
}

#[test]
fn both_reply_framings_parse() {
    let array = b"[0.5,-1.25,0.04,1,0,0,0]";
    let object = br#"{"data": [0.5, -1.25, 0.04, 1, 0, 0, 0]}"#;
    let expected = [0.5, -1.25, 0.04, 1.0, 0.0, 0.0, 0.0];
    assert_eq!(poses(array).unwrap(), vec![expected]);
    assert_eq!(poses(object).unwrap(), vec![expected]);
    assert_eq!(parse_first_pose(array).unwrap(), (expected, array.len()));
    let with_extra = br#"{"ts": 12.5, "ids": [125], "data": [0.5,-1.25,0.04,1,0,0,0], "ok": true}"#;
    assert_eq!(parse_first_pose(with_extra).unwrap().0, expected);
    let two = b"[1,2,3,1,0,0,0, 4,5,6,0,0,0,1]";
    assert_eq!(
        poses(two).unwrap(),
        vec![
            [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0],
            [4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 1.0]
        ]
    );
    assert_eq!(
        parse_first_pose(two).unwrap().0,
        [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0]
    );
    // Bodies beyond the room given are counted, not kept.
    let mut one = [[0.0; 7]];
    assert_eq!(parse_poses(two, &mut one).unwrap().bodies, 2);
}

#[test]
fn bad_replies_are_told_apart() {
    use PoseReplyError::*;
    let cases: [(&[u8], PoseReplyError); 11] = [
        (b"[1,2,3,1,0,0", Incomplete),
        (br#"{"data":[1,2,3"#, Incomplete),
        (b"", Incomplete),
        (br#"{"data":[1,2]}"#, WrongLength),
        (b"[]", WrongLength),
        (br#"{"other":[1,2,3,4,5,6,7]}"#, WrongLength),
        (b"[1,2,3,4,5,6,7,8]", WrongLength),
        (b"hello", Malformed),
        (br#"["a",2,3,4,5,6,7]"#, Malformed),
        (b"[1,2,3,4,5,6,1e999]", Malformed),
        (b"[1,2,3,4,5,6,7,]", Malformed),
    ];
    for (bytes, error) in cases {
        assert_eq!(
            parse_first_pose(bytes),
            Err(error),
            "{}",
            String::from_utf8_lossy(bytes)
        );
    }
}

#[test]
fn replies_are_written_in_both_framings() {
    let poses = [
        [0.5, -0.25, 0.04, 0.965926, 0.0, -0.0, 0.258819],
        [1e-7, -1e-7, 2.0, f64::NAN, 1.0, 0.0, 0.0],
    ];
    let mut array = String::new();
    encode_pose_reply(Framing::Array, &poses, &mut array).unwrap();
    // a negative zero is `-0` (the lab's never-tracked row); -1e-7 rounds to `0`
    assert_eq!(
        array,
        "[0.5,-0.25,0.04,0.965926,0,-0,0.258819,0,0,2,0,1,0,0]"
    );
    let mut object = String::new();
    encode_pose_reply(Framing::Object, &poses[..1], &mut object).unwrap();
    assert_eq!(
        object,
        r#"{"data":[0.5,-0.25,0.04,0.965926,0,-0,0.258819]}"#
    );
    // the never-tracked row as SPEC §3a quotes it, byte for byte, and read back
    let identity = [0.0, -0.0, 0.0, 1.0, 0.0, -0.0, 0.0];
    let mut row = String::new();
    encode_pose_reply(Framing::Array, &[identity], &mut row).unwrap();
    assert_eq!(row, "[0,-0,0,1,0,-0,0]");
    let (read, used) = parse_first_pose(row.as_bytes()).unwrap();
    assert_eq!((read, used), (identity, row.len()));
    assert!(read[1].is_sign_negative() && read[5].is_sign_negative());
    // Large values are written out in full and read back.
    let mut large = String::new();
    encode_pose_reply(Framing::Array, &[[1e30; 7]], &mut large).unwrap();
    assert!(
        large.starts_with("[1000000000000000019884624838656,"),
        "{large}"
    );
    assert_eq!(poses_of(&large)[0], [1e30; 7]);
}

fn poses_of(text: &str) -> Vec<[f64; 7]> {
    poses(text.as_bytes()).unwrap()
}

#[test]
fn yaw_follows_the_firmware_formula() {
    for yaw in [-3.0, -PI / 2.0, -0.4, 0.0, 0.3, 1.0, PI / 2.0, 2.9] {
        let (qw, qz) = ((yaw / 2.0f64).cos(), (yaw / 2.0f64).sin());
        assert!(
            (yaw_from_quaternion(qw, 0.0, 0.0, qz) - yaw).abs() < 1e-12,
            "{yaw}"
        );
    }
    // The formula itself, on a quaternion with every component set.
    let (qw, qx, qy, qz): (f64, f64, f64, f64) = (0.8, 0.1, -0.2, 0.55);
    let expected = (qz - qx).atan2(qw - qy) + (qx + qz).atan2(qy + qw);
    assert!((yaw_from_quaternion(qw, qx, qy, qz) - expected).abs() < 1e-12);
}

#[test]
fn the_wheel_command_is_cbor_float32() {
    let frame = |left_rpm, right_rpm| {
        WheelCommand {
            left_rpm,
            right_rpm,
        }
        .encode()
    };
    assert_eq!(
        frame(100.0, -50.5),
        [0x82, 0xFA, 0x42, 0xC8, 0x00, 0x00, 0xFA, 0xC2, 0x4A, 0x00, 0x00]
    );
    assert_eq!(frame(0.0, 0.0), [0x82, 0xFA, 0, 0, 0, 0, 0xFA, 0, 0, 0, 0]);
    assert_eq!(
        frame(850.0, -850.0),
        [0x82, 0xFA, 0x44, 0x54, 0x80, 0x00, 0xFA, 0xC4, 0x54, 0x80, 0x00]
    );
    // minicbor reads the same two float32.
    let bytes = frame(12.25, -3.5);
    let mut d = minicbor::Decoder::new(&bytes);
    assert_eq!(d.array().unwrap(), Some(2));
    assert_eq!((d.f32().unwrap(), d.f32().unwrap()), (12.25, -3.5));
}

#[test]
fn odometry_lines_parse_and_garbage_is_counted() {
    let line = br#"{"x":12.500,"y":-3.000,"theta":0.1000,"drho":0.0100,"dtheta":-0.0020}"#;
    let report = parse_odometry_report(line).unwrap();
    assert_eq!(
        (
            report.x_mm,
            report.y_mm,
            report.theta,
            report.drho,
            report.dtheta
        ),
        (12.5, -3.0, 0.1, 0.01, -0.002)
    );
    assert_eq!(
        parse_odometry_report(br#"{"x":1,"y":2,"theta":0}"#),
        Err(ReportError::MissingKey)
    );
    assert_eq!(
        parse_odometry_report(br#"{"drho":5,"dtheta":0}"#),
        Err(ReportError::Implausible)
    );
    // whole: the pose all three or none (a flipped bit in a key leaves part of it); the
    // plain reader takes the missing coordinates as 0, as the field firmware reads them
    for corrupted in [
        &br#"{"z":-254.8,"y":3374.9,"theta":2.6884,"drho":0.04980,"dtheta":0.21664}"#[..],
        br#"{"x":-254.8,"y":3374.9,"thuta":2.6884,"drho":0.04980,"dtheta":0.21664}"#,
        br#"{"x":-254.8,"drho":0.04980,"dtheta":0.21664}"#,
    ] {
        assert_eq!(
            parse_whole_odometry_report(corrupted),
            Err(ReportError::MissingKey),
            "{}",
            String::from_utf8_lossy(corrupted)
        );
        assert!(parse_odometry_report(corrupted).is_ok());
        let mut whole = OdometryReader::default().requiring_whole_pose(true);
        let mut plain = OdometryReader::default();
        let mut line = corrupted.to_vec();
        line.push(b'\n');
        let (mut whole_out, mut plain_out) = (Vec::new(), Vec::new());
        whole.feed(&line, |r, _| whole_out.push(r));
        plain.feed(&line, |r, _| plain_out.push(r));
        assert_eq!(whole_out, vec![Err(ReportError::MissingKey)]);
        assert!(matches!(plain_out[..], [Ok(_)]), "{plain_out:?}");
    }
    for whole in [
        &br#"{"x":1.0,"y":2.0,"theta":0.5,"drho":0.01,"dtheta":0.02}"#[..],
        br#"{"drho":0.01,"dtheta":0.02}"#,
    ] {
        assert!(parse_whole_odometry_report(whole).is_ok());
    }
    let deltas_only = parse_odometry_report(br#"{"drho":0.01,"dtheta":0.02}"#).unwrap();
    assert_eq!(
        (deltas_only.x_mm, deltas_only.y_mm, deltas_only.theta),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(
        parse_odometry_report(br#"{"drho":"a","dtheta":0}"#),
        Err(ReportError::Malformed)
    );

    let mut reader = OdometryReader::default();
    let mut outcomes = Vec::new();
    let stream = [
        &b"\xff\x00garbage\n"[..],
        b"{\"drho\":0.01,",
        b"\"dtheta\":0.02}\n\n",
        b"noise{\"drho\":0.03,\"dtheta\":0}\r\n",
        b"\"dtheta\":0.5}\n",
        b"{\"drho\":0.04,\"dtheta\":0}\n",
    ];
    for chunk in stream {
        reader.feed(chunk, |outcome, _| outcomes.push(outcome.map(|r| r.drho)));
    }
    assert_eq!(
        outcomes,
        vec![
            Err(ReportError::Malformed),
            Ok(0.01),
            Ok(0.03),
            Err(ReportError::Malformed),
            Ok(0.04)
        ]
    );
    let mut long = vec![b'{'; 300];
    long.push(b'\n');
    long.extend_from_slice(b"{\"drho\":0.05,\"dtheta\":0}\n");
    outcomes.clear();
    reader.feed(&long, |outcome, _| outcomes.push(outcome.map(|r| r.drho)));
    assert_eq!(outcomes, vec![Err(ReportError::TooLong), Ok(0.05)]);
}

#[test]
fn the_32u4_line_reads_back() {
    let report = OdometryReport {
        x_mm: -1234.5,
        y_mm: 0.04,
        theta: 3.0,
        drho: 0.012345,
        dtheta: -0.5,
    };
    let line = report.encode();
    assert_eq!(
        line.as_str(),
        "{\"x\":-1234.5,\"y\":0.0,\"theta\":3.0000,\"drho\":0.01235,\"dtheta\":-0.50000}\n"
    );
    let mut got = Vec::new();
    OdometryReader::default().feed(line.as_bytes(), |outcome, len| got.push((outcome, len)));
    let expected = OdometryReport {
        y_mm: 0.0,
        drho: 0.01235,
        ..report
    };
    assert_eq!(got, vec![(Ok(expected), line.len())]);
}

#[test]
fn coalesced_and_split_waypoint_packets_all_count() {
    let points = [
        Point { x: 0.5, y: -1.0 },
        Point { x: 0.6, y: -0.9 },
        Point { x: 0.7, y: -0.8 },
        Point { x: 0.8, y: -0.7 },
    ];
    let stream: Vec<u8> = points.iter().flat_map(|&p| encode_waypoint(p)).collect();
    let mut decoder = WaypointDecoder::default();
    let mut got = Vec::new();
    // Three records in one packet, then the fourth split 3 + 5.
    decoder.feed(&stream[..27], |p| got.push(p));
    decoder.feed(&stream[27..], |p| got.push(p));
    let expected: Vec<_> = points
        .iter()
        .map(|p| {
            Some(Point {
                x: f64::from(p.x as f32),
                y: f64::from(p.y as f32),
            })
        })
        .collect();
    assert_eq!(got, expected);
    // Non-finite or off-platform records are refused, and the stream stays aligned.
    let mut bad = Vec::new();
    bad.extend_from_slice(&f32::NAN.to_le_bytes());
    bad.extend_from_slice(&0.0f32.to_le_bytes());
    bad.extend_from_slice(&1e6f32.to_le_bytes());
    bad.extend_from_slice(&0.0f32.to_le_bytes());
    bad.extend_from_slice(&encode_waypoint(Point { x: 1.0, y: 2.0 }));
    got.clear();
    decoder.feed(&bad, |p| got.push(p));
    assert_eq!(got, vec![None, None, Some(Point { x: 1.0, y: 2.0 })]);
}

/// docs/interfaces.md: a waypoint decodes when both coordinates are finite and within 10 m
/// (`MAX_WAYPOINT_M`) of the origin, its bound included; a hair beyond on either axis is refused.
#[test]
fn a_waypoint_within_10_m_is_taken_and_one_beyond_refused() {
    let record = |x: f32, y: f32| {
        let mut r = [0u8; 8];
        r[..4].copy_from_slice(&x.to_le_bytes());
        r[4..].copy_from_slice(&y.to_le_bytes());
        r
    };
    for (x, y) in [(10.0, -10.0), (-10.0, 10.0), (0.0, 0.0)] {
        assert_eq!(
            decode_waypoint(&record(x, y)),
            Some(Point {
                x: f64::from(x),
                y: f64::from(y)
            }),
            "({x}, {y})"
        );
    }
    for (x, y) in [(10.001, 0.0), (0.0, -10.001), (f32::INFINITY, 0.0)] {
        assert_eq!(decode_waypoint(&record(x, y)), None, "({x}, {y})");
    }
}

#[test]
fn telemetry_is_the_field_json() {
    let t = Telemetry {
        x: 0.12345,
        y: -1.5,
        theta_k: 1.23456,
        xg: 0.0,
        yg: 2.25,
    };
    let packet = encode_telemetry(&t);
    assert_eq!(
        packet.as_str(),
        r#"{"x":0.1235,"y":-1.5000,"thetaK":1.2346,"xg":0.0000,"yg":2.2500}"#
    );
    assert_eq!(
        decode_telemetry(packet.as_bytes()),
        Some(Telemetry {
            x: 0.1235,
            theta_k: 1.2346,
            ..t
        })
    );
    let packet = encode_telemetry(&Telemetry {
        x: f64::NAN,
        y: f64::INFINITY,
        theta_k: -1e300,
        xg: 0.0,
        yg: 0.0,
    });
    let value: serde_json::Value = serde_json::from_slice(packet.as_bytes()).expect("valid JSON");
    assert_eq!(value["x"], 0.0);
    assert_eq!(value["y"], 0.0);
    assert_eq!(value["thetaK"], -1e9);
}

#[cfg(feature = "serde")]
#[test]
fn the_serde_names_are_the_wires() {
    let t = Telemetry {
        x: 0.5,
        y: -1.0,
        theta_k: 0.25,
        xg: 0.0,
        yg: 2.0,
    };
    assert_eq!(
        serde_json::to_string(&t).unwrap(),
        r#"{"x":0.5,"y":-1.0,"thetaK":0.25,"xg":0.0,"yg":2.0}"#
    );
    assert_eq!(
        serde_json::to_string(&Framing::Object).unwrap(),
        r#""object""#
    );
    assert!(serde_json::from_str::<Point>(r#"{"x":1,"y":2,"z":3}"#).is_err());
}

#[test]
fn only_telemetry_decodes_as_telemetry() {
    let t = decode_telemetry(br#"{"x":0.5,"y":-1,"thetaK":0.1,"xg":0.6,"yg":-1.1, "extra":[1]} "#)
        .unwrap();
    assert_eq!((t.theta_k, t.yg), (0.1, -1.1));
    for bad in [
        &br#"{"x":1}"#[..],
        b"\xff",
        br#"{"x":0.5,"y":-1,"thetaK":0.1,"xg":0.6,"yg":-1.1}x"#,
        br#"{"x":0.5,"x":0.5,"y":-1,"thetaK":0.1,"xg":0.6,"yg":-1.1}"#,
        br#"{"x":"0.5","y":-1,"thetaK":0.1,"xg":0.6,"yg":-1.1}"#,
    ] {
        assert_eq!(
            decode_telemetry(bad),
            None,
            "{}",
            String::from_utf8_lossy(bad)
        );
    }
}

/// The decoded request, or its error's message.
fn request(bytes: &[u8]) -> Result<Vec<u32>, String> {
    match decode_request(bytes) {
        Ok(Request::Pose(ids)) => Ok(ids.as_slice().to_vec()),
        Ok(Request::Exit) => Err("exit".into()),
        Err(RequestError::Malformed(m)) => Err(m.to_string()),
        Err(e) => Err(format!("{e:?}")),
    }
}

#[test]
fn requests_decode_and_bad_ones_say_why() {
    assert_eq!(request(br#"{"dst":1,"cmd":1,"pld":125}"#), Ok(vec![125]));
    assert_eq!(
        request(br#"{ "pld" : [2, 125,1] , "cmd":1, "dst":1, "x":{"y":[null]} }"#),
        Ok(vec![2, 125, 1])
    );
    assert_eq!(
        request(br#"{"dst":1,"cmd":1,"pld":7,"pld":[]}"#),
        Ok(vec![])
    );
    let cases: [(&[u8], &str); 9] = [
        (
            br#"{"dst":1,"cmd":1,"pld":1,}"#,
            "invalid JSON: trailing comma at line 1 column 26",
        ),
        (
            b"{\"dst\":1,\n\"cmd\" 1}",
            "invalid JSON: expected `:` at line 2 column 7",
        ),
        (
            br#"{"dst":"1","cmd":1,"pld":1}"#,
            "`dst` and `cmd` must be integers",
        ),
        (
            br#"{"dst":1.0,"cmd":1,"pld":1}"#,
            "`dst` and `cmd` must be integers",
        ),
        (
            br#"{"dst":1,"cmd":1}"#,
            "`pld` must be a non-negative integer id or a list of them",
        ),
        (
            br#"{"dst":1,"cmd":1,"pld":-3}"#,
            "`pld` must be a non-negative integer id or a list of them",
        ),
        (
            br#"{"dst":1,"cmd":1,"pld":4294967296}"#,
            "`pld` must be a non-negative integer id or a list of them",
        ),
        (
            br#"{"dst":1,"cmd":1,"pld":[1,"2"]}"#,
            "`pld` must be a non-negative integer id or a list of them",
        ),
        (
            br#"{"dst":2,"cmd":5,"pld":1}"#,
            "UnknownCommand { dst: 2, cmd: 5 }",
        ),
    ];
    for (bytes, why) in cases {
        assert_eq!(
            request(bytes),
            Err(why.to_string()),
            "{}",
            String::from_utf8_lossy(bytes)
        );
    }
    let ids = vec!["1"; 257].join(",");
    assert_eq!(
        request(format!(r#"{{"dst":1,"cmd":1,"pld":[{ids}]}}"#).as_bytes()),
        Err("`pld` names 257 ids, at most 256 allowed".into())
    );
}

#[test]
fn a_bad_start_shows_its_first_bytes_as_rust_would() {
    for start in [
        &b"hello"[..],
        b"[1,2,3]",
        b"\xff\xfe{}",
        b"it's \"quoted\"\t\x01 and more than sixteen",
        b"e\xcc\x81\xe2\x82",
    ] {
        let mut framer = RequestFramer::new(1024);
        let Framed::Done {
            outcome: Err(RequestError::Malformed(m @ Malformed::BadStart { .. })),
            ..
        } = framer.next(start)
        else {
            panic!("{start:?} is not a request start");
        };
        let shown = String::from_utf8_lossy(&start[..start.len().min(16)]);
        assert_eq!(
            m.to_string(),
            format!("expected a JSON object or EXIT, got {shown:?}")
        );
    }
}

#[test]
fn the_framer_cuts_requests_and_exit_out_of_a_stream() {
    let stream =
        b" {\"dst\":1,\"cmd\":1,\"pld\":1}\n{\"a\":\"}{\",\"dst\":1,\"cmd\":1,\"pld\":[2]}EXIT{";
    let mut framer = RequestFramer::new(1024);
    let mut at = 0;
    let mut got = Vec::new();
    loop {
        match framer.next(&stream[at..]) {
            Framed::Done { len, outcome } => {
                at += len;
                got.push(outcome);
            }
            Framed::Incomplete { skip } => {
                at += skip;
                break;
            }
        }
    }
    assert_eq!(got.len(), 3);
    assert!(matches!(&got[1], Ok(Request::Pose(ids)) if ids.as_slice() == [2]));
    assert_eq!(got[2], Ok(Request::Exit));
    assert_eq!(&stream[at..], b"{", "the partial request stays buffered");
    // Over the cap, complete or not.
    let mut framer = RequestFramer::new(8);
    assert_eq!(
        framer.next(br#"{"dst":1,"cmd":1}"#),
        Framed::Done {
            len: 0,
            outcome: Err(RequestError::Oversized { bytes: 17 })
        }
    );
    let mut framer = RequestFramer::new(8);
    assert_eq!(
        framer.next(br#"  {"dst":1,"#),
        Framed::Done {
            len: 2,
            outcome: Err(RequestError::Oversized { bytes: 9 })
        }
    );
    let mut text = String::new();
    write!(text, "{:?}", RequestFramer::new(1).next(b"EX")).unwrap();
    assert_eq!(text, "Incomplete { skip: 0 }");
}

mod number_text {
    //! The reply's numbers through the fast integer path are the formatter's digits.
    use proptest::prelude::*;
    use robot_wire::robotat::encode_pose_reply;
    use robot_wire::Framing;

    /// The reply as the formatter alone writes it (the rule of `encode_pose_reply`).
    fn formatted(value: f64) -> String {
        let value = if value.is_finite() { value } else { 0.0 };
        if value == 0.0 && value.is_sign_negative() {
            return "-0".to_string();
        }
        let text = format!("{value:.6}");
        let text = text.trim_end_matches('0').trim_end_matches('.');
        if text == "-0" { "0" } else { text }.to_string()
    }

    fn encoded(value: f64) -> String {
        let mut out = String::new();
        encode_pose_reply(Framing::Array, &[[value; 7]], &mut out).unwrap();
        let first = out.trim_start_matches('[').split(',').next().unwrap();
        first.trim_end_matches(']').to_string()
    }

    #[test]
    fn halves_edges_and_large_values_match_the_formatter() {
        for value in [
            0.0,
            -0.0,
            0.5e-6,
            -0.5e-6,
            1.5e-6,
            2.5e-6,
            0.1234565,
            0.1234575,
            -0.1234565,
            1.0000005,
            999_999.999_999_5,
            1e6,
            -1e6,
            1e6 + 0.25,
            123_456_789.123_456_7,
            1e300,
            -1e-7,
            -4e-7,
            4e-7,
            0.9999995,
            -0.9999995,
            0.000_001,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
        ] {
            assert_eq!(encoded(value), formatted(value), "{value:e}");
        }
    }

    proptest! {
        #[test]
        fn any_pose_number_matches_the_formatter(value in -3.0e6f64..3.0e6) {
            prop_assert_eq!(encoded(value), formatted(value));
        }

        #[test]
        fn large_numbers_match_the_formatter(value in -1.0e13f64..1.0e13) {
            prop_assert_eq!(encoded(value), formatted(value));
        }

        #[test]
        fn values_on_the_micro_grid_and_its_halves_match(micro in -2_000_000_000i64..2_000_000_000, half in 0..3u8) {
            let value = (micro as f64 + f64::from(half) * 0.5) / 1e6;
            prop_assert_eq!(encoded(value), formatted(value));
        }
    }
}
