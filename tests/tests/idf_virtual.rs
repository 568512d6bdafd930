//! ESP-IDF C apps on the virtual clock, through the library API as a user's
//! CI would run them: the unmodified example app drives route 1–3
//! deterministically (reviewed snapshots of the rounded summaries), the same
//! seed gives byte-identical outputs and another seed another run, a task
//! that never blocks is reported by name, and a crash keeps the run's outputs.

use std::path::{Path, PathBuf};

use hil_runner::{exit_code, ClockKind, FirmwareTarget, Summary};
use rig_tests::{assert_clean_completed_run, out_dir, root, scenario};

fn example_app() -> FirmwareTarget {
    FirmwareTarget::Idf(root().join("idf-host/examples/robotat-idf-app"))
}

fn test_app(name: &str) -> FirmwareTarget {
    FirmwareTarget::Idf(root().join("idf-host/tests/apps").join(name))
}

fn run_into(dir: &Path, name: &str, overrides: &[&str]) -> (Vec<u8>, Summary) {
    let summary = scenario(name, overrides)
        .firmware(example_app())
        .out_dir(dir)
        .run()
        .unwrap();
    let trace = std::fs::read(dir.join("trace.jsonl")).unwrap();
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut written: Summary = serde_json::from_str(&text).unwrap();
    assert_eq!(written.wall_s, summary.wall_s);
    written.wall_s = 0.0;
    (trace, written)
}

#[test]
fn example_app_route_summaries() {
    for n in 1..=3 {
        let name = format!("idf-route{n}");
        let summary = scenario(&name, &[]).firmware(example_app()).run().unwrap();
        // independent of the snapshot: the run is what the scenario says it is
        assert_eq!(summary.clock, "virtual");
        assert!(summary.firmware_failure.is_none(), "{summary:?}");
        assert!(summary.completed, "route {n}: {summary:?}");
        assert!(
            summary.serial.reports > 50 && summary.mocap.replies > 50,
            "odometry and poses reached the app: {summary:?}"
        );
        assert_eq!(exit_code(&summary), 0, "{summary:?}");
        assert_clean_completed_run(&summary, &track::Route::builtin(n).unwrap());
        // the app's path without the checkout's folder, so the snapshot holds anywhere
        let mut rounded = summary.rounded(3);
        rounded.firmware = rounded
            .firmware
            .replace(&format!("{}/", root().display()), "");
        insta::assert_json_snapshot!(format!("idf_route{n}_summary"), rounded);
    }
}

/// The lab's server greets each connection (SPEC §3a). The example app drains its socket before
/// each request, as the MATLAB toolbox does, so the greeting costs it nothing: route 1 passes with
/// the same replies per request and the same pose lag as without it. Read one request late (no
/// drain), every pose would reach its EKF a request period (≈ 100 ms) older.
#[test]
fn the_example_app_drains_the_greeting() {
    let run = |greeting: &str| {
        let summary = scenario("idf-route1", &[&format!("mocap.greeting={greeting}")])
            .firmware(example_app())
            .run()
            .unwrap();
        assert!(
            summary.passed(),
            "greeting = {greeting}: {}",
            summary.to_json()
        );
        summary
    };
    let plain = run("false");
    let greeted = run("true");
    let per_request = |s: &Summary| s.mocap.replies as f64 / s.mocap.requests as f64;
    assert_eq!(per_request(&greeted), per_request(&plain));
    let lag = |s: &Summary| s.estimate_lag_s.expect("a pose lag");
    assert!(
        (lag(&greeted) - lag(&plain)).abs() < 0.02,
        "pose lag {} s with the greeting, {} s without",
        lag(&greeted),
        lag(&plain)
    );
    let mean = |s: &Summary| s.cross_track_error_m.mean;
    assert!(
        (mean(&greeted) - mean(&plain)).abs() < 0.01,
        "mean cross-track {} m with the greeting, {} m without",
        mean(&greeted),
        mean(&plain)
    );
}

#[test]
fn same_seed_same_run_another_seed_another() {
    let (trace_a, summary_a) = run_into(&out_dir("idf-determinism-a"), "idf-route1", &[]);
    let (trace_b, summary_b) = run_into(&out_dir("idf-determinism-b"), "idf-route1", &[]);
    assert!(
        trace_a.len() > 10_000,
        "a real trace: {} bytes",
        trace_a.len()
    );
    assert!(trace_a == trace_b, "trace.jsonl differs between two runs");
    assert_eq!(summary_a, summary_b);
    let (trace_c, _) = run_into(&out_dir("idf-determinism-c"), "idf-route1", &["seed=99"]);
    assert!(trace_a != trace_c, "the seed reaches the noise models");
}

#[test]
fn the_virtual_clock_is_the_default_for_idf_and_real_stays_available() {
    let s = scenario("idf-route1", &[]).firmware(example_app());
    assert_eq!(s.effective_clock(), ClockKind::Virtual);
    let s = scenario("idf-route1", &["clock=\"real\""]).firmware(example_app());
    assert_eq!(s.effective_clock(), ClockKind::Real);
    let s = scenario("idf-route1", &["clock=\"real\""])
        .firmware(example_app())
        .clock(ClockKind::Virtual);
    assert_eq!(s.effective_clock(), ClockKind::Virtual, "the flag wins");
    let exec = scenario("route1", &[]).firmware("exec:true".parse().unwrap());
    assert_eq!(exec.effective_clock(), ClockKind::Real);
}

