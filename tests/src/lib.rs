//! End-to-end tests across the rig's crates live in tests/tests/; this
//! library holds what they share: where the fixtures are, fresh output
//! directories, loading a scenario with overrides, the built binaries (the
//! host-built reference firmware among them), and the routes and set-ups the
//! controllers' tests drive (the S-curves, a goal a metre away).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use hil_runner::Scenario;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `fixtures/scenarios/<name>.toml`.
pub fn scenario_path(name: &str) -> PathBuf {
    root()
        .join("fixtures/scenarios")
        .join(format!("{name}.toml"))
}

/// Loads `fixtures/scenarios/<name>.toml` with `--set` overrides.
pub fn scenario(name: &str, overrides: &[&str]) -> Scenario {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::load_with(scenario_path(name), &overrides)
        .unwrap_or_else(|e| panic!("loading {name}: {e}"))
}

/// A fresh, empty directory under the target directory for one test's outputs.
pub fn out_dir(test: &str) -> PathBuf {
    let dir = target_dir().join("rig-tests").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("creating the test output directory");
    dir
}

/// The profile directory these tests were built into (`<target>/debug`
/// for the dev profile), found from the test executable's own path:
/// `<target>/<profile>/deps/<test>-<hash>`. CARGO_TARGET_DIR is honoured
/// that way without reading it.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    exe.parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root().join("target/debug"))
}

/// The cargo target directory (the profile directory's parent).
pub fn target_dir() -> PathBuf {
    profile_dir()
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root().join("target"))
}

/// The host-built reference firmware (`robotat-firmware`), built once per
/// test process with `cargo build -p robotat-firmware` into the same target
/// directory and profile as the tests (so nothing is built twice).
pub fn reference_firmware() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        cargo_build(&["-p", "robotat-firmware", "--bin", "robotat-firmware"]);
        let exe = profile_dir().join("robotat-firmware");
        assert!(exe.exists(), "{} missing after the build", exe.display());
        exe
    })
}

/// An S-shaped route of four 90° curves of `radius` (m) joined by straights,
/// points every 0.1 m (as the planned routes), from (0, −1.5) heading north:
/// left, right, right, left. The controllers' test of tight curves.
pub fn s_curves(radius: f64) -> track::Route {
    use std::f64::consts::FRAC_PI_2;
    use track::geometry::{resample, trace, Piece, Pose};
    let arc = |angle: f64| Piece::Arc { radius, angle };
    let pieces = [
        Piece::Straight(0.5),
        arc(FRAC_PI_2),
        Piece::Straight(0.3),
        arc(-FRAC_PI_2),
        Piece::Straight(0.3),
        arc(-FRAC_PI_2),
        Piece::Straight(0.3),
        arc(FRAC_PI_2),
        Piece::Straight(0.5),
    ];
    let (line, _) = trace(Pose::new(0.0, -1.5, FRAC_PI_2), &pieces, 0.0);
    track::Route {
        points: resample(&line, 0.1),
    }
}

/// `scenario` following `route` instead of its own: the route is written to
/// `dir/name.csv` and the scenario's `route` key names it.
pub fn on_route(mut scenario: Scenario, route: &track::Route, dir: &Path, name: &str) -> Scenario {
    let path = dir.join(format!("{name}.csv"));
    std::fs::write(&path, route.to_csv()).expect("writing the route CSV");
    scenario.file.route = path.display().to_string();
    scenario
}

/// A goal a metre away, in the field set-up (`route2.toml`): the robot at
/// (−0.5, 0) heading 0.4 rad, the firmware's first goal (0.5, 0) with
/// `controller`, vMax 0.5 m/s; the feeder's route is the last 10 cm before
/// the goal (waypoints (0.4, 0), then (0.5, 0) 0.2 s later). The run lasts
/// `duration_s` whatever happens: the route's end never counts as reached
/// (radius 1 mm), so the trace shows the robot stop and stay.
pub fn goal_a_metre_away(
    controller: robotat_firmware::ControllerKind,
    duration_s: f64,
    dir: &Path,
) -> Scenario {
    let duration = format!("duration={duration_s}");
    let mut s = scenario(
        "route2",
        &[
            &duration,
            "speed=0.5",
            "robot.start={x=-0.5,y=0.0,theta=0.4}",
            "firmware.first_goal={x=0.5,y=0.0}",
        ],
    );
    s.file.firmware.controller = controller;
    s.file.assertions = hil_runner::scenario::Assertions {
        completion_radius_m: 0.001,
        ..hil_runner::scenario::Assertions::default()
    };
    let last_stretch = track::Route {
        points: vec![track::Point::new(0.4, 0.0), track::Point::new(0.5, 0.0)],
    };
    on_route(s, &last_stretch, dir, "goal-a-metre-away")
}

/// Where a goal run ended: the distance of the true pose from the goal (m), and
/// whether every wheel command of the last `stay_s` seconds was a stop.
pub fn arrived_and_stayed(run: &hil_runner::RunOutput, stay_s: f64) -> (f64, bool) {
    let goal = *run.setup.route.points.last().expect("routes have points");
    let trace = &run.record.trace;
    let last = trace.last().expect("a run has steps");
    let distance = (last.pose[0] - goal.x).hypot(last.pose[1] - goal.y);
    let mut lately = trace
        .iter()
        .filter(|s| s.t >= last.t - stay_s)
        .filter_map(|s| s.wheel)
        .peekable();
    let stopped = lately.peek().is_some() && lately.all(|w| w == [0.0, 0.0]);
    (distance, stopped)
}

