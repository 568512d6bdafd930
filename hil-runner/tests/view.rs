//! The view and report.html in a real browser: Debian's headless Chromium
//! driven over WebDriver (chromedriver). A real-clock run with `--view`
//! (the robot marker moves, the verdict appears), a recorded run replayed
//! with `hil-runner view` and sought, and report.html opened from disk.
//! Screenshots go to `target/view-screenshots/` for a person to look at.
//!
//! Without Chromium (scripts/setup installs it) the tests say so and skip,
//! except under CI (`CI` set), where that is a failure.

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc::Receiver;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;
use test_support::ChildGuard;

mod common;
use common::browser::{browser_available, lines_of, wait_line, Browser};
use common::{root, scratch};

/// One browser at a time: two cores, and the real-clock run keeps time.
static BROWSER: Mutex<()> = Mutex::new(());

/// The `host:port` of the live view a run announces (`view on http://…/`) within 20 s.
fn view_address(lines: &Receiver<String>) -> String {
    let ready = wait_line(lines, "view on http://127.0.0.1:", Duration::from_secs(20));
    ready
        .trim_start_matches("view on http://")
        .trim_end_matches('/')
        .to_string()
}

fn hil_runner() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    c.current_dir(root());
    c
}

/// The robot marker's (x, y, t) on the page.
fn robot(b: &Browser) -> Option<(f64, f64, f64)> {
    let v = b.js("const r = document.getElementById('robot'); \
         return r && r.dataset.t ? [r.dataset.x, r.dataset.y, r.dataset.t] : null;");
    let a = v.as_array()?;
    let n = |i: usize| a[i].as_str().and_then(|s| s.parse::<f64>().ok());
    Some((n(0)?, n(1)?, n(2)?))
}

/// The warnings a page shows (`#warnings li`, those visible).
fn shown_warnings(b: &Browser) -> Vec<String> {
    let v = b.js("const w = document.getElementById('warnings'); \
         if (!w || w.hidden) return []; \
         return [...w.querySelectorAll('li')].map((li) => li.textContent);");
    serde_json::from_value(v).unwrap()
}

/// A summary's warnings; route1's run has one (the 0.7 m/s feed outpaces the reference
/// firmware's 0.5 m/s), so the pages have something to show.
fn summary_warnings(summary: &Value) -> Vec<String> {
    let warnings: Vec<String> =
        serde_json::from_value(summary["warnings"].clone()).expect("summary.warnings");
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("the feed outpaced the robot")),
        "{warnings:?}"
    );
    warnings
}

