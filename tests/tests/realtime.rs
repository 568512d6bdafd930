//! Real-time runs with a firmware process: the host-built reference firmware
//! completes route 1 under `exec:` on the real clock (acceptance: mean ≤
//! 0.06 m), and a firmware that stops talking is reported as hung within
//! about 2 s, with the trace and summary still written; the host-built
//! ESP-IDF example app follows route 1 on the real clock too (mean ≤
//! 0.10 m; the virtual clock is its default), its trace with the same record
//! types as a virtual-clock run's. The fragile example app, which assumes one
//! report per `uart_read_bytes`, crashes on the real clock when reports are
//! split (and, ignored until fixed, still crashes now and then without serial
//! faults: the host's scheduling). Real-time runs
//! take turns so they don't skew each other's timing.

use hil_runner::verdict::Verdict;
use hil_runner::{exit_code, ClockKind, FirmwareTarget, Scenario, Summary};
use rig_tests::{out_dir, reference_firmware, root, scenario};

#[test]
fn host_built_reference_firmware_completes_route1() {
    let _turn = realtime_turn::take();
    let fw = reference_firmware();
    let dir = out_dir("exec-route1");
    let cmd = format!(
        "exec:{} --controller lookahead --v-max 0.7 --quiet --robotat {{robotat}} --serial {{serial}} --waypoints-bind {{waypoints}} --telemetry {{telemetry}}",
        fw.display()
    );
    let summary = scenario("route1", &["duration=60"])
        .firmware(cmd.parse::<FirmwareTarget>().unwrap())
        .clock(ClockKind::Real)
        .out_dir(&dir)
        .run()
        .unwrap();
    assert_eq!(summary.clock, "real");
    assert!(summary.firmware_failure.is_none(), "{summary:?}");
    assert!(summary.completed, "{summary:?}");
    assert!(
        summary.cross_track_error_m.mean <= 0.06,
        "{:?}",
        summary.cross_track_error_m
    );
    assert!(
        summary.mocap.requests > 50 && summary.serial.commands > 50,
        "{summary:?}"
    );
    let trace = std::fs::read_to_string(dir.join("trace.jsonl")).unwrap();
    assert!(
        trace.contains("\"telemetry\""),
        "the monitor heard the firmware"
    );
}

#[test]
fn a_silent_firmware_is_reported_hung() {
    let _turn = realtime_turn::take();
    // Asks for one pose over bash's /dev/tcp, then says nothing more.
    let cmd = r#"exec:bash -c 'exec 3<>/dev/tcp/${HIL_ROBOTAT%:*}/${HIL_ROBOTAT##*:}; printf "{\"dst\":1,\"cmd\":1,\"pld\":125}" >&3; echo asked; sleep 30'"#;
    let dir = out_dir("exec-hang");
    let summary = scenario("route1", &["duration=20"])
        .firmware(cmd.parse::<FirmwareTarget>().unwrap())
        .out_dir(&dir)
        .run()
        .unwrap();
    let failure = summary.firmware_failure.clone().unwrap_or_default();
    assert!(failure.contains("hung"), "{summary:?}");
    assert!(failure.contains("asked"), "last output kept: {failure}");
    assert!(
        summary.duration_s < 4.0,
        "noticed within about 2 s: {}",
        summary.duration_s
    );
    assert_eq!(exit_code(&summary), 3);
    assert!(dir.join("summary.json").exists() && dir.join("trace.jsonl").exists());
}

