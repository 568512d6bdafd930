//! Car-following (`keep_distance_m`): the list request and its multi-row
//! reply (through fake-robotat), the speed law and its hysteresis, the
//! corridor ahead (not the opposite lane, not behind), the roundabout yield,
//! and a robot driving up behind a standing one in closed loop (in memory,
//! virtual time), holding at the documented gap and going on when it opens.

use fake_robotat::{
    AgentConfig, MocapNoise, Motion, Outcome, PlanarPose, Robotat, RobotatConfig, ScriptedPoses,
    VisibilityMode,
};
use robot_wire::robotat::{decode_request, Request};
use robot_wire::{Decoded, OdometryReport, WheelCommandDecoder};
use robotat_firmware::control::{Point, Pose, Twist};
use robotat_firmware::following::{
    follow_scale, Follower, Hold, HoldReason, Roundabout, CORRIDOR_HALF_WIDTH_M, ROBOT_DIAMETER_M,
};
use robotat_firmware::memory::MemoryIo;
use robotat_firmware::{ConfigError, ControllerKind, Firmware, FirmwareConfig, FollowingCounters};
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Duration;

const OWN: u32 = 125;
/// The default marker offset: body yaw = heading + 3.2.
const MARKER_OFFSET: f64 = 3.2;

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

fn following(keep_distance_m: f64, neighbours: &[u32]) -> FirmwareConfig {
    FirmwareConfig {
        keep_distance_m,
        neighbours: neighbours.to_vec(),
        ..FirmwareConfig::default()
    }
}

/// fake-robotat's reply (noise off, tracked everywhere) to `request`, the bodies at
/// `(id, x, y, body yaw)`; ids it does not know get its never-tracked row.
fn reply(request: &[u8], bodies: &[(u32, f64, f64, f64)]) -> Vec<u8> {
    let mut config = RobotatConfig::default();
    config.mocap.noise = MocapNoise::OFF;
    config.mocap.visibility = VisibilityMode::Everywhere;
    let mut poses = ScriptedPoses::new();
    for &(id, x, y, yaw) in bodies {
        config.mocap.agents.push(AgentConfig {
            id,
            marker_yaw_offset_rad: 0.0,
            ..AgentConfig::default()
        });
        poses.insert(id, Motion::Static(PlanarPose { x, y, yaw }));
    }
    let mut robotat = Robotat::new(config, 1).expect("valid mocap config");
    let mut session = robotat.session();
    match &session.receive(&mut robotat, &mut poses, Duration::ZERO, request)[..] {
        [Outcome::Reply { bytes, .. }] => bytes.clone(),
        other => panic!("fake-robotat did not answer {request:?}: {other:?}"),
    }
}

/// The first request the firmware sends.
fn first_request(config: FirmwareConfig) -> Vec<u8> {
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    io.take_robotat()
}

