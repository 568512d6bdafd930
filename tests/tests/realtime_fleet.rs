//! Several robots on the real clock, each a firmware process of its own, in one world: four
//! host-built reference firmwares (`exec:`) drive Avenida Reforma side by side, each asking
//! the one Robotat for its own rigid body and commanding its wheels every 100 ms as a lone
//! robot does; an `exec:` firmware and an ESP-IDF app mixed; two robots driven head-on meet
//! as bodies (`collided`, both names); one firmware dying ends its robot's run only; in-process
//! reference robots paced to the wall clock; what cannot share the real clock is refused.
//! Real-time runs take turns so they don't skew each other's timing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hil_runner::summary::Summary;
use hil_runner::verdict::Verdict;
use rig_tests::{binaries, out_dir, reference_firmware, root};

/// The shipped four-robot real-clock scenario.
fn real_fleet() -> PathBuf {
    root().join("fixtures/scenarios/real-fleet.toml")
}

/// `exec:` the host-built reference firmware; its wires come from the `HIL_*` variables.
fn exec_reference() -> String {
    format!("exec:{} --quiet", reference_firmware().display())
}

/// Runs `hil-runner run SCENARIO ARGS… --out OUT` and reads the summary.
fn run(scenario: &Path, out: &Path, args: &[&str]) -> (Output, Option<Summary>) {
    let output = Command::new(binaries().join("hil-runner"))
        .arg("run")
        .arg(scenario)
        .args(["-q", "--out"])
        .arg(out)
        .args(args)
        .output()
        .expect("running hil-runner");
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .map(|text| serde_json::from_str(&text).expect("summary.json parses"));
    (output, summary)
}

/// What each robot did, from the merged trace: its wheel-command times and the rigid bodies
/// its replies carried.
#[derive(Default, Debug)]
struct Seen {
    commands: Vec<f64>,
    bodies: std::collections::BTreeSet<u64>,
    /// How far each telemetry datagram's estimate lay from the robot's true position then (m).
    telemetry_off_m: Vec<f64>,
}

impl Seen {
    /// Asserts the robot's telemetry reached the robot, not another: the monitor tells robots
    /// apart by source address. Neighbours drive 0.19 m apart; an estimate lags its robot by
    /// its age (~0.1 s at 0.4 m/s, 0.04 m).
    fn assert_own_telemetry(&self, name: &str) {
        let mut off = self.telemetry_off_m.clone();
        assert!(off.len() > 10, "{name}: {} telemetry datagrams", off.len());
        off.sort_by(f64::total_cmp);
        let median = off[off.len() / 2];
        assert!(
            median < 0.08,
            "{name}: estimates a median {median} m from its robot"
        );
    }
}

fn seen_by_robot(out: &Path) -> BTreeMap<String, Seen> {
    let mut seen: BTreeMap<String, Seen> = BTreeMap::new();
    let trace = std::fs::read_to_string(out.join("trace.jsonl")).unwrap();
    for line in trace.lines() {
        let step: serde_json::Value = serde_json::from_str(line).unwrap();
        let robot = step["robot"].as_str().expect("a fleet's steps are named");
        let entry = seen.entry(robot.to_string()).or_default();
        let t = step["t"].as_f64().unwrap();
        if step.get("wheel").is_some() {
            entry.commands.push(t);
        }
        if let Some(telemetry) = step.get("telemetry") {
            let at = |v: &serde_json::Value| v.as_f64().unwrap();
            let (x, y) = (at(&telemetry["x"]), at(&telemetry["y"]));
            let pose = &step["pose"];
            let off = (x - at(&pose[0])).hypot(y - at(&pose[1]));
            entry.telemetry_off_m.push(off);
        }
        for record in step["mocap"].as_array().into_iter().flatten() {
            for body in record["reply"]["bodies"].as_array().into_iter().flatten() {
                entry.bodies.insert(body["id"].as_u64().unwrap());
            }
        }
    }
    seen
}

/// The gaps between consecutive commands (s), sorted.
fn gaps(times: &[f64]) -> Vec<f64> {
    let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(f64::total_cmp);
    gaps
}

