//! The view's page in a real browser (Debian's headless Chromium over WebDriver), on a
//! recorded route1 run: the layout at a desktop, a small window and a phone (the map first
//! and wide, text 12 px or more, one legend), zoom, pan and follow with the view kept in the
//! address's hash, heading arrows, the cross-track plot's ticks, limit and playhead, the
//! seek bar's labels and event ticks, Space, and events that seek the replay to their time.
//! Screenshots go to `target/view-screenshots/`.
//!
//! Without Chromium (scripts/setup installs it) the tests say so and skip, except under CI.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

use serde_json::Value;

mod common;
use common::browser::{browser_available, serve_view, Browser};
use common::{hil_runner, scratch};

/// One browser at a time: two cores.
static BROWSER: Mutex<()> = Mutex::new(());

/// Route1 on the virtual clock, recorded once for this file's tests.
fn route1() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("view-page-route1");
        let o = hil_runner(&[
            "run",
            "fixtures/scenarios/route1.toml",
            "-q",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{o:?}");
        dir
    })
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Waits until the page has its recording (the seek bar's range is set).
fn wait_recording(b: &Browser) -> u64 {
    b.wait_for(
        "the recording",
        "return Number(document.getElementById('seek').max);",
        Duration::from_secs(15),
    )
    .as_u64()
    .unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64()
        .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
        .unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The map's viewBox: x, y, width, height.
fn view_box(b: &Browser) -> [f64; 4] {
    let v = b.js("return document.querySelector('#map svg').getAttribute('viewBox');");
    let n: Vec<f64> = v
        .as_str()
        .unwrap()
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    [n[0], n[1], n[2], n[3]]
}

/// The scale bar's pixels a metre, checked against the map: a metre on the platform, measured
/// on screen between two points the overlay places.
fn scale_bar(b: &Browser) -> f64 {
    let v = b.js(
        "const bar = document.getElementById('scale-bar'); \
         const line = document.getElementById('scale-line').getBoundingClientRect().width; \
         const m = document.getElementById('overlay').getScreenCTM(); \
         const a = new DOMPoint(0, 0).matrixTransform(m), c = new DOMPoint(1, 0).matrixTransform(m); \
         return [Number(bar.dataset.metres), line, Math.hypot(c.x - a.x, c.y - a.y), \
                 document.getElementById('scale-label').textContent];",
    );
    let (metres, line, measured) = (num(&v[0]), num(&v[1]), num(&v[2]));
    assert!(metres > 0.0, "{v}");
    let label = v[3].as_str().unwrap();
    let said = if let Some(cm) = label.strip_suffix(" cm") {
        cm.parse::<f64>().unwrap() / 100.0
    } else {
        label.strip_suffix(" m").unwrap().parse::<f64>().unwrap()
    };
    assert!((said - metres).abs() < 1e-9, "{v}");
    assert!(
        (line / metres - measured).abs() < measured * 0.02 + 0.5,
        "the bar's {line} px for {metres} m against {measured} px a metre on the map"
    );
    measured
}

fn no_console_errors(b: &Browser) {
    let errors = b.console_errors();
    assert!(errors.is_empty(), "console errors: {errors:#?}");
}

#[test]
fn the_page_fits_a_desktop_a_small_window_and_a_phone() {
    if !browser_available() {
        return;
    }
    let dir = route1();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-sizes");
    let (_view, url) = serve_view(&[dir]);
    for (w, h, name) in [
        (1400, 1000, "desktop"),
        (1024, 700, "small-window"),
        (390, 844, "phone"),
    ] {
        browser.set_size(w, h);
        browser.open(&format!("{url}#t=30"));
        browser.js("location.reload();");
        wait_recording(&browser);
        let inner = num(&browser.js("return window.innerWidth;"));
        assert!(
            (inner - f64::from(w)).abs() < 40.0,
            "{name}: the viewport is {inner} px wide, asked {w}"
        );
        let m = browser.js(
            "const r = (id) => document.getElementById(id).getBoundingClientRect(); \
             const map = document.querySelector('#map svg').getBoundingClientRect(); \
             return { mapW: map.width, mapH: map.height, mapTop: map.top, mapLeft: map.left, \
                      mapRight: map.right, sideTop: r('side').top, sideLeft: r('side').left, \
                      page: document.documentElement.scrollWidth, \
                      inner: window.innerWidth };",
        );
        let (map_w, map_h) = (num(&m["mapW"]), num(&m["mapH"]));
        assert!(
            num(&m["page"]) <= num(&m["inner"]) + 1.0,
            "{name}: the page is wider than the window: {m}"
        );
        if w < 960 {
            assert!(
                map_w >= 350.0 && map_h >= 200.0,
                "{name}: the map is {map_w}×{map_h}"
            );
            assert!(
                num(&m["sideTop"]) >= num(&m["mapTop"]) + map_h - 1.0,
                "{name}: the panels below the map: {m}"
            );
        } else {
            assert!(map_w >= 500.0, "{name}: the map is {map_w} px wide");
            assert!(
                num(&m["sideLeft"]) >= num(&m["mapRight"]) - 1.0,
                "{name}: the panels beside the map: {m}"
            );
        }
        // every text of the legend and the side panel 12 px or more
        let small = browser.js(
            "const out = []; \
             for (const e of document.querySelectorAll('#legend *, #side *, #xte-plot text')) { \
               const own = [...e.childNodes].some((n) => n.nodeType === 3 && n.textContent.trim()); \
               if (!own || e.getClientRects().length === 0) continue; \
               const px = parseFloat(getComputedStyle(e).fontSize); \
               if (px < 12) out.push(e.tagName + ' ' + px + ' ' + e.textContent.slice(0, 30)); } \
             return out;",
        );
        assert_eq!(small, Value::Array(vec![]), "{name}: text under 12 px");
        let legends = browser.js("return [document.querySelectorAll('.legend').length, \
                     document.querySelectorAll('#map svg g.legend').length, \
                     document.querySelectorAll('#legend li').length];");
        assert_eq!(legends[0], 1, "{name}: one legend: {legends}");
        assert_eq!(legends[1], 0, "{name}: none inside the map: {legends}");
        assert!(num(&legends[2]) >= 6.0, "{name}: {legends}");
        browser.screenshot(&format!("view-{name}-{w}x{h}.png"));
    }
    no_console_errors(&browser);
}

#[test]
fn zoom_pan_and_follow_change_the_map_and_the_hash_restores_them() {
    if !browser_available() {
        return;
    }
    let dir = route1();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-zoom");
    let (_view, url) = serve_view(&[dir]);
    browser.open(&url);
    wait_recording(&browser);
    browser.click("#play"); // pause
    let whole = view_box(&browser);
    let scale_before = scale_bar(&browser);
    browser.keys("++");
    let zoomed = view_box(&browser);
    let scale_after = scale_bar(&browser);
    assert!(
        (scale_after / scale_before - 2.25).abs() < 0.05,
        "the scale bar follows the zoom: {scale_before} → {scale_after} px a metre"
    );
    assert!(
        (zoomed[2] - whole[2] / 2.25).abs() < 1.0 && (zoomed[3] - whole[3] / 2.25).abs() < 1.0,
        "two `+` zoom 1.5² times: {whole:?} → {zoomed:?}"
    );
    // the wheel zooms further, about the pointer
    browser.js(
        "const s = document.querySelector('#map svg'); const r = s.getBoundingClientRect(); \
         s.dispatchEvent(new WheelEvent('wheel', { deltaY: -300, clientX: r.left + r.width / 2, \
           clientY: r.top + r.height / 2, bubbles: true, cancelable: true }));",
    );
    let wheeled = view_box(&browser);
    assert!(wheeled[2] < zoomed[2] * 0.8, "{zoomed:?} → {wheeled:?}");
    // an arrow pans right
    browser.keys("\u{E014}");
    let panned = view_box(&browser);
    assert!(
        panned[0] > wheeled[0] + wheeled[2] * 0.05,
        "{wheeled:?} → {panned:?}"
    );
    // a drag pans too (pointer actions)
    let before_drag = view_box(&browser);
    browser.post(
        "actions",
        serde_json::json!({ "actions": [{ "type": "pointer", "id": "mouse",
            "parameters": { "pointerType": "mouse" }, "actions": [
            { "type": "pointerMove", "origin": "viewport", "x": 400, "y": 400 },
            { "type": "pointerDown", "button": 0 },
            { "type": "pointerMove", "origin": "viewport", "x": 300, "y": 450, "duration": 100 },
            { "type": "pointerUp", "button": 0 } ] }] }),
    );
    let dragged = view_box(&browser);
    assert!(
        dragged[0] > before_drag[0] && dragged[1] < before_drag[1],
        "dragging left and down moves the view right and up: {before_drag:?} → {dragged:?}"
    );
    // `f` follows the robot: the view's centre is the robot's place on the map
    browser.keys("f");
    let frame = browser.js("const r = document.getElementById('robot'); \
         return [Number(r.dataset.x), Number(r.dataset.y)];");
    let following =
        browser.js("return document.getElementById('follow').getAttribute('aria-pressed');");
    assert_eq!(following, "true", "follow is on");
    let vb = view_box(&browser);
    let (cx, cy) = (vb[0] + vb[2] / 2.0, vb[1] + vb[3] / 2.0);
    let placed = browser.js(&format!(
        "const o = document.getElementById('overlay').transform.baseVal.consolidate().matrix; \
         return [o.a * {x} + o.e, o.d * {y} + o.f];",
        x = num(&frame[0]),
        y = num(&frame[1])
    ));
    // the map's edge may hold the view short of centring a robot near it
    let edge = (vb[0] <= 1.0) || (vb[1] <= 1.0);
    assert!(
        edge || ((num(&placed[0]) - cx).abs() < 2.0 && (num(&placed[1]) - cy).abs() < 2.0),
        "following: centre ({cx}, {cy}), robot at {placed}"
    );
    // seek half way, then the hash holds zoom, centre, follow and time; a reload restores them
    browser.js(
        "const s = document.getElementById('seek'); s.value = Math.floor(s.max / 2); \
         s.dispatchEvent(new Event('input'));",
    );
    let t = num(&browser.js("return document.getElementById('time').dataset.t;"));
    let hash = browser.wait_for(
        "the hash",
        &format!(
            "const h = location.hash; return h.includes('t={t:.2}') && h.includes('f=1') ? h : null;"
        ),
        Duration::from_secs(5),
    );
    let kept = view_box(&browser);
    browser.js("location.reload();");
    wait_recording(&browser);
    let restored = view_box(&browser);
    for k in 0..4 {
        assert!(
            (restored[k] - kept[k]).abs() < 0.5,
            "{hash}: {kept:?} restored as {restored:?}"
        );
    }
    let t2 = num(&browser.js("return document.getElementById('time').dataset.t;"));
    assert!((t2 - t).abs() < 0.006, "{hash}: time {t} restored as {t2}");
    assert_eq!(
        browser.js("return document.getElementById('play').textContent;"),
        "play",
        "a link to a moment opens paused there"
    );
    // `0` shows the whole map again
    browser.keys("0");
    let back = view_box(&browser);
    assert!(
        (back[2] - whole[2]).abs() < 0.5,
        "{whole:?} against {back:?}"
    );
    browser.screenshot("view-zoomed.png");
    no_console_errors(&browser);
}

#[test]
fn the_robot_and_the_estimate_show_their_heading_and_the_plot_the_whole_run() {
    if !browser_available() {
        return;
    }
    let dir = route1();
    let summary = summary(dir);
    let limit = summary["assertions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == "max_cross_track_m")
        .unwrap()["limit"]
        .as_f64()
        .unwrap();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-heading");
    let (_view, url) = serve_view(&[dir]);
    browser.open(&url);
    let frames = wait_recording(&browser);
    browser.click("#play"); // pause
    let seek_to = |i: u64| {
        browser.js(&format!(
            "const s = document.getElementById('seek'); s.value = {i}; \
             s.dispatchEvent(new Event('input'));"
        ));
    };
    seek_to(frames / 3);
    let plot_at = || {
        browser.js("const p = document.getElementById('xte-plot'); \
             return [Number(p.dataset.tmax), \
                     Number(document.getElementById('xte-playhead').getAttribute('x1'))];")
    };
    let third = plot_at();
    // the robot and the estimate: arrows turned to their heading
    let arrows = browser.js(
        "const r = document.getElementById('robot'), e = document.getElementById('estimate'); \
         return [r.getAttribute('transform'), e.getAttribute('transform'), \
                 e.getAttribute('visibility'), e.querySelectorAll('polygon').length, \
                 r.querySelectorAll('polygon.heading').length];",
    );
    for k in 0..2 {
        assert!(
            arrows[k].as_str().unwrap().contains("rotate("),
            "turned to its heading: {arrows}"
        );
    }
    assert_eq!(arrows[2], "visible", "{arrows}");
    assert_eq!(arrows[3], 1, "the estimate is an arrow: {arrows}");
    assert_eq!(arrows[4], 1, "{arrows}");
    // the estimate's trail, dashed, and the true path, solid
    let trails = browser.js(
        "const t = document.getElementById('true-trail'), e = document.getElementById('estimate-trail'); \
         return [t.getAttribute('points').split(' ').length, e.getAttribute('points').split(' ').length, \
                 t.getAttribute('stroke-dasharray'), e.getAttribute('stroke-dasharray')];",
    );
    assert!(num(&trails[0]) > 10.0 && num(&trails[1]) > 10.0, "{trails}");
    assert_eq!(trails[2], Value::Null, "the true path solid: {trails}");
    assert!(trails[3].is_string(), "the estimate dashed: {trails}");
    // the plot: ticks on both axes, the max limit as a labelled line
    let ticks = browser.js(
        "return [document.querySelectorAll('#xte-plot .xtick').length, \
                 document.querySelectorAll('#xte-plot .ytick').length, \
                 document.getElementById('xte-limit-label').textContent];",
    );
    assert!(num(&ticks[0]) >= 3.0 && num(&ticks[1]) >= 3.0, "{ticks}");
    assert_eq!(ticks[2], format!("max limit {limit:.3} m"));
    // the whole run on the time axis: it does not rescale as it plays; the playhead moves
    seek_to(frames * 2 / 3);
    let two_thirds = plot_at();
    let duration = summary["duration_s"].as_f64().unwrap();
    assert!(
        (num(&third[0]) - duration).abs() < 0.06 && third[0] == two_thirds[0],
        "the axis spans the run ({duration} s): {third} then {two_thirds}"
    );
    assert!(
        num(&two_thirds[1]) > num(&third[1]) + 20.0,
        "the playhead moves on: {third} → {two_thirds}"
    );
    // the seek bar: time labels at its start, middle and end
    let labels = browser.js(
        "return ['seek-start', 'seek-mid', 'seek-end'].map((id) => document.getElementById(id).textContent);",
    );
    assert_eq!(labels[0], "0 s");
    assert_eq!(labels[2], format!("{duration:.1} s"));
    // the route's direction arrows along it
    let route_arrows =
        browser.js("return document.querySelectorAll('#route-arrows polygon').length;");
    assert!(num(&route_arrows) > 10.0, "{route_arrows}");
    browser.screenshot("view-heading.png");
    no_console_errors(&browser);
}

#[test]
fn events_json_lists_the_events_and_a_click_seeks_the_replay_to_its_time() {
    if !browser_available() {
        return;
    }
    // a copy of the run (12 s) with its timeline beside it
    let dir = scratch("view-page-events");
    for f in ["summary.json", "trace.jsonl", "report.html"] {
        std::fs::copy(route1().join(f), dir.join(f)).unwrap();
    }
    std::fs::write(
        dir.join("events.json"),
        r#"[{"t": 0.0, "kind": "firmware_started", "text": "the firmware started"},
            {"t": 6.345, "kind": "lane_departure_entered", "text": "left its lane at the roundabout"},
            {"t": 9.5, "kind": "fault_injected", "text": "a bit flipped on the serial line", "robot": "3pi"}]"#,
    )
    .unwrap();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-events");
    let (_view, url) = serve_view(&[&dir]);
    browser.open(&url);
    wait_recording(&browser);
    browser.click("#play"); // pause
    let listed = browser.js(
        "return [...document.querySelectorAll('#events li')].map((li) => \
           [li.dataset.t, li.dataset.kind, li.textContent]);",
    );
    let listed = listed.as_array().unwrap();
    assert_eq!(
        listed.len(),
        3,
        "events.json replaces the trace's: {listed:?}"
    );
    assert_eq!(listed[1][1], "lane_departure_entered");
    assert!(
        listed[2][2]
            .as_str()
            .unwrap()
            .ends_with("3pi: a bit flipped on the serial line"),
        "{listed:?}"
    );
    let ticks = browser.js("return document.querySelectorAll('#seek-ticks i').length;");
    assert_eq!(ticks, 3, "an event tick on the seek bar each");
    let marks = browser.js("return document.querySelectorAll('#xte-plot .event-mark').length;");
    assert_eq!(marks, 3, "and on the cross-track plot");
    // a click on the event: the replay goes to its time
    browser.click("#events li[data-kind=lane_departure_entered]");
    let t = num(&browser.js("return document.getElementById('time').dataset.t;"));
    assert!((t - 6.345).abs() < 1e-9, "the replay's time: {t}");
    let shown = num(&browser.js("return document.getElementById('robot').dataset.t;"));
    assert!(
        shown <= 6.345 + 1e-9 && shown > 6.345 - 0.06,
        "the frame shown: {shown}"
    );
    let future = browser.js(
        "return [...document.querySelectorAll('#events li')].map((li) => li.classList.contains('future'));",
    );
    assert_eq!(future, serde_json::json!([false, false, true]));
    // Space plays, Space pauses
    browser.js("document.activeElement.blur();");
    browser.keys(" ");
    browser.wait_for(
        "playing after Space",
        "return Number(document.getElementById('robot').dataset.t) > 6.6;",
        Duration::from_secs(5),
    );
    browser.keys(" ");
    let paused = num(&browser.js("return document.getElementById('robot').dataset.t;"));
    std::thread::sleep(Duration::from_millis(400));
    let still = num(&browser.js("return document.getElementById('robot').dataset.t;"));
    assert_eq!(paused, still, "paused by the second Space");
    browser.screenshot("view-events.png");
    no_console_errors(&browser);
}

#[test]
fn without_events_json_the_trace_events_are_listed_in_words() {
    if !browser_available() {
        return;
    }
    let dir = scratch("view-page-faulted");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/faulted-route1.toml",
        "-q",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
    let trace = std::fs::read_to_string(dir.join("trace.jsonl")).unwrap();
    // a recording from before the timeline: no events.json
    std::fs::remove_file(dir.join("events.json")).expect("the run wrote events.json");
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-trace-events");
    let (_view, url) = serve_view(&[&dir]);
    browser.open(&url);
    wait_recording(&browser);
    let texts = browser.js(
        "return [...document.querySelectorAll('#events li')].map((li) => li.dataset.kind + ' ' + li.textContent);",
    );
    let texts: Vec<String> = serde_json::from_value(texts).unwrap();
    assert!(
        texts.iter().any(|t| t.starts_with("firmware_connected ")
            && t.ends_with("the firmware connected to the mocap")),
        "{texts:#?}"
    );
    if trace.contains("Fault {") {
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("fault_injected ") && t.contains("3pi: ")),
            "the device's faults in words: {texts:#?}"
        );
        assert!(
            !texts.iter().any(|t| t.contains("Fault {")),
            "no Rust debug text: {texts:#?}"
        );
    }
    no_console_errors(&browser);
}