#[test]
fn host_built_idf_app_drives_route1() {
    let _turn = realtime_turn::take();
    // The unmodified ESP-IDF example app, built for the host by idf-host
    // (needs `cc` and libcjson-dev: scripts/setup installs them).
    let app = rig_tests::root().join("idf-host/examples/robotat-idf-app");
    let dir = out_dir("idf-route1");
    // On the real clock the host's load moves the figures (0.066–0.073 m quiet, 0.081 m seen
    // with other builds running): the deterministic gate is the virtual clock's snapshot; here
    // the app must follow the route within 0.10 m mean. On an ideal network: in the scenario's
    // modem sleep the app's real-clock runs scatter far more (hil-runner/README.md, "Two
    // clocks"); the link on the real clock has its own test (wifi_link.rs).
    let summary = scenario(
        "idf-route1",
        &[
            "assertions.mean_cross_track_m=0.10",
            "network.profile=\"ideal\"",
        ],
    )
    .firmware(FirmwareTarget::Idf(app))
    .clock(ClockKind::Real)
    .out_dir(&dir)
    .run()
    .unwrap();
    assert_eq!(summary.clock, "real");
    assert!(summary.firmware_failure.is_none(), "{summary:?}");
    assert!(summary.completed, "{summary:?}");
    assert!(
        summary.cross_track_error_m.mean <= 0.10,
        "{:?}",
        summary.cross_track_error_m
    );
    assert!(
        summary.serial.reports > 50,
        "reply-mode odometry reached the app: {summary:?}"
    );
    assert_eq!(exit_code(&summary), 0, "the scenario's assertions hold");
    // trace parity: the same record types and field names as on the virtual clock, both on
    // an ideal network (with a modelled link both carry its times: wifi_link.rs)
    let virtual_dir = out_dir("idf-route1-virtual");
    scenario("idf-route1", &["network.profile=\"ideal\""])
        .firmware(FirmwareTarget::Idf(
            rig_tests::root().join("idf-host/examples/robotat-idf-app"),
        ))
        .out_dir(&virtual_dir)
        .run()
        .unwrap();
    let real = record_types(&dir.join("trace.jsonl"));
    let virt = record_types(&virtual_dir.join("trace.jsonl"));
    for needed in [
        "mocap.reply.latency_s",
        "mocap.reply.bodies.tracked",
        "odometry",
        "wheel",
        "telemetry.thetaK",
        "waypoint",
        "events",
    ] {
        assert!(
            real.contains(needed),
            "real-clock trace lacks {needed}: {real:?}"
        );
    }
    assert_eq!(real, virt, "record types differ between the clocks");
}

/// Every field path in a trace: `odometry`, `mocap.reply.latency_s`, `telemetry.x`, …
fn record_types(path: &std::path::Path) -> std::collections::BTreeSet<String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut std::collections::BTreeSet<String>) {
        match v {
            serde_json::Value::Object(map) => {
                for (k, v) in map {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    out.insert(key.clone());
                    walk(&key, v, out);
                }
            }
            serde_json::Value::Array(items) => {
                for item in items.iter().filter(|i| i.is_object()) {
                    walk(prefix, item, out);
                }
            }
            _ => {}
        }
    }
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = std::collections::BTreeSet::new();
    for line in text.lines() {
        walk("", &serde_json::from_str(line).unwrap(), &mut out);
    }
    out
}

#[test]
fn remote_control_over_tcp_on_the_real_clock() {
    let _turn = realtime_turn::take();
    // The PC on real sockets: pose requests to fake-robotat's server, CBOR
    // wheel speeds to fake-3pi's agent port. At 0.4 m/s: at the scenario's 0.7 m/s the
    // PC's 110 ms pose-to-command delay sits 5–10 ms below where the weaving robot gets
    // lost (virtual clock, seeds 1–10: 10/10 complete at 115 ms, 5/10 at 120), and the
    // host's scheduling on a loaded machine added that once in a CI run (240 s, never
    // completed); at 0.4 m/s 10/10 complete up to 125 ms.
    let dir = out_dir("remote-real");
    let summary = scenario("remote-route1", &["speed=0.4", "duration=120"])
        .clock(ClockKind::Real)
        .out_dir(&dir)
        .run()
        .unwrap();
    assert_eq!(summary.clock, "real");
    assert!(summary.completed, "{summary:?}");
    assert_eq!(summary.serial.reports, 0, "agent port: no reports");
    assert!(
        summary.mocap.requests >= 25 && summary.serial.commands >= 25,
        "{summary:?}"
    );
    let e = summary.cross_track_error_m;
    assert!(
        e.mean > 0.05 && e.mean < 0.4,
        "degraded but following: {e:?}"
    );
}

