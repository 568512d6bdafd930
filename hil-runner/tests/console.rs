//! Console expectations (`[[expect]]`, `[[fail_on]]`): validation with file:line:col, line
//! times on the wall clock (a process) and on the virtual clock (an ESP-IDF app), the bench's
//! USB console on a pty, and the results in summary.json and JUnit.

use std::io::Write;
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use hil_runner::console::SerialConsole;
use hil_runner::process::{FirmwareProcess, LineClock};
use hil_runner::{FirmwareTarget, Scenario, ScenarioError};

mod common;
use common::{hil_runner, root, scratch};

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn bad_console_tables_name_file_line_and_column() {
    let dir = scratch("console-bad");
    let cases: &[(&str, usize, usize, &str)] = &[
        (
            "route = \"route1\"\n[[expect]]\nregex = \"goal (\"\n",
            3,
            1,
            "does not compile",
        ),
        (
            "route = \"route1\"\n[[expect]]\ntext = \"a\"\n[[expect]]\ntext = \"b\"\nregex = \"b\"\n",
            4,
            1,
            "not both",
        ),
        (
            "route = \"route1\"\n[[expect]]\ntext = \"a\"\nwithin_s = -1.0\n",
            4,
            1,
            "within_s",
        ),
        (
            "route = \"route1\"\n[[fail_on]]\ntext = \"\"\n",
            2,
            1,
            "empty",
        ),
        (
            "route = \"route1\"\n[[expect]]\ntxt = \"a\"\n",
            3,
            1,
            "unknown field",
        ),
    ];
    for (i, (body, line, column, says)) in cases.iter().enumerate() {
        let path = dir.join(format!("bad{i}.toml"));
        std::fs::write(&path, body).unwrap();
        match Scenario::load(&path) {
            Err(ScenarioError::Syntax {
                line: l,
                column: c,
                message,
                ..
            }) => {
                assert_eq!((l, c), (*line, *column), "case {i}: {message}");
                assert!(message.contains(says), "case {i}: {message}");
            }
            Err(other) => panic!("case {i}: not placed: {other}"),
            Ok(_) => panic!("case {i} was accepted"),
        }
    }
    // an override is named as the override
    let err = Scenario::builtin_with("route1", &["fail_on=[{ regex = \"(\" }]".into()])
        .expect_err("a bad regex override is refused");
    assert!(matches!(err, ScenarioError::Override { .. }), "{err}");
}

#[test]
fn process_lines_carry_the_wall_time_they_were_read_at() {
    let _turn = realtime_turn::take();
    // The script prints "ready" only once the test writes its fifo, after the test has read
    // "boot": when that write happened is measured, not assumed.
    let dir = test_support::temp_dir("console-fifo");
    let fifo = dir.path().join("go");
    nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).unwrap();
    let start = Instant::now();
    let mut p = FirmwareProcess::spawn_timed(
        &format!(
            "sh -c 'echo boot; read go < {}; echo ready; echo oops >&2'",
            fifo.display()
        ),
        &[],
        None,
        LineClock::Wall(start),
    )
    .unwrap();
    test_support::wait_until(Duration::from_secs(5), || p.console_lines().len() == 1)
        .expect("boot read");
    // opening a fifo without blocking succeeds once its reader is there
    let mut go = None;
    test_support::wait_until(Duration::from_secs(5), || {
        go = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&fifo)
            .ok();
        go.is_some()
    })
    .expect("the script opens its fifo");
    let written = start.elapsed().as_secs_f64();
    go.unwrap().write_all(b"go\n").unwrap();
    assert!(
        p.wait_exit(Duration::from_secs(5)).is_some(),
        "the script ends"
    );
    p.stop();
    let lines = p.console_lines();
    let texts: Vec<&str> = lines.iter().map(|l| l.text.as_str()).collect();
    assert_eq!(texts.len(), 3, "{texts:?}");
    assert_eq!(texts[0], "boot");
    let boot = lines[0].t;
    let ready = lines.iter().find(|l| l.text == "ready").unwrap().t;
    assert!(
        boot <= written,
        "boot read at {boot} s, the fifo written at {written} s"
    );
    assert!(
        ready >= written,
        "ready read at {ready} s, before the fifo was written at {written} s"
    );
    assert!(
        ready - written < 2.0,
        "ready read at {ready} s, the fifo written at {written} s"
    );
}

#[test]
fn the_bench_console_is_read_from_its_serial_device() {
    let _turn = realtime_turn::take();
    let pair = nix::pty::openpty(None, None).unwrap();
    let slave = std::fs::read_link(format!("/proc/self/fd/{}", pair.slave.as_raw_fd())).unwrap();
    // raw mode on the device side, as a USB-UART adapter would be
    let mut t = nix::sys::termios::tcgetattr(&pair.slave).unwrap();
    nix::sys::termios::cfmakeraw(&mut t);
    nix::sys::termios::tcsetattr(&pair.slave, nix::sys::termios::SetArg::TCSANOW, &t).unwrap();
    let start = Instant::now();
    let console = SerialConsole::open(slave.to_str().unwrap(), 115_200, start).unwrap();
    let mut esp32 = std::fs::File::from(pair.master);
    esp32
        .write_all(b"\x1b[0;32mI (312) app: robotat: connected\x1b[0m\r\n")
        .unwrap();
    // the second line is written once the first was read, and when it was written is
    // measured: each line's time is never before its write, and late by a generous bound
    test_support::wait_until(Duration::from_secs(5), || console.lines().len() == 1)
        .expect("the first line read");
    let second_written = start.elapsed().as_secs_f64();
    esp32.write_all(b"W (612) app: no reply\r\n").unwrap();
    test_support::wait_until(Duration::from_secs(5), || console.lines().len() == 2)
        .expect("the second line read");
    let lines = console.finish();
    let texts: Vec<&str> = lines.iter().map(|l| l.text.as_str()).collect();
    assert_eq!(
        texts,
        ["I (312) app: robotat: connected", "W (612) app: no reply"]
    );
    assert!(lines[0].t <= second_written, "{lines:?}");
    assert!(
        lines[1].t >= second_written,
        "{lines:?} before {second_written}"
    );
    assert!(lines[1].t - second_written < 2.0, "{lines:?}");
}

