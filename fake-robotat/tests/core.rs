//! The server core: frames, noise, calibration offsets, untracked modes, faults, counters and
//! configuration, driven in virtual time.

use std::time::Duration;

use fake_robotat::{
    AgentConfig, ConfigError, Framing, MarkerLayout, MocapNoise, Motion, Outcome, PlanarPose,
    PoseSource, Robotat, RobotatConfig, RobotatFaults, ScriptedPoses, StallWindow, Trajectory,
    TrajectoryError, UntrackedMode,
};

const REQUEST_125: &[u8] = br#"{"dst":1,"cmd":1,"pld":125}"#;

/// The server before 2026 (every camera frame published, no modelled latency, no greeting): these
/// tests pin frame times and fixed latencies; the measured server's are `tests/lab2026.rs`'s.
fn config(noise: MocapNoise) -> RobotatConfig {
    let mut config = RobotatConfig::before_2026();
    config.mocap.noise = noise;
    config.mocap.agents.push(AgentConfig {
        id: 125,
        marker_yaw_offset_rad: 3.2,
        ..AgentConfig::default()
    });
    config
}

fn at(x: f64, y: f64, yaw: f64) -> ScriptedPoses {
    let mut poses = ScriptedPoses::new();
    poses.insert(125, Motion::Static(PlanarPose { x, y, yaw }));
    poses
}

/// The reply's numbers, parsed as a client would.
fn numbers(bytes: &[u8]) -> Vec<f64> {
    let value: serde_json::Value = serde_json::from_slice(bytes).expect("reply is JSON");
    let array = value
        .get("data")
        .unwrap_or(&value)
        .as_array()
        .expect("an array of numbers")
        .clone();
    array
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect()
}

fn ask(
    robotat: &mut Robotat,
    source: &mut dyn PoseSource,
    now: Duration,
    request: &[u8],
) -> Vec<Outcome> {
    let mut session = robotat.session();
    session.receive(robotat, source, now, request)
}

fn reply(outcomes: &[Outcome]) -> (Duration, Vec<u8>) {
    match outcomes {
        [Outcome::Reply { send_at, bytes, .. }] => (*send_at, bytes.clone()),
        other => panic!("expected one reply, got {other:?}"),
    }
}

/// SPEC §3: the firmware's yaw extraction.
/// The yaw the firmware reads from a reply's quaternion.
fn firmware_yaw(q: &[f64]) -> f64 {
    robot_wire::yaw_from_quaternion(q[3], q[4], q[5], q[6])
}

fn angle_difference(a: f64, b: f64) -> f64 {
    robot_wire::wrap_angle(a - b)
}

#[test]
fn firmware_yaw_formula_recovers_heading_plus_offset_over_the_full_circle() {
    for framing in [Framing::Array, Framing::Object] {
        let mut robotat = Robotat::new(
            RobotatConfig {
                framing,
                ..config(MocapNoise::OFF)
            },
            1,
        )
        .unwrap();
        for tenth in -1800..1800 {
            let heading = (tenth as f64 / 10.0).to_radians();
            let mut poses = at(0.3, -0.4, heading);
            // One frame per heading: within a frame the server repeats its sample.
            let now = Duration::from_secs_f64((tenth + 2000) as f64 / 180.0 + 0.001);
            let (_, bytes) = reply(&ask(&mut robotat, &mut poses, now, REQUEST_125));
            assert!(
                bytes.len() < 100,
                "one agent's reply is {} bytes",
                bytes.len()
            );
            let pose = numbers(&bytes);
            assert_eq!(pose.len(), 7);
            assert_eq!((pose[0], pose[1], pose[2]), (0.3, -0.4, 0.06));
            let error = angle_difference(firmware_yaw(&pose), heading + 3.2)
                .to_degrees()
                .abs();
            assert!(error < 0.01, "heading {heading}: yaw error {error}°");
        }
    }
}

#[test]
fn requests_in_one_frame_get_the_same_numbers_and_the_next_frame_new_noise() {
    let mut robotat = Robotat::new(config(MocapNoise::default()), 42).unwrap();
    let mut poses = at(0.1, 0.2, 0.5);
    // 180 Hz: frame 18 spans [100 ms, 105.56 ms).
    let first = reply(&ask(
        &mut robotat,
        &mut poses,
        Duration::from_micros(100_100),
        REQUEST_125,
    ))
    .1;
    let same = reply(&ask(
        &mut robotat,
        &mut poses,
        Duration::from_micros(105_000),
        REQUEST_125,
    ))
    .1;
    let next = reply(&ask(
        &mut robotat,
        &mut poses,
        Duration::from_micros(105_600),
        REQUEST_125,
    ))
    .1;
    assert_eq!(first, same);
    assert_ne!(first, next);
    // Noise is of the configured size: 0.1 mm, 0.5°.
    let pose = numbers(&first);
    assert!((pose[0] - 0.1).abs() < 0.001 && (pose[1] - 0.2).abs() < 0.001);
    assert!(
        angle_difference(firmware_yaw(&pose), 3.7)
            .to_degrees()
            .abs()
            < 3.0
    );
}

