//! Runs that explain themselves: a robot that gets lost ends the run early
//! with a verdict and a cause naming what went wrong; the summary carries the
//! estimate against the truth and the mocap's tracking; the plots show it; the
//! firmware's console is kept, bounded.

use std::path::Path;

use hil_runner::verdict::Verdict;
use hil_runner::{exit_code, FirmwareTarget};
use quick_xml::events::Event;
use rig_tests::{out_dir, scenario};

/// Every text node of an SVG document (it must parse as XML).
fn svg_texts(path: &Path) -> Vec<String> {
    let xml = std::fs::read_to_string(path).unwrap();
    let mut reader = quick_xml::Reader::from_str(&xml);
    let mut texts = Vec::new();
    loop {
        match reader.read_event() {
            Ok(Event::Text(t)) => texts.push(t.unescape().unwrap().into_owned()),
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("{}: not well-formed: {e}", path.display()),
        }
    }
    texts
}

#[test]
fn a_wrong_marker_offset_ends_lost_naming_the_heading() {
    let dir = out_dir("explain-lost");
    let path = rig_tests::root().join("fixtures/demos/wrong-marker-offset.toml");
    let summary = hil_runner::Scenario::load(path)
        .unwrap()
        .out_dir(&dir)
        .run()
        .unwrap();
    assert_eq!(summary.verdict, Verdict::Lost, "{summary:?}");
    assert!(
        summary
            .cause
            .contains("the estimate diverged while tracked")
            && summary.cause.contains("heading error 3.0"),
        "{}",
        summary.cause
    );
    assert!(
        summary.duration_s < summary.verdict_at_s + 5.5 && summary.duration_s < 20.0,
        "the run ends once the robot has been lost for 5 s, not at 60 s: {summary:?}"
    );
    assert_eq!(
        exit_code(&summary),
        1,
        "a lost robot is an assertion failure"
    );
    let heading = summary.heading_error_rad.unwrap();
    assert!(heading.mean > 2.5, "{heading:?}");
    // the plots show it
    let route = svg_texts(&dir.join("route.svg"));
    let has = |texts: &[String], needle: &str| texts.iter().any(|t| t.contains(needle));
    for label in [
        "mocap dead zone",
        "planned route",
        "true path",
        "firmware's estimate",
        "start",
        "end",
        "largest error",
    ] {
        assert!(has(&route, label), "route.svg lacks {label:?}");
    }
    assert!(
        has(&route, "wrong-marker-offset") && has(&route, "lost") && has(&route, "seed 1"),
        "the title names scenario, seed and verdict: {route:?}"
    );
    let errors = svg_texts(&dir.join("errors.svg"));
    for label in [
        "cross-track error (m)",
        "run time (s)",
        "distance along the route (m)",
        "estimate position error (m)",
        "estimate heading error (°)",
        "run's mean",
    ] {
        assert!(has(&errors, label), "errors.svg lacks {label:?}");
    }
    // the path against a goal fed seconds ahead told the wrong story: the map shows the path
    assert!(!has(&errors, "fed goal"), "errors.svg: {errors:?}");
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(text.contains("\"verdict\": \"lost\""), "{text}");
}

#[test]
fn a_passing_run_says_so_and_compares_the_estimate() {
    let summary = scenario("route1", &["seed=3"]).run().unwrap();
    assert_eq!(summary.verdict, Verdict::Passed);
    assert_eq!(summary.cause, "every assertion holds");
    let e = summary.estimate_error_m.unwrap();
    // the reference firmware's estimate lags the truth by at most one odometry period
    assert!(e.mean > 0.0 && e.max < 0.1, "{e:?}");
    assert_eq!(summary.overrides, ["seed=3"]);
    assert_eq!(summary.mocap.first_untracked_s, None);
}

#[test]
fn a_failed_assertion_names_the_value_and_the_limit() {
    let summary = scenario("route1", &["assertions.mean_cross_track_m=0.001"])
        .run()
        .unwrap();
    assert_eq!(summary.verdict, Verdict::Failed);
    assert!(
        summary
            .cause
            .starts_with("assertion mean_cross_track_m failed:")
            && summary.cause.contains("against the limit 0.001"),
        "{}",
        summary.cause
    );
}