#[test]
fn four_firmware_processes_share_the_real_clock_each_at_its_own_period() {
    let _turn = realtime_turn::take();
    let out = out_dir("real-fleet-exec");
    let firmware = exec_reference();
    let (o, summary) = run(&real_fleet(), &out, &["--firmware", &firmware]);
    let summary = summary.unwrap_or_else(|| panic!("no summary: {o:?}"));
    assert_eq!(o.status.code(), Some(0), "{}", summary.cause);
    assert_eq!(summary.clock, "real");
    assert_eq!(summary.verdict, Verdict::Passed, "{}", summary.cause);
    assert_eq!(summary.robots.len(), 4);
    let seen = seen_by_robot(&out);
    for r in &summary.robots {
        let name = r.robot.as_deref().unwrap();
        assert_eq!(r.clock, "real", "{name}");
        assert!(r.completed && r.firmware_failure.is_none(), "{name}: {r:?}");
        assert!(
            r.mocap.requests > 20 && r.serial.commands > 20,
            "{name} counts its own requests and commands: {:?} {:?}",
            r.mocap,
            r.serial
        );
        let mine = &seen[name];
        mine.assert_own_telemetry(name);
        let agent = u64::from(r.agent.unwrap());
        assert_eq!(
            mine.bodies,
            [agent].into(),
            "{name} is answered with its own body only"
        );
        // the firmware's 100 ms command period, seen at the loop's 5 ms tick: as a lone robot's
        let gaps = gaps(&mine.commands);
        let median = gaps[gaps.len() / 2];
        assert!(
            (0.09..=0.11).contains(&median),
            "{name}: median command gap {median} s"
        );
        assert!(
            *gaps.last().unwrap() < 0.5,
            "{name}: longest command gap {:?} s (the watchdog's limit is 2 s)",
            gaps.last()
        );
        // the summary gives the 32U4's own view: every command it took (the trace keeps the
        // last of a 5 ms tick), timed off the wire rather than at the loop's tick
        let said = r
            .command_gaps_s
            .expect("a real-clock run reports its command gaps");
        assert!(
            said.count >= gaps.len() && said.count <= gaps.len() + 3,
            "{name}: {} gaps against the trace's {}",
            said.count,
            gaps.len()
        );
        assert!(
            (said.median - median).abs() <= 0.006,
            "{name}: {said:?} against the trace's {median} (a tick apart at most)"
        );
        assert!(
            said.min > gaps[0] - 0.006 && said.max < gaps[gaps.len() - 1] + 0.006,
            "{name}: {said:?} against the trace's {}..{}",
            gaps[0],
            gaps[gaps.len() - 1]
        );
    }
    assert!(out.join("robots/sur/firmware.log").exists());
}

#[test]
fn an_exec_firmware_and_an_esp_idf_app_mix_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let out = out_dir("real-fleet-mixed");
    let firmware = exec_reference();
    let (o, summary) = run(
        &real_fleet(),
        &out,
        &[
            "--firmware",
            &firmware,
            "--set",
            "robots.norte.firmware=\"idf:../../idf-host/examples/robotat-idf-app\"",
            "--set",
            "robots.norte.sdkconfig.CONFIG_ROBOTAT_AGENT_ID=3",
        ],
    );
    let summary = summary.unwrap_or_else(|| panic!("no summary: {o:?}"));
    assert_eq!(o.status.code(), Some(0), "{}", summary.cause);
    let norte = summary
        .robots
        .iter()
        .find(|r| r.robot.as_deref() == Some("norte"))
        .unwrap();
    assert!(norte.firmware.starts_with("idf:"), "{}", norte.firmware);
    assert!(norte.completed, "{norte:?}");
    assert!(
        norte.serial.reports > 20,
        "the app read its odometry: {norte:?}"
    );
    let seen = seen_by_robot(&out);
    assert_eq!(seen["norte"].bodies, [3].into(), "the app asked for body 3");
    // the app sends from its robot's address (HIL_NET_SELF), the exec robots from theirs
    for (name, robot) in &seen {
        robot.assert_own_telemetry(name);
    }
    assert!(summary.robots.iter().all(|r| r.completed));
}

/// Writes a scenario of two robots driven at each other along y = 0.4.
fn head_on(dir: &Path, extra: &str) -> PathBuf {
    let line = |x0: f64, x1: f64| {
        let mut csv = String::from("x,y\n");
        for i in 0..=12 {
            csv.push_str(&format!(
                "{:.3},0.4\n",
                x0 + (x1 - x0) * f64::from(i) / 12.0
            ));
        }
        csv
    };
    std::fs::write(dir.join("east.csv"), line(-0.6, 0.6)).unwrap();
    std::fs::write(dir.join("west.csv"), line(0.6, -0.6)).unwrap();
    let path = dir.join("head-on.toml");
    std::fs::write(
        &path,
        format!(
            "seed = 3\nduration = 15.0\nspeed = 0.4\n[robot]\nreport = \"reply\"\n\
             [firmware]\nmarker_offset_rad = 3.2\ncontroller = \"lookahead\"\n\
             [mocap]\nframing = \"object\"\n{extra}\
             [[robots]]\nname = \"ana\"\nroute = \"east.csv\"\n\
             [[robots]]\nname = \"beto\"\nroute = \"west.csv\"\n"
        ),
    )
    .unwrap();
    path
}

