//! Fuzz target for the 32U4 as a whole: arbitrary bytes fed in 7-byte reads must never panic
//! the core nor make it send a report line longer than 90 bytes, and the true pose stays
//! finite. (The command decoder alone is fuzzed in robot-wire/fuzz, `wheel_command`.)

#![no_main]

use std::time::Duration;

use fake_3pi::{DeviceEvent, Fake3pi, Fake3piConfig, TruePose};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|bytes: &[u8]| {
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
