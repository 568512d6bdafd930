//! The failures `hil-runner search` found in the reference firmware, kept as
//! scenarios (`fixtures/regressions/`): each failed (`left_platform`) before
//! its fix and must pass now; the one the EKF's heading gate fixes still fails
//! with the gate off, so the gate is what holds it; the route-2 and route-3
//! ones fail again with the published value of the setting that fixed them
//! (`stall-in-an-s-bend` excepted: no setting brings its 1.0 m stop back alone), and the
//! fleet's with the car-following of before (`keep_unseen_neighbours = false`).

use hil_runner::verdict::Verdict;
use rig_tests::{out_dir, root};

fn regression_files() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(root().join("fixtures/regressions"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// `fixtures/regressions/FILE.toml` run with `overrides`, its outputs under `out`.
fn run_regression(file: &str, overrides: &[&str], out: &str) -> hil_runner::Summary {
    let path = root().join(format!("fixtures/regressions/{file}.toml"));
    let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
    hil_runner::Scenario::load_with(&path, &overrides)
        .unwrap()
        .out_dir(out_dir(out))
        .run()
        .unwrap()
}

#[test]
fn every_regression_found_by_search_passes() {
    let files = regression_files();
    assert!(files.len() >= 4, "{files:?}");
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let summary = hil_runner::Scenario::load(&path)
            .unwrap()
            .out_dir(out_dir(&format!("regression-{name}")))
            .run()
            .unwrap();
        assert_eq!(
            summary.verdict,
            Verdict::Passed,
            "{name}: {}",
            summary.cause
        );
        assert!(summary.completed, "{name}: {summary:?}");
    }
}

#[test]
fn without_the_heading_gate_late_mocap_still_throws_the_heading_off() {
    // with the published Robotat client (one request at a time) and no safety stop: asking
    // again after a late reply changes which replies come when (this run then passes without
    // the gate too), and the safety stop turns the fall into a stop (`stalled`)
    let summary = run_regression(
        "late-mocap-heading",
        &[
            "firmware.ekf.heading_gate_rad=0",
            "firmware.robotat_retry_ms=0",
            "firmware.stale_pose_stop_m=0",
            "firmware.ekf.heading_drift_rad_per_m=0",
            "firmware.lead_by_commands=false",
            "firmware.predict_between_reports=false",
            "firmware.refuse_partial_pose=false",
        ],
        "regression-no-heading-gate",
    );
    assert_eq!(summary.verdict, Verdict::LeftPlatform, "{}", summary.cause);
    assert!(
        summary
            .cause
            .contains("the estimate diverged while tracked")
            && summary.cause.contains("heading error"),
        "{}",
        summary.cause
    );
}

/// Each fix of this kind is a setting whose published value brings the failure back —
/// with the field EKF's heading noise, since the heading-drift fix (found later on route 3)
/// alone also keeps these on the platform. `lost-lines-in-a-turn` is not among them any more:
/// since a reply's round trip is timed from the newest request it fits, its drops no longer
/// turn the retries off, the robot is not blind long enough for the lost lines' heading to
/// matter, and it passes with `odometry_catch_up = false` too; the catch-up's effect is held
/// by `firmware/tests/firmware.rs` (`the_motion_of_lost_lines_comes_back_after_a_corrupted_pose`).
#[test]
fn with_the_published_settings_the_route2_and_route3_findings_fail_again() {
    for (file, published) in [
        ("dropped-replies", "firmware.robotat_retry_ms=0"),
        ("stall-after-heading-reset", "firmware.stale_pose_stop_m=0"),
    ] {
        let summary = run_regression(
            file,
            &[
                published,
                "firmware.ekf.heading_drift_rad_per_m=0",
                "firmware.lead_by_commands=false",
                "firmware.predict_between_reports=false",
                "firmware.refuse_partial_pose=false",
            ],
            &format!("regression-{file}-published"),
        );
        assert_eq!(
            summary.verdict,
            Verdict::LeftPlatform,
            "{file} with {published}: {}",
            summary.cause
        );
    }
}

/// The two slow-report findings on route 3: with one controller step per report (the
/// published form) the ticks between reports repeat a command computed on an old pose, and
/// each fails again as it was found.
#[test]
fn with_one_controller_step_per_report_the_slow_report_findings_fail_again() {
    for (file, verdict) in [
        ("slow-reports-at-the-corner", Verdict::LeftPlatform),
        ("slow-reports-into-the-dead-band", Verdict::Stalled),
    ] {
        let summary = run_regression(
            file,
            &["firmware.predict_between_reports=false"],
            &format!("regression-{file}-one-step-per-report"),
        );
        assert_eq!(summary.verdict, verdict, "{file}: {}", summary.cause);
    }
}

/// With one controller step per report (the firmware before the ticks between reports were
/// steered on the carried estimate, which keeps this run's heading within the gate) the gate
/// fires, the run passes, and firmware.log says so.
#[test]
fn the_heading_gate_fires_and_says_so() {
    let dir = out_dir("regression-heading-gate-log");
    let summary = run_regression(
        "late-mocap-heading",
        &["firmware.predict_between_reports=false"],
        "regression-heading-gate-log",
    );
    assert_eq!(summary.verdict, Verdict::Passed, "{}", summary.cause);
    let log = std::fs::read_to_string(dir.join("firmware.log")).unwrap();
    assert!(
        log.contains("firmware: heading reset to the mocap heading"),
        "{log}"
    );
}

#[test]
fn with_the_field_heading_noise_late_replies_weave_again() {
    let summary = run_regression(
        "late-replies-heading-drift",
        &["firmware.ekf.heading_drift_rad_per_m=0"],
        "regression-late-replies-field-ekf",
    );
    assert_eq!(summary.verdict, Verdict::Failed, "{}", summary.cause);
    assert!(
        summary.cause.contains("mean_cross_track_m"),
        "{}",
        summary.cause
    );
}

/// The taxi behind a car whose marker the server of before 2026 answers with zeros: with the
/// car-following of before (`keep_unseen_neighbours = false`: the car forgotten at its first
/// unknown row) it drives into the car again, as the fleet search found it.
#[test]
fn forgetting_an_untracked_neighbour_collides_again() {
    let summary = run_regression(
        "convoy-car-untracked",
        &["firmware.keep_unseen_neighbours=false"],
        "regression-convoy-car-untracked-forgetting",
    );
    assert_eq!(summary.verdict, Verdict::Collided, "{}", summary.cause);
    assert!(
        summary.cause.contains("car and taxi collided"),
        "{}",
        summary.cause
    );
}
