//! The Robotat as measured on the real platform in 2026 (SPEC §3a): the greeting (in the
//! core, over loopback TCP, glued to the first reply of a client that does not drain it), the
//! never-tracked row, the per-body freeze across connections, the 82 Hz publication, the
//! latency profiles over 10 000 draws, and the motion-capture-down garbage.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use fake_robotat::{
    server, AgentConfig, LatencyProfile, MocapNoise, Motion, NeverTracked, Outcome, PlanarPose,
    PoseSource, Robotat, RobotatConfig, RobotatFaults, ScriptedPoses, StallWindow, GREETING,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::time::timeout;

const REQUEST_1: &[u8] = br#"{"dst":1,"cmd":1,"pld":1}"#;
const LIMIT: Duration = Duration::from_secs(20);

fn config() -> RobotatConfig {
    let mut config = RobotatConfig::default();
    config.mocap.noise = MocapNoise::OFF;
    config.mocap.agents.push(AgentConfig {
        id: 1,
        ..AgentConfig::default()
    });
    config
}

fn standing(x: f64) -> ScriptedPoses {
    let mut poses = ScriptedPoses::new();
    poses.insert(
        1,
        Motion::Static(PlanarPose {
            x,
            y: 0.0,
            yaw: 0.0,
        }),
    );
    poses
}

fn reply_bytes(outcomes: &[Outcome]) -> Vec<u8> {
    match outcomes {
        [Outcome::Reply { bytes, .. }] => bytes.clone(),
        other => panic!("expected one reply, got {other:?}"),
    }
}

fn send_at(outcomes: &[Outcome]) -> Duration {
    match outcomes {
        [Outcome::Reply { send_at, .. }] => *send_at,
        other => panic!("expected one reply, got {other:?}"),
    }
}

#[test]
fn the_greeting_is_52_bytes_without_a_terminator_and_only_when_on() {
    assert_eq!(GREETING.len(), 52);
    assert!(GREETING.starts_with(b"Connected to the Robotat server..."));
    assert!(GREETING.ends_with(b"Type EXIT to stop"));
    let mut on = Robotat::new(
        RobotatConfig {
            greeting: true,
            ..config()
        },
        0,
    )
    .unwrap();
    assert_eq!(on.session().greeting(), Some(GREETING.as_slice()));
    let mut off = Robotat::new(
        RobotatConfig {
            greeting: false,
            ..config()
        },
        0,
    )
    .unwrap();
    assert_eq!(off.session().greeting(), None);
}

/// Serves `config` over loopback; returns the address and the server task.
async fn serve(config: RobotatConfig) -> (std::net::SocketAddr, tokio::task::JoinHandle<()>) {
    let core = Arc::new(Mutex::new(Robotat::new(config, 1).unwrap()));
    let source: Arc<Mutex<dyn PoseSource>> = Arc::new(Mutex::new(standing(0.5)));
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let task = tokio::spawn(async move {
        server::serve(
            listener,
            core,
            source,
            std::time::Instant::now(),
            std::future::pending(),
        )
        .await
        .unwrap();
    });
    (address, task)
}

/// Reads until `expected` bytes came (or the limit passes).
async fn read_exactly(stream: &mut TcpStream, expected: usize) -> Vec<u8> {
    let mut got = vec![0u8; expected];
    timeout(LIMIT, stream.read_exact(&mut got))
        .await
        .expect("the bytes come in time")
        .unwrap();
    got
}

#[tokio::test]
async fn a_client_that_does_not_drain_the_greeting_finds_it_glued_to_its_first_reply() {
    let (address, task) = serve(RobotatConfig {
        greeting: true,
        ..config()
    })
    .await;
    let reply = b"[0.5,0,0.06,1,0,0,0]";
    // Not drained: the greeting comes in front of the first reply, as one byte stream.
    let mut careless = TcpStream::connect(address).await.unwrap();
    careless.write_all(REQUEST_1).await.unwrap();
    let got = read_exactly(&mut careless, GREETING.len() + reply.len()).await;
    assert_eq!(&got[..GREETING.len()], GREETING.as_slice());
    assert_eq!(&got[GREETING.len()..], reply.as_slice());
    assert!(
        serde_json::from_slice::<Vec<f64>>(&got).is_err(),
        "a client parsing the whole read fails its first query"
    );
    // Drained first (the MATLAB toolbox flushes before every request): a clean reply.
    let mut careful = TcpStream::connect(address).await.unwrap();
    assert_eq!(read_exactly(&mut careful, GREETING.len()).await, GREETING);
    careful.write_all(REQUEST_1).await.unwrap();
    let got = read_exactly(&mut careful, reply.len()).await;
    assert_eq!(serde_json::from_slice::<Vec<f64>>(&got).unwrap().len(), 7);
    task.abort();
}

