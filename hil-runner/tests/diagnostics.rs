//! What a run tells the person watching it on stderr, beside its results, as the README promises
//! it: the status line every 5 s of wall time off a terminal, `--gdb`'s pid line (and hang
//! detection off while it is on), and the `RUST_LOG` targets of the Logs table. Each by running
//! the binary as a user would, with its stderr a pipe (not a terminal), under a [`ChildGuard`].
//! Real-clock runs: each takes its turn with the others.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use regex::Regex;
use test_support::ChildGuard;

mod common;
use common::{adapter, marker, processes_with, root, scratch, LOOPBACK_BENCH};

fn hil_runner() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    c.current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

/// The lines a child prints on stderr, each with the instant it was read.
fn stderr_lines(child: &mut ChildGuard) -> Receiver<(Instant, String)> {
    let err = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send((Instant::now(), line)).is_err() {
                break;
            }
        }
    });
    rx
}

/// The first line of `lines` that `matches`, within `limit`; fails with the lines that came.
fn wait_for(
    lines: &Receiver<(Instant, String)>,
    matches: impl Fn(&str) -> bool,
    limit: Duration,
) -> (Instant, String) {
    let start = Instant::now();
    let mut seen = Vec::new();
    while let Some(left) = limit.checked_sub(start.elapsed()) {
        match lines.recv_timeout(left) {
            Ok((at, line)) if matches(&line) => return (at, line),
            Ok((_, line)) => seen.push(line),
            Err(_) => break,
        }
    }
    panic!("no such line within {limit:?}; got {seen:#?}");
}

/// The README: off a terminal, "one line every 5 s of wall time, `route1: t=12.3 s, progress
/// 45% (28/63 waypoints), cross-track 0.021 m (max 0.040 m), within limits so far`". An 11 s
/// run of route 1 on the real clock with stderr a pipe: its lines come 5 s of wall time apart,
/// never earlier, the first no sooner than 5 s after the start, in that form. (A virtual-clock
/// run prints none: `cli.rs::a_passing_run_exits_0_and_writes_its_outputs`.)
#[test]
fn off_a_terminal_a_status_line_every_5_s_of_wall_time() {
    let _turn = realtime_turn::take();
    let out = scratch("progress-lines");
    let started = Instant::now();
    let mut run = ChildGuard::spawn(
        hil_runner()
            .args(["run", "fixtures/scenarios/route1.toml", "--clock", "real"])
            .args(["--set", "duration=11", "--out"])
            .arg(&out),
    )
    .unwrap();
    let lines = stderr_lines(&mut run);
    let shape = Regex::new(
        r"^route1: t=(\d+\.\d) s, progress (\d+)% \((\d+)/(\d+) waypoints\), cross-track \d+\.\d{3} m \(max \d+\.\d{3} m\), within limits so far$",
    )
    .unwrap();
    let status = run.wait_timeout(Duration::from_secs(40)).unwrap();
    let printed: Vec<(Instant, String)> = lines.try_iter().collect();
    // 11 s do not complete route 1 (exit 1): the run ran to its end, it did not fail to run
    assert!(
        matches!(status.and_then(|s| s.code()), Some(0 | 1)),
        "{status:?}: {printed:#?}"
    );
    let status_lines: Vec<&(Instant, String)> = printed
        .iter()
        .filter(|(_, l)| l.starts_with("route1: t="))
        .collect();
    assert!(status_lines.len() >= 2, "{printed:#?}");
    let route_points = track::Route::builtin(1).unwrap().points.len();
    let mut last: Option<(Instant, f64, usize)> = None;
    for (at, line) in status_lines {
        let found = shape
            .captures(line)
            .unwrap_or_else(|| panic!("not the README's form: {line}"));
        let number = |i: usize| found[i].parse::<f64>().unwrap();
        let (t, percent, fed, points) = (number(1), number(2), number(3) as usize, number(4));
        assert_eq!(points as usize, route_points, "{line}");
        assert!(percent <= 100.0 && fed <= route_points, "{line}");
        match last {
            None => {
                assert!(
                    at.duration_since(started) >= Duration::from_secs(5),
                    "the first line {:?} after the start: {line}",
                    at.duration_since(started)
                );
                assert!(t >= 4.0, "{line}");
            }
            Some((before, t_before, fed_before)) => {
                // read as it came: a line read late makes the next gap look shorter, so the
                // run times printed are what is held to 5 s
                assert!(
                    (4.9..7.0).contains(&(t - t_before)),
                    "{t_before} s then {t} s: {line}"
                );
                assert!(*at > before && fed >= fed_before, "{line}");
            }
        }
        last = Some((*at, t, fed));
    }
}