#[test]
fn a_task_that_never_blocks_is_named_and_the_run_kept() {
    let dir = out_dir("idf-busy");
    // built first (the run finds it in idf-host's cache): the wall time below is the run's
    let app = root().join("idf-host/tests/apps/busy");
    idf_host::build(&app).unwrap_or_else(|e| panic!("{e}"));
    // the hang is noticed on the wall clock: a real-time check
    let _turn = realtime_turn::take();
    let started = std::time::Instant::now();
    let summary = scenario("idf-route1", &[])
        .firmware(test_app("busy"))
        .out_dir(&dir)
        .run()
        .unwrap();
    let failure = summary.firmware_failure.clone().unwrap_or_default();
    assert!(
        failure.contains("task \"spinner\" never blocks"),
        "{failure}"
    );
    assert!(
        failure.contains("spinning from tick 2"),
        "last output kept: {failure}"
    );
    assert_eq!(exit_code(&summary), 3);
    assert!(
        started.elapsed().as_secs_f64() < 10.0,
        "noticed after about 2 s of wall time"
    );
    for file in ["trace.jsonl", "summary.json"] {
        assert!(dir.join(file).is_file(), "{file} written");
    }
}

#[test]
fn a_crash_is_reported_with_its_signal_and_task() {
    let dir = out_dir("idf-crash");
    let summary = scenario("idf-route1", &[])
        .firmware(test_app("crash"))
        .out_dir(&dir)
        .run()
        .unwrap();
    let failure = summary.firmware_failure.clone().unwrap_or_default();
    assert!(failure.contains("SIGABRT"), "{failure}");
    assert!(
        failure.contains("in task \"crasher\""),
        "the panic line names the task: {failure}"
    );
    assert!(
        failure.contains("t = 0.020 s"),
        "when, on the virtual clock: {failure}"
    );
    assert_eq!(exit_code(&summary), 3);
    assert!(dir.join("summary.json").is_file());
}

#[test]
fn an_app_that_exits_with_status_0_has_crashed_as_on_the_real_clock() {
    let dir = out_dir("idf-exit0");
    let summary = scenario("idf-route1", &[])
        .firmware(test_app("exits"))
        .out_dir(&dir)
        .run()
        .unwrap();
    let failure = summary.firmware_failure.clone().unwrap_or_default();
    assert!(failure.contains("exited with status 0"), "{failure}");
    assert_eq!(summary.verdict, hil_runner::verdict::Verdict::Crashed);
    assert_eq!(exit_code(&summary), 3);
}

/// The library API of the README: an app on the virtual clock from a user's
/// own test.
#[test]
fn readme_library_example() {
    let app: PathBuf = root().join("idf-host/examples/robotat-idf-app");
    let summary = hil_runner::Scenario::load(root().join("fixtures/scenarios/idf-route1.toml"))
        .unwrap()
        .firmware(FirmwareTarget::Idf(app))
        .clock(ClockKind::Virtual)
        .run()
        .unwrap();
    assert!(summary.passed(), "{}", summary.to_json());
}

/// The times (ms, the app's log stamps) of the example app's console lines that contain `text`.
fn log_times(log: &str, text: &str) -> Vec<u64> {
    log.lines()
        .filter(|l| l.contains(text))
        .filter_map(|l| l.split_once('(')?.1.split_once(')')?.0.parse().ok())
        .collect()
}

/// The example app's console over the first 3 s of idf-route1 with `overrides`.
fn first_seconds_log(dir: &str, overrides: &[&str]) -> String {
    let dir = out_dir(dir);
    let mut all = vec!["duration=3", "assertions.completed=false"];
    all.extend_from_slice(overrides);
    scenario("idf-route1", &all)
        .firmware(example_app())
        .out_dir(&dir)
        .run()
        .unwrap();
    std::fs::read_to_string(dir.join("firmware.log")).unwrap()
}

/// Behind modem sleep the server's greeting (sent on accept) crosses the reply link late and
/// can still be in flight at the example app's first drain. Its first recv then reads the
/// greeting, one reply is lost as malformed, and the drain before the next request throws the
/// late reply away, so every later request reads its own reply. The lab's clients have the
/// same race (the MATLAB toolbox flushes before each request as the app does; SPEC §3a saw
/// bursts of new connections fail, "possibly the greeting race"), and it costs one pose before
/// the robot moves, so the app keeps it rather than wait for 52 bytes a server before 2026
/// never sends. With the scenario's DTIM 1 the greeting is in before the first drain (none
/// lost, seeds 1–12); with DTIM 3 (replies 102–307 ms late) it is not: exactly one malformed
/// reply, within 0.5 s of connecting, and none without the greeting.
#[test]
fn under_modem_sleep_the_greeting_costs_the_app_at_most_its_first_reply() {
    const MALFORMED: &str = "robotat: malformed reply";
    let log = first_seconds_log("idf-greeting-dtim1", &[]);
    assert_eq!(log_times(&log, MALFORMED), Vec::<u64>::new(), "{log}");
    let log = first_seconds_log("idf-greeting-dtim3", &["network.dtim_period=3"]);
    let connected = log_times(&log, "robotat: connected to");
    let malformed = log_times(&log, MALFORMED);
    assert_eq!((connected.len(), malformed.len()), (1, 1), "{log}");
    assert!(
        malformed[0] - connected[0] < 500,
        "the greeting's reply is the first: {log}"
    );
    let log = first_seconds_log(
        "idf-greeting-off-dtim3",
        &["network.dtim_period=3", "mocap.greeting=false"],
    );
    assert_eq!(log_times(&log, MALFORMED), Vec::<u64>::new(), "{log}");
}