#[test]
fn the_request_names_the_neighbours_only_when_following_is_on() {
    let published = br#"{"dst":1,"cmd":1,"pld":125}"#.to_vec();
    assert_eq!(first_request(FirmwareConfig::default()), published);
    assert_eq!(first_request(following(0.0, &[1, 2])), published, "off");
    assert_eq!(first_request(following(0.2, &[])), published, "no one");
    let list = first_request(following(0.2, &[1, 20, 3]));
    assert_eq!(list, br#"{"dst":1,"cmd":1,"pld":[125,1,20,3]}"#);
    // the server reads it as those ids in that order
    match decode_request(&list) {
        Ok(Request::Pose(ids)) => assert_eq!(ids.as_slice(), [125, 1, 20, 3]),
        other => panic!("{other:?}"),
    }
    // 19 neighbours of ten digits still fit the request
    let many: Vec<u32> = (0..19).map(|i| 4_000_000_000 + i).collect();
    let list = first_request(following(0.2, &many));
    match decode_request(&list) {
        Ok(Request::Pose(ids)) => {
            assert_eq!(ids.as_slice()[0], OWN);
            assert_eq!(&ids.as_slice()[1..], &many[..]);
        }
        other => panic!("{other:?}"),
    }
}

/// Sends the first request, answers it with `answer` (built from the request), and
/// returns the firmware after the reply.
fn answered(config: FirmwareConfig, answer: impl FnOnce(&[u8]) -> Vec<u8>) -> Firmware {
    let mut firmware = Firmware::new(config);
    let mut io = MemoryIo::new();
    firmware.poll(ms(0), &mut io);
    let request = io.take_robotat();
    io.robotat_to_firmware.extend(answer(&request));
    firmware.poll(ms(5), &mut io);
    firmware
}

#[test]
fn a_reply_for_three_ids_corrects_the_own_pose_and_gives_the_neighbours() {
    // agent 9 is not on the server: its row is the never-tracked [0,-0,0,1,0,-0,0]
    let firmware = answered(following(0.2, &[3, 9]), |request| {
        reply(
            request,
            &[(OWN, 0.5, -0.25, MARKER_OFFSET), (3, 1.25, -0.5, 0.75)],
        )
    });
    let state = firmware.state();
    assert_eq!(state.mocap.corrections, 1, "{state:?}");
    assert!(
        (state.estimate.x - 0.5).abs() < 1e-6 && (state.estimate.y + 0.25).abs() < 1e-6,
        "{:?}",
        state.estimate
    );
    let known: Vec<_> = firmware.neighbours().known().copied().collect();
    assert_eq!(known.len(), 1, "{known:?}");
    assert_eq!(known[0].agent, 3);
    assert!((known[0].x - 1.25).abs() < 1e-6 && (known[0].y + 0.5).abs() < 1e-6);
    assert!((known[0].body_yaw_rad - 0.75).abs() < 1e-5);
    assert_eq!(known[0].received_at, ms(5));
    assert_eq!(state.following.unknown_rows, 1, "agent 9's zero row");
    assert_eq!(firmware.neighbours().agents(), [3, 9]);
}

#[test]
fn a_reply_with_the_wrong_row_count_is_refused() {
    let row = "0.5,-0.25,0.06,0.998,0,0,-0.058";
    for rows in [1, 2, 4] {
        let text = format!("[{}]", vec![row; rows].join(","));
        let firmware = answered(following(0.2, &[3, 4]), |_| text.into_bytes());
        let state = firmware.state();
        assert_eq!(
            (
                state.mocap.corrections,
                state.mocap.untracked,
                state.localised
            ),
            (0, 1, false),
            "{rows} rows for 3 ids: {state:?}"
        );
        assert_eq!(firmware.neighbours().known().count(), 0);
    }
    let text = format!("[{}]", [row; 3].join(","));
    let firmware = answered(following(0.2, &[3, 4]), |_| text.into_bytes());
    assert_eq!(firmware.state().mocap.corrections, 1, "3 rows for 3 ids");
    assert_eq!(firmware.neighbours().known().count(), 2);
}

#[test]
fn neighbour_rows_off_the_platform_or_not_a_pose_are_unknown() {
    let own = "0.5,-0.25,0.06,0.998,0,0,-0.058";
    let rows = [
        "2.5,0,0.06,1,0,0,0",   // off the platform (x > 1.9)
        "0,-2.6,0.06,1,0,0,0",  // off the platform (y < −2.4)
        "0.3,0.2,0.06,3,0,0,0", // not a unit quaternion
        "0,0,0,0,0,0,0",        // all zeros
        "1,0.5,0.05,1,0,0,0",   // a robot
    ];
    let text = format!("[{own},{}]", rows.join(","));
    let firmware = answered(following(0.2, &[1, 2, 3, 4, 5]), |_| text.into_bytes());
    let known: Vec<_> = firmware.neighbours().known().map(|n| n.agent).collect();
    assert_eq!(known, [5]);
    assert_eq!(firmware.state().following.unknown_rows, 4);
}

#[test]
fn the_speed_law_at_its_boundaries() {
    let d = 0.2;
    for (gap, share) in [
        (-0.05, 0.0),
        (0.0, 0.0),
        (0.1, 0.0),
        (0.125, 0.25),
        (0.15, 0.5),
        (0.2, 1.0),
        (0.5, 1.0),
    ] {
        assert!(
            (follow_scale(gap, d) - share).abs() < 1e-12,
            "gap {gap}: {} not {share}",
            follow_scale(gap, d)
        );
    }
}

/// A follower whose neighbours' rows the test moves; its controller's command is
/// straight ahead unless the test bends it.
struct Scene {
    follower: Follower,
    now: Duration,
    command: Twist,
}

/// Straight ahead at 0.3 m/s.
const STRAIGHT: Twist = Twist { v: 0.3, omega: 0.0 };

impl Scene {
    fn new(config: &FirmwareConfig) -> Scene {
        Scene {
            follower: Follower::new(config),
            now: Duration::ZERO,
            command: STRAIGHT,
        }
    }

    /// The neighbours at (x, y), in `neighbours` order, seen 100 ms later; the share
    /// of speed the robot at `pose` then keeps.
    fn step(&mut self, pose: Pose, neighbours: &[(f64, f64)]) -> f64 {
        self.now += ms(100);
        let rows: Vec<[f64; 7]> = neighbours
            .iter()
            .map(|&(x, y)| [x, y, 0.06, 1.0, 0.0, 0.0, 0.0])
            .collect();
        self.follower.take_rows(self.now, &rows);
        self.follower.speed_scale(self.now, pose, self.command)
    }
}

const AT_ORIGIN: Pose = Pose {
    x: 0.0,
    y: 0.0,
    theta: 0.0,
};

#[test]
fn the_hold_starts_at_55_percent_of_the_keep_distance_and_ends_at_65() {
    let config = following(0.2, &[3]);
    let mut scene = Scene::new(&config);
    let centre = |gap: f64| gap + ROBOT_DIAMETER_M;
    let mut at = |gap: f64| {
        let share = scene.step(AT_ORIGIN, &[(centre(gap), 0.0)]);
        (share, scene.follower.hold().map(|h| h.agent))
    };
    let close = |(share, _): (f64, Option<u32>), expected: f64| (share - expected).abs() < 1e-9;
    let s = at(0.15);
    assert!(close(s, 0.5) && s.1.is_none(), "{s:?}");
    let s = at(0.111);
    assert!(
        close(s, 0.11) && s.1.is_none(),
        "just above the hold gap: {s:?}"
    );
    let s = at(0.109);
    assert_eq!(s, (0.0, Some(3)), "below the hold gap");
    let s = at(0.125);
    assert_eq!(s, (0.0, Some(3)), "opening, still below the resume gap");
    let s = at(0.129);
    assert_eq!(s, (0.0, Some(3)));
    let s = at(0.131);
    assert!(close(s, 0.31) && s.1.is_none(), "resumed: {s:?}");
    let s = at(0.12);
    assert!(
        close(s, 0.2) && s.1.is_none(),
        "above the hold gap again: {s:?}"
    );
    let hold = {
        at(0.1);
        scene.follower.hold().expect("holding")
    };
    assert_eq!(hold.reason, HoldReason::Following);
    assert!((hold.gap_m - 0.1).abs() < 1e-9, "{hold:?}");
    assert_eq!(scene.follower.counters().holds, 2);
}

#[test]
fn robots_in_the_opposite_lane_or_behind_are_no_obstacle() {
    let config = following(0.2, &[3]);
    // the track's lane centres are a 183 mm lane and an 8 mm line apart
    let opposite_lane = 0.183 + 0.008;
    assert!(opposite_lane > CORRIDOR_HALF_WIDTH_M + 0.09);
    for (x, y, what) in [
        (0.15, opposite_lane, "opposite lane, left"),
        (0.15, -opposite_lane, "opposite lane, right"),
        (-0.15, 0.0, "behind"),
        (-0.1, 0.02, "just behind"),
        (0.0, 0.12, "alongside"),
    ] {
        let mut scene = Scene::new(&config);
        let share = scene.step(AT_ORIGIN, &[(x, y)]);
        assert_eq!(
            (share, scene.follower.hold()),
            (1.0, None),
            "{what} at ({x}, {y})"
        );
    }
    // the same spots ahead of a robot that faces the other way are obstacles
    let facing_back = Pose {
        theta: PI,
        ..AT_ORIGIN
    };
    let mut scene = Scene::new(&config);
    assert_eq!(scene.step(facing_back, &[(-0.15, 0.0)]), 0.0);
    // the corridor is the robot's width either side: a robot 9 cm off the line holds it
    let mut scene = Scene::new(&config);
    assert_eq!(scene.step(AT_ORIGIN, &[(0.15, 0.09)]), 0.0);
    // the nearest of several ahead counts
    let mut scene = Scene::new(&following(0.2, &[3, 4]));
    assert_eq!(scene.step(AT_ORIGIN, &[(0.5, 0.0), (0.2, 0.01)]), 0.0);
    assert_eq!(scene.follower.hold().map(|h| h.agent), Some(4));
}

#[test]
fn off_means_no_slowdown_whoever_is_ahead() {
    for config in [following(0.0, &[3]), following(0.2, &[])] {
        let mut scene = Scene::new(&config);
        assert_eq!(scene.step(AT_ORIGIN, &[(0.1, 0.0)]), 1.0);
        assert_eq!(scene.follower.hold(), None);
        assert!(!scene.follower.active());
    }
}

#[test]
fn a_neighbour_not_heard_of_for_five_seconds_is_dropped() {
    let config = following(0.2, &[3]);
    let mut follower = Follower::new(&config);
    follower.take_rows(ms(100), &[[0.2, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0]]);
    assert_eq!(
        follower.speed_scale(ms(5100), AT_ORIGIN, STRAIGHT),
        0.0,
        "5 s old"
    );
    assert_eq!(
        follower.speed_scale(ms(5101), AT_ORIGIN, STRAIGHT),
        1.0,
        "older"
    );
    assert_eq!(follower.hold(), None);
    assert_eq!(follower.counters().stale_dropped, 1);
}

/// `keep_unseen_neighbours = false`, the form before: the first unknown row forgets the car
/// ahead (the taxi drives on), and a pose is dropped after 0.5 s.
#[test]
fn without_keep_unseen_neighbours_an_unknown_row_forgets_at_once() {
    const ZEROS: [f64; 7] = [0.0, -0.0, 0.0, 1.0, 0.0, -0.0, 0.0];
    let config = FirmwareConfig {
        keep_unseen_neighbours: false,
        ..following(0.2, &[3])
    };
    let mut follower = Follower::new(&config);
    follower.take_rows(ms(100), &[[0.2, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0]]);
    assert_eq!(follower.speed_scale(ms(100), AT_ORIGIN, STRAIGHT), 0.0);
    follower.take_rows(ms(200), &[ZEROS]);
    assert_eq!(
        follower.speed_scale(ms(200), AT_ORIGIN, STRAIGHT),
        1.0,
        "forgotten"
    );
    follower.take_rows(ms(300), &[[0.2, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0]]);
    assert_eq!(
        follower.speed_scale(ms(800), AT_ORIGIN, STRAIGHT),
        0.0,
        "0.5 s old"
    );
    assert_eq!(
        follower.speed_scale(ms(801), AT_ORIGIN, STRAIGHT),
        1.0,
        "older"
    );
    assert_eq!(follower.counters().stale_dropped, 1);
}

/// The car ahead goes untracked (the server's zeros before 2026, or garbage): the taxi
/// behind keeps holding for it at its last pose until its row comes back or the pose is
/// 5 s old — a row the mocap cannot give does not move the robot. A neighbour never seen
/// stays no obstacle.
#[test]
fn a_neighbour_seen_then_untracked_stays_an_obstacle_at_its_last_pose() {
    const ZEROS: [f64; 7] = [0.0, -0.0, 0.0, 1.0, 0.0, -0.0, 0.0];
    let config = following(0.2, &[3, 4]);
    let mut follower = Follower::new(&config);
    follower.take_rows(ms(100), &[[0.2, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0], ZEROS]);
    assert_eq!(follower.speed_scale(ms(100), AT_ORIGIN, STRAIGHT), 0.0);
    for t in [200, 1000, 3000, 5100] {
        follower.take_rows(ms(t), &[ZEROS, ZEROS]);
        assert_eq!(
            follower.speed_scale(ms(t), AT_ORIGIN, STRAIGHT),
            0.0,
            "at {t} ms the untracked car is still ahead"
        );
    }
    assert_eq!(follower.counters().unknown_rows, 9);
    follower.take_rows(ms(5101), &[ZEROS, ZEROS]);
    assert_eq!(
        follower.speed_scale(ms(5101), AT_ORIGIN, STRAIGHT),
        1.0,
        "forgotten"
    );
    assert_eq!(follower.counters().stale_dropped, 1);
    // back in view, elsewhere: its new row counts at once
    follower.take_rows(ms(5200), &[[0.2, 0.5, 0.06, 1.0, 0.0, 0.0, 0.0], ZEROS]);
    assert_eq!(
        follower.speed_scale(ms(5200), AT_ORIGIN, STRAIGHT),
        1.0,
        "beside, not ahead"
    );
    follower.take_rows(ms(5300), &[[0.2, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0], ZEROS]);
    assert_eq!(
        follower.speed_scale(ms(5300), AT_ORIGIN, STRAIGHT),
        0.0,
        "ahead again"
    );
}

#[test]
fn an_entering_robot_yields_to_one_circulating_toward_its_entry_until_it_has_passed() {
    let ring = Roundabout::default();
    let config = FirmwareConfig {
        roundabout: Some(ring),
        ..following(0.2, &[7])
    };
    let centre = |angle: f64, r: f64| (ring.x + r * angle.cos(), ring.y + r * angle.sin());
    // at the south entry, 10 cm outside the circle, heading north (inward): agent 7
    // passes 0.22 m in front, never within the hold gap
    let (x, y) = centre(-FRAC_PI_2, ring.radius_m + 0.1);
    let entering = Pose {
        x,
        y,
        theta: FRAC_PI_2,
    };
    assert!(ring.entering(entering));
    let mut scene = Scene::new(&config);
    // agent 7 circulates counter-clockwise on the outer lane (0.45 m) at 0.3 m/s, from
    // half a turn upstream of the south entry to a quarter turn past it
    let lane = 0.45;
    let mut log = Vec::new();
    let mut angle = -FRAC_PI_2 - PI;
    while angle < 0.0 {
        let share = scene.step(entering, &[centre(angle, lane)]);
        log.push((angle, share, scene.follower.hold()));
        angle += 0.3 * 0.1 / lane;
    }
    let upstream = |a: f64| -FRAC_PI_2 - a;
    for (angle, share, hold) in &log {
        let yields = upstream(*angle) <= FRAC_PI_2 && upstream(*angle) > -ROBOT_DIAMETER_M / lane;
        assert_eq!(
            *share == 0.0,
            yields,
            "{:.3} rad upstream: {share} {hold:?}",
            upstream(*angle)
        );
        if yields {
            let hold = hold.expect("a hold");
            assert_eq!((hold.agent, hold.reason), (7, HoldReason::Yielding));
        }
    }
    assert!(log.iter().any(|(_, s, _)| *s == 0.0) && log.last().unwrap().1 == 1.0);
    assert_eq!(scene.follower.counters().yields, 1);
    assert_eq!(scene.follower.counters().holds, 0);
}

#[test]
fn only_a_robot_about_to_enter_yields() {
    let ring = Roundabout::default();
    let config = FirmwareConfig {
        roundabout: Some(ring),
        ..following(0.2, &[7])
    };
    let at = |angle: f64, r: f64, theta: f64| Pose {
        x: ring.x + r * angle.cos(),
        y: ring.y + r * angle.sin(),
        theta,
    };
    // agent 7 a tenth of a turn upstream of the south entry, on the outer lane
    let circulating = at(-FRAC_PI_2 - 0.3, 0.45, 0.0);
    for (pose, what) in [
        (
            at(-FRAC_PI_2, ring.radius_m + 0.05, -FRAC_PI_2),
            "leaving (heading out)",
        ),
        (
            at(
                -FRAC_PI_2,
                ring.radius_m + ring.entry_margin_m + 0.05,
                FRAC_PI_2,
            ),
            "still beyond the margin",
        ),
        (at(-FRAC_PI_2, 0.45, 0.0), "circulating itself"),
        (
            at(-FRAC_PI_2, ring.radius_m + 0.05, 0.0),
            "passing by (heading east)",
        ),
    ] {
        let mut scene = Scene::new(&config);
        let share = scene.step(pose, &[(circulating.x, circulating.y)]);
        let hold = scene.follower.hold();
        assert!(
            !matches!(hold, Some(h) if h.reason == HoldReason::Yielding),
            "{what}: {share} {hold:?}"
        );
    }
    // without a roundabout set, none yields
    let mut scene = Scene::new(&following(0.2, &[7]));
    let share = scene.step(
        at(-FRAC_PI_2, ring.radius_m + 0.05, FRAC_PI_2),
        &[(circulating.x, circulating.y)],
    );
    assert_eq!(share, 1.0);
}

#[test]
fn the_neighbours_and_roundabout_are_checked() {
    let refused = |config: FirmwareConfig| config.validate().unwrap_err();
    let neighbours = |problem| ConfigError {
        field: "neighbours",
        problem,
    };
    assert_eq!(
        refused(following(0.2, &(1..=20).collect::<Vec<_>>())),
        neighbours("must name at most 19 agents")
    );
    assert!(following(0.2, &(1..=19).collect::<Vec<_>>())
        .validate()
        .is_ok());
    assert_eq!(
        refused(following(0.2, &[3, 4, 3])),
        neighbours("must name each agent once")
    );
    assert_eq!(
        refused(following(0.2, &[3, OWN])),
        neighbours("must not name the robot's own agent")
    );
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(refused(following(bad, &[3])).field, "keep_distance_m");
    }
    let ring = |ring: Roundabout| FirmwareConfig {
        roundabout: Some(ring),
        ..following(0.2, &[3])
    };
    let obelisco = Roundabout::default();
    assert!(ring(obelisco).validate().is_ok());
    for (bad, field) in [
        (
            Roundabout {
                x: f64::NAN,
                ..obelisco
            },
            "roundabout.x",
        ),
        (
            Roundabout {
                radius_m: 0.0,
                ..obelisco
            },
            "roundabout.radius_m",
        ),
        (
            Roundabout {
                entry_margin_m: -1.0,
                ..obelisco
            },
            "roundabout.entry_margin_m",
        ),
    ] {
        assert_eq!(refused(ring(bad)).field, field);
    }
}