/// A 30 s real-clock run of route 1 with `exec:FIRMWARE` (`extra` flags after it).
fn spawn_route1(firmware: &str, out: &std::path::Path, extra: &[&str]) -> ChildGuard {
    ChildGuard::spawn(
        hil_runner()
            .args(["run", "fixtures/scenarios/route1.toml", "--firmware"])
            .arg(format!("exec:{firmware}"))
            .args(["--set", "duration=30", "--out"])
            .arg(out)
            .args(extra),
    )
    .unwrap()
}

/// The README: "`--gdb` (exec and idf): the run prints the firmware's pid and `gdb -p PID` to
/// attach, and turns hang detection off". A firmware that sends one wheel command and goes
/// silent: without `--gdb` it is `hung` 2 s later (exit 3); with it the runner prints that
/// firmware's pid and the line to attach with, and the run is still on 5 s after the command
/// (more than twice the hang window); a SIGINT then ends it as interrupted, not hung.
#[test]
fn gdb_prints_the_firmware_pid_and_turns_hang_detection_off() {
    let _turn = realtime_turn::take();
    let dir = scratch("gdb");
    let command = dir.join("wheel-command");
    std::fs::write(
        &command,
        fake_3pi::WheelCommand {
            left_rpm: 30.0,
            right_rpm: 30.0,
        }
        .encode(),
    )
    .unwrap();
    let sent = dir.join("sent");
    let firmware = |sleeper: &str| {
        format!(
            "sh -c 'cat {} > {{serial}} && touch {}; sleep {sleeper}'",
            command.display(),
            sent.display()
        )
    };

    let sleeper = marker(1101);
    let out = dir.join("without");
    let mut run = spawn_route1(&firmware(&sleeper), &out, &[]);
    test_support::wait_until(Duration::from_secs(10), || sent.exists()).expect("command sent");
    let status = run.wait_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(status.and_then(|s| s.code()), Some(3), "hung without --gdb");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["verdict"], "hung", "{summary}");
    assert!(
        summary["cause"]
            .as_str()
            .unwrap_or_default()
            .starts_with("firmware hung: no wheel command or pose request for 2 s"),
        "{summary}"
    );

    std::fs::remove_file(&sent).unwrap();
    let sleeper = marker(1102);
    let out = dir.join("with");
    let mut run = spawn_route1(&firmware(&sleeper), &out, &["--gdb"]);
    let lines = stderr_lines(&mut run);
    let (_, line) = wait_for(
        &lines,
        |l| l.starts_with("hil-runner: firmware pid "),
        Duration::from_secs(10),
    );
    let pid: i32 = line["hil-runner: firmware pid ".len()..]
        .split(';')
        .next()
        .and_then(|p| p.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert_eq!(
        line,
        format!("hil-runner: firmware pid {pid}; attach with: gdb -p {pid}; hang detection is off")
    );
    assert!(
        processes_with(&sleeper).iter().any(|(p, _)| *p == pid),
        "pid {pid} is not the firmware's: {:?}",
        processes_with(&sleeper)
    );
    test_support::wait_until(Duration::from_secs(10), || sent.exists()).expect("command sent");
    assert_eq!(
        run.wait_timeout(Duration::from_secs(5)).unwrap(),
        None,
        "the run ended within 5 s of the firmware's last command with --gdb"
    );
    run.signal(libc::SIGINT).unwrap();
    let status = run.wait_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(status.and_then(|s| s.code()), Some(130));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["interrupted"], true, "{summary}");
    assert_eq!(summary["verdict"], "interrupted", "{summary}");
    assert!(summary["firmware_failure"].is_null(), "{summary}");
    assert!(
        processes_with(&sleeper).is_empty(),
        "the firmware outlived the run"
    );
}

/// The log lines of `stderr` (tracing's format: time, level, target, message; colours taken
/// out): each line's first target segment (`fake_robotat` for `fake_robotat::server`) and the
/// line.
fn log_lines(stderr: &str) -> Vec<(String, String)> {
    let colour = Regex::new("\x1b\\[[0-9;]*m").unwrap();
    let line = Regex::new(r"^\d{4}-\d\d-\d\dT\S+\s+(TRACE|DEBUG|INFO|WARN|ERROR)\s+([A-Za-z_]\w*)")
        .unwrap();
    stderr
        .lines()
        .map(|l| colour.replace_all(l, "").into_owned())
        .filter_map(|l| {
            let target = line.captures(&l)?[2].to_string();
            Some((target, l))
        })
        .collect()
}