/// The reference firmware's controllers as its figures compare them (firmware/README.md):
/// a name, the controller and the PID gains.
pub fn controllers() -> [(
    &'static str,
    robotat_firmware::ControllerKind,
    robotat_firmware::control::PidGains,
); 3] {
    use robotat_firmware::control::PidGains;
    use robotat_firmware::ControllerKind;
    [
        ("pid field", ControllerKind::Pid, PidGains::default()),
        (
            "pid published-sim",
            ControllerKind::Pid,
            PidGains::published_sim(),
        ),
        ("lookahead", ControllerKind::Lookahead, PidGains::default()),
    ]
}

/// What the summary of a clean run that completed says of itself, checked apart from its
/// snapshot: every waypoint of `route` fed, every pose request answered (none dropped), one
/// odometry report per accepted command (reply mode) and nothing undecodable, each
/// assertion's value the figure it names and judged against its limit, the error statistics
/// in order, and a run no shorter than feeding the route took.
pub fn assert_clean_completed_run(s: &hil_runner::Summary, route: &track::Route) {
    use hil_runner::verdict::Verdict;
    let name = &s.scenario;
    assert!(
        s.completed && s.verdict == Verdict::Passed && s.passed(),
        "{name}: {s:?}"
    );
    assert_eq!(
        s.waypoints_sent,
        route.points.len(),
        "{name}: every waypoint fed"
    );
    let m = s.mocap;
    assert!(m.requests > 0 && m.requests == m.replies, "{name}: {m:?}");
    assert_eq!(m.dropped, 0, "{name}: {m:?}");
    let c = s.serial;
    assert!(c.commands > 0 && c.commands == c.reports, "{name}: {c:?}");
    assert_eq!(c.decode_errors, 0, "{name}: {c:?}");
    let e = s.cross_track_error_m;
    assert!(e.mean <= e.p95 && e.p95 <= e.max, "{name}: {e:?}");
    for a in &s.assertions {
        let (value, holds) = match a.name.as_str() {
            "max_cross_track_m" => (e.max, e.max <= a.limit),
            "mean_cross_track_m" => (e.mean, e.mean <= a.limit),
            "completed" => (1.0, true),
            other => panic!("{name}: an assertion this check does not know: {other}"),
        };
        assert_eq!((a.value, a.ok), (value, holds), "{name}: {a:?}");
    }
    let feed_s =
        hil_runner::feeder::spacing(route) * (route.points.len() - 1) as f64 / s.feed_speed_m_s;
    assert!(
        s.duration_s >= feed_s,
        "{name}: done in {} s, before the last waypoint was fed at {feed_s:.2} s",
        s.duration_s
    );
}

/// A goal run (see [`goal_a_metre_away`]) that reached its goal: the robot ended within
/// 0.15 m of it and every wheel command of the last second was a stop; poses and reports
/// flowed, every command decoded, and the firmware's telemetry followed the truth (it read
/// the fakes' poses and reports).
pub fn assert_reached_the_goal(run: &hil_runner::RunOutput, who: &str) {
    let s = &run.summary;
    assert!(s.firmware_failure.is_none(), "{who}: {s:?}");
    let (distance, stayed) = arrived_and_stayed(run, 1.0);
    eprintln!("{who}: {distance:.3} m from the goal, stopped {stayed}");
    assert!(
        distance < 0.15 && stayed,
        "{who} did not reach the goal and stay: {distance:.3} m, stopped {stayed}; {s:?}"
    );
    assert!(
        s.mocap.replies > 5 && s.serial.reports > 5,
        "{who}: {:?} {:?}",
        s.mocap,
        s.serial
    );
    assert_eq!(s.serial.decode_errors, 0, "{who}: every command decoded");
    let estimate = s.estimate_error_m.expect("the firmware's telemetry");
    assert!(estimate.mean < 0.1, "{who} localised: {estimate:?}");
}

/// Both runs reached the route's end and the look-ahead's largest cross-track error is
/// below the PID's.
pub fn assert_lookahead_beats_the_pid(
    what: &str,
    pid: &hil_runner::Summary,
    lookahead: &hil_runner::Summary,
) {
    let (p, l) = (pid.cross_track_error_m, lookahead.cross_track_error_m);
    eprintln!(
        "{what}: pid max {:.3} mean {:.3}; lookahead max {:.3} mean {:.3}",
        p.max, p.mean, l.max, l.mean
    );
    for s in [pid, lookahead] {
        assert!(s.completed, "{what}: reaches the end: {s:?}");
    }
    assert!(l.max < p.max, "{what}: lookahead {l:?} vs pid {p:?}");
}

/// The directory holding the rig's binaries (`hil-runner`, `fake-robotat`,
/// `fake-3pi`, `robotat-firmware`), built once per test process into this
/// profile like [`reference_firmware`].
pub fn binaries() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        cargo_build(&[
            "--bins",
            "-p",
            "hil-runner",
            "-p",
            "fake-robotat",
            "-p",
            "fake-3pi",
            "-p",
            "robotat-firmware",
        ]);
        profile_dir()
    })
}

/// `cargo build -q ARGS…` with the tests' own profile and target directory.
fn cargo_build(args: &[&str]) {
    let profile = match profile_dir().file_name().and_then(|n| n.to_str()) {
        Some("debug") | None => "dev".to_string(),
        Some(name) => name.to_string(),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root())
        .args(["build", "-q", "--profile", &profile])
        .args(args)
        .env("CARGO_TARGET_DIR", target_dir())
        .status()
        .expect("running cargo build");
    assert!(status.success(), "cargo build {} failed", args.join(" "));
}