#[test]
fn the_toml_keys_and_their_defaults() {
    let config: FirmwareConfig = toml::from_str("").unwrap();
    assert_eq!(
        (
            config.keep_distance_m,
            config.neighbours.len(),
            config.roundabout
        ),
        (0.0, 0, None)
    );
    let config: FirmwareConfig = toml::from_str(
        r#"
        keep_distance_m = 0.25
        neighbours = [1, 2, 3]
        [roundabout]
        "#,
    )
    .unwrap();
    assert_eq!(config.keep_distance_m, 0.25);
    assert_eq!(config.neighbours, [1, 2, 3]);
    assert_eq!(
        config.roundabout,
        Some(Roundabout {
            x: -0.55,
            y: -1.06,
            radius_m: 0.5745,
            entry_margin_m: 0.15
        })
    );
    assert!(config.keep_unseen_neighbours, "on by default");
    let config: FirmwareConfig = toml::from_str("keep_unseen_neighbours = false").unwrap();
    assert!(!config.keep_unseen_neighbours);
    assert!(toml::from_str::<FirmwareConfig>("[roundabout]\nradius = 1.0").is_err());
    // written out (as the rig does for the host binary) and read back, off and on
    let on = FirmwareConfig {
        roundabout: Some(Roundabout::default()),
        ..following(0.25, &[1, 2])
    };
    for config in [FirmwareConfig::default(), on] {
        let text = toml::to_string(&config).unwrap();
        assert_eq!(
            toml::from_str::<FirmwareConfig>(&text).unwrap(),
            config,
            "{text}"
        );
    }
    // the README's example
    let readme = include_str!("../README.md");
    let section = &readme[readme.find("## Car-following").expect("the section")..];
    let start = section.find("```toml\n").expect("a TOML example") + "```toml\n".len();
    let example = &section[start..start + section[start..].find("```").unwrap()];
    let config: FirmwareConfig = toml::from_str(example).unwrap();
    assert_eq!(
        (
            config.keep_distance_m,
            &config.neighbours[..],
            config.roundabout
        ),
        (0.2, &[1, 2, 4][..], Some(Roundabout::default()))
    );
    assert!(config.validate().is_ok() && config.car_following());
}

