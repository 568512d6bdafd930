//! Transcripts on a virtual clock: command bytes in, report lines out, with their times.
//! Each snapshot reads as the serial line would look to the firmware.

use std::fmt::Write as _;
use std::time::Duration;

use fake_3pi::{
    Counters, Fake3pi, Fake3piConfig, OdometryReport, ReportMode, SerialFaults, TruePose,
    WheelCommand,
};

fn frame(left_rpm: f32, right_rpm: f32) -> Vec<u8> {
    WheelCommand {
        left_rpm,
        right_rpm,
    }
    .encode()
    .to_vec()
}

/// What crossed the serial line, in order, and the counters at the end.
struct Transcript {
    writes: Vec<Write>,
    counters: Counters,
}

/// One write on the line at a millisecond: towards the 32U4, or out of it.
enum Write {
    In(u64, Vec<u8>),
    Out(u64, Vec<u8>),
}

impl Transcript {
    /// One line per write: `t=…ms in <hex>` or `t=…ms out <escaped text>`, then the counters.
    fn render(&self) -> String {
        let mut out = String::new();
        for write in &self.writes {
            match write {
                Write::In(t, bytes) => writeln!(out, "t={t}ms in  {}", hex(bytes)),
                Write::Out(t, bytes) => writeln!(
                    out,
                    "t={t}ms out {}",
                    String::from_utf8_lossy(bytes).escape_debug()
                ),
            }
            .unwrap();
        }
        writeln!(
            out,
            "counters {}",
            serde_json::to_string(&self.counters).unwrap()
        )
        .unwrap();
        out
    }

    /// The 32U4's writes: (ms, bytes).
    fn outs(&self) -> Vec<(u64, &[u8])> {
        self.writes
            .iter()
            .filter_map(|w| match w {
                Write::Out(t, bytes) => Some((*t, bytes.as_slice())),
                Write::In(..) => None,
            })
            .collect()
    }

    /// The milliseconds at which commands went in.
    fn ins(&self) -> Vec<u64> {
        self.writes
            .iter()
            .filter_map(|w| match w {
                Write::In(t, _) => Some(*t),
                Write::Out(..) => None,
            })
            .collect()
    }

    /// Every complete line the 32U4 wrote (writes joined, split after each newline), parsed as
    /// the firmware would: the report's five numbers, or `None` for a line that is not one.
    fn reports(&self) -> Vec<Option<OdometryReport>> {
        let bytes: Vec<u8> = self
            .outs()
            .iter()
            .flat_map(|(_, b)| b.iter().copied())
            .collect();
        bytes
            .split_inclusive(|b| *b == b'\n')
            .filter(|line| line.ends_with(b"\n"))
            .map(|line| {
                let v: serde_json::Value = serde_json::from_slice(line).ok()?;
                let f = |key: &str| v.get(key)?.as_f64();
                Some(OdometryReport {
                    x_mm: f("x")?,
                    y_mm: f("y")?,
                    theta: f("theta")?,
                    drho: f("drho")?,
                    dtheta: f("dtheta")?,
                })
            })
            .collect()
    }
}

/// Feeds `inputs` (time in ms, bytes) and polls the output every millisecond up to `until_ms`.
fn transcript(robot: &mut Fake3pi, inputs: &[(u64, Vec<u8>)], until_ms: u64) -> Transcript {
    let mut writes = Vec::new();
    for t in 0..=until_ms {
        let now = Duration::from_millis(t);
        for (_, bytes) in inputs.iter().filter(|(at, _)| *at == t) {
            writes.push(Write::In(t, bytes.clone()));
            robot.receive(now, bytes);
        }
        while let Some(bytes) = robot.poll_transmit(now) {
            writes.push(Write::Out(t, bytes));
        }
    }
    Transcript {
        writes,
        counters: robot.counters(),
    }
}

