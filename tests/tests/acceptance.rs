//! The acceptance figures that are deterministic on the virtual clock:
//! reference firmware on routes 1–3 at 0.7 m/s (max ≤ 0.10 m, mean ≤
//! 0.05 m), and the remote-control degradation of the published simulation
//! (mean ≥ 0.12 m at 0.7 m/s, ≤ 0.05 m at 0.2 m/s).

use rig_tests::scenario;

fn onboard(n: u8) {
    let s = scenario(&format!("route{n}"), &[]).run().unwrap();
    let e = s.cross_track_error_m;
    assert!(s.completed, "route{n} completed: {s:?}");
    assert!(e.max <= 0.10 && e.mean <= 0.05, "route{n}: {e:?}");
    assert!(s.passed(), "route{n} assertions: {:?}", s.assertions);
}

fn remote(n: u8) {
    let fast = scenario(&format!("remote-route{n}"), &[]).run().unwrap();
    let slow = scenario(&format!("remote-route{n}"), &["speed=0.2"])
        .run()
        .unwrap();
    let (f, s) = (fast.cross_track_error_m, slow.cross_track_error_m);
    assert!(f.mean >= 0.12, "remote-route{n} at 0.7 m/s: {f:?}");
    assert!(s.mean <= 0.05, "remote-route{n} at 0.2 m/s: {s:?}");
    assert!(slow.completed, "remote-route{n} at 0.2 m/s completes");
    assert_eq!(fast.serial.reports, 0, "agent port: no odometry reports");
}

#[test]
fn reference_firmware_route1() {
    onboard(1);
}

#[test]
fn reference_firmware_route2() {
    onboard(2);
}

#[test]
fn reference_firmware_route3() {
    onboard(3);
}

#[test]
fn remote_control_route1() {
    remote(1);
}

#[test]
fn remote_control_route2() {
    remote(2);
}

#[test]
fn remote_control_route3() {
    remote(3);
}
