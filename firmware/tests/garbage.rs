//! Garbage on every input never panics the firmware and never makes its
//! estimate or command non-finite (seeded property tests).

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use robot_wire::{parse_first_pose, parse_odometry_report, parse_poses, OdometryReader};
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::{ControllerKind, Firmware, FirmwareConfig};
use std::time::Duration;

fn config() -> Config {
    Config {
        cases: 256,
        rng_seed: RngSeed::Fixed(0x5eed_f1a3),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Bytes that look like the real thing often enough to reach deep paths.
fn noisy_bytes() -> impl Strategy<Value = Vec<u8>> {
    let pieces = prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..40),
        Just(br#"{"x":1,"y":2,"theta":0.1,"drho":0.01,"dtheta":0.02}"#.to_vec()),
        Just(b"\n".to_vec()),
        Just(b"[0.1,0.2,0.04,1,0,0,0]".to_vec()),
        Just(br#"{"data":[1e308,-1e308,0,0.5,0.5,0.5,0.5]}"#.to_vec()),
        Just(b"[[[[[[[[[[[[[[[[[[[[".to_vec()),
        Just(br#"{"drho":-0.9,"dtheta":6.2}"#.to_vec()),
        Just(b"{\"drho\":1e-320,\"dtheta\":-0}\n".to_vec()),
    ];
    proptest::collection::vec(pieces, 0..12).prop_map(|v| v.concat())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn parsers_take_any_bytes(bytes in noisy_bytes()) {
        // any Ok is finite and of the documented shape: a reply of whole 7-number bodies that
        // takes no more bytes than it was given; a report with steps within their bounds
        if let Ok((pose, len)) = parse_first_pose(&bytes) {
            prop_assert!(pose.iter().all(|v| v.is_finite()), "{pose:?}");
            prop_assert!(len > 0 && len <= bytes.len());
        }
        let mut poses = [[0.0; 7]; 3];
        if let Ok(extent) = parse_poses(&bytes, &mut poses) {
            prop_assert!(extent.bodies >= 1 && extent.len > 0 && extent.len <= bytes.len());
            let kept = extent.bodies.min(poses.len());
            prop_assert!(poses[..kept].iter().flatten().all(|v| v.is_finite()), "{poses:?}");
            prop_assert!(poses[kept..].iter().flatten().all(|v| *v == 0.0), "{poses:?}");
        }
        if let Ok(r) = parse_odometry_report(&bytes) {
            let fields = [r.x_mm, r.y_mm, r.theta, r.drho, r.dtheta];
            prop_assert!(fields.iter().all(|v| v.is_finite()), "{r:?}");
            prop_assert!(r.drho.abs() <= 1.0 && r.dtheta.abs() <= 2.0 * std::f64::consts::PI, "{r:?}");
        }
        let mut reader = OdometryReader::default();
        reader.feed(&bytes, |outcome, _| {
            if let Ok(r) = outcome {
                assert!(r.drho.is_finite() && r.dtheta.is_finite());
            }
        });
    }

    #[test]
    fn the_firmware_takes_garbage_on_every_link(
        chunks in proptest::collection::vec((0u8..4, noisy_bytes(), 1u64..120), 1..40),
        lookahead in any::<bool>(),
    ) {
        let controller = if lookahead { ControllerKind::Lookahead } else { ControllerKind::Pid };
        let mut firmware = Firmware::new(FirmwareConfig { controller, ..FirmwareConfig::default() });
        let mut io = MemoryIo::new();
        let mut t = 0;
        for (link, bytes, gap) in chunks {
            match link {
                0 => io.serial_to_firmware.extend(&bytes),
                1 => io.robotat_to_firmware.extend(&bytes),
                2 => io.waypoints_to_firmware.extend(&bytes),
                _ => io.close_robotat(),
            }
            t += gap;
            firmware.poll(Duration::from_millis(t), &mut io);
            let state = firmware.state();
            let e = state.estimate;
            prop_assert!(e.x.is_finite() && e.y.is_finite() && e.theta.is_finite(), "{:?}", state);
            prop_assert!(state.wheels.left_rpm.abs() <= 850.0 && state.wheels.right_rpm.abs() <= 850.0);
            prop_assert!(firmware.next_wakeup() > Duration::from_millis(t), "every due task ran");
        }
        for command in io.take_serial().chunks(11) {
            prop_assert_eq!(command.len(), 11);
            prop_assert_eq!(command[0], 0x82);
        }
    }
}
