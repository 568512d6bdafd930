//! Byte formats: the exact pose request, both reply framings, the yaw formula,
//! the CBOR wheel command, the odometry lines, coalesced waypoint packets and
//! the telemetry JSON.

use robotat_firmware::control::Point;
use robotat_firmware::robotat::{
    encode_pose_request, parse_first_pose, parse_pose_reply, yaw_from_quaternion, MocapScreen,
    MocapVerdict, PoseReplyError,
};
use robotat_firmware::wire::{
    encode_telemetry, encode_waypoint, encode_wheel_command, parse_odometry_report, OdometryReader,
    ReportError, Telemetry, WaypointDecoder,
};
use std::f64::consts::PI;

#[test]
fn the_pose_request_is_exact() {
    assert_eq!(encode_pose_request(125), br#"{"dst":1,"cmd":1,"pld":125}"#);
    assert_eq!(encode_pose_request(0), br#"{"dst":1,"cmd":1,"pld":0}"#);
    assert_eq!(encode_pose_request(7), br#"{"dst":1,"cmd":1,"pld":7}"#);
    assert_eq!(
        encode_pose_request(u32::MAX),
        br#"{"dst":1,"cmd":1,"pld":4294967295}"#
    );
}

#[test]
fn both_reply_framings_parse() {
    let array = b"[0.5,-1.25,0.04,1,0,0,0]";
    let object = br#"{"data": [0.5, -1.25, 0.04, 1, 0, 0, 0]}"#;
    let expected = [0.5, -1.25, 0.04, 1.0, 0.0, 0.0, 0.0];
    assert_eq!(parse_pose_reply(array).unwrap(), vec![expected]);
    assert_eq!(parse_pose_reply(object).unwrap(), vec![expected]);
    assert_eq!(parse_first_pose(array).unwrap(), (expected, array.len()));
    let with_extra = br#"{"ts": 12.5, "ids": [125], "data": [0.5,-1.25,0.04,1,0,0,0], "ok": true}"#;
    assert_eq!(parse_first_pose(with_extra).unwrap().0, expected);
    let two = b"[1,2,3,1,0,0,0, 4,5,6,0,0,0,1]";
    assert_eq!(
        parse_pose_reply(two).unwrap(),
        vec![
            [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0],
            [4.0, 5.0, 6.0, 0.0, 0.0, 0.0, 1.0]
        ]
    );
    assert_eq!(
        parse_first_pose(two).unwrap().0,
        [1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0]
    );
}

#[test]
fn bad_replies_are_told_apart() {
    assert_eq!(
        parse_first_pose(b"[1,2,3,1,0,0"),
        Err(PoseReplyError::Incomplete)
    );
    assert_eq!(
        parse_first_pose(br#"{"data":[1,2,3"#),
        Err(PoseReplyError::Incomplete)
    );
    assert_eq!(parse_first_pose(b""), Err(PoseReplyError::Incomplete));
    assert_eq!(
        parse_first_pose(br#"{"data":[1,2]}"#),
        Err(PoseReplyError::WrongLength)
    );
    assert_eq!(parse_first_pose(b"[]"), Err(PoseReplyError::WrongLength));
    assert_eq!(
        parse_first_pose(br#"{"other":[1,2,3,4,5,6,7]}"#),
        Err(PoseReplyError::WrongLength)
    );
    assert_eq!(
        parse_first_pose(b"[1,2,3,4,5,6,7,8]"),
        Err(PoseReplyError::WrongLength)
    );
    assert_eq!(parse_first_pose(b"hello"), Err(PoseReplyError::Malformed));
    assert_eq!(
        parse_first_pose(br#"["a",2,3,4,5,6,7]"#),
        Err(PoseReplyError::Malformed)
    );
    assert_eq!(
        parse_first_pose(b"[1,2,3,4,5,6,1e999]"),
        Err(PoseReplyError::Malformed)
    );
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
fn the_screen_subtracts_the_marker_offset_and_skips_stale_samples() {
    let mut screen = MocapScreen::new(3.2);
    let body_yaw = 0.5f64;
    let sample = [
        0.1,
        0.2,
        0.04,
        (body_yaw / 2.0).cos(),
        0.0,
        0.0,
        (body_yaw / 2.0).sin(),
    ];
    let MocapVerdict::Fresh(pose) = screen.judge(sample) else {
        panic!("fresh")
    };
    assert_eq!((pose.x, pose.y), (0.1, 0.2));
    // 0.5 − 3.2 = −2.7, inside (−π, π].
    assert!((pose.theta - (0.5 - 3.2)).abs() < 1e-12, "{pose:?}");
    assert_eq!(screen.judge(sample), MocapVerdict::Frozen);
    assert_eq!(screen.judge([0.0; 7]), MocapVerdict::Untracked);
    assert_eq!(
        screen.judge([1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        MocapVerdict::Invalid
    );
    // Wrapping: body yaw −2.0 − 3.2 = −5.2 → 1.083.
    let mut screen = MocapScreen::new(3.2);
    let sample = [0.0, 0.0, 0.04, (-1.0f64).cos(), 0.0, 0.0, (-1.0f64).sin()];
    let MocapVerdict::Fresh(pose) = screen.judge(sample) else {
        panic!("fresh")
    };
    assert!((pose.theta - (-5.2 + 2.0 * PI)).abs() < 1e-12, "{pose:?}");
}

#[test]
fn the_wheel_command_is_cbor_float32() {
    assert_eq!(
        encode_wheel_command(100.0, -50.5),
        [0x82, 0xFA, 0x42, 0xC8, 0x00, 0x00, 0xFA, 0xC2, 0x4A, 0x00, 0x00]
    );
    assert_eq!(
        encode_wheel_command(0.0, 0.0),
        [0x82, 0xFA, 0, 0, 0, 0, 0xFA, 0, 0, 0, 0]
    );
    assert_eq!(
        encode_wheel_command(850.0, -850.0),
        [0x82, 0xFA, 0x44, 0x54, 0x80, 0x00, 0xFA, 0xC4, 0x54, 0x80, 0x00]
    );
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
fn coalesced_and_split_waypoint_packets_all_count() {
    let points = [
        Point { x: 0.5, y: -1.0 },
        Point { x: 0.6, y: -0.9 },
        Point { x: 0.7, y: -0.8 },
        Point { x: 0.8, y: -0.7 },
    ];
    let mut stream = Vec::new();
    for p in points {
        stream.extend_from_slice(&encode_waypoint(p));
    }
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

#[test]
fn telemetry_is_the_field_json() {
    let packet = encode_telemetry(&Telemetry {
        x: 0.12345,
        y: -1.5,
        theta_k: 1.23456,
        xg: 0.0,
        yg: 2.25,
    });
    assert_eq!(
        std::str::from_utf8(packet.as_bytes()).unwrap(),
        r#"{"x":0.1235,"y":-1.5000,"thetaK":1.2346,"xg":0.0000,"yg":2.2500}"#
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
