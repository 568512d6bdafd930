//! A run's events.json, firmware.log and report.html as a student reads them: every event in
//! words with its time (the faulted scenario's stall and faults, a lane departure), the
//! timeline agreeing with the summary's verdict, the reference firmware's log, and the page
//! in headless Chromium at a phone's, a small window's and a desktop's size: an event's click
//! marks its instant on the plots, every text at 12 px or more, no console errors.
//! Screenshots go to `target/view-screenshots/report-*.png`.

use std::path::Path;
use std::process::Command;
use std::sync::Mutex;
use std::time::Duration;

use serde_json::Value;

mod common;
use common::browser::{browser_available, Browser};
use common::{root, scratch};

/// One browser at a time: two cores.
static BROWSER: Mutex<()> = Mutex::new(());

/// Runs `scenario` (with `--set`s) into `dir`; its summary and events.
fn run(scenario: &str, sets: &[&str], dir: &Path) -> (Value, Vec<Value>) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hil-runner"));
    c.current_dir(root())
        .args(["run", scenario, "-q", "--out"])
        .arg(dir);
    for s in sets {
        c.args(["--set", s]);
    }
    let o = c.output().unwrap();
    assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
    let summary =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let events: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("events.json")).unwrap())
            .expect("events.json is JSON");
    (summary, events.as_array().expect("an array").clone())
}

fn of_kind<'a>(events: &'a [Value], kind: &str) -> Vec<&'a Value> {
    events.iter().filter(|e| e["kind"] == kind).collect()
}

#[test]
fn the_faulted_run_lists_its_stall_and_faults_in_words_at_their_times() {
    let dir = scratch("report-faulted");
    let (summary, events) = run("fixtures/scenarios/faulted-route1.toml", &[], &dir);
    let stall = of_kind(&events, "mocap_stall_started");
    // the stall window is 3.0–4.0 s; the firmware, reconnecting after the reset at 2.7 s,
    // asks first at 3.3 s, and its first request answered after the window is at 4.4 s
    assert_eq!(stall.len(), 1, "one stall: {stall:?}");
    let t = stall[0]["t"].as_f64().unwrap();
    assert!(
        (3.0..4.0).contains(&t),
        "the stall starts in its window: {t}"
    );
    let ended = of_kind(&events, "mocap_stall_ended")[0]["t"]
        .as_f64()
        .unwrap();
    assert!((4.0..4.6).contains(&ended), "and ends after it: {ended}");
    let faults = of_kind(&events, "fault_injected");
    assert!(!faults.is_empty(), "faults listed");
    for f in &faults {
        let text = f["text"].as_str().unwrap();
        assert!(
            !text.contains('{') && text.ends_with("(fault)"),
            "a fault in words: {text}"
        );
    }
    let times: Vec<f64> = events.iter().map(|e| e["t"].as_f64().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "in time order");
    agrees_with_the_summary(&summary, &events);
    // the reference firmware's log is its own events
    let log = std::fs::read_to_string(dir.join("firmware.log")).unwrap();
    let first = log.lines().next().unwrap_or_default();
    assert!(
        first.ends_with(
            "firmware: reference firmware started (in the rig's process: its own events follow)"
        ),
        "{log}"
    );
    assert!(log.contains("firmware: connected to the Robotat"), "{log}");
    assert!(log.contains("firmware: pose reply timed out"), "{log}");
}

/// The timeline says what the summary and the verdict say: as many lane departures and
/// divergences, the verdict last with its cause.
fn agrees_with_the_summary(summary: &Value, events: &[Value]) {
    assert_eq!(
        of_kind(events, "lane_departure_entered").len() as u64,
        summary["lane_departures"].as_u64().unwrap(),
        "lane departures"
    );
    let divergences = summary["divergences"].as_array().map_or(0, Vec::len);
    assert_eq!(of_kind(events, "divergence_started").len(), divergences);
    let last = events.last().expect("events");
    assert_eq!(last["kind"], "verdict");
    let text = last["text"].as_str().unwrap();
    assert!(
        text.contains(summary["verdict"].as_str().unwrap())
            && text.contains(summary["cause"].as_str().unwrap()),
        "{text} against {summary}"
    );
    assert_eq!(of_kind(events, "run_ended").len(), 1);
    assert_eq!(events[0]["kind"], "firmware_started");
}