#[test]
fn noise_depends_only_on_seed_frame_and_agent() {
    let sample = |seed: u64, asks: &[u64]| {
        let mut robotat = Robotat::new(config(MocapNoise::default()), seed).unwrap();
        let mut poses = at(0.0, 0.0, 0.0);
        let mut last = Vec::new();
        for ms in asks {
            last = reply(&ask(
                &mut robotat,
                &mut poses,
                Duration::from_millis(*ms),
                REQUEST_125,
            ))
            .1;
        }
        last
    };
    // Frame of 500 ms asked directly or after other frames: the same numbers.
    assert_eq!(sample(9, &[500]), sample(9, &[10, 200, 333, 500]));
    assert_ne!(sample(9, &[500]), sample(10, &[500]));
}

#[test]
fn noise_statistics_match_the_configuration() {
    let mut robotat = Robotat::new(
        config(MocapNoise {
            position_sigma_mm: 1.0,
            yaw_sigma_deg: 2.0,
        }),
        3,
    )
    .unwrap();
    let mut poses = at(0.0, 0.0, 0.0);
    let frames = 2000;
    let (mut sx, mut syaw) = (0.0, 0.0);
    for k in 0..frames {
        let now = Duration::from_secs_f64((k as f64 + 0.5) / 180.0);
        let pose = numbers(&reply(&ask(&mut robotat, &mut poses, now, REQUEST_125)).1);
        sx += pose[0] * pose[0];
        syaw += angle_difference(firmware_yaw(&pose), 3.2).powi(2);
    }
    let sigma_x_mm = (sx / frames as f64).sqrt() * 1000.0;
    let sigma_yaw_deg = (syaw / frames as f64).sqrt().to_degrees();
    assert!((0.9..1.1).contains(&sigma_x_mm), "σx = {sigma_x_mm} mm");
    assert!(
        (1.8..2.2).contains(&sigma_yaw_deg),
        "σyaw = {sigma_yaw_deg}°"
    );
}

/// A body that starts in the middle of the platform and moves into a dead corner at 1 s.
struct IntoTheCorner;
impl PoseSource for IntoTheCorner {
    fn pose(&mut self, _id: u32, t: Duration) -> Option<PlanarPose> {
        Some(if t < Duration::from_secs(1) {
            PlanarPose {
                x: 0.2,
                y: 0.3,
                yaw: 0.0,
            }
        } else {
            PlanarPose {
                x: 1.85,
                y: 2.35,
                yaw: 0.0,
            }
        })
    }
}

#[test]
fn untracked_modes() {
    let run = |mode: UntrackedMode| {
        let mut config = config(MocapNoise::OFF);
        config.mocap.untracked = mode;
        let mut robotat = Robotat::new(config, 0).unwrap();
        let before = ask(
            &mut robotat,
            &mut IntoTheCorner,
            Duration::from_millis(500),
            REQUEST_125,
        );
        let after = ask(
            &mut robotat,
            &mut IntoTheCorner,
            Duration::from_millis(1500),
            REQUEST_125,
        );
        (before, after, robotat.counters())
    };
    let (before, after, counters) = run(UntrackedMode::Freeze);
    assert_eq!(
        reply(&before).1,
        reply(&after).1,
        "freeze repeats the last tracked pose"
    );
    assert!(matches!(&after[0], Outcome::Reply { samples, .. } if !samples[0].tracked));
    assert_eq!(counters.untracked, 1);
    let (_, after, _) = run(UntrackedMode::Zeros);
    assert_eq!(reply(&after).1, b"[0,0,0,0,0,0,0]");
    let (_, after, counters) = run(UntrackedMode::Silent);
    assert_eq!(after, vec![Outcome::Silent { ids: vec![125] }]);
    assert_eq!((counters.silent, counters.replies), (1, 1));
}