#[tokio::test]
async fn without_the_greeting_the_first_bytes_are_the_reply() {
    let (address, task) = serve(RobotatConfig {
        greeting: false,
        ..config()
    })
    .await;
    let mut client = TcpStream::connect(address).await.unwrap();
    client.write_all(REQUEST_1).await.unwrap();
    let reply = b"[0.5,0,0.06,1,0,0,0]";
    assert_eq!(read_exactly(&mut client, reply.len()).await, reply);
    task.abort();
}

#[test]
fn never_tracked_and_undefined_ids_answer_the_identity_row() {
    let mut config = config();
    config.mocap.never_tracked = NeverTracked::Identity;
    let mut robotat = Robotat::new(config, 0).unwrap();
    // body 1 stands in the top dead band from the start: never tracked; id 7 is not defined
    let mut poses = ScriptedPoses::new();
    poses.insert(
        1,
        Motion::Static(PlanarPose {
            x: 0.0,
            y: 2.35,
            yaw: 0.0,
        }),
    );
    let mut session = robotat.session();
    let outcomes = session.receive(
        &mut robotat,
        &mut poses,
        Duration::from_secs(1),
        br#"{"dst":1,"cmd":1,"pld":[1,7]}"#,
    );
    // the lab's bytes: the reply encoder (robot-wire) prints −0 as `-0`, as the server does
    assert_eq!(
        String::from_utf8(reply_bytes(&outcomes)).unwrap(),
        "[0,-0,0,1,0,-0,0,0,-0,0,1,0,-0,0]"
    );
    assert_eq!(
        NeverTracked::Identity.row()[1].to_bits(),
        (-0.0f64).to_bits()
    );
    assert_eq!(NeverTracked::Zeros.row(), [0.0; 7]);
}

/// Stands tracked at x = 0.5 until 1 s, then in the top dead band.
struct WalksIntoTheBand;

impl PoseSource for WalksIntoTheBand {
    fn pose(&mut self, _id: u32, t: Duration) -> Option<PlanarPose> {
        Some(PlanarPose {
            x: 0.5,
            y: if t < Duration::from_secs(1) {
                0.0
            } else {
                2.35
            },
            yaw: 0.0,
        })
    }
}

#[test]
fn the_freeze_belongs_to_the_body_a_new_connection_sees_the_frozen_pose() {
    let mut robotat = Robotat::new(config(), 0).unwrap();
    let mut first = robotat.session();
    let tracked = first.receive(
        &mut robotat,
        &mut WalksIntoTheBand,
        Duration::from_millis(500),
        REQUEST_1,
    );
    assert_eq!(reply_bytes(&tracked), b"[0.5,0,0.06,1,0,0,0]".to_vec());
    // A connection opened after the body went out of view, which never saw it tracked.
    let mut second = robotat.session();
    let frozen = second.receive(
        &mut robotat,
        &mut WalksIntoTheBand,
        Duration::from_secs(5),
        REQUEST_1,
    );
    assert_eq!(reply_bytes(&frozen), reply_bytes(&tracked));
    assert!(matches!(&frozen[0], Outcome::Reply { samples, .. } if !samples[0].tracked));
}

/// Moves along x at 1 m/s: every frame has other numbers.
struct Moving;

impl PoseSource for Moving {
    fn pose(&mut self, _id: u32, t: Duration) -> Option<PlanarPose> {
        Some(PlanarPose {
            x: t.as_secs_f64(),
            y: 0.0,
            yaw: 0.0,
        })
    }
}

/// The x each request at these instants is answered with.
fn answered_x(config: RobotatConfig, at_ms: impl Iterator<Item = u64>) -> Vec<f64> {
    let mut robotat = Robotat::new(config, 0).unwrap();
    let mut session = robotat.session();
    at_ms
        .map(|ms| {
            let outcomes = session.receive(
                &mut robotat,
                &mut Moving,
                Duration::from_millis(ms),
                REQUEST_1,
            );
            let numbers: Vec<f64> = serde_json::from_slice(&reply_bytes(&outcomes)).unwrap();
            numbers[0]
        })
        .collect()
}