/// Sets the page's viewport to `width` × `height` CSS pixels.
fn viewport(b: &Browser, width: i64, height: i64) {
    let mut size = (width, height);
    for _ in 0..3 {
        b.post(
            "window/rect",
            serde_json::json!({"width": size.0, "height": size.1}),
        );
        let inner = b.js("return [window.innerWidth, window.innerHeight];");
        let (w, h) = (inner[0].as_i64().unwrap(), inner[1].as_i64().unwrap());
        if (w, h) == (width, height) {
            return;
        }
        size = (size.0 + width - w, size.1 + height - h);
    }
    let inner = b.js("return [window.innerWidth, window.innerHeight];");
    assert_eq!(inner[0].as_i64(), Some(width), "viewport {inner}");
}

/// The smallest text on the page as rendered (CSS pixels): HTML text by its computed size,
/// SVG text by its size times the drawing's scale; with what it says.
const SMALLEST_TEXT: &str = "let small = [1e9, ''];\
 const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);\
 while (walker.nextNode()) { const n = walker.currentNode; const e = n.parentElement;\
   if (!n.textContent.trim() || !e || e.closest('title,script,style')) continue;\
   const r = e.getBoundingClientRect(); if (r.width === 0 && r.height === 0) continue;\
   if (getComputedStyle(e).display === 'none') continue;\
   let size = parseFloat(getComputedStyle(e).fontSize);\
   const svg = e.closest('svg');\
   if (svg) { const vb = svg.viewBox.baseVal; size *= svg.getBoundingClientRect().width / vb.width; }\
   if (size < small[0]) small = [size, n.textContent.trim().slice(0, 40)]; }\
 return small;";

