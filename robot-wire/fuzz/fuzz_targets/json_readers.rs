//! Fuzz target for the JSON readers of the firmware's links: pose replies, odometry lines,
//! telemetry datagrams and waypoint records take any bytes without panicking; what they accept
//! is finite, and a report line the 32U4 writes for any numbers fits 90 bytes and reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use robot_wire::{
    decode_telemetry, parse_first_pose, parse_poses, OdometryReader, OdometryReport,
    WaypointDecoder, MAX_REPORT_BYTES,
};

fuzz_target!(|data: &[u8]| {
    if let Ok((pose, len)) = parse_first_pose(data) {
        assert!(pose.iter().all(|v| v.is_finite()) && len <= data.len());
    }
    let _ = parse_poses(data, &mut [[0.0; 7]; 2]);
    if let Some(t) = decode_telemetry(data) {
        assert!(t.x.is_finite() && t.theta_k.is_finite());
    }
    OdometryReader::default().feed(data, |outcome, _| {
        if let Ok(r) = outcome {
            assert!(r.drho.is_finite() && r.dtheta.is_finite());
        }
    });
    WaypointDecoder::default().feed(data, |p| {
        if let Some(p) = p {
            assert!(p.x.is_finite() && p.y.is_finite());
        }
    });
    if let Some(raw) = data.get(..40) {
        let f = |i: usize| f64::from_le_bytes(raw[i * 8..i * 8 + 8].try_into().unwrap());
        let report = OdometryReport { x_mm: f(0), y_mm: f(1), theta: f(2), drho: f(3), dtheta: f(4) };
        let line = report.encode();
        assert!(line.len() <= MAX_REPORT_BYTES, "{}", line.as_str());
        let mut read = 0;
        OdometryReader::default().feed(line.as_bytes(), |_, _| read += 1);
        assert_eq!(read, 1, "{}", line.as_str());
    }
});
