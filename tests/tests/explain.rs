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
        "distance to the route",
        "position (m)",
        "heading (rad)",
        "true x",
        "fed goal x",
    ] {
        assert!(has(&errors, label), "errors.svg lacks {label:?}");
    }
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
    let _turn = realtime_turn::take();
    // one 50 MB line, then silence: the run is cut short by the hang rule or the duration
    let cmd = r#"exec:sh -c 'head -c 50000000 /dev/zero | tr "\0" x; echo; echo after the flood; sleep 30'"#;
    let dir = out_dir("explain-console");
    let summary = scenario("route1", &["duration=3"])
        .firmware(cmd.parse::<FirmwareTarget>().unwrap())
        .out_dir(&dir)
        .run()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("firmware.log")).unwrap();
    assert!(log.len() < 64 * 1024, "{} bytes", log.len());
    assert!(log.contains("line cut"), "the cut is marked");
    assert!(log.contains("after the flood"), "later lines are kept");
    assert_ne!(summary.verdict, Verdict::Passed);
    assert!(
        summary
            .firmware_log_tail
            .iter()
            .any(|l| l.contains("after the flood")),
        "the tail is in the summary: {:?}",
        summary.firmware_log_tail
    );
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(
        text.len() < 64 * 1024,
        "summary.json is {} bytes",
        text.len()
    );
}