#[test]
fn the_report_marks_a_clicked_event_and_reads_at_every_size() {
    if !browser_available() {
        return;
    }
    let dir = scratch("report-browser");
    let (summary, events) = run("fixtures/scenarios/faulted-route1.toml", &[], &dir);
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for outside in ["src=\"http", "href=\"http", "<link", "<script src", "url("] {
        assert!(!html.contains(outside), "self-contained: found `{outside}`");
    }
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("report-events");
    let path = std::fs::canonicalize(dir.join("report.html")).unwrap();
    browser.open(&format!("file://{}", path.display()));
    browser.wait_for(
        "the verdict",
        "return document.getElementById('verdict').dataset.verdict;",
        Duration::from_secs(10),
    );
    let listed = browser.js("return document.querySelectorAll('#events li').length;");
    assert_eq!(
        listed.as_u64(),
        Some(events.len().min(2000) as u64),
        "every event listed"
    );
    // the stall in words at its time
    let stall = browser.js(
        "const li = document.querySelector('#events li[data-kind=mocap_stall_started]');\
         return li && [li.querySelector('.t').textContent, li.querySelector('.text').textContent];",
    );
    let t = of_kind(&events, "mocap_stall_started")[0]["t"]
        .as_f64()
        .unwrap();
    assert_eq!(stall[0], format!("{t:.3} s"), "{stall}");
    assert!(
        stall[1].as_str().unwrap().contains("mocap stalled"),
        "{stall}"
    );
    let fault = browser.js(
        "const li = document.querySelector('#events li[data-kind=fault_injected] .text');\
         return li && li.textContent;",
    );
    assert!(
        fault.as_str().is_some_and(|f| f.ends_with("(fault)")),
        "{fault}"
    );
    // a click marks the instant on every panel over run time and on the map
    let marked = browser.js(
        "document.querySelector('#events li[data-kind=mocap_stall_started]').click();\
         const panels = JSON.parse(document.getElementById('errors-plot').dataset.panels);\
         const lines = [...document.querySelectorAll('#errors-plot svg line.instant')];\
         const ring = document.querySelector('#route-plot svg circle.instant');\
         return {panels, xs: lines.map(l => +l.getAttribute('x1')),\
                 ring: ring && [+ring.getAttribute('cx'), +ring.getAttribute('cy')],\
                 frame: document.getElementById('route-plot').dataset.frame};",
    );
    let panels = marked["panels"].as_array().unwrap();
    let time_panels: Vec<&Value> = panels.iter().filter(|p| p["time"] == true).collect();
    let xs = marked["xs"].as_array().unwrap();
    assert_eq!(
        xs.len(),
        time_panels.len(),
        "a line on each panel over time: {marked}"
    );
    for (p, x) in time_panels.iter().zip(xs) {
        let (px0, px1) = (p["px0"].as_f64().unwrap(), p["px1"].as_f64().unwrap());
        let (v0, v1) = (p["v0"].as_f64().unwrap(), p["v1"].as_f64().unwrap());
        assert_eq!(v0, 0.0, "run time from 0 s");
        let end = summary["duration_s"].as_f64().unwrap();
        assert!((v1 - end).abs() < 0.1, "to the run's end {end}: {v1}");
        let want = px0 + t / v1 * (px1 - px0);
        assert!(
            (x.as_f64().unwrap() - want).abs() < 1.0,
            "{x} against {want}"
        );
    }
    // the ring where the robot truly was then (trace.jsonl), on the map's frame
    let frame: Vec<f64> = marked["frame"]
        .as_str()
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let trace = std::fs::read_to_string(dir.join("trace.jsonl")).unwrap();
    let pose = trace
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .min_by(|a, b| {
            let d = |s: &Value| (s["t"].as_f64().unwrap() - t).abs();
            d(a).total_cmp(&d(b))
        })
        .unwrap()["pose"]
        .clone();
    let (x, y) = (pose[0].as_f64().unwrap(), pose[1].as_f64().unwrap());
    let ring = marked["ring"].as_array().expect("a ring on the map");
    let (cx, cy) = (frame[0] + x * frame[2], frame[1] - y * frame[2]);
    assert!(
        (ring[0].as_f64().unwrap() - cx).hypot(ring[1].as_f64().unwrap() - cy) < 0.1 * frame[2],
        "the ring within 0.1 m of the robot then: {ring:?} against ({cx}, {cy})"
    );
    // the heading error in degrees beside radians, with a hint
    let heading = browser
        .js("const e = document.getElementById('heading-error'); return e && e.textContent;");
    assert!(
        heading
            .as_str()
            .is_some_and(|h| h.contains(" rad / ") && h.contains('°')),
        "{heading}"
    );
    for (w, h) in [(390, 844), (1024, 700), (1400, 1000)] {
        viewport(&browser, w, h);
        let small = browser.js(SMALLEST_TEXT);
        assert!(
            small[0].as_f64().unwrap() >= 11.9,
            "at {w}×{h} the smallest text is {small}"
        );
        let overflow =
            browser.js("return document.documentElement.scrollWidth - window.innerWidth;");
        assert!(
            overflow.as_f64().unwrap() <= 1.0,
            "at {w}×{h} the page scrolls sideways by {overflow} px (the plots scroll, not the page)"
        );
        let map = browser.js(
            "const r = document.querySelector('#route-plot svg').getBoundingClientRect(); return [r.width, r.height];",
        );
        assert!(
            map[1].as_f64().unwrap() > 300.0,
            "the map shown at {w}×{h}: {map}"
        );
        browser.screenshot(&format!("report-{w}x{h}.png"));
    }
    let errors = browser.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:?}");
}

#[test]
fn a_lane_departure_is_listed_and_agrees_with_the_summary() {
    let dir = scratch("report-departures");
    // the estimate faces backwards: the robot leaves its lane, then the route (lost)
    let (summary, events) = run("fixtures/demos/wrong-marker-offset.toml", &[], &dir);
    let departures = summary["lane_departures"].as_u64().unwrap();
    assert!(departures > 0, "this run leaves its lane: {summary}");
    let first = of_kind(&events, "lane_departure_entered")[0];
    assert!(
        first["text"]
            .as_str()
            .unwrap()
            .starts_with("left its lane at ("),
        "{first}"
    );
    agrees_with_the_summary(&summary, &events);
    assert_eq!(summary["verdict"], "lost");
    let off = of_kind(&events, "off_route_entered")[0]["t"]
        .as_f64()
        .unwrap();
    let at = summary["verdict_at_s"].as_f64().unwrap();
    assert!(
        (off - at).abs() < 1e-6,
        "off the route when the verdict says: {off} against {at}"
    );
    let diverged = of_kind(&events, "divergence_started")[0]["t"]
        .as_f64()
        .unwrap();
    let start = summary["divergences"][0]["start_s"].as_f64().unwrap();
    assert!(
        (diverged - start).abs() < 1e-6,
        "{diverged} against {start}"
    );
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("data-kind=\"lane_departure_entered\""));
}