/// Forward speed of a wheel command with the firmware's geometry (r = 16 mm).
fn forward_speed(left_rpm: f32, right_rpm: f32) -> f64 {
    let rad_s = |rpm: f32| f64::from(rpm) * std::f64::consts::TAU / 60.0;
    0.016 * (rad_s(left_rpm) + rad_s(right_rpm)) / 2.0
}

/// A robot on the line y = 0 facing +x, its firmware on in-memory links: the wheels
/// roll at the last command's forward speed, the 32U4 reports every 100 ms (whole
/// 0.1 mm, so the reports' deltas and pose agree exactly).
struct StraightRobot {
    agent: u32,
    firmware: Firmware,
    io: MemoryIo,
    decoder: WheelCommandDecoder,
    /// True position (m) and the 32U4's own (mm).
    x: f64,
    x_mm: f64,
    speed: f64,
}

impl StraightRobot {
    fn new(config: FirmwareConfig, x: f64) -> StraightRobot {
        StraightRobot {
            agent: config.agent,
            firmware: Firmware::new(config),
            io: MemoryIo::new(),
            decoder: WheelCommandDecoder::new(850.0, Duration::from_secs(1)),
            x,
            x_mm: 0.0,
            speed: 0.0,
        }
    }

    /// The wheels at `t`: every 100 ms they have rolled at the last command, and the
    /// 32U4 reports it.
    fn roll(&mut self, t: u64) {
        if t % 100 == 50 {
            let drho = (self.speed * 0.1 * 1e4).round() / 1e4;
            self.x += drho;
            self.x_mm += drho * 1000.0;
            let report = OdometryReport {
                x_mm: self.x_mm,
                y_mm: 0.0,
                theta: 0.0,
                drho,
                dtheta: 0.0,
            };
            self.io
                .serial_to_firmware
                .extend(report.encode().as_bytes());
        }
    }

