//! Many bodies on one platform: occlusion by the other robots, the identity swap fault,
//! per-body tracking loss, and list requests answered from one frame.

use std::time::Duration;

use fake_robotat::mocap::{Mocap, Observation};
use fake_robotat::{
    AgentConfig, ConfigError, MarkerLayout, MocapConfig, MocapNoise, Motion, Occlusion, Outcome,
    PlanarPose, PoseSource, Robotat, RobotatConfig, RobotatFaults, ScriptedPoses, TrackingLoss,
    Trajectory, UntrackedMode,
};

/// Index of the east lateral camera (1.9, 0, 0.5) in `fixtures/cameras.toml`.
const EAST_MID: usize = 1;
/// Any time well inside a frame.
const NOW: Duration = Duration::from_millis(1000);

fn pose(x: f64, y: f64, yaw: f64) -> PlanarPose {
    PlanarPose { x, y, yaw }
}

fn agent(id: u32) -> AgentConfig {
    AgentConfig {
        id,
        ..AgentConfig::default()
    }
}

fn mocap(agents: Vec<AgentConfig>, occlusion: bool) -> Mocap {
    let config = MocapConfig {
        agents,
        occlusion,
        noise: MocapNoise::OFF,
        ..MocapConfig::default()
    };
    Mocap::new(&config, 7)
}

fn standing(bodies: &[(u32, PlanarPose)]) -> ScriptedPoses {
    let mut poses = ScriptedPoses::new();
    for &(id, p) in bodies {
        poses.insert(id, Motion::Static(p));
    }
    poses
}

/// Body 1 at (−1.0, 0), heading 0: its marker 0 sits at (−0.965, 0, 0.06). The line of sight
/// to the east lateral camera at (1.9, 0, 0.5) runs along y = 0 and rises 0.44 m over 2.865 m:
/// z = 0.06 + 0.15358·d at d metres east of the marker.
const A: PlanarPose = PlanarPose {
    x: -1.0,
    y: 0.0,
    yaw: 0.0,
};

#[test]
fn a_neighbours_electronics_stack_hides_a_marker_from_the_lateral_camera() {
    // Body 2 at (−0.9, 0), 0.1 m east (the bodies touch at 0.097 m). Its stack (radius 0.02 m,
    // top 0.06 + 0.01 = 0.07 m) begins at x = −0.92, d = 0.045 m: there the line of sight is at
    // 0.06 + 0.15358 · 0.045 = 0.0669 m, under the stack's top. Its markers stay clear: the one
    // on the line (x = −0.865, d = 0.1) is 0.0152 m below it, more than a marker diameter.
    let mut m = mocap(vec![agent(1), agent(2)], true);
    let mut poses = standing(&[(1, A), (2, pose(-0.9, 0.0, 0.0))]);
    let hidden = m.occlusions(&mut poses, NOW, 1);
    assert!(
        hidden.contains(&Occlusion {
            marker: 0,
            camera: EAST_MID,
            by: 2
        }),
        "{hidden:?}"
    );
    // Only the east lateral camera loses anything (the others look from the west or from high).
    assert!(hidden.iter().all(|o| o.camera == EAST_MID && o.by == 2));
    // Nothing hides body 2 from the east: body 1 stands behind it.
    assert!(m
        .occlusions(&mut poses, NOW, 2)
        .iter()
        .all(|o| o.camera != EAST_MID));
    // The line of sight clears the stack's top (0.07 m) at d = 0.01 / 0.15358 = 0.0651 m: with
    // the stack's near side there, body 2 stands at x = −0.965 + 0.0651 + 0.02 = −0.8799.
    let hides = |x: f64| {
        let mut m = mocap(vec![agent(1), agent(2)], true);
        let mut poses = standing(&[(1, A), (2, pose(x, 0.0, 0.0))]);
        m.occlusions(&mut poses, NOW, 1).contains(&Occlusion {
            marker: 0,
            camera: EAST_MID,
            by: 2,
        })
    };
    assert!(hides(-0.882) && !hides(-0.878));
    // One lost camera of many: body 1 in the middle of the platform stays tracked.
    assert!(matches!(
        m.observe(&mut poses, NOW, 1),
        Observation::Tracked(_)
    ));
}

