//! Throughput of the sans-IO core: decoding command frames, and simulating a field run
//! (a command every 100 ms, a reply to each, physics at 1 ms sub-steps with slip noise).
//! `cargo bench -p fake-3pi --bench core`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fake_3pi::{CommandDecoder, Fake3pi, Fake3piConfig, TruePose, WheelCommand};

fn frames(n: usize) -> Vec<u8> {
    (0..n)
        .flat_map(|i| {
            WheelCommand {
                left_rpm: i as f32,
                right_rpm: -(i as f32),
            }
            .encode()
        })
        .collect()
}

fn decode(c: &mut Criterion) {
    let stream = frames(1000);
    let mut group = c.benchmark_group("decoder");
    group.throughput(Throughput::Bytes(stream.len() as u64));
    group.bench_function("1000 frames", |b| {
        b.iter(|| {
            let mut decoder = CommandDecoder::new(10_000.0, Duration::from_millis(50));
            black_box(decoder.push(Duration::ZERO, black_box(&stream)).len())
        })
    });
    group.finish();
}

fn field_run(c: &mut Criterion) {
    let frame = WheelCommand {
        left_rpm: 400.0,
        right_rpm: 380.0,
    }
    .encode();
    let mut group = c.benchmark_group("fake3pi");
    group.throughput(Throughput::Elements(10)); // simulated seconds
    group.bench_function("10 s of reply-mode driving", |b| {
        b.iter(|| {
            let mut robot = Fake3pi::new(Fake3piConfig::default(), TruePose::default(), 1);
            for i in 0..100u64 {
                let now = Duration::from_millis(i * 100);
                robot.receive(now, &frame);
                while let Some(bytes) = robot.poll_transmit(now) {
                    black_box(bytes);
                }
            }
            black_box(robot.true_pose_at(Duration::from_secs(10)))
        })
    });
    group.finish();
}

criterion_group!(benches, decode, field_run);
criterion_main!(benches);