    /// The firmware at `t`, the Robotat answering from `bodies` (the true poses
    /// after [`StraightRobot::roll`]).
    fn poll(&mut self, t: u64, bodies: &[(u32, f64, f64, f64)]) {
        self.firmware.poll(ms(t), &mut self.io);
        let request = self.io.take_robotat();
        if !request.is_empty() {
            self.io.robotat_to_firmware.extend(reply(&request, bodies));
        }
        let speed = &mut self.speed;
        self.decoder.feed(ms(t), &self.io.take_serial(), |d| {
            if let Decoded::Command(c) = d {
                *speed = forward_speed(c.left_rpm, c.right_rpm);
            }
        });
    }

    /// As fake-robotat sees it (heading 0 under the default marker offset).
    fn body(&self) -> (u32, f64, f64, f64) {
        (self.agent, self.x, 0.0, MARKER_OFFSET)
    }
}

#[test]
fn a_robot_behind_a_standing_one_holds_at_the_documented_gap_and_goes_when_it_opens() {
    for controller in [ControllerKind::Pid, ControllerKind::Lookahead] {
        for v_max in [0.5, 0.7] {
            follow_a_standing_robot(controller, v_max);
        }
    }
}

/// One robot drives along +x up to a standing one (agent 3), holds, and goes on when
/// the other leaves.
fn follow_a_standing_robot(controller: ControllerKind, v_max: f64) {
    let keep = 0.2;
    let config = FirmwareConfig {
        controller,
        v_max,
        first_goal: Point { x: 1.8, y: 0.0 },
        ..following(keep, &[3])
    };
    let mut robot = StraightRobot::new(config, -1.0);
    let mut leader_x = 0.0;
    let mut gaps = Vec::new();
    for t in 0..9_500u64 {
        if t == 8_000 {
            leader_x = 1.2; // the leader drives off
        }
        robot.roll(t);
        robot.poll(t, &[robot.body(), (3, leader_x, 0.0, 0.0)]);
        if t % 100 == 0 {
            let gap = leader_x - robot.x - ROBOT_DIAMETER_M;
            gaps.push((t, gap, robot.speed, robot.firmware.state()));
        }
    }
    // it drove up, and held from 0.55 × keep on, never closer than keep / 2
    let (held_at, first) = gaps
        .iter()
        .find(|(_, _, _, s)| s.holding_for.is_some())
        .map(|(t, gap, _, _)| (*t, *gap))
        .expect("a hold");
    // from 0.55 × keep, and the law's last step (v_max × 100 ms × its share, less than
    // keep / 2 here) does not carry it past keep / 2 — give or take the estimate's
    // error: this plant moves in steps at the reports, which the firmware takes for a
    // continuous motion, and its estimate lags by the report line's 6 ms (4 mm at 0.7 m/s)
    let documented = keep / 2.0 - 0.005..=0.55 * keep;
    assert!(
        documented.contains(&first),
        "{controller:?} at {v_max} m/s: held at {held_at} ms with a gap of {first:.4} m"
    );
    let standing: Vec<_> = gaps
        .iter()
        .filter(|(t, ..)| (6_000..8_000).contains(t))
        .collect();
    for (t, gap, speed, state) in &standing {
        assert_eq!(*speed, 0.0, "{controller:?}, {t} ms: gap {gap:.4}");
        let hold = state.holding_for.expect("holding");
        assert_eq!((hold.agent, hold.reason), (3, HoldReason::Following));
        assert!((hold.gap_m - gap).abs() < 0.005, "{hold:?} against {gap}");
    }
    let gap = standing[0].1;
    assert!(documented.contains(&gap), "stood at {gap:.4} m");
    // the leader went: it drives again, and follows at its own speed
    let last = gaps.last().unwrap();
    assert!(last.3.holding_for.is_none() && last.1 > keep, "{last:?}");
    let x = robot.x;
    assert!(x > standing[0].3.estimate.x + 0.3, "drove on to {x}");
    assert_eq!(last.3.following.holds, 1);
    eprintln!(
        "{controller:?} at {v_max} m/s: held from {held_at} ms at a gap of {first:.4} m, stood at {gap:.4} m"
    );
}