#[test]
fn a_neighbour_below_the_line_of_sight_hides_nothing_unless_its_body_is_taller() {
    // Body 2 at (−0.8, 0): its stack begins at d = 0.145 m, where the line is at 0.0823 m,
    // above the stack's 0.07 m; its 0.039 m body is far below; its marker on the line
    // (x = −0.765, d = 0.2) is 0.031 m below it.
    let mut m = mocap(vec![agent(1), agent(2)], true);
    let mut poses = standing(&[(1, A), (2, pose(-0.8, 0.0, 0.0))]);
    assert_eq!(m.occlusions(&mut poses, NOW, 1), vec![]);
    // The same place with a 0.12 m tall body: its cylinder (radius 0.0485) begins at
    // d = 0.1165 m, where the line is at 0.0779 m, under the 0.12 m top.
    let tall = AgentConfig {
        body_height_m: 0.12,
        ..agent(2)
    };
    let mut m = mocap(vec![agent(1), tall], true);
    assert!(m.occlusions(&mut poses, NOW, 1).contains(&Occlusion {
        marker: 0,
        camera: EAST_MID,
        by: 2
    }));
}

/// Body 1 with the three-marker layout near the west edge, heading 45°, where the east lateral
/// camera is one of the two cameras two of its markers have; body 2 stands 0.1 m east of it.
fn near_the_west_edge(occlusion: bool, neighbour: bool) -> Observation {
    let three = AgentConfig {
        markers: MarkerLayout::Three,
        ..agent(1)
    };
    let mut m = mocap(vec![three, agent(2)], occlusion);
    let body_1 = pose(-1.8, -1.6, std::f64::consts::FRAC_PI_4);
    let mut poses = standing(&[(1, body_1)]);
    if neighbour {
        poses.insert(2, Motion::Static(pose(-1.7, -1.6, 0.0)));
    }
    m.observe(&mut poses, NOW, 1)
}

#[test]
fn a_neighbour_can_make_a_body_untracked_and_the_setting_off_restores_it() {
    assert!(matches!(
        near_the_west_edge(true, false),
        Observation::Tracked(_)
    ));
    assert!(matches!(
        near_the_west_edge(true, true),
        Observation::Untracked(_)
    ));
    assert!(matches!(
        near_the_west_edge(false, true),
        Observation::Tracked(_)
    ));
}

#[test]
fn overlapping_bodies_do_not_occlude_each_other() {
    // 1 cm apart along the lateral cameras' axis: they cannot stand there, so no ray-test.
    let mut m = mocap(vec![agent(1), agent(2)], true);
    let mut poses = standing(&[(1, A), (2, pose(-0.99, 0.0, 0.0))]);
    assert_eq!(m.occlusions(&mut poses, NOW, 1), vec![]);
}

/// Every outcome of one session asking `request` every 7 ms, `steps` times.
fn replies(
    config: &RobotatConfig,
    source: &mut dyn PoseSource,
    request: &[u8],
    steps: u64,
) -> Vec<Outcome> {
    let mut robotat = Robotat::new(config.clone(), 3).unwrap();
    let mut session = robotat.session();
    (0..steps)
        .flat_map(|k| {
            let now = Duration::from_millis(7 * k);
            session.receive(&mut robotat, source, now, request)
        })
        .collect()
}

fn config_with(agents: Vec<AgentConfig>, faults: RobotatFaults) -> RobotatConfig {
    let mut config = RobotatConfig {
        faults,
        ..RobotatConfig::default()
    };
    config.mocap.agents = agents;
    config
}

/// One body crossing the platform through the dead bands.
fn crossing() -> ScriptedPoses {
    let text = "t,x,y,yaw_deg\n0,-1.8,-2.4,0\n2,1.8,2.4,720\n";
    let mut poses = ScriptedPoses::new();
    poses.insert(1, Motion::Trajectory(Trajectory::parse_csv(text).unwrap()));
    poses
}