#[test]
fn a_fleets_events_name_their_robots_and_end_with_the_runs_verdict() {
    let dir = scratch("report-fleet");
    let (summary, events) = run("fixtures/scenarios/reforma-convoy.toml", &[], &dir);
    let robots: Vec<&str> = summary["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["robot"].as_str().unwrap())
        .collect();
    assert!(robots.len() > 1, "{summary}");
    for robot in &robots {
        let own: Vec<&Value> = events.iter().filter(|e| e["robot"] == *robot).collect();
        assert_eq!(own[0]["kind"], "firmware_started", "{robot}: {own:?}");
        assert_eq!(
            own.iter().filter(|e| e["kind"] == "verdict").count(),
            1,
            "{robot}'s own verdict"
        );
    }
    let last = events.last().unwrap();
    assert_eq!(last["kind"], "verdict");
    assert!(last.get("robot").is_none(), "the run's own: {last}");
    assert!(
        last["text"]
            .as_str()
            .unwrap()
            .contains(summary["verdict"].as_str().unwrap()),
        "{last}"
    );
}

#[test]
fn a_live_observer_is_handed_each_timeline_event_as_it_happens() {
    use hil_runner::model::observer::StepObserver;
    use hil_runner::model::timeline::{EventKind, RunEvent};
    use hil_runner::Scenario;
    // (step time, event) as the observer was handed them
    let seen: std::sync::Arc<Mutex<Vec<(f64, RunEvent)>>> = Default::default();
    let observer = {
        let seen = seen.clone();
        StepObserver::new(move |step, events| {
            let mut seen = seen.lock().unwrap();
            seen.extend(events.iter().map(|e| (step.t, e.clone())));
        })
    };
    let scenario = Scenario::load(root().join("fixtures/scenarios/faulted-route1.toml"))
        .unwrap()
        .progress(false)
        .observe(observer);
    let output = scenario.run_full().unwrap();
    let seen = std::mem::take(&mut *seen.lock().unwrap());
    // what only the finished run knows is not handed over live
    let known_at_the_end = [
        EventKind::FirmwareStarted,
        EventKind::RunEnded,
        EventKind::Verdict,
        EventKind::ExpectationMet,
        EventKind::ExpectationFailed,
        EventKind::FirmwareCrashed,
        EventKind::FirmwareExited,
        EventKind::FirmwareHung,
    ];
    let timeline: Vec<RunEvent> = output
        .events()
        .into_iter()
        .filter(|e| !known_at_the_end.contains(&e.kind))
        .collect();
    assert!(
        seen.iter().any(|(_, e)| e.kind == EventKind::FaultInjected),
        "the faults live: {seen:#?}"
    );
    assert!(
        seen.iter()
            .any(|(_, e)| e.kind == EventKind::MocapStallStarted),
        "the stall live: {seen:#?}"
    );
    let mut live: Vec<RunEvent> = seen.iter().map(|(_, e)| e.clone()).collect();
    live.sort_by(|a, b| a.t.total_cmp(&b.t));
    let round = |e: &RunEvent| (format!("{:.6}", e.t), e.kind, e.text.clone());
    assert_eq!(
        live.iter().map(round).collect::<Vec<_>>(),
        timeline.iter().map(round).collect::<Vec<_>>(),
        "the live events are the timeline's"
    );
    for (at, e) in &seen {
        assert!(
            e.t <= at + 1e-9,
            "handed over at {at} s, not before its own time: {e:?}"
        );
    }
}