#[test]
fn two_firmwares_in_one_lane_the_faster_follows_the_slower_at_a_gap() {
    // agent 1 drives at 0.2 m/s, agent 2 behind it at up to 0.5 m/s; each asks for the other
    let keep = 0.2;
    let robot = |agent: u32, other: u32, v_max: f64, x: f64| {
        StraightRobot::new(
            FirmwareConfig {
                agent,
                v_max,
                first_goal: Point { x: 1.8, y: 0.0 },
                ..following(keep, &[other])
            },
            x,
        )
    };
    let mut leader = robot(1, 2, 0.2, -0.5);
    let mut follower = robot(2, 1, 0.5, -1.2);
    let mut gaps = Vec::new();
    for t in 0..8_000u64 {
        leader.roll(t);
        follower.roll(t);
        let bodies = [leader.body(), follower.body()];
        leader.poll(t, &bodies);
        follower.poll(t, &bodies);
        if t % 100 == 0 {
            gaps.push((t, leader.x - follower.x - ROBOT_DIAMETER_M, follower.speed));
        }
    }
    let closest = gaps.iter().map(|g| g.1).fold(f64::INFINITY, f64::min);
    assert!(closest >= keep / 2.0, "closest {closest:.4} m");
    // at the leader's speed the law's gap is keep/2 + 0.2/0.5 × keep/2 = 0.14 m; the
    // leader's pose is one request period old when the controller runs (the reply to
    // the request sent with this report comes after it), so the true gap is what the
    // leader drives in 100 ms more: 0.16 m
    let (t, gap, speed) = *gaps.last().unwrap();
    assert!(
        (gap - 0.16).abs() < 0.01 && (speed - 0.2).abs() < 0.02,
        "{t} ms: gap {gap:.4} m at {speed:.3} m/s"
    );
    assert_eq!(
        leader.firmware.state().following,
        FollowingCounters::default()
    );
    assert!(leader.x > 0.8, "the leader drove on to {}", leader.x);
    eprintln!("closest {closest:.4} m, settled at {gap:.4} m, {speed:.3} m/s");
}