#[test]
fn two_processes_driven_head_on_meet_as_bodies_and_the_run_is_collided() {
    let _turn = realtime_turn::take();
    let dir = out_dir("real-fleet-head-on");
    let path = head_on(&dir, "");
    let out = dir.join("out");
    let firmware = exec_reference();
    let (o, summary) = run(&path, &out, &["--firmware", &firmware]);
    let summary = summary.unwrap_or_else(|| panic!("no summary: {o:?}"));
    assert_eq!(o.status.code(), Some(1), "{}", summary.cause);
    assert_eq!(summary.verdict, Verdict::Collided, "{}", summary.cause);
    assert!(
        summary.cause.contains("ana") && summary.cause.contains("beto"),
        "{}",
        summary.cause
    );
    let world = summary.world.as_ref().unwrap();
    assert!(world.collisions >= 1, "{world:?}");
    // never overlapping by more than the loop's 5 ms of driving (0.4 m/s · 5 ms = 2 mm each)
    let trace = std::fs::read_to_string(out.join("trace.jsonl")).unwrap();
    let mut last: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut closest = f64::INFINITY;
    for line in trace.lines() {
        let step: serde_json::Value = serde_json::from_str(line).unwrap();
        let pose = &step["pose"];
        let xy = (pose[0].as_f64().unwrap(), pose[1].as_f64().unwrap());
        last.insert(step["robot"].as_str().unwrap().to_string(), xy);
        if let (Some(a), Some(b)) = (last.get("ana"), last.get("beto")) {
            closest = closest.min(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt());
        }
    }
    assert!(
        closest > 0.097 - 0.01,
        "bodies overlapped: {closest} m apart"
    );
    assert!(
        trace.contains("world: contact with beto"),
        "ana's contact event"
    );
}

#[test]
fn one_firmware_dying_ends_its_robots_run_and_the_other_drives_on() {
    let _turn = realtime_turn::take();
    let dir = out_dir("real-fleet-crash");
    let path = head_on(&dir, "");
    let out = dir.join("out");
    let firmware = exec_reference();
    // beto's firmware prints a line and exits with status 7 at once, so beto stands at its
    // start (0.6, 0.4); ana drives the next lane, 0.19 m clear of it
    std::fs::write(
        dir.join("east.csv"),
        "x,y\n-0.6,0.21\n-0.3,0.21\n0.0,0.21\n0.3,0.21\n0.6,0.21\n",
    )
    .unwrap();
    let (o, summary) = run(
        &path,
        &out,
        &[
            "--firmware",
            &firmware,
            "--set",
            "robots.beto.firmware=\"exec:echo giving up; exit 7\"",
        ],
    );
    let summary = summary.unwrap_or_else(|| panic!("no summary: {o:?}"));
    assert_eq!(o.status.code(), Some(3), "{}", summary.cause);
    let by_name = |name: &str| {
        summary
            .robots
            .iter()
            .find(|r| r.robot.as_deref() == Some(name))
            .unwrap()
    };
    let beto = by_name("beto");
    assert_eq!(beto.verdict, Verdict::Crashed, "{}", beto.cause);
    let failure = beto.firmware_failure.as_deref().unwrap_or_default();
    assert!(
        failure.contains("status 7") && failure.contains("giving up"),
        "{failure}"
    );
    let ana = by_name("ana");
    assert_eq!(ana.verdict, Verdict::Passed, "{}", ana.cause);
    assert!(ana.completed, "{ana:?}");
}

#[test]
fn in_process_reference_robots_are_paced_to_the_wall_clock() {
    let _turn = realtime_turn::take();
    let dir = out_dir("real-fleet-in-process");
    std::fs::write(dir.join("a.csv"), "x,y\n-0.6,0.21\n-0.3,0.21\n0.0,0.21\n").unwrap();
    std::fs::write(dir.join("b.csv"), "x,y\n-0.6,0.59\n-0.3,0.59\n0.0,0.59\n").unwrap();
    let path = dir.join("pair.toml");
    std::fs::write(
        &path,
        "seed = 1\nduration = 10.0\nspeed = 0.4\n[firmware]\ncontroller = \"lookahead\"\n\
         [[robots]]\nname = \"a\"\nroute = \"a.csv\"\n[[robots]]\nname = \"b\"\nroute = \"b.csv\"\n",
    )
    .unwrap();
    let out = dir.join("out");
    let started = std::time::Instant::now();
    let (o, summary) = run(&path, &out, &["--clock", "real"]);
    let wall = started.elapsed().as_secs_f64();
    let summary = summary.unwrap_or_else(|| panic!("no summary: {o:?}"));
    assert_eq!(o.status.code(), Some(0), "{}", summary.cause);
    assert_eq!(summary.clock, "real");
    assert!(
        wall >= summary.duration_s,
        "a {} s run took {wall} s of wall time",
        summary.duration_s
    );
}

#[test]
fn what_cannot_share_the_real_clock_is_refused_naming_the_robot() {
    let dir = out_dir("real-fleet-refused");
    let path = head_on(&dir, "");
    let firmware = exec_reference();
    // the in-process reference firmware beside a process
    let (o, _) = run(
        &path,
        &dir.join("a"),
        &[
            "--firmware",
            &firmware,
            "--set",
            "robots.beto.firmware=\"reference\"",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("robot \"beto\""), "{err}");
    assert!(err.contains("exec:"), "says how: {err}");
    // two ESP32s on the one bench wiring
    let (o, _) = run(&path, &dir.join("b"), &["--firmware", "bench"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("ana, beto") && err.contains("bench"), "{err}");
}
