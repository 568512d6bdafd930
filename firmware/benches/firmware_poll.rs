//! What the firmware's work costs per call: a poll that handles an odometry
//! report and a pose reply, a look-ahead step on a full waypoint ring, and the
//! parsers. `cargo bench -p robotat-firmware`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use robot_wire::{parse_first_pose, OdometryReader};
use robotat_firmware::control::{Lookahead, LookaheadConfig, Point, Pose, PATH_CAPACITY};
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::{ControllerKind, Firmware, FirmwareConfig};
use std::time::Duration;

const REPORT: &[u8] =
    b"{\"x\":120.000,\"y\":-35.500,\"theta\":0.1234,\"drho\":0.0123,\"dtheta\":0.0010}\n";
const REPLY: &[u8] = br#"{"data":[0.1234,-0.5678,0.0400,0.0292,0.0000,0.0000,0.9996]}"#;

fn poll_with_traffic(c: &mut Criterion) {
    for controller in [ControllerKind::Pid, ControllerKind::Lookahead] {
        let mut firmware = Firmware::new(FirmwareConfig {
            controller,
            ..FirmwareConfig::default()
        });
        let mut io = MemoryIo::new();
        let mut t = 0u64;
        c.bench_function(&format!("poll 100 ms of traffic ({controller:?})"), |b| {
            b.iter(|| {
                // One period: a report, the request it triggers, its reply, the command and telemetry.
                io.serial_to_firmware.extend(REPORT);
                t += 10;
                firmware.poll(Duration::from_millis(t), &mut io);
                io.robotat_to_firmware.extend(REPLY);
                t += 5;
                firmware.poll(Duration::from_millis(t), &mut io);
                t += 85;
                firmware.poll(Duration::from_millis(t), &mut io);
                io.serial_from_firmware.clear();
                io.robotat_from_firmware.clear();
                io.telemetry.clear();
            })
        });
    }
}

fn lookahead_step(c: &mut Criterion) {
    let mut lookahead = Lookahead::new(LookaheadConfig::default(), 0.7);
    for i in 0..PATH_CAPACITY {
        let s = i as f64 * 0.1;
        lookahead.push_waypoint(Point {
            x: s,
            y: (s * 2.0).sin() * 0.3,
        });
    }
    c.bench_function("lookahead step, full ring", |b| {
        b.iter(|| {
            lookahead.step(black_box(Pose {
                x: 0.05,
                y: 0.02,
                theta: 0.3,
            }))
        })
    });
}

fn parsers(c: &mut Criterion) {
    c.bench_function("parse pose reply", |b| {
        b.iter(|| parse_first_pose(black_box(REPLY)))
    });
    let mut reader = OdometryReader::default();
    c.bench_function("read odometry line", |b| {
        b.iter(|| {
            reader.feed(black_box(REPORT), |outcome, _| {
                let _ = black_box(outcome);
            })
        })
    });
}

criterion_group!(benches, poll_with_traffic, lookahead_step, parsers);
criterion_main!(benches);