#[test]
fn with_one_body_the_occlusion_setting_changes_nothing() {
    let mut off = config_with(vec![agent(1)], RobotatFaults::default());
    off.mocap.occlusion = false;
    let on = config_with(vec![agent(1)], RobotatFaults::default());
    let request = br#"{"dst":1,"cmd":1,"pld":1}"#;
    let with = replies(&on, &mut crossing(), request, 300);
    assert_eq!(with, replies(&off, &mut crossing(), request, 300));
    // The run crosses the dead bands: both tracked and untracked replies were compared.
    let tracked = |o: &Outcome| matches!(o, Outcome::Reply { samples, .. } if samples[0].tracked);
    assert!(with.iter().any(tracked) && !with.iter().all(tracked));
}

#[test]
fn asking_for_occlusions_changes_no_reply() {
    let config = config_with(vec![agent(1), agent(2)], RobotatFaults::default());
    let request = br#"{"dst":1,"cmd":1,"pld":[1,2]}"#;
    let mut poses = standing(&[(1, A), (2, pose(-0.9, 0.0, 0.0))]);
    let mut plain = Robotat::new(config.clone(), 3).unwrap();
    let mut asking = Robotat::new(config, 3).unwrap();
    let (mut s1, mut s2) = (plain.session(), asking.session());
    for k in 0..20 {
        let now = Duration::from_millis(5 * k);
        assert!(!asking.occlusions(&mut poses, now, 1).is_empty());
        assert_eq!(
            s1.receive(&mut plain, &mut poses, now, request),
            s2.receive(&mut asking, &mut poses, now, request)
        );
    }
}

/// The x of each row of a reply.
fn xs(outcome: &Outcome) -> Vec<f64> {
    match outcome {
        Outcome::Reply { samples, .. } => samples.iter().map(|s| s.pose[0]).collect(),
        other => panic!("expected a reply, got {other:?}"),
    }
}

fn swapping(within: f64, probability: f64) -> RobotatFaults {
    RobotatFaults {
        swap_within_m: within,
        swap_probability: probability,
        ..RobotatFaults::default()
    }
}

#[test]
fn near_bodies_swap_identities_with_the_swap_probability_and_far_ones_never() {
    let bodies = [(1, pose(0.0, 0.0, 0.0)), (2, pose(0.15, 0.0, 0.0))];
    let request = br#"{"dst":1,"cmd":1,"pld":[1,2]}"#;
    let agents = || vec![agent(1), agent(2)];
    let honest = replies(
        &config_with(agents(), RobotatFaults::default()),
        &mut standing(&bodies),
        request,
        50,
    );
    let mut robotat = Robotat::new(config_with(agents(), swapping(0.2, 1.0)), 3).unwrap();
    let mut session = robotat.session();
    let mut poses = standing(&bodies);
    for (k, plain) in honest.iter().enumerate() {
        let now = Duration::from_millis(7 * k as u64);
        let swapped = session.receive(&mut robotat, &mut poses, now, request);
        let (honest_xs, swapped_xs) = (xs(plain), xs(&swapped[0]));
        // Each id answers with the other's measured pose, noise included.
        assert_eq!(swapped_xs, vec![honest_xs[1], honest_xs[0]]);
    }
    assert_eq!(robotat.counters().swaps, 2 * honest.len() as u64);
    // 0.15 m apart is beyond a 0.1 m swap distance: never swapped.
    let far = replies(
        &config_with(agents(), swapping(0.1, 1.0)),
        &mut standing(&bodies),
        request,
        50,
    );
    assert_eq!(far, honest);
}

/// For each of `frames` frames, whether body 1 answered with body 2's pose, asking as `ask`
/// says (the requests made at each frame).
fn swapped_frames(ask: &[&[u8]], frames: u64) -> Vec<bool> {
    let config = config_with(vec![agent(1), agent(2)], swapping(0.2, 0.5));
    let mut robotat = Robotat::new(config, 11).unwrap();
    let mut session = robotat.session();
    let mut poses = standing(&[(1, pose(0.0, 0.0, 0.0)), (2, pose(0.15, 0.0, 0.0))]);
    (0..frames)
        .map(|k| {
            // Frame k, 1 ms into it (180 Hz).
            let now = Duration::from_secs_f64(k as f64 / 180.0 + 0.001);
            let mut body_1_x = None;
            for request in ask {
                for outcome in session.receive(&mut robotat, &mut poses, now, request) {
                    if let Outcome::Reply { samples, .. } = outcome {
                        let row = samples.iter().find(|s| s.id == 1);
                        body_1_x = body_1_x.or(row.map(|s| s.pose[0]));
                    }
                }
            }
            body_1_x.expect("body 1 asked for") > 0.075
        })
        .collect()
}

