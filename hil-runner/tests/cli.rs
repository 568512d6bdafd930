//! The command line's contract: exit codes (0 pass, 1 assertion failed,
//! 2 usage or config error, 3 firmware crashed or hung), file:line:column
//! for bad scenarios, the outputs and --junit, `route` and `map`.

use std::path::Path;

mod common;
use common::{hil_runner, scratch, BENCH_WITHOUT_SERIAL};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn a_passing_run_exits_0_and_writes_its_outputs() {
    let out = scratch("pass");
    let junit = out.join("junit.xml");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    for f in ["trace.jsonl", "summary.json", "route.svg", "errors.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let xml = std::fs::read_to_string(junit).unwrap();
    assert!(xml.contains("failures=\"0\""), "{xml}");
    assert!(
        o.stderr.is_empty(),
        "no progress bar off a terminal: {}",
        text(&o.stderr)
    );
}

/// The README: `run`'s default output is `runs/<scenario>-<timestamp>` (UTC, `YYYYMMDD-HHMMSS`)
/// under the directory it runs in.
#[test]
fn without_out_a_run_writes_runs_scenario_timestamp() {
    let cwd = scratch("default-out");
    let scenario = common::root().join("fixtures/scenarios/route1.toml");
    let o = common::output(
        std::process::Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(&cwd)
            .args(["run", scenario.to_str().unwrap(), "-q"]),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let made: Vec<String> = std::fs::read_dir(cwd.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(made.len(), 1, "{made:?}");
    let stamp = made[0]
        .strip_prefix("route1-")
        .unwrap_or_else(|| panic!("{made:?}"));
    let shape: String = stamp
        .chars()
        .map(|c| if c.is_ascii_digit() { '9' } else { c })
        .collect();
    assert_eq!(shape, "99999999-999999", "{stamp}");
    assert!(cwd
        .join("runs")
        .join(&made[0])
        .join("summary.json")
        .is_file());
}

#[test]
fn a_failed_assertion_exits_1() {
    let out = scratch("fail");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--set",
        "assertions.max_cross_track_m=0.0001",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    assert!(text(&o.stdout).contains("FAIL max_cross_track_m"));
}

#[test]
fn config_and_usage_errors_exit_2() {
    let dir = scratch("bad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "seed = 1\n\n[mocap]\nframing = \"xml\"\n").unwrap();
    let o = hil_runner(&["run", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("bad.toml:4:1: unknown variant `xml`"), "{err}");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--set",
        "speed=fast",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--set speed=fast"));
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--firmware",
        "flash",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = hil_runner(&["run", "no/such/scenario.toml"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn control_characters_in_a_scenario_are_shown_escaped_in_its_errors() {
    let dir = scratch("nul");
    let bad = dir.join("nul.toml");
    std::fs::write(&bad, "route = \"rou\\u0000te\\u001b[31m.csv\"\n").unwrap();
    let o = hil_runner(&["run", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        !o.stderr.contains(&0) && !o.stderr.contains(&0x1b) && !o.stdout.contains(&0),
        "raw control bytes: {:?}",
        o.stderr
    );
    let err = text(&o.stderr);
    assert!(err.contains("rou\\u{0}te\\u{1b}[31m.csv"), "{err}");
}

#[test]
fn a_crashing_firmware_exits_3_with_its_signal_and_last_words() {
    let _turn = realtime_turn::take();
    let out = scratch("crash");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--firmware",
        "exec:sh -c 'echo booting on {serial}; sleep 0.5; kill -SEGV $$'",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let failure = summary["firmware_failure"].as_str().unwrap();
    assert!(failure.contains("SIGSEGV"), "{failure}");
    assert!(failure.contains("booting on /dev/pts/"), "{failure}");
    assert!(
        summary["duration_s"].as_f64().unwrap() < 2.5,
        "noticed within 2 s"
    );
    assert!(out.join("trace.jsonl").exists());
}

#[test]
fn route_reports_the_tightest_radius_and_writes_csv() {
    let dir = scratch("route");
    let csv = dir.join("r.csv");
    let o = hil_runner(&[
        "route",
        "--from",
        "-0.45,-1.76",
        "--to",
        "0.12,-0.96",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("tightest radius"));
    let rows = std::fs::read_to_string(csv).unwrap();
    assert!(rows.lines().count() > 3);
    let o = hil_runner(&["route", "--from", "1", "--to", "0,0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn map_draws_the_dead_zones() {
    let dir = scratch("map");
    let svg = dir.join("map.svg");
    let o = hil_runner(&["map", "--out", svg.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let drawing = std::fs::read_to_string(svg).unwrap();
    assert!(drawing.starts_with("<svg") || drawing.starts_with("<?xml"));
    assert!(drawing.contains("mocap dead zone"));
}

#[test]
fn bench_without_its_serial_device_is_a_clear_setup_error() {
    let o = hil_runner(&BENCH_WITHOUT_SERIAL);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("/nonexistent/ttyUSB9"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn idf_build_prints_the_executable() {
    let o = hil_runner(&["idf", "build", "idf-host/examples/robotat-idf-app"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let exe = text(&o.stdout);
    assert!(Path::new(exe.trim()).is_file(), "{exe}");
    let o = hil_runner(&["idf", "build", "no/such/app"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn idf_build_set_config_reaches_the_app() {
    let app = "idf-host/tests/apps/kconfig";
    let run = |args: &[&str]| {
        let o = hil_runner(args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let exe = text(&o.stdout);
        let out = std::process::Command::new(exe.trim()).output().unwrap();
        // the app's lines, after the runtime's main_task lines before app_main
        let console = text(&out.stdout);
        let start = "I (0) main_task: Started on CPU0\nI (0) main_task: Calling app_main()\n";
        assert!(console.starts_with(start), "{console}");
        console[start.len()..].to_string()
    };
    let plain = run(&["idf", "build", app]);
    assert!(plain.starts_with("agent=7\nssid=lab-net\n"), "{plain}");
    let set = run(&[
        "idf",
        "build",
        app,
        "--set-config",
        "CONFIG_ROBOT_AGENT_ID=125",
        "--set-config",
        "CONFIG_ROBOT_SSID=robotat",
    ]);
    assert!(set.starts_with("agent=125\nssid=robotat\n"), "{set}");
    let o = hil_runner(&[
        "idf",
        "build",
        app,
        "--set-config",
        "CONFIG_ROBOT_AGENT_ID=900",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("CONFIG_ROBOT_AGENT_ID=900 not applied"),
        "{}",
        text(&o.stderr)
    );
    let o = hil_runner(&["idf", "build", app, "--set-config", "ROBOT_AGENT_ID"]);
    assert_eq!(o.status.code(), Some(2));
}