#[test]
fn poses_change_at_the_publication_rate_on_a_fixed_grid() {
    let mut config = config();
    config.mocap.visibility = fake_robotat::VisibilityMode::Everywhere;
    config.mocap.pose_rate_hz = 82.0;
    // every millisecond for one second: 82 distinct poses, the k-th the first camera frame
    // at or after the tick k / 82 s, so two or three frames (11.1 or 16.7 ms) apart
    let xs = answered_x(config.clone(), 0..1000);
    let mut distinct = xs.clone();
    distinct.dedup();
    assert_eq!(distinct.len(), 82);
    for (k, x) in distinct.iter().enumerate() {
        let frame = (k as f64 * 180.0 / 82.0 - 1e-9).ceil();
        assert!((x - frame / 180.0).abs() < 1e-6, "publication {k}: {x}");
    }
    let gaps: Vec<i64> = distinct
        .windows(2)
        .map(|w| ((w[1] - w[0]) * 180.0).round() as i64)
        .collect();
    assert!(gaps.iter().all(|&g| g == 2 || g == 3), "{gaps:?}");
    // two queries 14 ms apart can return the same frame (1 ms and 15 ms: frame 0 until the
    // second publication at 16.7 ms)
    let pair = answered_x(config.clone(), [1, 15].into_iter());
    assert_eq!(pair[0], pair[1]);
    // and never a frame from the future: each answer is at or before its request
    for (ms, x) in xs.iter().enumerate() {
        assert!(*x <= ms as f64 / 1000.0 + 1e-9, "{ms} ms answered with {x}");
    }
    // at the frame rate every frame is a new pose: 180 in a second
    config.mocap.pose_rate_hz = 180.0;
    let mut every = answered_x(config, 0..1000);
    every.dedup();
    assert_eq!(every.len(), 180);
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// 10 000 delays of `profile` for requests naming `ids` ids, from a fixed seed, sorted.
fn draws(profile: LatencyProfile, ids: usize) -> Vec<f64> {
    let model = profile.model().expect("a modelled profile");
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut delays: Vec<f64> = (0..10_000)
        .map(|_| {
            let normal: f64 = rng.sample(StandardNormal);
            model.delay_ms(ids, normal, rng.random(), rng.random())
        })
        .collect();
    delays.sort_by(f64::total_cmp);
    delays
}

#[test]
fn the_lab_latency_profiles_land_within_the_measured_figures() {
    assert_eq!(LatencyProfile::None.model(), None);
    // one id, back to back: min 1.85 ms, p50 2.6 ms, p95 4.2 ms
    let one = draws(LatencyProfile::Lab2026, 1);
    assert!((1.85..2.0).contains(&one[0]), "min {}", one[0]);
    let p50 = percentile(&one, 0.5);
    let p95 = percentile(&one, 0.95);
    assert!((2.5..=2.7).contains(&p50), "p50 {p50}");
    assert!((4.0..=4.4).contains(&p95), "p95 {p95}");
    // six ids at 10 Hz: p50 3.3–3.9, p95 5.2–39.8, max 34–741 ms (over four sessions)
    for profile in [LatencyProfile::Lab2026, LatencyProfile::Lab2026Degraded] {
        let six = draws(profile, 6);
        let (p50, p95, max) = (
            percentile(&six, 0.5),
            percentile(&six, 0.95),
            six[six.len() - 1],
        );
        assert!((3.3..=3.9).contains(&p50), "{profile:?} p50 {p50}");
        assert!((5.2..=39.8).contains(&p95), "{profile:?} p95 {p95}");
        assert!((34.0..=741.0).contains(&max), "{profile:?} max {max}");
    }
    // the degraded profile is the worst session's: its max near 741 ms, the ordinary one's
    // near the typical 34 ms
    let ordinary = draws(LatencyProfile::Lab2026, 6);
    let degraded = draws(LatencyProfile::Lab2026Degraded, 6);
    assert!(ordinary[9_999] < 50.0 && degraded[9_999] > 600.0);
    assert!(percentile(&degraded, 0.95) > 3.0 * percentile(&ordinary, 0.95));
}

#[test]
fn the_profile_delays_replies_deterministically_and_explicit_latency_adds_to_it() {
    let delays = |faults: RobotatFaults, seed: u64| {
        let mut robotat = Robotat::new(RobotatConfig { faults, ..config() }, seed).unwrap();
        let mut session = robotat.session();
        let mut poses = standing(0.5);
        (0..200u64)
            .map(|k| {
                let now = Duration::from_millis(100 * k);
                let outcomes = session.receive(&mut robotat, &mut poses, now, REQUEST_1);
                (send_at(&outcomes) - now).as_secs_f64() * 1000.0
            })
            .collect::<Vec<f64>>()
    };
    let lab = RobotatFaults {
        latency_profile: LatencyProfile::Lab2026,
        ..RobotatFaults::default()
    };
    let first = delays(lab.clone(), 3);
    assert_eq!(first, delays(lab.clone(), 3), "same seed, same delays");
    assert_ne!(first, delays(lab.clone(), 4));
    assert!(first.iter().all(|&d| d > 1.8), "{first:?}");
    let with_fixed = delays(
        RobotatFaults {
            latency_ms: 10.0,
            ..lab
        },
        3,
    );
    for (a, b) in first.iter().zip(&with_fixed) {
        assert!((b - a - 10.0).abs() < 1e-3, "{a} + 10 ≠ {b}");
    }
    // no profile, no latency: replies at once (the server before 2026)
    assert!(delays(RobotatConfig::before_2026().faults, 3)
        .iter()
        .all(|&d| d == 0.0));
}

#[test]
fn with_the_mocap_software_down_every_row_is_frozen_garbage() {
    let mut config = config();
    config.faults.mocap_down = vec![StallWindow {
        start_s: 2.0,
        end_s: 4.0,
    }];
    let mut robotat = Robotat::new(config.clone(), 9).unwrap();
    let mut poses = standing(0.5);
    let mut session = robotat.session();
    let mut ask = |robotat: &mut Robotat, ms: u64| {
        reply_bytes(&session.receive(
            robotat,
            &mut poses,
            Duration::from_millis(ms),
            br#"{"dst":1,"cmd":1,"pld":[1,7]}"#,
        ))
    };
    let before = ask(&mut robotat, 1_000);
    let down = ask(&mut robotat, 2_500);
    let still_down = ask(&mut robotat, 3_900);
    let after = ask(&mut robotat, 4_500);
    assert_eq!(before, after, "the body is back as it was");
    assert_eq!(down, still_down, "frozen for the whole window");
    let numbers: Vec<f64> = serde_json::from_slice(&down).unwrap();
    assert_eq!(numbers.len(), 14, "still 7 numbers per requested id");
    assert!(
        numbers.iter().any(|v| v.abs() > 1e6),
        "garbage of the measured kind (huge values): {numbers:?}"
    );
    assert_eq!(robotat.counters().garbage, 4);
    // seeded: the same seed gives the same garbage, another seed other garbage
    let garbage = |seed: u64| {
        let mut robotat = Robotat::new(config.clone(), seed).unwrap();
        let mut session = robotat.session();
        reply_bytes(&session.receive(
            &mut robotat,
            &mut standing(0.5),
            Duration::from_millis(2_500),
            REQUEST_1,
        ))
    };
    assert_eq!(garbage(9), garbage(9));
    assert_ne!(garbage(9), garbage(10));
}

#[test]
fn bad_pose_rates_and_mocap_down_windows_are_refused() {
    let mut config = config();
    config.mocap.pose_rate_hz = 0.0;
    assert_eq!(
        Robotat::new(config.clone(), 0).unwrap_err().to_string(),
        "pose_rate_hz = 0: must be in (0, 250]"
    );
    config.mocap.pose_rate_hz = 82.0;
    config.faults.mocap_down = vec![StallWindow {
        start_s: 3.0,
        end_s: 3.0,
    }];
    assert_eq!(
        Robotat::new(config, 0).unwrap_err().to_string(),
        "mocap_down window [3, 3) is empty or reversed"
    );
    let parsed: RobotatConfig = toml::from_str(
        r#"
        greeting = true
        [mocap]
        pose_rate_hz = 82
        never_tracked = "identity"
        [faults]
        latency_profile = "lab-2026-degraded"
        mocap_down = [{ start_s = 1, end_s = 2 }]
        "#,
    )
    .unwrap();
    assert!(parsed.greeting);
    assert_eq!(
        parsed.faults.latency_profile,
        LatencyProfile::Lab2026Degraded
    );
    assert_eq!(parsed.mocap.never_tracked, NeverTracked::Identity);
    let wrong = toml::from_str::<RobotatConfig>("[faults]\nlatency_profile = \"lab\"\n");
    assert!(wrong.unwrap_err().to_string().contains("lab-2026"));
}

/// How far a row's z axis leans from the vertical (degrees).
fn tilt_deg_of(row: &[f64]) -> f64 {
    let (qw, qx, qy, qz) = (row[3], row[4], row[5], row[6]);
    let norm2 = qw * qw + qx * qx + qy * qy + qz * qz;
    (1.0 - 2.0 * (qx * qx + qy * qy) / norm2)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// 200 requests for body 1 (standing at (0.5, 0) facing 1 rad), 20 ms apart, under the
/// tilt fault: the replies' numbers and the server's counters.
fn tilt_run(probability: f64, tilt_deg: f64, seed: u64) -> (Vec<Vec<f64>>, u64) {
    let mut config = config();
    config.faults.tilt_probability = probability;
    config.faults.tilt_deg = tilt_deg;
    let mut robotat = Robotat::new(config, seed).unwrap();
    let mut poses = ScriptedPoses::new();
    poses.insert(
        1,
        Motion::Static(PlanarPose {
            x: 0.5,
            y: 0.0,
            yaw: 1.0,
        }),
    );
    let mut session = robotat.session();
    let rows = (1..=200)
        .map(|i| {
            let bytes = reply_bytes(&session.receive(
                &mut robotat,
                &mut poses,
                Duration::from_millis(20 * i),
                REQUEST_1,
            ));
            serde_json::from_slice::<Vec<f64>>(&bytes).unwrap()
        })
        .collect();
    (rows, robotat.counters().tilted)
}

#[test]
fn the_tilt_fault_leans_tracked_rows_counted_and_drawn_from_the_seed() {
    // off (the default): the rows are upright, as without the key
    let (upright, none) = tilt_run(0.0, 45.0, 5);
    assert_eq!(none, 0);
    assert!(upright.iter().all(|row| tilt_deg_of(row) < 1e-6));
    // always: every row leans by exactly tilt_deg, its position and unit length kept
    let (leaning, all) = tilt_run(1.0, 40.0, 5);
    assert_eq!(all, 200);
    for (tilted, plain) in leaning.iter().zip(&upright) {
        assert!((tilt_deg_of(tilted) - 40.0).abs() < 1e-3, "{tilted:?}");
        assert_eq!(tilted[..3], plain[..3], "the position is not touched");
        let norm: f64 = tilted[3..].iter().map(|q| q * q).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-5, "{tilted:?}");
    }
    let axes: std::collections::BTreeSet<String> = leaning
        .iter()
        .map(|row| format!("{:?}", &row[3..]))
        .collect();
    assert!(
        axes.len() > 100,
        "the axis is drawn per row: {}",
        axes.len()
    );
    // at 0.3: about 60 of 200 (binomial sd 6.5), each counted one a row past 30°
    let (some, counted) = tilt_run(0.3, 45.0, 5);
    let past_30 = some.iter().filter(|row| tilt_deg_of(row) > 30.0).count() as u64;
    assert_eq!(past_30, counted);
    assert!((40..=80).contains(&counted), "{counted} of 200 at p = 0.3");
    // seeded: the same seed the same rows, another seed others
    assert_eq!(tilt_run(0.3, 45.0, 5).0, some);
    assert_ne!(tilt_run(0.3, 45.0, 6).0, some);
}

#[test]
fn bad_tilt_settings_are_refused() {
    let mut config = config();
    config.faults.tilt_deg = 0.0;
    assert_eq!(
        Robotat::new(config.clone(), 0).unwrap_err().to_string(),
        "tilt_deg = 0: must be in (0, 180] degrees"
    );
    config.faults.tilt_deg = 45.0;
    config.faults.tilt_probability = 1.5;
    assert!(Robotat::new(config, 0)
        .unwrap_err()
        .to_string()
        .contains("tilt_probability"));
}

#[test]
fn the_tilt_fault_leaves_untracked_rows_upright() {
    // an id no body has: the never-tracked row, which the tilt fault must not lean
    let mut config = config();
    config.faults.tilt_probability = 1.0;
    config.faults.tilt_deg = 40.0;
    let mut robotat = Robotat::new(config, 5).unwrap();
    let mut poses = ScriptedPoses::new();
    let mut session = robotat.session();
    for i in 1..=20 {
        let bytes = reply_bytes(&session.receive(
            &mut robotat,
            &mut poses,
            Duration::from_millis(20 * i),
            br#"{"dst":1,"cmd":1,"pld":9}"#,
        ));
        let row: Vec<f64> = serde_json::from_slice(&bytes).unwrap();
        assert!(tilt_deg_of(&row) < 1e-6, "untracked, upright: {row:?}");
    }
    assert_eq!(robotat.counters().tilted, 0);
}
