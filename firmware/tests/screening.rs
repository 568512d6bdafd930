//! The mocap screen: the marker offset subtracted, stale, untracked and
//! invalid samples told apart.

use robotat_firmware::screening::{MocapScreen, MocapVerdict};
use std::f64::consts::PI;

#[test]
fn the_screen_subtracts_the_marker_offset_and_skips_stale_samples() {
    let mut screen = MocapScreen::new(3.2);
    let body_yaw = 0.5f64;
    let sample = [
        0.1,
        0.2,
        0.04,
        (body_yaw / 2.0).cos(),
        0.0,
        0.0,
        (body_yaw / 2.0).sin(),
    ];
    let MocapVerdict::Fresh(pose) = screen.judge(sample) else {
        panic!("fresh")
    };
    assert_eq!((pose.x, pose.y), (0.1, 0.2));
    // 0.5 − 3.2 = −2.7, inside (−π, π].
    assert!((pose.theta - (0.5 - 3.2)).abs() < 1e-12, "{pose:?}");
    assert_eq!(screen.judge(sample), MocapVerdict::Frozen);
    assert_eq!(screen.judge([0.0; 7]), MocapVerdict::Untracked);
    assert_eq!(
        screen.judge([1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        MocapVerdict::Invalid
    );
    // Wrapping: body yaw −2.0 − 3.2 = −5.2 → 1.083.
    let mut screen = MocapScreen::new(3.2);
    let sample = [0.0, 0.0, 0.04, (-1.0f64).cos(), 0.0, 0.0, (-1.0f64).sin()];
    let MocapVerdict::Fresh(pose) = screen.judge(sample) else {
        panic!("fresh")
    };
    assert!((pose.theta - (-5.2 + 2.0 * PI)).abs() < 1e-12, "{pose:?}");
}

#[test]
fn the_lab_servers_never_tracked_row_garbage_and_tilted_poses_are_not_fresh() {
    let mut screen = MocapScreen::new(0.0);
    // the never-tracked row, −0 as the lab server prints it and as 0
    assert_eq!(
        screen.judge([0.0, -0.0, 0.0, 1.0, 0.0, -0.0, 0.0]),
        MocapVerdict::Untracked
    );
    assert_eq!(
        screen.judge([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
        MocapVerdict::Untracked
    );
    // garbage (the motion capture software down): huge values, even with a unit quaternion
    assert_eq!(
        screen.judge([9.083e223, -1.2e-300, 4.0e17, 1.0, 0.0, 0.0, 0.0]),
        MocapVerdict::Invalid
    );
    assert_eq!(
        screen.judge([0.1, 0.2, 0.05, 9.083e223, 0.0, 0.0, 0.0]),
        MocapVerdict::Invalid
    );
    // and fake-robotat's garbage rows, whatever the seed
    for seed in 0..50 {
        let mut config = fake_robotat::RobotatConfig::default();
        config
            .mocap
            .agents
            .push(fake_robotat::AgentConfig::default());
        config.faults.mocap_down = vec![fake_robotat::StallWindow {
            start_s: 0.0,
            end_s: 1.0,
        }];
        let mut robotat = fake_robotat::Robotat::new(config, seed).unwrap();
        let mut session = robotat.session();
        let outcomes = session.receive(
            &mut robotat,
            &mut fake_robotat::ScriptedPoses::new(),
            std::time::Duration::from_millis(500),
            br#"{"dst":1,"cmd":1,"pld":1}"#,
        );
        let [fake_robotat::Outcome::Reply { samples, .. }] = outcomes.as_slice() else {
            panic!("one reply: {outcomes:?}")
        };
        let verdict = MocapScreen::new(0.0).judge(samples[0].pose);
        assert!(
            matches!(verdict, MocapVerdict::Invalid | MocapVerdict::Untracked),
            "seed {seed}: {:?} judged {verdict:?}",
            samples[0].pose
        );
    }
    // tilted: 29° about x passes, 31° is rejected (the 2026 swarm client's 30°)
    let about_x = |deg: f64| {
        let half = deg.to_radians() / 2.0;
        [0.5, 0.5, 0.05, half.cos(), half.sin(), 0.0, 0.0]
    };
    assert!(matches!(
        MocapScreen::new(0.0).judge(about_x(29.0)),
        MocapVerdict::Fresh(_)
    ));
    assert_eq!(
        MocapScreen::new(0.0).judge(about_x(31.0)),
        MocapVerdict::Invalid
    );
    let about_y = [0.5, 0.5, 0.05, 0.95, 0.0, 0.3122, 0.0];
    assert_eq!(MocapScreen::new(0.0).judge(about_y), MocapVerdict::Invalid);
}