#[test]
fn swap_draws_depend_on_seed_frame_and_pair_not_on_who_asks_or_how_often() {
    let both: &[u8] = br#"{"dst":1,"cmd":1,"pld":[1,2]}"#;
    let one: &[u8] = br#"{"dst":1,"cmd":1,"pld":1}"#;
    let two: &[u8] = br#"{"dst":1,"cmd":1,"pld":2}"#;
    let reference = swapped_frames(&[both], 400);
    assert_eq!(swapped_frames(&[one], 400), reference);
    assert_eq!(swapped_frames(&[two, one, one], 400), reference);
    let share = reference.iter().filter(|&&s| s).count() as f64 / 400.0;
    assert!((0.4..0.6).contains(&share), "swapped in {share} of frames");
}

#[test]
fn a_body_swaps_with_at_most_one_other_per_frame() {
    // Three bodies all within reach, every draw a swap: pairs go in id order, so 1 and 2
    // swap and 3 keeps its own pose.
    let bodies = [
        (1, pose(0.0, 0.0, 0.0)),
        (2, pose(0.12, 0.0, 0.0)),
        (3, pose(0.06, 0.11, 0.0)),
    ];
    let config = config_with(vec![agent(1), agent(2), agent(3)], swapping(0.2, 1.0));
    let request = br#"{"dst":1,"cmd":1,"pld":[3,1,2]}"#;
    let outcomes = replies(&config, &mut standing(&bodies), request, 10);
    for outcome in &outcomes {
        let x = xs(outcome);
        assert!((x[0] - 0.06).abs() < 0.001, "3 keeps its pose: {x:?}");
        assert!((x[1] - 0.12).abs() < 0.001 && x[2].abs() < 0.001, "{x:?}");
    }
}

#[test]
fn a_tracking_loss_window_untracks_one_body_whatever_the_cameras_see() {
    let faults = RobotatFaults {
        tracking_loss: vec![TrackingLoss {
            agent: 1,
            start_s: 1.0,
            end_s: 2.0,
        }],
        ..RobotatFaults::default()
    };
    let mut config = config_with(vec![agent(1), agent(2)], faults);
    config.mocap.noise = MocapNoise::OFF;
    let mut robotat = Robotat::new(config, 3).unwrap();
    let mut session = robotat.session();
    let request = br#"{"dst":1,"cmd":1,"pld":[1,2]}"#;
    // Body 1 moves east at 0.1 m/s; body 2 stands still, far from it.
    let mut poses = ScriptedPoses::new();
    let path = "t,x,y,yaw_deg\n0,0,0,0\n10,1,0,0\n";
    poses.insert(1, Motion::Trajectory(Trajectory::parse_csv(path).unwrap()));
    poses.insert(2, Motion::Static(pose(-1.0, 1.0, 0.0)));
    let mut at = |s: f64| match session
        .receive(
            &mut robotat,
            &mut poses,
            Duration::from_secs_f64(s),
            request,
        )
        .remove(0)
    {
        Outcome::Reply { samples, .. } => {
            ((samples[0].tracked, samples[0].pose[0]), samples[1].tracked)
        }
        other => panic!("{other:?}"),
    };
    let (before, _) = at(0.9);
    assert!(before.0 && (before.1 - 0.09).abs() < 0.001);
    for s in [1.0, 1.5, 1.99] {
        let (body_1, body_2) = at(s);
        assert_eq!(body_1, (false, before.1), "frozen at {s} s");
        assert!(body_2);
    }
    let (after, _) = at(2.0);
    assert!(after.0 && (after.1 - 0.2).abs() < 0.001);
}

