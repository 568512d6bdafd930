//! Throughput of the sans-IO core: decoding command frames, and simulating a field run
//! (a command every 100 ms, a reply to each, physics at 1 ms sub-steps with slip noise).
//! And the real-time pty adapter's round trip (command written → report read).
//! `cargo bench -p fake-3pi --bench core`.

use std::fs::OpenOptions;
use std::hint::black_box;
use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use fake_3pi::adapters::Pty;
use fake_3pi::{Fake3pi, Fake3piConfig, TruePose, WheelCommand, WheelCommandDecoder};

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
            let mut decoder = WheelCommandDecoder::new(10_000.0, Duration::from_millis(50));
            let mut decisions = 0;
            decoder.feed(Duration::ZERO, black_box(&stream), |_| decisions += 1);
            black_box(decisions)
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

fn pty_round_trip(c: &mut Criterion) {
    let core = Arc::new(Mutex::new(Fake3pi::new(
        Fake3piConfig::default(),
        TruePose::default(),
        1,
    )));
    let pty = Pty::open(None).expect("pty");
    let path = pty.path().to_path_buf();
    let running = pty.spawn(core, Instant::now()).expect("adapter");
    let mut uart = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .expect("slave");
    let frame = WheelCommand {
        left_rpm: 100.0,
        right_rpm: 100.0,
    }
    .encode();
    c.bench_function("pty command → report", |b| {
        b.iter(|| {
            uart.write_all(&frame).unwrap();
            let mut line = Vec::new();
            let mut buf = [0u8; 128];
            while !line.ends_with(b"\n") {
                let n = uart.read(&mut buf).unwrap();
                line.extend_from_slice(&buf[..n]);
            }
            black_box(line)
        })
    });
    running.join().unwrap();
}

criterion_group!(benches, decode, field_run, pty_round_trip);
criterion_main!(benches);
