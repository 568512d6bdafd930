//! The Robotat a scenario gets by default is the lab's server as measured in 2026 (SPEC §3a):
//! greeting, identity rows for never-tracked ids, 82 Hz of poses, the `lab-2026` request
//! latency. That latency was measured end to end on the lab's network, so behind a modelled
//! Wi-Fi link (which is that network for an ESP32) the default profile is `none` — the network's
//! delay is not counted twice — while a profile the scenario names is applied as named. The four
//! keys of `RobotatConfig::before_2026` give the old server back.

use std::path::PathBuf;

use fake_robotat::{LatencyProfile, NeverTracked, RobotatConfig};
use hil_runner::{FirmwareTarget, Scenario, Setup};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../fixtures/scenarios"
    ))
    .join(format!("{name}.toml"))
}

fn resolved(name: &str, overrides: &[&str]) -> Setup {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::load_with(fixture(name), &overrides).unwrap();
    Setup::resolve(&scenario).unwrap()
}

fn example_app() -> FirmwareTarget {
    FirmwareTarget::Idf(PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../idf-host/examples/robotat-idf-app"
    )))
}

#[test]
fn the_measured_server_is_the_default() {
    // route1 says nothing of the server's 2026 keys and runs on an ideal network
    let robotat = resolved("route1", &[]).robotat;
    assert!(robotat.greeting);
    assert_eq!(robotat.mocap.never_tracked, NeverTracked::Identity);
    assert_eq!(robotat.mocap.pose_rate_hz, 82.0);
    assert_eq!(robotat.faults.latency_profile, LatencyProfile::Lab2026);
    let defaults = RobotatConfig::default();
    assert_eq!(
        (
            defaults.greeting,
            defaults.mocap.never_tracked,
            defaults.mocap.pose_rate_hz,
            defaults.faults.latency_profile
        ),
        (true, NeverTracked::Identity, 82.0, LatencyProfile::Lab2026)
    );
}

#[test]
fn the_four_keys_give_the_server_before_2026_back() {
    let robotat = resolved(
        "route1",
        &[
            "mocap.greeting=false",
            "mocap.never_tracked=\"zeros\"",
            "mocap.pose_rate_hz=180",
            "faults.robotat.latency_profile=\"none\"",
        ],
    )
    .robotat;
    let old = RobotatConfig::before_2026();
    assert!(!old.greeting);
    assert_eq!(old.mocap.never_tracked, NeverTracked::Zeros);
    assert_eq!(old.mocap.pose_rate_hz, old.mocap.frame_rate_hz);
    assert_eq!(old.faults.latency_profile, LatencyProfile::None);
    assert_eq!(robotat.greeting, old.greeting);
    assert_eq!(robotat.mocap.never_tracked, old.mocap.never_tracked);
    assert_eq!(robotat.mocap.pose_rate_hz, old.mocap.pose_rate_hz);
    assert_eq!(robotat.faults, old.faults);
}

#[test]
fn behind_a_wifi_link_the_default_latency_is_the_links_alone() {
    let load = |name: &str, overrides: &[&str]| {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Scenario::load_with(fixture(name), &overrides).unwrap()
    };
    // the example app behind ESP-IDF's modem sleep, as idf-route1 says
    let idf = Setup::resolve(&load("idf-route1", &[]).firmware(example_app())).unwrap();
    assert_eq!(idf.link.profile.name(), "esp32-modem-sleep");
    assert_eq!(idf.robotat.faults.latency_profile, LatencyProfile::None);
    // the reference firmware put behind a station without power save
    let no_sleep = resolved("route1", &["network.profile=\"esp32-no-sleep\""]);
    assert_eq!(
        no_sleep.robotat.faults.latency_profile,
        LatencyProfile::None
    );
    // a profile the scenario names is applied as named, link or not
    let named = Setup::resolve(
        &load(
            "idf-route1",
            &["faults.robotat.latency_profile=\"lab-2026-degraded\""],
        )
        .firmware(example_app()),
    )
    .unwrap();
    assert_eq!(
        named.robotat.faults.latency_profile,
        LatencyProfile::Lab2026Degraded
    );
    // one server for a fleet: its app robots sit behind modem sleep by default
    let fleet = Setup::resolve_fleet(&load("idf-fleet", &[])).unwrap();
    assert!(fleet
        .iter()
        .all(|r| r.setup.robotat.faults.latency_profile == LatencyProfile::None));
}

/// The lab's robots carry their markers 0.038–0.069 m above the floor (SPEC §3a, "marker
/// height, tilt"): a fleet robot's `marker_height_m` is its rigid body's on the platform's one
/// mocap, so the camera model sees each robot's markers at their own height (the edge of a
/// dead band moves with it), and a robot that says nothing keeps fake-robotat's 0.06 m.
#[test]
fn each_fleet_robots_marker_height_reaches_the_camera_model() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("marker-heights");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("heights.toml");
    std::fs::write(
        &path,
        "route = \"route1\"\n\
         [[robots]]\nname = \"low\"\nmarker_height_m = 0.038\n\
         [[robots]]\nname = \"high\"\nmarker_height_m = 0.069\n\
         [[robots]]\nname = \"plain\"\n",
    )
    .unwrap();
    let fleet = Setup::resolve_fleet(&Scenario::load(&path).unwrap()).unwrap();
    let heights: Vec<(u32, f64)> = fleet[0]
        .setup
        .robotat
        .mocap
        .agents
        .iter()
        .map(|a| (a.id, a.marker_height_m))
        .collect();
    assert_eq!(heights, [(1, 0.038), (2, 0.069), (3, 0.06)]);
    assert!(fleet
        .iter()
        .all(|r| r.setup.robotat.mocap == fleet[0].setup.robotat.mocap));
    // the first y, walking from the platform's middle to its top edge at x = 0, where the
    // cameras lose the body (the top dead band's edge), for each body alone
    let robotat = fake_robotat::Robotat::new(fleet[0].setup.robotat.clone(), 1).unwrap();
    let band_edge = |id: u32| {
        (0..=240)
            .map(|i| f64::from(i) * 0.01)
            .find(|&y| {
                let pose = fake_robotat::PlanarPose {
                    x: 0.0,
                    y,
                    yaw: 0.0,
                };
                robotat.is_tracked(id, pose) == Some(false)
            })
            .unwrap_or_else(|| panic!("body {id} is tracked up to y = 2.4 m"))
    };
    let (low, high, plain) = (band_edge(1), band_edge(2), band_edge(3));
    // the top cameras lose higher markers sooner (measured: 1.97, 1.93, 1.92 m)
    assert!(
        high < plain && plain < low,
        "the dead band's edge moves with the marker height: {low} m (0.038), {high} m \
         (0.069), {plain} m (0.06)"
    );
}