/// A virtual-clock run of route1 into `dir`, as the CLI writes it.
fn recorded_run(dir: &Path) -> Value {
    let o = hil_runner()
        .args(["run", "fixtures/scenarios/route1.toml", "-q", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_live_real_clock_run_moves_the_robot_and_ends_with_its_verdict() {
    if !browser_available() {
        return;
    }
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    // the browser first, then the real-time turn, in every test that takes both
    let _turn = realtime_turn::take();
    let browser = Browser::start("live");
    let out = scratch("view-live");
    let mut run = ChildGuard::spawn(
        hil_runner()
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "--clock",
                "real",
                "--set",
                "duration=6",
                "--view",
                "127.0.0.1:0",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap();
    let lines = lines_of(&mut run);
    let ready = wait_line(&lines, "view on http://127.0.0.1:", Duration::from_secs(20));
    let url = ready.trim_start_matches("view on ").to_string();
    assert!(
        url.ends_with('/') && !url.ends_with(":0/"),
        "a chosen port: {url}"
    );
    browser.open(&url);
    browser.wait_for(
        "the robot marker",
        "const r = document.getElementById('robot'); return r && r.dataset.t;",
        Duration::from_secs(10),
    );
    let first = robot(&browser).unwrap();
    let start = Instant::now();
    let moved = loop {
        let now = robot(&browser).unwrap();
        let d = (now.0 - first.0).hypot(now.1 - first.1);
        if now.2 > first.2 && d > 0.02 {
            break now;
        }
        assert!(
            start.elapsed() < Duration::from_secs(8),
            "the robot did not move: {first:?} then {now:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(moved.2 > first.2, "run time goes on: {first:?} → {moved:?}");
    let state = browser.js("return document.getElementById('mocap-state').dataset.state;");
    assert!(
        ["tracked", "untracked", "frozen"].contains(&state.as_str().unwrap_or("")),
        "mocap state shown: {state}"
    );
    let plotted = browser
        .js("return document.getElementById('xte-line').getAttribute('points').split(' ').length;");
    assert!(
        plotted.as_u64().unwrap_or(0) > 2,
        "cross-track plot: {plotted}"
    );
    let fed = browser.js("return document.querySelectorAll('#waypoints circle').length;");
    assert!(fed.as_u64().unwrap_or(0) > 0, "waypoints fed drawn: {fed}");
    browser.screenshot("live-running.png");
    let verdict = browser.wait_for(
        "the verdict",
        "return document.getElementById('verdict').dataset.verdict;",
        Duration::from_secs(20),
    );
    let shot = browser.screenshot("live-verdict.png");
    let status = {
        let start = Instant::now();
        loop {
            if let Some(s) = run.try_wait().unwrap() {
                break s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "hil-runner did not exit after the run"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    };
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        verdict, summary["verdict"],
        "the page's verdict is the run's"
    );
    assert_eq!(summary["clock"], "real");
    assert!(matches!(status.code(), Some(0 | 1)), "{status:?}");
    let report_line = wait_line(&lines, "  report: ", Duration::from_secs(2));
    assert!(report_line.ends_with("report.html"), "{report_line}");
    eprintln!("screenshot: {}", shot.display());
}

#[test]
fn a_recorded_run_replays_and_seeks() {
    if !browser_available() {
        return;
    }
    let dir = scratch("view-replay");
    let summary = recorded_run(&dir);
    let trace: Vec<Value> = std::fs::read_to_string(dir.join("trace.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("replay");
    let mut view = ChildGuard::spawn(
        hil_runner()
            .args(["view"])
            .arg(&dir)
            .args(["--bind", "127.0.0.1:0"])
            .stdout(Stdio::piped()),
    )
    .unwrap();
    let lines = lines_of(&mut view);
    let ready = wait_line(&lines, "view on http://127.0.0.1:", Duration::from_secs(20));
    browser.open(ready.trim_start_matches("view on "));
    let frames = browser.wait_for(
        "the recording",
        "return Number(document.getElementById('seek').max);",
        Duration::from_secs(10),
    );
    let frames = frames.as_u64().unwrap();
    assert!(frames > 100, "route1 at 20 frames a second: {frames}");
    browser.js("document.getElementById('play').click();"); // pause
    let seek = |i: u64| {
        browser.js(&format!(
            "const s = document.getElementById('seek'); s.value = {i}; \
             s.dispatchEvent(new Event('input')); return s.value;"
        ));
        robot(&browser).expect("the robot marker")
    };
    // the middle: the marker stands where the trace says the robot was then
    let (x, y, t) = seek(frames / 2);
    let step = trace
        .iter()
        .find(|s| (s["t"].as_f64().unwrap() - t).abs() < 1e-3)
        .unwrap_or_else(|| panic!("no trace step at t = {t}"));
    let (tx, ty) = (
        step["pose"][0].as_f64().unwrap(),
        step["pose"][1].as_f64().unwrap(),
    );
    assert!(
        (x - tx).abs() < 1e-3 && (y - ty).abs() < 1e-3,
        "at t = {t}: page ({x}, {y}), trace ({tx}, {ty})"
    );
    let duration = summary["duration_s"].as_f64().unwrap();
    assert!((t - duration / 2.0).abs() < duration * 0.2, "half way: {t}");
    let verdict = browser.js("return document.getElementById('verdict').dataset.verdict;");
    assert_eq!(verdict, "", "no verdict half way");
    browser.screenshot("replay-middle.png");
    // the end: the verdict
    let (_, _, t_end) = seek(frames);
    assert!(
        (t_end - duration).abs() < 0.06,
        "{t_end} against {duration}"
    );
    let verdict = browser.js("return document.getElementById('verdict').dataset.verdict;");
    assert_eq!(verdict, summary["verdict"]);
    assert_eq!(
        shown_warnings(&browser),
        summary_warnings(&summary),
        "the summary's warnings under the verdict"
    );
    browser.screenshot("replay-end.png");
    // back to the start: the trail is short again
    let (x0, y0, t0) = seek(0);
    assert!(t0 < 0.06, "{t0}");
    assert!(
        shown_warnings(&browser).is_empty(),
        "no warnings before the end"
    );
    let first = &trace[0]["pose"];
    assert!(
        (x0 - first[0].as_f64().unwrap()).abs() < 1e-3
            && (y0 - first[1].as_f64().unwrap()).abs() < 1e-3
    );
    // play at 10×: it moves on by itself
    browser.js(
        "const s = document.getElementById('speed'); s.value = '10'; \
         s.dispatchEvent(new Event('change')); document.getElementById('play').click();",
    );
    browser.wait_for(
        "playing on",
        "return Number(document.getElementById('robot').dataset.t) > 1.0;",
        Duration::from_secs(5),
    );
    // it stops on SIGTERM, exit 0
    unsafe { libc::kill(view.pid(), libc::SIGTERM) };
    let start = Instant::now();
    let status = loop {
        if let Some(s) = view.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "view did not stop"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(0));
}

#[test]
fn report_html_shows_the_verdict_both_plots_and_needs_no_network() {
    if !browser_available() {
        return;
    }
    let dir = scratch("view-report");
    let summary = recorded_run(&dir);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for outside in ["src=\"http", "href=\"http", "<link", "<script src", "url("] {
        assert!(!html.contains(outside), "self-contained: found `{outside}`");
    }
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("report");
    let path = std::fs::canonicalize(dir.join("report.html")).unwrap();
    browser.open(&format!("file://{}", path.display()));
    let verdict = browser.wait_for(
        "the verdict",
        "return document.getElementById('verdict').dataset.verdict;",
        Duration::from_secs(10),
    );
    assert_eq!(verdict, summary["verdict"]);
    assert_eq!(
        shown_warnings(&browser),
        summary_warnings(&summary),
        "the summary's warnings near the verdict"
    );
    let below = browser.js(
        "return document.getElementById('warnings').getBoundingClientRect().top \
         < document.getElementById('assertions').getBoundingClientRect().top;",
    );
    assert_eq!(
        below, true,
        "the warnings before the figures and assertions"
    );
    let meta = browser.js("return document.querySelector('header .meta').textContent;");
    let meta = meta.as_str().unwrap_or_default();
    let network = summary["network"].as_str().expect("summary.network");
    assert!(
        meta.contains(&format!("network {network}")),
        "the header names the network: {meta}"
    );
    let age = browser.js("return document.getElementById('estimate-age').textContent;");
    let lag = summary["estimate_lag_s"]
        .as_f64()
        .expect("summary.estimate_lag_s");
    assert!(
        age.as_str()
            .is_some_and(|a| a.starts_with(&format!("{lag:.2} s; "))),
        "the figures give the estimate's age: {age}"
    );
    for plot in ["route-plot", "errors-plot"] {
        let size = browser.js(&format!(
            "const s = document.querySelector('#{plot} svg'); \
             if (!s) return null; const r = s.getBoundingClientRect(); return [r.width, r.height];"
        ));
        let a = size.as_array().unwrap_or_else(|| panic!("{plot}: no svg"));
        assert!(
            a[0].as_f64().unwrap() > 200.0 && a[1].as_f64().unwrap() > 200.0,
            "{plot} drawn: {size}"
        );
    }
    let rows = browser.js("return document.querySelectorAll('#assertions tr').length;");
    let asserted = summary["assertions"].as_array().unwrap().len() as u64;
    assert_eq!(rows.as_u64().unwrap(), asserted + 1, "a row per assertion");
    let events = browser.js("return document.querySelectorAll('#events li').length;");
    assert!(events.as_u64().unwrap() > 0, "events timeline");
    let command = browser.js("return document.getElementById('command').textContent;");
    assert!(
        command
            .as_str()
            .unwrap()
            .contains("fixtures/scenarios/route1.toml"),
        "{command}"
    );
    browser.screenshot("report.png");
}

#[test]
fn a_virtual_run_is_paced_for_the_view_and_browsers_that_never_read_or_leave_do_not_hold_it() {
    let _turn = realtime_turn::take();
    use std::io::Write;
    let out = scratch("view-paced");
    let started = Instant::now();
    let mut run = ChildGuard::spawn(
        hil_runner()
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "4",
                "-q",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap();
    let lines = lines_of(&mut run);
    let addr = view_address(&lines);
    let request = format!("GET /api/events HTTP/1.1\r\nHost: {addr}\r\n\r\n");
    // one that never reads a byte, one that leaves at once, one that leaves half way
    let mut never_reads = std::net::TcpStream::connect(&addr).unwrap();
    never_reads.write_all(request.as_bytes()).unwrap();
    {
        let mut leaves = std::net::TcpStream::connect(&addr).unwrap();
        leaves.write_all(request.as_bytes()).unwrap();
    }
    let mut half = std::net::TcpStream::connect(&addr).unwrap();
    half.write_all(request.as_bytes()).unwrap();
    half.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut head = [0u8; 512];
    let n = std::io::Read::read(&mut half, &mut head).unwrap();
    let head = String::from_utf8_lossy(&head[..n]).to_string();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(head.contains("text/event-stream"), "{head}");
    drop(half);
    let status = loop {
        if let Some(s) = run.try_wait().unwrap() {
            break s;
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the run did not end"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    drop(never_reads);
    assert_eq!(status.code(), Some(0));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (sim, wall) = (
        summary["duration_s"].as_f64().unwrap(),
        summary["wall_s"].as_f64().unwrap(),
    );
    assert!(
        wall >= sim / 4.0 * 0.95,
        "paced to 4× the wall clock: {sim} s simulated in {wall} s"
    );
    assert!(wall < sim / 4.0 + 3.0, "not slowed: {sim} s in {wall} s");
    let mut stderr = String::new();
    std::io::Read::read_to_string(run.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert!(stderr.contains("browser(s) connected"), "{stderr}");
}

/// The README: `--view` without an address serves at `127.0.0.1:8700`, on loopback. The one test
/// that takes the fixed port (the others pick a free one): where something else holds 8700 it
/// fails saying so, since the default cannot be checked there, and never passes unchecked.
#[test]
fn view_without_an_address_serves_on_loopback_port_8700() {
    let _turn = realtime_turn::take();
    if let Err(e) = std::net::TcpListener::bind("127.0.0.1:8700") {
        panic!(
            "port 8700 is taken on this machine ({e}; `ss -ltnp 'sport = :8700'` names who has \
             it): the default of `--view` cannot be checked here"
        );
    }
    let out = scratch("view-default");
    let mut run = ChildGuard::spawn(
        hil_runner()
            .args(["run", "fixtures/scenarios/route1.toml", "--view", "-q"])
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .unwrap();
    let lines = lines_of(&mut run);
    let ready = wait_line(&lines, "view on http://", Duration::from_secs(20));
    assert_eq!(ready, "view on http://127.0.0.1:8700/");
    let page = ureq::get("http://127.0.0.1:8700/")
        .timeout(Duration::from_secs(10))
        .call()
        .expect("the view's page at 127.0.0.1:8700")
        .into_string()
        .unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"), "{page}");
    // bound to 127.0.0.1 itself, not to every address: another loopback address is refused
    let elsewhere = "127.0.0.2:8700".parse().unwrap();
    assert!(
        std::net::TcpStream::connect_timeout(&elsewhere, Duration::from_secs(2)).is_err(),
        "the view answers on 127.0.0.2:8700 too: bound beyond 127.0.0.1"
    );
    run.signal(libc::SIGINT).unwrap();
    let status = run.wait_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(130),
        "the run was still on"
    );
}

#[test]
fn view_usage_errors_exit_2_with_a_message() {
    let dir = scratch("view-usage");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "run",
                "fixtures/scenarios/route1.toml",
                "fixtures/scenarios/route2.toml",
                "--view",
            ],
            "one scenario",
        ),
        (
            vec![
                "run",
                "fixtures/scenarios/route1.toml",
                "--view",
                "--view-speed",
                "0",
            ],
            "--view-speed",
        ),
        (
            vec![
                "run",
                "fixtures/scenarios/route1.toml",
                "--view",
                "not-an-address",
            ],
            "view address",
        ),
        (
            vec!["view", dir.to_str().unwrap(), "--bind", "127.0.0.1:0"],
            "summary.json",
        ),
    ];
    for (args, says) in cases {
        let o = hil_runner().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: `{says}` in {stderr}");
    }
}

#[test]
fn the_real_time_loop_feeds_the_view_at_least_10_frames_a_second() {
    let _turn = realtime_turn::take();
    use std::io::{Read, Write};
    // remote control on the real clock runs the sockets-and-processes loop (realtime.rs),
    // the one exec: and bench runs go through
    let out = scratch("view-realtime");
    let mut run = ChildGuard::spawn(
        hil_runner()
            .args([
                "run",
                "fixtures/scenarios/remote-route1.toml",
                "--clock",
                "real",
                "--set",
                "duration=2",
                "--view",
                "127.0.0.1:0",
                "-q",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::null()),
    )
    .unwrap();
    let lines = lines_of(&mut run);
    let addr = view_address(&lines);
    let mut sse = std::net::TcpStream::connect(&addr).unwrap();
    sse.write_all(format!("GET /api/events HTTP/1.1\r\nHost: {addr}\r\n\r\n").as_bytes())
        .unwrap();
    sse.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut text = String::new();
    let mut buf = [0u8; 8192];
    let start = Instant::now();
    while !text.contains("event: end") {
        assert!(start.elapsed() < Duration::from_secs(15), "no end: {text}");
        let n = sse.read(&mut buf).unwrap_or(0);
        assert!(n > 0, "the stream closed before the end: {text}");
        text.push_str(&String::from_utf8_lossy(&buf[..n]));
    }
    let mut frames: Vec<Value> = Vec::new();
    for event in text.split("event: ") {
        let Some((kind, rest)) = event.split_once("\ndata: ") else {
            continue;
        };
        let data: Value = serde_json::from_str(rest.lines().next().unwrap()).unwrap();
        match kind {
            "history" => frames.extend(data.as_array().unwrap().iter().cloned()),
            "frame" => frames.push(data),
            _ => {}
        }
    }
    let last_t = frames
        .iter()
        .map(|f| f["t"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(last_t > 1.5, "the run's 2 s: {last_t}");
    assert!(
        frames.len() as f64 >= 10.0 * last_t,
        "{} frames over {last_t} s",
        frames.len()
    );
    assert!(
        frames.iter().any(|f| f["mocap"] == "tracked"),
        "the mocap state is in the frames"
    );
    let status = run.wait().unwrap();
    assert!(matches!(status.code(), Some(0 | 1)), "{status:?}");
}

/// `hil-runner view DIR` on a loopback port and the page open in a browser of its own (the
/// browser lock held while the guard lives).
fn replay_in_browser(
    dir: &Path,
    name: &str,
) -> (std::sync::MutexGuard<'static, ()>, Browser, ChildGuard) {
    let one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start(name);
    let mut view = ChildGuard::spawn(
        hil_runner()
            .args(["view"])
            .arg(dir)
            .args(["--bind", "127.0.0.1:0"])
            .stdout(Stdio::piped()),
    )
    .unwrap();
    let lines = lines_of(&mut view);
    let ready = wait_line(&lines, "view on http://127.0.0.1:", Duration::from_secs(20));
    browser.open(ready.trim_start_matches("view on "));
    (one, browser, view)
}

#[test]
fn a_fleet_replay_draws_every_robot_with_its_name() {
    if !browser_available() {
        return;
    }
    let dir = scratch("view-fleet");
    let o = hil_runner()
        .args([
            "run",
            "fixtures/scenarios/reforma-convoy.toml",
            "-q",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let trace = std::fs::read_to_string(dir.join("trace.jsonl")).unwrap();
    let (_one, browser, _view) = replay_in_browser(&dir, "fleet");
    browser.wait_for(
        "the recording",
        "return Number(document.getElementById('seek').max) > 50;",
        Duration::from_secs(10),
    );
    browser.js(
        "document.getElementById('play').click(); const s = document.getElementById('seek'); \
         s.value = s.max; s.dispatchEvent(new Event('input'));",
    );
    let names = browser.wait_for(
        "the other robots",
        "const g = [...document.querySelectorAll('.other-robot')]; \
         return g.length == 2 ? g.map(e => e.dataset.name).join(',') : null;",
        Duration::from_secs(5),
    );
    assert_eq!(names, "car,taxi");
    let lead = browser.js("return document.getElementById('robot').dataset.name;");
    assert_eq!(lead, "bus");
    // each other robot stands where the trace last has it
    let last = |name: &str| -> (f64, f64) {
        let step: Value = trace
            .lines()
            .rev()
            .map(|l| serde_json::from_str::<Value>(l).unwrap())
            .find(|s| s["robot"] == name)
            .unwrap();
        (
            step["pose"][0].as_f64().unwrap(),
            step["pose"][1].as_f64().unwrap(),
        )
    };
    let at = browser.js(
        "const g = document.querySelector('.other-robot[data-name=taxi]').parentNode; \
         return g.getAttribute('transform');",
    );
    let (x, y) = last("taxi");
    let shown = at.as_str().unwrap().to_string();
    let want = format!("translate({x:.4} {y:.4})");
    // the frame's pose is the last step of its 50 ms: within a few mm of the trace's last
    let nums: Vec<f64> = shown
        .trim_start_matches("translate(")
        .trim_end_matches(')')
        .split(' ')
        .map(|n| n.parse().unwrap())
        .collect();
    assert!(
        (nums[0] - x).abs() < 0.02 && (nums[1] - y).abs() < 0.02,
        "{shown} against {want}"
    );
    // the others' estimates, each a ring in its robot's colour
    let rings = browser.js(
        "return [...document.querySelectorAll('.other-estimate')]          .filter(e => e.getAttribute('visibility') == 'visible')          .map(e => e.dataset.name).join(',');",
    );
    assert_eq!(rings, "car,taxi");
    // every robot's events in the one list, each after its name
    let events = browser.js("return document.getElementById('events').textContent;");
    let events = events.as_str().unwrap();
    for name in ["bus", "car", "taxi"] {
        assert!(
            events.contains(&format!("{name}: ")),
            "no event of {name}: {events}"
        );
    }
    browser.screenshot("fleet-replay.png");
}

#[test]
fn a_hidden_line_of_sight_is_drawn_to_its_camera() {
    if !browser_available() {
        return;
    }
    // robot a beside a parked robot p, which hides a's marker 1 from the east lateral camera
    // at (1.9, 0) (tests/tests/fleet.rs has the geometry)
    let dir = scratch("view-hidden-sight");
    std::fs::write(dir.join("south.csv"), "x,y\n-1.0,0.0\n-1.0,-0.6\n").unwrap();
    let scenario = dir.join("beside.toml");
    std::fs::write(
        &scenario,
        "route = \"south.csv\"\nseed = 1\nduration = 2.0\nspeed = 0.2\n[mocap]\n\
         framing = \"object\"\n[[robots]]\nname = \"a\"\n[[robots]]\nname = \"p\"\n\
         firmware = \"parked\"\nstart = { x = -0.9, y = 0.0 }\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = hil_runner()
        .arg("run")
        .arg(&scenario)
        .args(["-q", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let (_one, browser, _view) = replay_in_browser(&out, "hidden-sight");
    browser.wait_for(
        "the recording",
        "return Number(document.getElementById('seek').max) > 10;",
        Duration::from_secs(10),
    );
    browser.js(
        "document.getElementById('play').click(); const s = document.getElementById('seek'); \
         s.value = 5; s.dispatchEvent(new Event('input'));",
    );
    let line = browser.wait_for(
        "the hidden line of sight",
        "const l = document.querySelector('.hidden-sight'); \
         return l ? [l.dataset.robot, l.dataset.by, l.getAttribute('x2'), l.getAttribute('y2')].join(' ') : null;",
        Duration::from_secs(5),
    );
    assert_eq!(line, "a p 1.9 0", "from a, hidden by p, to the east camera");
    browser.screenshot("hidden-sight.png");
}