#[test]
fn latency_jitter_drops_resets_and_stalls_are_applied_and_counted() {
    let faulty = |faults: RobotatFaults| {
        let mut config = config(MocapNoise::OFF);
        config.faults = faults;
        Robotat::new(config, 5).unwrap()
    };
    let mut poses = at(0.0, 0.0, 0.0);
    let now = Duration::from_secs(2);

    let mut robotat = faulty(RobotatFaults {
        latency_ms: 20.0,
        jitter_ms: 10.0,
        ..RobotatConfig::before_2026().faults
    });
    let mut session = robotat.session();
    let mut previous = Duration::ZERO;
    for _ in 0..200 {
        let (send_at, _) = reply(&session.receive(&mut robotat, &mut poses, now, REQUEST_125));
        assert!(
            send_at >= now + Duration::from_millis(20)
                && send_at <= now + Duration::from_millis(30)
        );
        assert!(send_at >= previous, "replies stay in order");
        previous = send_at;
    }

    let mut robotat = faulty(RobotatFaults {
        drop_probability: 0.3,
        ..RobotatConfig::before_2026().faults
    });
    let dropped = (0..1000)
        .filter(|_| {
            matches!(
                ask(&mut robotat, &mut poses, now, REQUEST_125).as_slice(),
                [Outcome::Dropped { .. }]
            )
        })
        .count();
    assert!(
        (240..360).contains(&dropped),
        "{dropped} of 1000 dropped at p = 0.3"
    );
    assert_eq!(robotat.counters().dropped, dropped as u64);
    assert_eq!(robotat.counters().replies, 1000 - dropped as u64);

    let mut robotat = faulty(RobotatFaults {
        reset_probability: 1.0,
        ..RobotatConfig::before_2026().faults
    });
    let mut session = robotat.session();
    let two = [REQUEST_125, REQUEST_125].concat();
    assert_eq!(
        session.receive(&mut robotat, &mut poses, now, &two),
        vec![Outcome::Reset]
    );
    assert!(session.is_closed());
    assert_eq!(robotat.counters().resets, 1);

    let stalls = vec![StallWindow {
        start_s: 1.0,
        end_s: 3.0,
    }];
    let mut robotat = faulty(RobotatFaults {
        stalls,
        ..RobotatConfig::before_2026().faults
    });
    assert!(matches!(
        ask(&mut robotat, &mut poses, now, REQUEST_125).as_slice(),
        [Outcome::Stalled { .. }]
    ));
    reply(&ask(
        &mut robotat,
        &mut poses,
        Duration::from_secs(3),
        REQUEST_125,
    ));
    assert_eq!(
        (robotat.counters().stalled, robotat.counters().replies),
        (1, 1)
    );
}

#[test]
fn one_agent_reply_stays_well_under_256_bytes_in_both_framings() {
    // `{"data":[…]}` around the array
    const OBJECT_FRAMING: usize = r#"{"data":}"#.len();
    for framing in [Framing::Array, Framing::Object] {
        let mut config = config(MocapNoise {
            position_sigma_mm: 5.0,
            yaw_sigma_deg: 5.0,
        });
        config.framing = framing;
        let mut robotat = Robotat::new(config, 8).unwrap();
        let mut poses = at(-1.234567, -1.765432, -2.5);
        for ms in 0..300 {
            let (_, bytes) = reply(&ask(
                &mut robotat,
                &mut poses,
                Duration::from_millis(ms * 7),
                REQUEST_125,
            ));
            // README (Protocol): 39–70 bytes for one agent
            let range = match framing {
                Framing::Array => 39..=70,
                Framing::Object => 39 + OBJECT_FRAMING..=70 + OBJECT_FRAMING,
            };
            assert!(
                range.contains(&bytes.len()),
                "{framing:?}: {} bytes, not in {range:?}: {}",
                bytes.len(),
                String::from_utf8_lossy(&bytes)
            );
            // README (Protocol): six decimals with trailing zeros trimmed, no `-0`
            let text = String::from_utf8_lossy(&bytes);
            let numbers = text
                .trim_start_matches("{\"data\":")
                .trim_start_matches('[')
                .trim_end_matches('}')
                .trim_end_matches(']');
            assert_eq!(numbers.split(',').count(), 7, "7 numbers per id: {text}");
            for number in numbers.split(',') {
                let decimals = number.split_once('.').map_or("", |(_, d)| d);
                assert!(
                    decimals.len() <= 6 && !decimals.ends_with('0') && number != "-0",
                    "{framing:?}: {number:?} is not six decimals, trimmed: {text}"
                );
                number
                    .parse::<f64>()
                    .unwrap_or_else(|_| panic!("{number:?} in {text}"));
            }
        }
    }
}