/// Clean real-clock runs of the fragile app in [`the_fragile_app_survives_the_real_clock_without_serial_faults`].
const FRAGILE_CLEAN_RUNS: usize = 6;

/// Each run's length (s of route run, the scenario's `duration`).
const FRAGILE_RUN_S: f64 = 8.0;

/// One real-clock run of the fragile example app on `fixtures/demos/search-route1.toml` (the
/// field set-up it is written for), `FRAGILE_RUN_S` long, not judged on completing the route.
fn fragile_real_clock_run(dir: &str, overrides: &[&str]) -> Summary {
    let app = root().join("idf-host/examples/fragile-idf-app");
    idf_host::build(&app).unwrap_or_else(|e| panic!("{e}"));
    let mut all = vec![
        format!("duration={FRAGILE_RUN_S}"),
        "assertions.completed=false".to_string(),
    ];
    all.extend(overrides.iter().map(|s| s.to_string()));
    Scenario::load_with(root().join("fixtures/demos/search-route1.toml"), &all)
        .unwrap()
        .firmware(FirmwareTarget::Idf(app))
        .clock(ClockKind::Real)
        .out_dir(out_dir(dir))
        .run()
        .unwrap()
}

/// The fragile app reads one `uart_read_bytes` as one whole report and dereferences what
/// cJSON_Parse returns: a read that begins inside a report crashes it. The fault that
/// `hil-runner search` shrinks it to on the virtual clock, reports split across two writes,
/// crashes it on the real clock too.
#[test]
fn the_fragile_app_crashes_on_the_real_clock_when_reports_are_split() {
    let _turn = realtime_turn::take();
    let split = fragile_real_clock_run(
        "fragile-real-split",
        &["faults.serial.split_probability=0.5"],
    );
    assert_eq!(split.clock, "real");
    let failure = split.firmware_failure.clone().unwrap_or_default();
    assert_eq!(split.verdict, Verdict::Crashed, "{failure}");
    assert!(
        failure.contains("SIGSEGV") && failure.contains("in task \"uart_rx\""),
        "{failure}"
    );
}

/// Without serial faults the fragile app never crashes: with the serial line's wire time (on
/// by default) a report reaches it within the tick of its command and its read ends at the
/// next command's tick, before the next report — 2–3 ms of margin in the tick, as on the chip.
/// On a busy host a normal thread's wake-up can be a few milliseconds late, enough to push a
/// report's last byte into the next tick; the read's 10-tick wait then outlasts the next
/// report's start and glues reports until its 199-byte buffer ends inside one (3 of 26 runs
/// crashed so, hil-runner/README.md "Host scheduling"). The rig now runs the app and fake-3pi's
/// serial thread under `SCHED_FIFO` (`--realtime-priority`, default 10) and paces the wire to
/// the nanosecond: the report's phase in its tick stays under 7.5 ms under load. Passing
/// bounds the crash probability of one such run below 0.39 (0.61^6 < 0.05) at 95 % confidence;
/// the measured rate with the fix is 0 of 40 runs.
#[test]
fn the_fragile_app_survives_the_real_clock_without_serial_faults() {
    let _turn = realtime_turn::take();
    for run in 0..FRAGILE_CLEAN_RUNS {
        let summary = fragile_real_clock_run(&format!("fragile-real-{run}"), &[]);
        assert_eq!(summary.clock, "real");
        let failure = summary.firmware_failure.clone().unwrap_or_default();
        assert!(
            summary.verdict != Verdict::Crashed && !failure.contains("SIGSEGV"),
            "run {run} crashed: {failure}"
        );
        assert!(
            summary.serial.reports > 40,
            "run {run}: the app read reports for {FRAGILE_RUN_S} s: {summary:?}"
        );
    }
}