/// The same run without serial faults (the physics draws from its own stream of the seed, so
/// the reports are the ones the faults were applied to): the bytes the 32U4 wrote, in order.
fn unfaulted(
    config: &Fake3piConfig,
    seed: u64,
    inputs: &[(u64, Vec<u8>)],
    until_ms: u64,
) -> Vec<Vec<u8>> {
    let clean = Fake3piConfig {
        faults: SerialFaults::default(),
        ..config.clone()
    };
    let mut robot = Fake3pi::new(clean, TruePose::default(), seed);
    let t = transcript(&mut robot, inputs, until_ms);
    t.outs().iter().map(|(_, b)| b.to_vec()).collect()
}

/// Every report parsed; none lost.
fn all_parse(reports: &[Option<OdometryReport>]) -> Vec<OdometryReport> {
    reports
        .iter()
        .map(|r| r.expect("a report line the firmware parses"))
        .collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn reply_mode_answers_each_command() {
    let mut robot = Fake3pi::new(Fake3piConfig::ideal(), TruePose::default(), 1);
    let inputs = vec![
        (0, frame(300.0, 300.0)),
        (100, frame(300.0, 300.0)),
        (200, frame(200.0, 400.0)),
        (300, frame(-850.0, 850.0)),
        (400, frame(0.0, 0.0)),
        (500, frame(0.0, 0.0)),
    ];
    let t = transcript(&mut robot, &inputs, 600);
    insta::assert_snapshot!(t.render());
    // one report per command, in the same millisecond
    let outs: Vec<u64> = t.outs().iter().map(|(at, _)| *at).collect();
    assert_eq!(outs, t.ins());
    let r = all_parse(&t.reports());
    assert_eq!((t.counters.commands, t.counters.reports), (6, 6));
    assert_eq!(
        r[0],
        OdometryReport::default(),
        "nothing moved before the first command"
    );
    // straight ahead at first: x (mm) is the sum of the distances (m), no turn
    assert!(
        (r[2].x_mm - 1000.0 * (r[1].drho + r[2].drho)).abs() < 0.1,
        "{r:?}"
    );
    assert!(
        r[..3].iter().all(|r| r.theta == 0.0 && r.y_mm == 0.0),
        "{r:?}"
    );
    // 200/400 rpm turns left; −850/850 spins on the spot: a big turn, little distance
    assert!(
        r[3].dtheta > 0.0 && r[4].dtheta > 2.0 && r[4].drho < r[3].drho,
        "{r:?}"
    );
    // stopped: the wheels run down, the distance per report shrinks
    assert!(r[5].drho < r[4].drho, "{r:?}");
    let bytes: usize = t.outs().iter().map(|(_, b)| b.len()).sum();
    assert_eq!(t.counters.bytes_sent, bytes as u64);
}

#[test]
fn split_frames_garbage_and_rejections() {
    let mut robot = Fake3pi::new(Fake3piConfig::ideal(), TruePose::default(), 1);
    let good = frame(400.0, 400.0);
    let nan = [0x82, 0xF9, 0x7E, 0x00, 0x00].to_vec();
    let inputs = vec![
        (0, good[..5].to_vec()),
        (1, good[5..].to_vec()),
        (100, [b"noise".to_vec(), frame(500.0, 500.0)].concat()),
        (200, nan),
        (300, [0x82, 0x19, 0x01, 0xF4, 0xF9, 0x5F, 0xD0].to_vec()), // [500, half 500.0]
    ];
    let t = transcript(&mut robot, &inputs, 400);
    insta::assert_snapshot!(t.render());
    // the split frame is answered once whole (1 ms), the frame after the noise at once, the
    // NaN frame not at all, the integer/half-float frame at once
    let outs: Vec<u64> = t.outs().iter().map(|(at, _)| *at).collect();
    assert_eq!(outs, [1, 100, 300]);
    let c = t.counters;
    assert_eq!((c.commands, c.rejected_commands), (3, 1));
    assert_eq!(c.garbage_bytes, 5, "the five bytes of \"noise\"");
    assert_eq!(c.decode_errors, 2, "a run of garbage and a rejected frame");
    let r = all_parse(&t.reports());
    // 500 rpm from 100 ms (the NaN changed nothing): 200 ms at 500 rpm ≈ 0.17 m, minus the lag
    assert!(r[2].drho > r[1].drho && r[2].drho < 0.17, "{r:?}");
}

#[test]
fn periodic_mode_reports_without_commands() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 50 },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    let inputs = vec![(20, frame(600.0, 600.0))];
    let t = transcript(&mut robot, &inputs, 200);
    insta::assert_snapshot!(t.render());
    // every 50 ms from power-on, none in reply to the command at 20 ms
    let outs: Vec<u64> = t.outs().iter().map(|(at, _)| *at).collect();
    assert_eq!(outs, [50, 100, 150, 200]);
    assert_eq!((t.counters.commands, t.counters.reports), (1, 4));
    let r = all_parse(&t.reports());
    // speeding up towards 600 rpm (≈ 1 m/s): each 50 ms covers more, at most 5 cm
    assert!(r.windows(2).all(|w| w[1].drho > w[0].drho), "{r:?}");
    assert!(
        r.iter().all(|r| r.drho < 0.0503 && r.dtheta == 0.0),
        "{r:?}"
    );
    let total: f64 = r.iter().map(|r| r.drho).sum();
    assert!((r[3].x_mm - 1000.0 * total).abs() < 0.2, "{r:?}");
}