#[test]
fn in_a_muxbal_hairpin_the_oncoming_lane_is_off_the_path() {
    // lane radii 0.1545 m and 0.3455 m about one centre (track/src/design/guatemala.rs)
    let (inner, outer) = (0.1545, 0.3455);
    let config = following(0.2, &[3]);
    // the share of speed left, over the other lane all round, for a robot at (r, 0)
    // driving either way round with the command `turning` gives
    let slowest = |r_self: f64, r_other: f64, turning: bool| {
        let mut slowest: f64 = 1.0;
        for heading in [FRAC_PI_2, -FRAC_PI_2] {
            let pose = Pose {
                x: r_self,
                y: 0.0,
                theta: heading,
            };
            for step in 0..720 {
                let angle = f64::from(step) * PI / 360.0;
                let mut scene = Scene::new(&config);
                if turning {
                    // on its lane: ω/v = ±1/r, left when it goes counter-clockwise
                    scene.command.omega = STRAIGHT.v / r_self * heading.signum();
                }
                let share = scene.step(pose, &[(r_other * angle.cos(), r_other * angle.sin())]);
                assert_eq!(scene.follower.hold(), None, "{r_self} {heading} {angle}");
                slowest = slowest.min(share);
            }
        }
        slowest
    };
    assert_eq!(slowest(inner, outer, true), 1.0);
    assert_eq!(slowest(outer, inner, true), 1.0);
    // a straight corridor would take the oncoming robot for one ahead
    let straight = slowest(inner, outer, false);
    assert!(straight < 0.7, "{straight}");
}

#[test]
fn on_a_curve_the_robot_ahead_in_the_lane_is_on_the_path() {
    // the Obelisco's outer lane (0.45 m), counter-clockwise: the follower at angle 0
    let ring = Roundabout::default();
    let lane = |r: f64, angle: f64| (ring.x + r * angle.cos(), ring.y + r * angle.sin());
    let (x, y) = lane(0.45, 0.0);
    let pose = Pose {
        x,
        y,
        theta: FRAC_PI_2,
    };
    let config = following(0.2, &[3]);
    let turning = Twist {
        v: 0.3,
        omega: 0.3 / 0.45,
    };
    // 0.18 m of lane ahead: a chord of 0.178 m, a gap of 0.081 m
    let mut scene = Scene::new(&config);
    scene.command = turning;
    assert_eq!(scene.step(pose, &[lane(0.45, 0.4)]), 0.0);
    let hold = scene.follower.hold().expect("a hold");
    assert!((hold.gap_m - 0.0814).abs() < 1e-3, "{hold:?}");
    // the inner lane (0.259 m) beside it is not
    let mut scene = Scene::new(&config);
    scene.command = turning;
    assert_eq!(scene.step(pose, &[lane(0.259, 0.4)]), 1.0);
    // keeping 0.3 m: 0.8 rad of lane ahead (a gap of 0.254 m), which a straight
    // corridor misses (0.137 m off the tangent)
    let config = following(0.3, &[3]);
    let mut scene = Scene::new(&config);
    scene.command = turning;
    let share = scene.step(pose, &[lane(0.45, 0.8)]);
    assert!((share - (0.2535 - 0.15) / 0.15).abs() < 0.01, "{share}");
    let mut scene = Scene::new(&config);
    assert_eq!(scene.step(pose, &[lane(0.45, 0.8)]), 1.0);
}

#[test]
fn a_hold_says_itself_as_an_event() {
    let hold = |reason, gap_m| Hold {
        agent: 3,
        gap_m,
        reason,
    };
    assert_eq!(
        hold(HoldReason::Following, 0.1149).to_string(),
        "holding for agent 3, gap 0.11 m"
    );
    assert_eq!(
        hold(HoldReason::Yielding, 0.25).to_string(),
        "yielding to agent 3 at the roundabout, gap 0.25 m"
    );
}

