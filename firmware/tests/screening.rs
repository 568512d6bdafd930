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