/// The README's Logs table: `RUST_LOG` picks what is logged, by target. Each target alone, at
/// debug, on a run where every one of them would have something to say: only that target's
/// lines, and the line it is there for — `firmware` the console lines of an `exec:` firmware
/// that also connects to the Robotat, `fake_robotat` that connection, `fake_3pi` the remote
/// PC joining the agent port, `hil_runner` a bench run's console read — and the README's
/// example `firmware=debug,fake_robotat=info` both of the first two.
#[test]
fn rust_log_picks_each_target_of_the_logs_table() {
    let _turn = realtime_turn::take();
    let dir = scratch("rust-log");
    let said = marker(1103);
    // prints, connects to the Robotat and waits for its greeting (so the server has logged the
    // client), then exits: the run ends at once (crashed, exit 3)
    let talker = format!(
        "exec:bash -c 'echo console-{said}; exec 3<>/dev/tcp/$(echo {{robotat}} | tr : /); \
         head -c 1 <&3 >/dev/null; echo greeted-{said}'"
    );
    let exec_run = |filter: &str, name: &str| {
        let out = dir.join(name);
        let o = common::output(
            hil_runner()
                .env("RUST_LOG", filter)
                .args([
                    "run",
                    "fixtures/scenarios/route1.toml",
                    "--firmware",
                    talker.as_str(),
                ])
                .args(["--set", "duration=10", "--out"])
                .arg(&out),
        );
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let remote_run = |filter: &str| {
        let out = dir.join("remote");
        let o = common::output(
            hil_runner()
                .env("RUST_LOG", filter)
                .args([
                    "run",
                    "fixtures/scenarios/remote-route1.toml",
                    "--clock",
                    "real",
                ])
                .args(["--set", "duration=2", "--out"])
                .arg(&out),
        );
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let (_esp32, serial) = adapter();
    let (_console_end, console) = adapter();
    let bench_run = |filter: &str| {
        let out = dir.join("bench");
        let o = common::output(
            hil_runner()
                .env("RUST_LOG", filter)
                .args([
                    "run",
                    "fixtures/scenarios/route1.toml",
                    "--firmware",
                    "bench",
                ])
                .arg("--set")
                .arg(format!("bench.serial={serial}"))
                .arg("--set")
                .arg(format!("bench.console={console}"))
                .args(LOOPBACK_BENCH)
                .args([
                    "--set",
                    "bench.waypoints=127.0.0.1:9",
                    "--set",
                    "bench.wait_s=1",
                ])
                .arg("--out")
                .arg(&out),
        );
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let console_line = format!("DEBUG firmware: console-{said}");
    let cases: Vec<(&str, String, Vec<&str>, Vec<String>)> = vec![
        (
            "firmware=debug",
            exec_run("firmware=debug", "firmware"),
            vec!["firmware"],
            vec![
                console_line.clone(),
                format!("DEBUG firmware: greeted-{said}"),
            ],
        ),
        (
            "fake_robotat=debug",
            exec_run("fake_robotat=debug", "fake-robotat"),
            vec!["fake_robotat"],
            vec!["INFO fake_robotat::server: client connected".to_string()],
        ),
        (
            "firmware=debug,fake_robotat=info",
            exec_run("firmware=debug,fake_robotat=info", "example"),
            vec!["firmware", "fake_robotat"],
            vec![
                console_line.clone(),
                "INFO fake_robotat::server: client connected".to_string(),
            ],
        ),
        (
            "fake_3pi=debug",
            remote_run("fake_3pi=debug"),
            vec!["fake_3pi"],
            vec!["fake_3pi::adapters::agent: agent port: client ".to_string()],
        ),
        (
            "hil_runner=debug",
            bench_run("hil_runner=debug"),
            vec!["hil_runner"],
            vec![format!(
                "hil_runner::io::serial_console: bench console {console}: 0 lines"
            )],
        ),
    ];
    for (filter, stderr, targets, wanted) in cases {
        let logged = log_lines(&stderr);
        for (target, line) in &logged {
            assert!(
                targets.contains(&target.as_str()),
                "RUST_LOG={filter} logged {target}: {line}\n{stderr}"
            );
        }
        for want in wanted {
            assert!(
                logged.iter().any(|(_, l)| l.contains(&want)),
                "RUST_LOG={filter}: no line with `{want}`\n{stderr}"
            );
        }
    }
}