#[test]
fn wire_timing_at_115200_baud() {
    let config = Fake3piConfig {
        wire_timing: true,
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    // 11 command bytes: complete after 0.955 ms, then the ~70-byte reply takes ~6 ms.
    let inputs = vec![(0, frame(100.0, 100.0)), (100, frame(100.0, 100.0))];
    let t = transcript(&mut robot, &inputs, 120);
    insta::assert_snapshot!(t.render());
    // 11 bytes in (0.955 ms), then the reply's bytes out at 10 bits each: ~7 ms after the
    // command, in one write
    let outs = t.outs();
    assert_eq!(outs.len(), 2);
    for ((at, bytes), sent) in outs.iter().zip([0u64, 100]) {
        let transfer_ms = (11 + bytes.len()) as f64 * 10.0 / 115.2;
        assert!(
            (*at as f64 - (sent as f64 + transfer_ms)).abs() <= 1.0,
            "{} bytes at {at} ms, sent at {sent} ms",
            bytes.len()
        );
    }
    assert_eq!(all_parse(&t.reports()).len(), 2);
}

#[test]
fn serial_faults_split_and_concatenate() {
    let config = Fake3piConfig {
        faults: SerialFaults {
            split_probability: 0.5,
            split_gap_ms: 30.0,
            concatenate_probability: 0.3,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config.clone(), TruePose::default(), 3);
    let inputs: Vec<_> = (0..8).map(|i| (i * 100, frame(300.0, 310.0))).collect();
    let t = transcript(&mut robot, &inputs, 850);
    insta::assert_snapshot!(t.render());
    let f = t.counters.faults;
    // seed 3's counts, exact: the snapshot above shows these very faults, so the counts are
    // the same contract (determinism); that the rates follow the configured probabilities is
    // `fault_rates_follow_their_probabilities`'
    assert_eq!((f.splits, f.concatenations), (2, 3), "{f:?}");
    // split reports end a write without their newline; concatenated ones share a write
    let outs = t.outs();
    let unfinished = outs.iter().filter(|(_, b)| !b.ends_with(b"\n")).count();
    assert_eq!(unfinished as u64, f.splits);
    let shared = outs
        .iter()
        .filter(|(_, b)| b.iter().filter(|c| **c == b'\n').count() == 2)
        .count();
    assert_eq!(shared, 2, "two pairs written together");
    // nothing lost or changed: the joined bytes are the unfaulted run's reports but the 8th,
    // held back to go out with the next one
    let joined: Vec<u8> = outs.iter().flat_map(|(_, b)| b.to_vec()).collect();
    let clean = unfaulted(&config, 3, &inputs, 850);
    assert_eq!(clean.len(), 8);
    assert_eq!(joined, clean[..7].concat());
    assert_eq!(all_parse(&t.reports()).len(), 7);
    assert_eq!(t.counters.bytes_sent, joined.len() as u64);
}

#[test]
fn serial_faults_drops_flips_delays() {
    let config = Fake3piConfig {
        faults: SerialFaults {
            byte_drop_probability: 0.02,
            bit_flip_probability: 0.02,
            delay_probability: 0.5,
            delay_ms: 40.0,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config.clone(), TruePose::default(), 5);
    let inputs: Vec<_> = (0..6).map(|i| (i * 100, frame(-200.0, 200.0))).collect();
    let t = transcript(&mut robot, &inputs, 650);
    insta::assert_snapshot!(t.render());
    let f = t.counters.faults;
    // seed 5's counts, exact for the same reason as in serial_faults_split_and_concatenate
    assert_eq!(
        (f.dropped_bytes, f.flipped_bits, f.delays),
        (5, 12, 3),
        "{f:?}"
    );
    // a delayed report goes out 40 ms late, the others at once: three of each
    let late: Vec<u64> = t.outs().iter().map(|(at, _)| at % 100).collect();
    assert_eq!(late.iter().filter(|l| **l == 40).count(), 3, "{late:?}");
    assert_eq!(late.iter().filter(|l| **l == 0).count(), 3, "{late:?}");
    // one write a report, each the unfaulted report less its dropped bytes, some bits flipped
    let outs = t.outs();
    let clean = unfaulted(&config, 5, &inputs, 650);
    assert_eq!((outs.len(), clean.len()), (6, 6));
    let bytes: usize = outs.iter().map(|(_, b)| b.len()).sum();
    let clean_bytes: usize = clean.iter().map(Vec::len).sum();
    assert_eq!(bytes as u64, clean_bytes as u64 - f.dropped_bytes);
    assert_eq!(t.counters.bytes_sent, bytes as u64);
    let damaged = outs.iter().zip(&clean).filter(|((_, b), c)| b != c).count();
    assert!(damaged >= 3, "{damaged} of 6 reports damaged");
    // an intact report still reads as the unfaulted one
    for ((_, b), c) in outs.iter().zip(&clean) {
        if b == c {
            assert!(serde_json::from_slice::<serde_json::Value>(b).is_ok());
        }
    }
}

/// The serial faults' counts over many reports, derived from the configured probabilities:
/// each within 5 binomial standard deviations of its expectation (a fault wired to the wrong
/// probability, or drawn twice, is far outside).
#[test]
fn fault_rates_follow_their_probabilities() {
    use rand::SeedableRng;
    let within = |name: &str, count: u64, trials: f64, p: f64| {
        let (mean, sd) = (trials * p, (trials * p * (1.0 - p)).sqrt());
        assert!(
            (count as f64 - mean).abs() <= 5.0 * sd,
            "{name}: {count} in {trials} trials, expected {mean:.0} ± {:.0}",
            5.0 * sd
        );
    };
    let faults = SerialFaults {
        byte_drop_probability: 0.02,
        bit_flip_probability: 0.03,
        split_probability: 0.5,
        split_gap_ms: 30.0,
        concatenate_probability: 0.3,
        delay_probability: 0.2,
        delay_ms: 40.0,
    };
    let mut tx = fake_3pi::Transmitter::new(
        faults.clone(),
        None,
        rand_chacha::ChaCha8Rng::seed_from_u64(11),
    );
    let report = b"{\"x\":1,\"y\":2,\"theta\":0.1,\"drho\":0.01,\"dtheta\":0.02}\n";
    let reports = 4000u64;
    for i in 0..reports {
        tx.send(Duration::from_millis(i * 100), report, |_| {});
    }
    let f = tx.counters();
    // a report is held back (concatenated) with p when none is held: holds are p / (1 + p) of
    // the reports; every other report is written with what was held
    let pc = faults.concatenate_probability;
    within(
        "concatenations",
        f.concatenations,
        reports as f64,
        pc / (1.0 + pc),
    );
    let writes = (reports - f.concatenations) as f64;
    let bytes = reports as f64 * report.len() as f64;
    within(
        "dropped bytes",
        f.dropped_bytes,
        bytes,
        faults.byte_drop_probability,
    );
    let kept = bytes - f.dropped_bytes as f64;
    within(
        "flipped bits",
        f.flipped_bits,
        kept,
        faults.bit_flip_probability,
    );
    within("delays", f.delays, writes, faults.delay_probability);
    within("splits", f.splits, writes, faults.split_probability);
}

/// Reports every 12 ms, each split with a 45 ms gap: the line needs 5.7 + 45 ms a report, so
/// the sketch, held in `Serial1.print` through each gap, writes a report only when it is
/// free again. Reports arrive late by at most one report's writing, never queued behind each
/// other: the ones written are the ones that arrived (but for the one on the wire), and each
/// is sampled when written, so what the last one says is the odometry of moments ago.
#[test]
fn a_line_slower_than_the_reports_holds_the_sketch_and_never_queues_reports() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 12 },
        wire_timing: true,
        faults: SerialFaults {
            split_probability: 1.0,
            split_gap_ms: 45.0,
            ..SerialFaults::default()
        },
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    let inputs: Vec<(u64, Vec<u8>)> = (0..20).map(|i| (i * 100, frame(300.0, 300.0))).collect();
    let t = transcript(&mut robot, &inputs, 2000);
    let generated = t.counters.reports;
    let arrived = t.outs().iter().filter(|(_, b)| b.ends_with(b"\n")).count() as u64;
    assert!(
        generated - arrived <= 1,
        "{generated} reports written, {arrived} arrived: reports queued behind the line"
    );
    // one report per gap and its two halves' wire time, not one per 12 ms
    let per_report_ms = 2000.0 / generated as f64;
    assert!(
        (45.0..60.0).contains(&per_report_ms),
        "a report every {per_report_ms:.1} ms"
    );
    // every one but the first was due while the sketch was held (and one more is due now)
    assert!(
        (generated - 1..=generated).contains(&t.counters.late_reports),
        "{:?}",
        t.counters
    );
    // the last report's pose is where the robot was at most one report's writing ago (a
    // gap, two halves on the wire, a period: 70 ms)
    let last = t
        .reports()
        .into_iter()
        .flatten()
        .last()
        .expect("reports parse");
    let now_x_mm = robot.true_pose().x * 1000.0;
    let written_ago_mm = now_x_mm - last.x_mm;
    let speed_mm_per_ms = 300.0 / 60.0 * std::f64::consts::TAU * 16.0 / 1000.0;
    assert!(
        (0.0..=speed_mm_per_ms * 70.0).contains(&written_ago_mm),
        "the last report is {written_ago_mm:.1} mm behind the robot"
    );
}

#[test]
fn a_line_with_room_writes_every_report_on_time() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 12 },
        wire_timing: true,
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    let t = transcript(&mut robot, &[(0, frame(300.0, 300.0))], 1200);
    assert_eq!((t.counters.reports, t.counters.late_reports), (100, 0));
}

/// Reports every 5 ms, each 5.7 ms on the wire at 115200 baud: with no fault at all the line
/// is the bottleneck, and the 64-byte transmit buffer is what holds the sketch — the reports
/// leave back to back, never more than a buffer's worth waiting.
#[test]
fn the_transmit_buffer_bounds_what_waits_for_the_wire() {
    let config = Fake3piConfig {
        report: ReportMode::Periodic { ms: 5 },
        wire_timing: true,
        ..Fake3piConfig::ideal()
    };
    let mut robot = Fake3pi::new(config, TruePose::default(), 1);
    let t = transcript(&mut robot, &[(0, frame(300.0, 300.0))], 2000);
    let generated = t.counters.reports;
    let arrived = t.outs().iter().filter(|(_, b)| b.ends_with(b"\n")).count() as u64;
    assert!(
        generated - arrived <= 2,
        "{generated} written, {arrived} arrived"
    );
    assert!(t.counters.late_reports > 0, "{:?}", t.counters);
    // the line is busy all the time: 2 s of 5.7 ms reports (the odometry's numbers grow, so
    // the reports a few bytes longer)
    assert!((320..=360).contains(&arrived), "{arrived} reports in 2 s");
}