#[test]
fn a_firmware_waits_at_the_entry_while_one_circulates_past_it_then_enters() {
    // a roundabout straight ahead of a robot driving along +x: its entry point is
    // the circle's west side; agent 7 circulates counter-clockwise on a 0.4 m lane at
    // 0.3 m/s, from the east side, past the north, toward that entry
    let ring = Roundabout {
        x: 0.8,
        y: 0.0,
        radius_m: 0.5,
        entry_margin_m: 0.15,
    };
    let config = FirmwareConfig {
        roundabout: Some(ring),
        first_goal: Point { x: 1.8, y: 0.0 },
        ..following(0.2, &[7])
    };
    let mut robot = StraightRobot::new(config, -1.0);
    let circulator = |t: u64| {
        let angle = 0.3 * (t as f64 / 1000.0) / 0.4;
        (
            ring.x + 0.4 * angle.cos(),
            ring.y + 0.4 * angle.sin(),
            angle,
        )
    };
    let mut log = Vec::new();
    for t in 0..7_000u64 {
        robot.roll(t);
        let (x, y, _) = circulator(t);
        robot.poll(t, &[robot.body(), (7, x, y, 0.0)]);
        if t % 100 == 0 {
            log.push((t, robot.x, robot.speed, robot.firmware.state().holding_for));
        }
    }
    let yielded: Vec<_> = log
        .iter()
        .filter(|(.., hold)| hold.is_some_and(|h| h.reason == HoldReason::Yielding))
        .collect();
    let (first, last) = (yielded.first().expect("a yield"), yielded.last().unwrap());
    // it stopped outside the circle (its front bumper too), and stood while it yielded
    let bumper = |x: f64| x + ROBOT_DIAMETER_M / 2.0;
    for (t, x, speed, hold) in &yielded {
        assert!(bumper(*x) < ring.x - ring.radius_m, "{t} ms at {x:.3}");
        assert_eq!(hold.unwrap().agent, 7);
        if *t > first.0 + 200 {
            assert_eq!(*speed, 0.0, "{t} ms");
        }
    }
    // it yielded while agent 7 came from a quarter turn upstream of the entry (π) until
    // it was a robot diameter past it, as the firmware saw it: agent 7's pose is up to
    // 200 ms old at the logged state (0.15 rad of its lane)
    let upstream = |t: u64| PI - circulator(t).2;
    let (passed, seen_late) = (ROBOT_DIAMETER_M / 0.4, 0.2 * 0.3 / 0.4);
    assert!(upstream(first.0) <= FRAC_PI_2, "{}", upstream(first.0));
    assert!(
        upstream(last.0) < -passed + seen_late && upstream(last.0) > -passed - seen_late,
        "{}",
        upstream(last.0)
    );
    // and then it entered
    assert!(robot.x > ring.x - ring.radius_m, "at {:.3}", robot.x);
    assert!(robot.firmware.state().following.yields >= 1);
    eprintln!(
        "yielded from {} ms at x {:.3} to {} ms; at {:.3} after 7 s",
        first.0, first.1, last.0, robot.x
    );
}

#[test]
fn a_reply_for_twenty_robots_fits_and_is_read_whole() {
    let neighbours: Vec<u32> = (1..=19).collect();
    let bodies: Vec<_> = std::iter::once(OWN)
        .chain(neighbours.iter().copied())
        .map(|id| {
            let k = f64::from(id % 100);
            (
                id,
                -1.812_345 + 0.187_654 * k / 10.0,
                2.345_678 - k * 0.2,
                -3.012_345,
            )
        })
        .collect();
    let firmware = answered(following(0.2, &neighbours), |request| {
        let bytes = reply(request, &bodies);
        // more than the published client's 512-byte buffer holds
        assert!(bytes.len() > 512, "{} bytes", bytes.len());
        bytes
    });
    assert_eq!(firmware.state().mocap.corrections, 1);
    let known: Vec<_> = firmware.neighbours().known().map(|n| n.agent).collect();
    assert_eq!(known, neighbours);
}

#[test]
fn off_by_either_key_runs_as_the_published_firmware() {
    // the same drive up to a standing robot: with no keep distance, or no one to keep
    // it to, every state along the way is the default firmware's
    let run = |config: FirmwareConfig| {
        let mut robot = StraightRobot::new(
            FirmwareConfig {
                first_goal: Point { x: 1.8, y: 0.0 },
                ..config
            },
            -1.0,
        );
        let mut states = Vec::new();
        for t in 0..4_000u64 {
            robot.roll(t);
            robot.poll(t, &[robot.body(), (3, 0.0, 0.0, 0.0)]);
            if t % 100 == 0 {
                states.push((robot.x, robot.firmware.state()));
            }
        }
        states
    };
    let published = run(FirmwareConfig::default());
    assert!(
        published.last().unwrap().0 > 0.0,
        "it drove through the other"
    );
    assert_eq!(run(following(0.0, &[3])), published);
    assert_eq!(run(following(0.2, &[])), published);
    assert_ne!(run(following(0.2, &[3])), published);
}