#[test]
fn scenario_toml_deserialises_with_defaults_and_rejects_unknown_keys() {
    let text = r#"
        framing = "object"
        [mocap]
        frame_rate_hz = 250
        untracked = "silent"
        noise = { position_sigma_mm = 0.2 }
        [[mocap.agents]]
        id = 125
        markers = 3
        marker_yaw_offset_rad = 3.2
        [[mocap.agents]]
        id = 7
        markers = [[0.03, 0.0], [-0.02, 0.02], [-0.02, -0.02]]
        [faults]
        latency_ms = 5
        stalls = [{ start_s = 10, end_s = 12 }]
    "#;
    let config: RobotatConfig = toml::from_str(text).expect("valid section");
    assert_eq!(config.framing, Framing::Object);
    assert_eq!(
        config.mocap.noise,
        MocapNoise {
            position_sigma_mm: 0.2,
            yaw_sigma_deg: 0.5
        }
    );
    assert_eq!(config.mocap.agents[0].markers, MarkerLayout::Three);
    assert_eq!(config.mocap.agents[0].marker_height_m, 0.06);
    assert_eq!(config.mocap.agents[1].markers.positions().len(), 3);
    assert_eq!(config.faults.stalls[0].end_s, 12.0);
    assert_eq!(config.max_request_bytes, 64 * 1024);
    assert!(Robotat::new(config, 0).is_ok());

    let error = toml::from_str::<RobotatConfig>("[mocap]\nframe_rate = 100\n")
        .unwrap_err()
        .to_string();
    assert!(error.contains("unknown field `frame_rate`"), "{error}");
    let error = toml::from_str::<RobotatConfig>("[[mocap.agents]]\nid = 1\nmarkers = 5\n")
        .unwrap_err()
        .to_string();
    assert!(error.contains("standard layouts are 3 and 4"), "{error}");
}

#[test]
fn invalid_values_are_config_errors() {
    let mut twice = config(MocapNoise::OFF);
    twice.mocap.agents.push(AgentConfig {
        id: 125,
        ..AgentConfig::default()
    });
    assert_eq!(
        Robotat::new(twice, 0).unwrap_err(),
        ConfigError::DuplicateAgent(125)
    );
    let mut fast = config(MocapNoise::OFF);
    fast.mocap.frame_rate_hz = 400.0;
    assert_eq!(
        Robotat::new(fast, 0).unwrap_err(),
        ConfigError::FrameRate(400.0)
    );
    let mut lossy = config(MocapNoise::OFF);
    lossy.faults.drop_probability = 1.5;
    assert!(matches!(
        Robotat::new(lossy, 0).unwrap_err(),
        ConfigError::Probability { .. }
    ));
}

#[test]
fn trajectories_interpolate_and_loop() {
    let csv = "t,x,y,yaw_deg\n0,0,0,170\n1,1,0,-170\n# comment\n2,1,1,-90\n";
    let trajectory = Trajectory::parse_csv(csv).unwrap();
    let half = trajectory.at(Duration::from_millis(500));
    assert!((half.x - 0.5).abs() < 1e-9 && half.y == 0.0);
    assert!(
        (angle_difference(half.yaw, std::f64::consts::PI)).abs() < 1e-9,
        "turns the short way"
    );
    let looped = trajectory.at(Duration::from_millis(2500));
    assert!((looped.x - 0.5).abs() < 1e-9);
    assert_eq!(
        Trajectory::parse_csv("0,0,0,0\n0,1,1,1\n"),
        Err(TrajectoryError::Line {
            line: 2,
            message: "time 0 does not increase (previous 0)".into()
        })
    );
    assert!(matches!(
        Trajectory::parse_csv("0,0,zero,0"),
        Err(TrajectoryError::Line { line: 1, .. })
    ));
    assert_eq!(
        Trajectory::parse_csv("t,x,y,yaw_deg\n"),
        Err(TrajectoryError::Empty)
    );
}

#[test]
fn cameras_come_inline_or_from_a_file() {
    let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/cameras.toml");
    let config: RobotatConfig =
        toml::from_str(&format!("[mocap]\ncameras = {fixture:?}\n")).expect("path form");
    assert_eq!(config.mocap.cameras, fake_robotat::CameraLayout::builtin());
    let inline = format!(
        "[mocap.cameras]\n{}",
        std::fs::read_to_string(fixture)
            .unwrap()
            .replace("[[cameras]]", "[[mocap.cameras.cameras]]")
    );
    let config: RobotatConfig = toml::from_str(&inline).expect("inline form");
    assert_eq!(config.mocap.cameras.cameras.len(), 6);
    let error = toml::from_str::<RobotatConfig>("[mocap]\ncameras = \"/nonexistent.toml\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("cannot read camera layout /nonexistent.toml"),
        "{error}"
    );
}