#[test]
fn a_live_run_links_its_report_when_it_ends_and_a_reload_replays_it() {
    if !browser_available() {
        return;
    }
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-live-end");
    let _turn = realtime_turn::take();
    let out = scratch("view-page-live-end");
    let mut run = test_support::ChildGuard::spawn(
        std::process::Command::new(env!("CARGO_BIN_EXE_hil-runner"))
            .current_dir(common::root())
            .args([
                "run",
                "fixtures/scenarios/route1.toml",
                "--view",
                "127.0.0.1:0",
                "--view-speed",
                "8",
                "--view-keep",
                "-q",
                "--out",
            ])
            .arg(&out)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped()),
    )
    .unwrap();
    let lines = common::browser::lines_of(&mut run);
    let ready =
        common::browser::wait_line(&lines, "view on http://127.0.0.1:", Duration::from_secs(20));
    let url = ready.trim_start_matches("view on ").to_string();
    browser.open(&url);
    let verdict = browser.wait_for(
        "the verdict",
        "return document.getElementById('verdict').dataset.verdict;",
        Duration::from_secs(30),
    );
    let kept =
        common::browser::wait_line(&lines, "view: the run is over;", Duration::from_secs(10));
    assert!(kept.ends_with("serves it until Ctrl-C"), "{kept}");
    assert_eq!(verdict, summary(&out)["verdict"]);
    // the report, linked and served from the run's directory
    let href = browser.js("const a = document.getElementById('report-link'); return a && a.href;");
    let href = href.as_str().expect("a report link").to_string();
    assert_eq!(href, format!("{url}report.html"));
    let report = ureq::get(&href)
        .timeout(Duration::from_secs(10))
        .call()
        .expect("report.html served")
        .into_string()
        .unwrap();
    assert_eq!(
        report,
        std::fs::read_to_string(out.join("report.html")).unwrap()
    );
    // the finished run plays back here: seek bar, and an event seeks it
    let frames = wait_recording(&browser);
    assert!(frames > 100, "{frames}");
    let first = browser
        .js("const li = document.querySelector('#events li'); return li && Number(li.dataset.t);");
    browser.click("#events li");
    let t = num(&browser.js("return document.getElementById('time').dataset.t;"));
    assert!((t - num(&first)).abs() < 1e-9, "{t} against {first}");
    // a reload after the run shows the run
    browser.js("location.reload();");
    let again = wait_recording(&browser);
    assert_eq!(again, frames, "the whole run again");
    browser.wait_for(
        "the verdict after a reload",
        "return document.getElementById('verdict').dataset.verdict || document.getElementById('seek').value < document.getElementById('seek').max;",
        Duration::from_secs(10),
    );
    browser.screenshot("live-ended.png");
    no_console_errors(&browser);
    run.signal(libc::SIGINT).unwrap();
    let status = run.wait_timeout(Duration::from_secs(10)).unwrap();
    assert_eq!(
        status.and_then(|s| s.code()),
        Some(0),
        "the run's exit code, not the signal's"
    );
}
