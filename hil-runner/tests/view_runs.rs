//! Runs side by side in a real browser (Debian's headless Chromium over WebDriver):
//! `hil-runner view runs/` lists the run directories found (verdict, scenario, firmware, date,
//! figures; sortable) and overlays the ones picked; `hil-runner view A B` overlays A and B
//! at once: both paths on one map in their own colour and line style, both cross-track
//! errors on one timeline. Three quick virtual-clock runs are made with the binary.
//!
//! Without Chromium (scripts/setup installs it) the browser tests say so and skip, except
//! under CI.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

use serde_json::Value;

mod common;
use common::browser::{browser_available, serve_view, Browser};
use common::{hil_runner, scratch};

static BROWSER: Mutex<()> = Mutex::new(());

/// `runs/` with three run directories: route1 at seeds 1 and 2, and route2.
fn runs() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("view-runs").join("runs");
        for (name, args) in [
            (
                "route1-seed1",
                ["fixtures/scenarios/route1.toml", "--seed", "1"],
            ),
            (
                "route1-seed2",
                ["fixtures/scenarios/route1.toml", "--seed", "2"],
            ),
            ("route2", ["fixtures/scenarios/route2.toml", "--seed", "1"]),
        ] {
            let out = dir.join(name);
            let mut all = vec!["run"];
            all.extend(args);
            all.extend(["-q", "--out", out.to_str().unwrap()]);
            let o = hil_runner(&all);
            assert!(matches!(o.status.code(), Some(0 | 1)), "{name}: {o:?}");
            assert!(out.join("summary.json").is_file(), "{name}");
        }
        dir
    })
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn num(v: &Value) -> f64 {
    v.as_f64()
        .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
        .unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The index's rows as the page shows them: each row's cells' text.
fn rows(b: &Browser) -> Vec<Vec<String>> {
    let v = b.js(
        "return [...document.querySelectorAll('#runs tbody tr')].map((tr) => \
                  [...tr.cells].map((td) => td.textContent));",
    );
    serde_json::from_value(v).unwrap()
}

/// Waits for `n` run paths on the map, seeks to the end and returns, for each, its run's id,
/// point count, colour and dash pattern.
fn overlaid(b: &Browser, n: usize) -> Vec<(String, usize, String, String)> {
    b.wait_for(
        "the overlay",
        &format!(
            "return document.querySelectorAll('#map .run-path').length == {n} && \
             Number(document.getElementById('seek').max) > 100;"
        ),
        Duration::from_secs(20),
    );
    b.js(
        "document.getElementById('play').click(); const s = document.getElementById('seek'); \
          s.value = s.max; s.dispatchEvent(new Event('input'));",
    );
    let v = b.js(
        "return [...document.querySelectorAll('#map .run-path')].map((p) => \
                  [p.dataset.run, p.getAttribute('points').split(' ').length, \
                   p.getAttribute('stroke'), p.getAttribute('stroke-dasharray') || '']);",
    );
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p[0].as_str().unwrap().to_string(),
                num(&p[1]) as usize,
                p[2].as_str().unwrap().to_string(),
                p[3].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn assert_distinct_paths(paths: &[(String, usize, String, String)]) {
    for (run, points, _, _) in paths {
        assert!(*points > 50, "run {run}: its path drawn: {paths:?}");
    }
    assert_ne!(paths[0].2, paths[1].2, "distinct colours: {paths:?}");
    assert_ne!(paths[0].3, paths[1].3, "distinct line styles: {paths:?}");
}

#[test]
fn the_index_lists_the_runs_sorts_them_and_overlays_the_ones_picked() {
    if !browser_available() {
        return;
    }
    let dir = runs();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-index");
    let (_view, url) = serve_view(&[dir]);
    browser.open(&url);
    browser.wait_for(
        "the index",
        "return document.querySelectorAll('#runs tbody tr').length;",
        Duration::from_secs(10),
    );
    let listed = rows(&browser);
    let names: Vec<&str> = listed.iter().map(|r| r[1].as_str()).collect();
    assert_eq!(names, ["route1-seed1", "route1-seed2", "route2"]);
    for row in &listed {
        let s = summary(&dir.join(&row[1]));
        assert_eq!(row[2], s["verdict"].as_str().unwrap(), "{row:?}");
        assert_eq!(row[3], s["scenario"].as_str().unwrap(), "{row:?}");
        assert_eq!(row[4], s["firmware"].as_str().unwrap(), "{row:?}");
        let date = &row[6];
        assert!(
            date.len() == 20 && date.ends_with(" UTC") && date.starts_with("20"),
            "a date: {row:?}"
        );
        assert_eq!(
            row[8],
            format!("{:.3}", s["cross_track_error_m"]["max"].as_f64().unwrap()),
            "{row:?}"
        );
    }
    // sorted by a column, both ways
    let durations =
        |rows: &[Vec<String>]| -> Vec<f64> { rows.iter().map(|r| r[7].parse().unwrap()).collect() };
    browser.click("#runs th[data-key=duration_s]");
    let up = durations(&rows(&browser));
    assert!(up.windows(2).all(|w| w[0] <= w[1]), "ascending: {up:?}");
    browser.click("#runs th[data-key=duration_s]");
    let down = durations(&rows(&browser));
    assert!(
        down.windows(2).all(|w| w[0] >= w[1]),
        "descending: {down:?}"
    );
    assert_eq!(
        browser.js("return document.querySelector('#runs th[data-key=duration_s]').getAttribute('aria-sort');"),
        "descending"
    );
    browser.screenshot("view-index.png");
    // pick the two route1 runs: the overlay shows both paths
    assert_eq!(
        browser.js("return document.getElementById('overlay-runs').disabled;"),
        true,
        "nothing picked yet"
    );
    for name in ["route1-seed1", "route1-seed2"] {
        let k = rows(&browser).iter().position(|r| r[1] == name).unwrap() + 1;
        browser.click(&format!("#runs tbody tr:nth-child({k}) input"));
    }
    browser.click("#overlay-runs");
    let paths = overlaid(&browser, 2);
    let mut ids: Vec<&str> = paths.iter().map(|p| p.0.as_str()).collect();
    ids.sort();
    assert_eq!(ids, ["0", "1"], "the two route1 runs");
    assert_distinct_paths(&paths);
    let hash = browser.js("return location.hash;");
    let hash = hash.as_str().unwrap();
    assert!(
        hash.starts_with("#runs=0,1") || hash.starts_with("#runs=1,0"),
        "the runs shown are in the address: {hash}"
    );
    let legend = browser.js("return document.getElementById('legend').textContent;");
    for name in ["route1-seed1", "route1-seed2"] {
        assert!(legend.as_str().unwrap().contains(name), "{legend}");
    }
    let series = browser.js("return document.querySelectorAll('#xte-plot .xte-series').length;");
    assert_eq!(series, 2, "both cross-track errors on the one timeline");
    browser.screenshot("view-overlay-picked.png");
    let errors = browser.console_errors();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn view_of_two_run_directories_overlays_them() {
    if !browser_available() {
        return;
    }
    let dir = runs();
    let _one = BROWSER.lock().unwrap_or_else(|p| p.into_inner());
    let browser = Browser::start("view-overlay");
    let (_view, url) = serve_view(&[dir.join("route1-seed1"), dir.join("route2")]);
    browser.open(&url);
    let paths = overlaid(&browser, 2);
    assert_distinct_paths(&paths);
    // each robot where its own run has it at the same run time
    let legend = browser.js("return document.getElementById('legend').textContent;");
    for name in ["route1-seed1: ", "route2: "] {
        assert!(
            legend.as_str().unwrap().contains(name),
            "each run by its directory's name: {legend}"
        );
    }
    let markers = browser.js("return document.querySelectorAll('#map .run-robot').length;");
    assert_eq!(markers, 1, "the second run's robot beside the first's");
    let series = browser.js("return document.querySelectorAll('#xte-plot .xte-series').length;");
    assert_eq!(series, 2);
    browser.screenshot("view-overlay.png");
    let errors = browser.console_errors();
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn view_of_several_runs_names_a_directory_that_is_not_one() {
    let dir = runs();
    let missing = scratch("view-runs-missing");
    let o = hil_runner(&[
        "view",
        dir.join("route2").to_str().unwrap(),
        missing.to_str().unwrap(),
        "--bind",
        "127.0.0.1:0",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{}", missing.join("summary.json").display())),
        "{stderr}"
    );
}

#[test]
fn a_malformed_events_json_is_refused_naming_it() {
    let dir = scratch("view-runs-bad-events");
    for f in ["summary.json", "trace.jsonl"] {
        std::fs::copy(runs().join("route2").join(f), dir.join(f)).unwrap();
    }
    std::fs::write(
        dir.join("events.json"),
        r#"[{"t": 1.0, "text": "no kind"}]"#,
    )
    .unwrap();
    let o = hil_runner(&["view", dir.to_str().unwrap(), "--bind", "127.0.0.1:0"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{}", dir.join("events.json").display()))
            && stderr.contains("missing field `kind`"),
        "{stderr}"
    );
}