#[test]
fn a_list_request_is_answered_from_one_frame_for_all_ids() {
    // Two bodies moving at different speeds; noise off, so each row is the true pose at its
    // frame's time.
    let mut poses = ScriptedPoses::new();
    let fast = "t,x,y,yaw_deg\n0,-1,0.5,0\n2,1,0.5,0\n";
    let slow = "t,x,y,yaw_deg\n0,0,-0.5,0\n2,0.5,-0.5,0\n";
    poses.insert(1, Motion::Trajectory(Trajectory::parse_csv(fast).unwrap()));
    poses.insert(2, Motion::Trajectory(Trajectory::parse_csv(slow).unwrap()));
    let mut config = config_with(vec![agent(1), agent(2)], RobotatFaults::default());
    config.mocap.noise = MocapNoise::OFF;
    // every camera frame published: the frames below are the cameras' (180 Hz)
    config.mocap.pose_rate_hz = config.mocap.frame_rate_hz;
    let mut robotat = Robotat::new(config, 3).unwrap();
    let mut session = robotat.session();
    let mut ask = |now: Duration, request: &[u8]| {
        let outcome = session.receive(&mut robotat, &mut poses, now, request);
        xs(&outcome[0])
    };
    // Body 1 alone first, then both in the next frames, then in the other order.
    let frame_time = |k: u64| k as f64 / 180.0;
    let x1 = |t: f64| -1.0 + t;
    let x2 = |t: f64| 0.25 * t;
    let first = ask(
        Duration::from_secs_f64(frame_time(90) + 0.002),
        b"{\"dst\":1,\"cmd\":1,\"pld\":1}",
    );
    assert!((first[0] - x1(frame_time(90))).abs() < 1e-6);
    for k in [91, 95, 180] {
        let now = Duration::from_secs_f64(frame_time(k) + 0.003);
        let t = frame_time(k);
        let rows = ask(now, br#"{"dst":1,"cmd":1,"pld":[1,2]}"#);
        assert!((rows[0] - x1(t)).abs() < 1e-6 && (rows[1] - x2(t)).abs() < 1e-6);
        let reversed = ask(now, br#"{"dst":1,"cmd":1,"pld":[2,1]}"#);
        assert_eq!(reversed, vec![rows[1], rows[0]]);
    }
}

#[test]
fn new_settings_default_and_deserialise() {
    let config: RobotatConfig = toml::from_str(
        r#"
        [mocap]
        occlusion = false
        [[mocap.agents]]
        id = 3
        body_radius_m = 0.05
        body_height_m = 0.04
        [faults]
        swap_within_m = 0.2
        swap_probability = 0.01
        tracking_loss = [{ agent = 3, start_s = 5, end_s = 6.5 }]
        "#,
    )
    .unwrap();
    assert!(!config.mocap.occlusion);
    assert_eq!(
        (
            config.mocap.agents[0].body_radius_m,
            config.mocap.agents[0].body_height_m
        ),
        (0.05, 0.04)
    );
    assert_eq!(config.faults.swap_within_m, 0.2);
    assert_eq!(config.faults.swap_probability, 0.01);
    assert_eq!(
        config.faults.tracking_loss,
        vec![TrackingLoss {
            agent: 3,
            start_s: 5.0,
            end_s: 6.5
        }]
    );
    config.validate().unwrap();
    let defaults: RobotatConfig = toml::from_str("[[mocap.agents]]\nid = 3\n").unwrap();
    assert!(defaults.mocap.occlusion);
    assert_eq!(defaults.mocap.agents[0].body_radius_m, 0.0485);
    assert_eq!(defaults.mocap.agents[0].body_height_m, 0.039);
    assert_eq!(defaults.faults, RobotatFaults::default());
    assert!(toml::from_str::<RobotatConfig>("[faults]\nswap_within = 1\n").is_err());
}

#[test]
fn nonsense_many_body_settings_are_config_errors() {
    let check = |edit: &dyn Fn(&mut RobotatConfig)| {
        let mut config = config_with(vec![agent(1), agent(2)], RobotatFaults::default());
        edit(&mut config);
        config.validate().unwrap_err()
    };
    let error = check(&|c| c.mocap.agents[1].body_radius_m = -0.01);
    assert_eq!(
        error,
        ConfigError::Negative {
            name: "body_radius_m",
            value: -0.01
        }
    );
    assert_eq!(
        error.to_string(),
        "body_radius_m = -0.01: must be finite and not negative"
    );
    assert!(matches!(
        check(&|c| c.mocap.agents[0].body_height_m = f64::NAN),
        ConfigError::Negative {
            name: "body_height_m",
            ..
        }
    ));
    assert!(matches!(
        check(&|c| c.faults.swap_within_m = -1.0),
        ConfigError::Negative {
            name: "swap_within_m",
            ..
        }
    ));
    assert_eq!(
        check(&|c| c.faults.swap_probability = 1.5),
        ConfigError::Probability {
            name: "swap_probability",
            value: 1.5
        }
    );
    let loss = |agent: u32, start_s: f64, end_s: f64| TrackingLoss {
        agent,
        start_s,
        end_s,
    };
    for (start_s, end_s) in [(2.0, 2.0), (3.0, 1.0), (0.0, f64::INFINITY)] {
        let error = check(&|c| c.faults.tracking_loss = vec![loss(1, start_s, end_s)]);
        assert!(
            matches!(error, ConfigError::TrackingLoss { agent: 1, .. }),
            "{error}"
        );
    }
    let error = check(&|c| c.faults.tracking_loss = vec![loss(9, 1.0, 2.0)]);
    assert_eq!(error, ConfigError::TrackingLossAgent(9));
    assert_eq!(
        error.to_string(),
        "tracking_loss names agent 9, which is not defined"
    );
    // The untracked mode applies to a tracking loss like to any untracked body.
    let mut zeros = config_with(vec![agent(1)], RobotatFaults::default());
    zeros.mocap.untracked = UntrackedMode::Zeros;
    zeros.faults.tracking_loss = vec![loss(1, 0.0, 1.0)];
    let outcomes = replies(
        &zeros,
        &mut standing(&[(1, pose(0.0, 0.0, 0.0))]),
        br#"{"dst":1,"cmd":1,"pld":1}"#,
        3,
    );
    assert!(matches!(&outcomes[2], Outcome::Reply { bytes, .. } if bytes == b"[0,0,0,0,0,0,0]"));
}

#[test]
fn tagged_sessions_are_counted_and_journaled_apart_on_one_core() {
    let mut config = RobotatConfig::default();
    config.mocap.agents = vec![agent(1), agent(2)];
    let mut robotat = Robotat::new(config, 3).unwrap();
    robotat.keep_journal();
    let mut poses = standing(&[(1, pose(0.0, 0.0, 0.0)), (2, pose(0.5, 0.0, 0.0))]);
    let mut first = robotat.session_tagged(4);
    let mut second = robotat.session_tagged(9);
    assert_eq!((first.tag(), second.tag()), (4, 9));
    let ask = |id: u32| format!(r#"{{"dst":1,"cmd":1,"pld":{id}}}"#);
    first.receive(&mut robotat, &mut poses, NOW, ask(1).as_bytes());
    second.receive(&mut robotat, &mut poses, NOW, ask(2).as_bytes());
    second.receive(&mut robotat, &mut poses, NOW * 2, ask(2).as_bytes());
    second.receive(&mut robotat, &mut poses, NOW * 2, b"not json");

    let (a, b, all) = (
        robotat.counters_of(4),
        robotat.counters_of(9),
        robotat.counters(),
    );
    assert_eq!(
        (a.sessions, a.requests, a.replies, a.malformed),
        (1, 1, 1, 0)
    );
    assert_eq!(
        (b.sessions, b.requests, b.replies, b.malformed),
        (1, 2, 2, 1)
    );
    assert_eq!((all.sessions, all.requests, all.replies), (2, 3, 3));
    assert_eq!(
        robotat.counters_of(5).requests,
        0,
        "an unused tag counts nothing"
    );

    let mine = robotat.take_journal_of(9);
    assert_eq!(mine.len(), 3, "two replies and the close: {mine:?}");
    assert!(mine.iter().all(|(at, _)| *at >= NOW));
    assert!(matches!(&mine[0].1, Outcome::Reply { samples, .. } if samples[0].id == 2));
    let rest = robotat.take_journal();
    assert_eq!(rest.len(), 1, "the other tag's entry stayed: {rest:?}");
    assert!(matches!(&rest[0].1, Outcome::Reply { samples, .. } if samples[0].id == 1));
}