/// A dead zone across route 1's first straight: the robot is untracked
/// while it drives through, and each untracked mode is counted as what it
/// sent.
#[test]
fn untracked_answers_are_counted_by_what_was_sent() {
    for (mode, field) in [("freeze", 0), ("zeros", 1), ("silent", 2)] {
        let summary = scenario(
            "route1",
            &[
                &format!("mocap.untracked=\"{mode}\""),
                "mocap.dead_zones=[{ polygon = [[-0.8, -1.5], [-0.1, -1.5], [-0.1, -1.3], [-0.8, -1.3]] }]",
                "assertions={}",
            ],
        )
        .run()
        .unwrap();
        let m = summary.mocap;
        let counts = [m.untracked_frozen, m.untracked_zeros, m.untracked_silent];
        assert!(counts[field] > 0, "{mode}: {m:?}");
        for (k, c) in counts.iter().enumerate() {
            if k != field {
                assert_eq!(*c, 0, "{mode}: {m:?}");
            }
        }
        // 0.2 m of dead zone at up to 0.7 m/s: a fraction of a second, early in the run
        assert!(
            m.first_untracked_s.is_some_and(|t| t < 3.0),
            "{mode}: {m:?}"
        );
        assert!(
            m.longest_untracked_s > 0.1 && m.longest_untracked_s < 2.0,
            "{mode}: {m:?}"
        );
    }
}

#[test]
fn the_console_is_kept_and_bounded() {
    use hil_runner::model::console::{CONSOLE_LOG_BYTES, MAX_LINE_BYTES};
    let _turn = realtime_turn::take();
    // The README (Reliability) states the two bounds the code holds: one source of the facts.
    let readme = std::fs::read_to_string(rig_tests::root().join("hil-runner/README.md")).unwrap();
    let cut = format!("lines are cut at {MAX_LINE_BYTES} bytes");
    let kept = format!("keeps the first {} MiB of lines", CONSOLE_LOG_BYTES >> 20);
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&cut), "the README does not say {cut:?}");
    assert!(flat.contains(&kept), "the README does not say {kept:?}");
    // one 5000-byte line, then 12 MB of short lines (past the log's limit), then silence: the
    // run is cut short by its duration
    let cmd = r#"exec:sh -c 'head -c 5000 /dev/zero | tr "\0" x; echo; yes 0123456789abcdef | head -c 12000000; echo after the flood; sleep 30'"#;
    let dir = out_dir("explain-console");
    let summary = scenario("route1", &["duration=8"])
        .firmware(cmd.parse::<FirmwareTarget>().unwrap())
        .out_dir(&dir)
        .run()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("firmware.log")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let long = format!(
        "{} …[line cut, {} more bytes]",
        "x".repeat(MAX_LINE_BYTES),
        5000 - MAX_LINE_BYTES
    );
    assert_eq!(
        lines[0], long,
        "the long line is cut at {MAX_LINE_BYTES} bytes"
    );
    assert!(
        lines.iter().all(|l| l.len() <= long.len()),
        "no line longer than the cut one"
    );
    // the first CONSOLE_LOG_BYTES of lines are kept (up to one line short of the limit), then
    // one line says how many more there were
    let footer = lines.last().unwrap();
    let body = log.len() - footer.len() - 1;
    assert!(
        body <= CONSOLE_LOG_BYTES && body + long.len() + 1 > CONSOLE_LOG_BYTES,
        "{body} bytes of lines kept, the limit is {CONSOLE_LOG_BYTES}"
    );
    let more: u64 = footer
        .strip_prefix(&format!(
            "[hil-runner: firmware.log is full at {} MiB; ",
            CONSOLE_LOG_BYTES >> 20
        ))
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no footer counting the lines not kept: {footer:?}"));
    // 12 000 000 bytes of 17-byte lines; the kept ones counted from the log itself
    let short_kept = lines.len() as u64 - 2;
    assert_eq!(more, 12_000_000 / 17 + 1 - short_kept, "{footer}");
    assert!(
        !log.contains("after the flood"),
        "past the limit nothing is kept"
    );
    assert_ne!(summary.verdict, Verdict::Passed);
    // the summary's tail is firmware.log's (README, summary.json): its last kept lines and the
    // line saying how many more there were; the firmware's own last words are in the failure
    let tail = &summary.firmware_log_tail;
    assert_eq!(tail.len(), 20, "{tail:?}");
    assert_eq!(tail[..], lines[lines.len() - 20..], "{tail:?}");
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        text.len() < 64 * 1024,
        "summary.json is {} bytes",
        text.len()
    );
}