/// The example app's console on the virtual clock: its "connected" line at the virtual
/// instant it printed it (after the WiFi and its 2 s pause), the same on every run.
#[test]
fn idf_app_console_lines_are_timed_on_the_virtual_clock() {
    let overrides = [
        "expect=[{ text = \"robotat: connected\", within_s = 3.0 }, { regex = 'waypoints: (listening|client connected)' }, { text = \"robotat: connected\", within_s = 1.0 }]".to_string(),
        "fail_on=[{ text = \"Guru Meditation\" }, { text = \"waypoints: client connected\" }]".to_string(),
    ];
    let app = root().join("idf-host/examples/robotat-idf-app");
    let run = || {
        Scenario::builtin_with("idf-route1", &overrides)
            .unwrap()
            .firmware(FirmwareTarget::Idf(app.clone()))
            .run()
            .unwrap()
    };
    let output = Scenario::builtin_with("idf-route1", &overrides)
        .unwrap()
        .firmware(FirmwareTarget::Idf(app.clone()))
        .run_full()
        .unwrap();
    // Every ESP_LOG line carries the app's own esp_log_timestamp (ms, the rig's clock):
    // each line's time is exactly that instant.
    let lines = output.record.console_lines.as_deref().unwrap();
    let mut logged = 0;
    for l in lines {
        let ms = l
            .text
            .split_once(" (")
            .and_then(|(_, rest)| rest.split_once(')'))
            .and_then(|(ms, _)| ms.parse::<u64>().ok());
        if let Some(ms) = ms {
            logged += 1;
            assert!(
                (l.t * 1000.0 - ms as f64).abs() < 1e-6,
                "{:?} timed {} s",
                l.text,
                l.t
            );
        }
    }
    assert!(logged >= 5, "{lines:?}");
    let first = output.summary;
    let a = &first.assertions;
    let find = |name: &str, n: usize| {
        a.iter()
            .filter(|x| x.name == name)
            .nth(n)
            .unwrap_or_else(|| panic!("{name} in {}", first.to_json()))
    };
    let connected = find("expect: \"robotat: connected\"", 0);
    assert!(connected.ok, "{}", first.to_json());
    assert!(
        (2.0..3.0).contains(&connected.value),
        "connected at {} s",
        connected.value
    );
    let too_early = find("expect: \"robotat: connected\"", 1);
    assert!(!too_early.ok);
    assert!(too_early
        .detail
        .as_deref()
        .unwrap()
        .contains("later than within_s"));
    assert!(find("expect: /waypoints: (listening|client connected)/", 0).ok);
    assert!(find("fail_on: \"Guru Meditation\"", 0).ok);
    let fired = find("fail_on: \"waypoints: client connected\"", 0);
    assert!(!fired.ok && fired.value >= 1.0, "{}", first.to_json());
    assert!(!first.passed());
    assert_eq!(hil_runner::exit_code(&first), 1);
    assert!(
        first.cause.contains("fail_on") || first.cause.contains("expect"),
        "{}",
        first.cause
    );
    let again = run();
    let times = |s: &hil_runner::Summary| s.assertions.iter().map(|a| a.value).collect::<Vec<_>>();
    assert_eq!(
        times(&first),
        times(&again),
        "virtual-clock line times repeat"
    );
}

#[test]
fn console_results_reach_the_cli_and_junit() {
    let dir = scratch("console-cli");
    let junit = dir.join("junit.xml");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/faulted-route1.toml",
        "--out",
        dir.join("run").to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
        "--set",
        "fail_on=[{ text = \"pose reply timed out\" }]",
        "--set",
        "expect=[{ regex = '^firmware: ' }]",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("FAIL fail_on: \"pose reply timed out\""),
        "{out}"
    );
    assert!(out.contains("ok   expect: /^firmware: /"), "{out}");
    let summary = std::fs::read_to_string(dir.join("run/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let fail_on = v["assertions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == "fail_on: \"pose reply timed out\"")
        .expect("the fail_on assertion in summary.json");
    assert_eq!(fail_on["ok"], false);
    assert_eq!(fail_on["limit"], 0.0);
    assert!(fail_on["detail"].as_str().unwrap().contains("first at t ="));
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(
        xml.contains("name=\"fail_on: &quot;pose reply timed out&quot;\""),
        "{xml}"
    );
    assert!(xml.contains("name=\"expect: /^firmware: /\""), "{xml}");
    let xsd = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/junit.xsd");
    let lint = Command::new("xmllint")
        .args(["--noout", "--schema"])
        .arg(&xsd)
        .arg(&junit)
        .output()
        .expect("xmllint is installed (scripts/setup installs libxml2-utils)");
    assert!(lint.status.success(), "{}", text(&lint.stderr));
}

#[test]
fn bench_expectations_need_the_console() {
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/route1.toml",
        "--firmware",
        "bench",
        "--set",
        "expect=[{ text = \"running\" }]",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("set bench.console"),
        "{}",
        text(&o.stderr)
    );
}
