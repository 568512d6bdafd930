//! The verdict's rules on made-up runs: each rule, the order of the causes, and how
//! [`decide`] weighs a signal, a firmware's failure (by its kind), a stop and the assertions.

use robot_wire::wrap_angle;

use super::*;

/// A straight route along x from (−1, 0) to (1, 0), points 0.1 m apart.
fn route() -> Vec<(f64, f64)> {
    (0..=20).map(|i| (-1.0 + 0.1 * f64::from(i), 0.0)).collect()
}

fn judge() -> Judge {
    Judge::new(VerdictRules::default(), &route())
}

/// The estimate `estimate` against `truth`, the same at the estimate's age (no lag).
fn sample(estimate: (f64, f64, f64), truth: (f64, f64, f64)) -> EstimateSample {
    let position = (estimate.0 - truth.0).hypot(estimate.1 - truth.1);
    let heading = wrap_angle(estimate.2 - truth.2).abs();
    EstimateSample {
        t: 0.0,
        x: estimate.0,
        y: estimate.1,
        theta: estimate.2,
        position_error_m: position,
        heading_error_rad: heading,
        lag_s: 0.0,
        position_error_at_lag_m: position,
        heading_error_at_lag_rad: heading,
    }
}

/// The firmware reports `estimate` at `t`, the truth being `truth`.
fn estimate(j: &mut Judge, t: f64, estimate: (f64, f64, f64), truth: (f64, f64, f64)) {
    j.estimate(t, &sample(estimate, truth));
}

/// Samples every 20 ms from `t0` to `t1` at `pos(t)`, fed `fed` points; the first verdict.
fn drive(
    j: &mut Judge,
    t0: f64,
    t1: f64,
    fed: usize,
    pos: impl Fn(f64) -> (f64, f64),
) -> Option<VerdictReport> {
    let mut t = t0;
    while t <= t1 + 1e-9 {
        let (x, y) = pos(t);
        if let Some(v) = j.sample(t, (x, y), y.abs(), fed) {
            return Some(v);
        }
        t += 0.02;
    }
    None
}

#[test]
fn a_robot_following_the_route_gets_no_verdict() {
    let mut j = judge();
    let v = drive(&mut j, 0.0, 8.0, 21, |t| (-1.0 + 0.25 * t, 0.01));
    assert_eq!(v, None);
}

#[test]
fn leaving_the_platform_stops_at_once() {
    let mut j = judge();
    let v = drive(&mut j, 0.0, 30.0, 21, |t| (-1.0, 0.5 * t)).unwrap();
    assert_eq!(v.verdict, Verdict::LeftPlatform);
    // y = 0.5 t passes 2.5 just after t = 5.0
    assert!((v.at_s - 5.02).abs() < 0.03, "{v:?}");
    assert!(
        v.cause.starts_with("left the platform at t = 5.0 s"),
        "{}",
        v.cause
    );
    // half the robot over the edge is still on the platform
    let mut j = judge();
    assert_eq!(j.sample(0.0, (1.99, 2.49), 2.4, 21), None);
    assert!(j.sample(0.0, (2.01, 0.0), 2.4, 21).is_some());
}

#[test]
fn lost_needs_the_whole_window_off_the_route() {
    let rules = VerdictRules::default();
    // 0.6 m off from t = 1 s: lost at 1 s, decided 5 s later
    let mut j = judge();
    let v = drive(&mut j, 0.0, 20.0, 21, |t| {
        (0.0, if t >= 1.0 { 0.6 } else { 0.0 })
    })
    .unwrap();
    assert_eq!(v.verdict, Verdict::Lost);
    assert!((v.at_s - 1.0).abs() < 0.03, "{v:?}");
    assert!(
        v.cause.contains("more than 0.50 m from t = 1.0 s"),
        "{}",
        v.cause
    );
    // off for just under the window, then back: nothing
    let mut j = judge();
    let back = 1.0 + rules.lost_after_s - 0.1;
    let v = drive(&mut j, 0.0, 20.0, 21, |t| {
        (
            -1.0 + 0.1 * t,
            if (1.0..back).contains(&t) { 0.6 } else { 0.0 },
        )
    });
    assert_eq!(v, None);
    // exactly at the distance is not off
    let mut j = judge();
    let v = drive(&mut j, 0.0, 20.0, 21, |t| {
        (-1.0 + 0.1 * t, rules.lost_distance_m)
    });
    assert_eq!(v, None);
}

#[test]
fn a_diverged_estimate_is_named_as_the_cause() {
    let mut j = judge();
    for i in 0..200 {
        let t = f64::from(i) * 0.02;
        j.mocap(t, true, 0.0, 0.0);
        if i % 5 == 0 {
            // good estimate until 1 s, then the heading is off by 3 rad
            let heading = if t >= 1.0 { 3.0 } else { 0.0 };
            estimate(&mut j, t, (0.0, 0.0, heading), (0.0, 0.0, 0.0));
        }
    }
    let v = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap();
    assert_eq!(v.verdict, Verdict::Lost);
    assert!(
        v.cause
            .contains("the estimate diverged while tracked from t = 1.0 s (heading error 3.00 rad / 172° at its start, 3.00 rad / 172° at worst at t = 1.0 s"),
        "{}",
        v.cause
    );
}

#[test]
fn an_estimate_that_never_converged_is_not_divergence() {
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    // the firmware reports zeros before its first pose: 1.8 m off, never within 0.2 m
    for i in 0..20 {
        estimate(
            &mut j,
            f64::from(i) * 0.1,
            (0.0, 0.0, 0.0),
            (-0.45, -1.76, 1.57),
        );
    }
    let v = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap();
    assert!(!v.cause.contains("diverged"), "{}", v.cause);
    assert!(
        v.cause
            .contains("largest cross-track error 1.00 m at t = 4.0 s"),
        "{}",
        v.cause
    );
}

#[test]
fn one_bad_report_is_not_divergence() {
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    estimate(&mut j, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    estimate(&mut j, 0.1, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    estimate(&mut j, 0.2, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    estimate(&mut j, 0.3, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    estimate(&mut j, 0.4, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    // a heading lagging 0.7 rad on a tight curve is not divergence either
    for i in 5..20 {
        estimate(&mut j, f64::from(i) * 0.1, (0.0, 0.0, 0.7), (0.0, 0.0, 0.0));
    }
    let v = drive(&mut j, 1.0, 20.0, 21, |_| (0.0, 1.0)).unwrap();
    assert!(!v.cause.contains("diverged"), "{}", v.cause);
}

#[test]
fn lost_tracking_is_named_with_its_dead_band() {
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 1.5);
    j.mocap(2.5, false, 0.3, 1.95);
    j.mocap(2.6, false, 0.3, 2.0);
    let v = drive(&mut j, 3.0, 20.0, 21, |_| (0.3, 1.0)).unwrap();
    assert_eq!(v.verdict, Verdict::Lost);
    assert!(
        v.cause.contains(
            "tracking lost at t = 2.5 s in the top dead band at (0.30, 1.95) and not regained"
        ),
        "{}",
        v.cause
    );
    // regained: no longer the cause
    let mut j = judge();
    j.mocap(2.5, false, 0.3, -1.95);
    j.mocap(2.7, true, 0.3, -1.9);
    let v = drive(&mut j, 3.0, 20.0, 21, |_| (0.3, 1.0)).unwrap();
    assert!(!v.cause.contains("tracking lost"), "{}", v.cause);
    assert_eq!(
        dead_band(0.0, -1.5),
        "in the bottom dead band at (0.00, -1.50)"
    );
}

#[test]
fn stalled_when_fed_ahead_and_not_moving() {
    let rules = VerdictRules::default();
    // standing at the start with the whole route fed
    let mut j = judge();
    let v = drive(&mut j, 0.0, 30.0, 21, |_| (-1.0, 0.0)).unwrap();
    assert_eq!(v.verdict, Verdict::Stalled);
    assert!((v.at_s - 0.0).abs() < 1e-9, "{v:?}");
    assert!(
        v.cause.starts_with(&format!(
            "no progress along the route for {:.0} s",
            rules.stall_after_s
        )),
        "{}",
        v.cause
    );
    // waiting for waypoints (only the first fed) is not a stall
    let mut j = judge();
    assert_eq!(drive(&mut j, 0.0, 30.0, 1, |_| (-1.0, 0.0)), None);
    // moving slowly but steadily is not a stall
    let mut j = judge();
    assert_eq!(
        drive(&mut j, 0.0, 30.0, 21, |t| (-1.0 + 0.06 * t, 0.0)),
        None
    );
}

/// The stall rule's three thresholds (README, "Verdicts"), each at both sides: waypoints fed
/// 0.3 m beyond the progress, 5 cm of progress, `stall_after_s` of none.
#[test]
fn the_stall_thresholds_at_their_boundaries() {
    let rules = VerdictRules::default();
    // five points fed: to 0.4 m along the route; standing 0.099 m along it is 0.301 m behind
    // (a stall), 0.101 m along is 0.299 m behind (waiting for waypoints, no stall)
    let mut j = judge();
    let v = drive(&mut j, 0.0, 30.0, 5, |_| (-1.0 + 0.099, 0.0)).expect("0.301 m fed ahead");
    assert_eq!(v.verdict, Verdict::Stalled, "{v:?}");
    let mut j = judge();
    assert_eq!(drive(&mut j, 0.0, 30.0, 5, |_| (-1.0 + 0.101, 0.0)), None);
    // decided once stall_after_s has passed, not a sample before
    let mut j = judge();
    let before = rules.stall_after_s - 0.02;
    assert_eq!(drive(&mut j, 0.0, before, 21, |_| (-1.0, 0.0)), None);
    assert!(j
        .sample(rules.stall_after_s, (-1.0, 0.0), 0.0, 21)
        .is_some());
    // creeping 4.9 cm per stall_after_s is a stall; 5.1 cm per stall_after_s is progress
    let creep = |cm: f64| move |t: f64| (-1.0 + cm / 100.0 * t / rules.stall_after_s, 0.0);
    let mut j = judge();
    let v = drive(&mut j, 0.0, 60.0, 21, creep(4.9)).expect("4.9 cm per window");
    assert_eq!(v.verdict, Verdict::Stalled, "{v:?}");
    let mut j = judge();
    assert_eq!(drive(&mut j, 0.0, 60.0, 21, creep(5.1)), None);
}

#[test]
fn names_and_dead_bands_as_the_summary_says_them() {
    assert_eq!(verdict_name(Verdict::LeftPlatform), "left_platform");
    assert_eq!(verdict_name(Verdict::Hung), "hung");
    let away = "away from the dead bands";
    let bands = [
        (1.5, "in the top dead band"),
        (1.3, away),
        (0.0, away),
        (-1.3, away),
        (-1.5, "in the bottom dead band"),
    ];
    for (y, band) in bands {
        assert_eq!(dead_band(0.5, y), format!("{band} at (0.50, {y:.2})"));
    }
}

#[test]
fn decide_weighs_signal_failure_stop_and_assertions() {
    let stop = VerdictReport {
        verdict: Verdict::Lost,
        at_s: 3.0,
        cause: "off".into(),
    };
    let hung = FirmwareFailure::new(FailureKind::Hung, "firmware hung: x");
    let v = decide(Some(&stop), Some(&hung), Some("SIGINT"), None, 9.0);
    assert_eq!(v.verdict, Verdict::Interrupted);
    // the kind decides, not the words: a crash that printed "hung", a silence not named so
    let cases = [
        (
            FailureKind::Hung,
            "no wheel command; its last output:\n  a",
            Verdict::Hung,
        ),
        (
            FailureKind::NeverStarted,
            "silent from the start",
            Verdict::Hung,
        ),
        (
            FailureKind::Crashed,
            "SIGSEGV; its last output:\n  hung",
            Verdict::Crashed,
        ),
        (
            FailureKind::Exited,
            "exit 0, never started",
            Verdict::Crashed,
        ),
    ];
    for (kind, text, verdict) in cases {
        let v = decide(
            Some(&stop),
            Some(&FirmwareFailure::new(kind, text)),
            None,
            None,
            9.0,
        );
        let cause = text.split(';').next().unwrap();
        assert_eq!(
            (v.verdict, v.cause.as_str(), v.at_s),
            (verdict, cause, 9.0),
            "{kind:?}"
        );
    }
    assert_eq!(decide(Some(&stop), None, None, Some("x".into()), 9.0), stop);
    let v = decide(None, None, None, Some("mean too high".into()), 9.0);
    assert_eq!((v.verdict, v.at_s), (Verdict::Failed, 9.0));
    assert_eq!(decide(None, None, None, None, 9.0).verdict, Verdict::Passed);
}

#[test]
fn severity_orders_the_verdicts_of_several_robots() {
    use Verdict::*;
    let order = [
        Passed,
        Failed,
        Stalled,
        Lost,
        LeftPlatform,
        Collided,
        Hung,
        Crashed,
        Interrupted,
    ];
    assert!(
        order.windows(2).all(|w| w[0].severity() < w[1].severity()),
        "{order:?}"
    );
    assert_eq!(Passed.severity(), 0);
}

#[test]
fn an_estimate_is_judged_by_its_difference_from_the_truth_away_from_the_origin() {
    // the first report against a truth at (x0, 2) heading 1 rad, then three reports `off` m off
    let cause = |first: (f64, f64, f64), x0: f64, off: f64| {
        let mut j = judge();
        j.mocap(0.0, true, 0.0, 0.0);
        estimate(&mut j, 0.0, first, (x0, 2.0, 1.0));
        for i in 1..4 {
            estimate(
                &mut j,
                0.1 * f64::from(i),
                (x0 + off, 2.0, 1.0),
                (x0, 2.0, 1.0),
            );
        }
        drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause
    };
    // at the truth: converged, then diverged from the first report off (a sum of the two
    // would never converge; a summed heading would be off from t = 0)
    let c = cause((1.0, 2.0, 1.0), 1.0, 0.5);
    assert!(c.contains("diverged while tracked from t = 0.1 s"), "{c}");
    // exactly CONVERGED_M from the truth is not within it: never converged, never diverged
    let c = cause((CONVERGED_M, 2.0, 1.0), 0.0, 0.5);
    assert!(!c.contains("diverged"), "{c}");
    // exactly DIVERGED_M off is not more than it
    let c = cause((0.0, 2.0, 1.0), 0.0, DIVERGED_M);
    assert!(!c.contains("diverged"), "{c}");
}

#[test]
fn one_report_off_is_not_yet_divergence_and_a_divergence_outlasts_tracking() {
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    estimate(&mut j, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    estimate(&mut j, 0.1, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(!c.contains("diverged"), "{c}");
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    for i in 0..4 {
        let heading = if i == 0 { 0.0 } else { 2.0 };
        estimate(
            &mut j,
            0.1 * f64::from(i),
            (0.0, 0.0, heading),
            (0.0, 0.0, 0.0),
        );
    }
    // tracking lost, the heading still off: the divergence stands
    j.mocap(0.5, false, 0.0, 0.0);
    estimate(&mut j, 0.5, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(c.contains("diverged while tracked from t = 0.1 s"), "{c}");
}

#[test]
fn a_report_exactly_at_the_divergence_limit_neither_counts_nor_clears() {
    // off, off, exactly DIVERGED_M off (neither more than it nor within it), off: three in a row
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    estimate(&mut j, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    for (i, off) in [0.5, 0.5, DIVERGED_M, 0.5].into_iter().enumerate() {
        estimate(
            &mut j,
            0.1 * (i + 1) as f64,
            (off, 0.0, 0.0),
            (0.0, 0.0, 0.0),
        );
    }
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(c.contains("diverged while tracked from t = 0.1 s"), "{c}");
}

/// Tracked, reporting every 0.1 s from `t0` to `t1` (inclusive) an estimate `off(t)` = (heading
/// error rad, position error m) from a truth at the origin, after a first good report at `t0`.
fn reports(j: &mut Judge, t0: f64, t1: f64, off: impl Fn(f64) -> (f64, f64)) {
    j.mocap(t0, true, 0.0, 0.0);
    estimate(j, t0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    let n = ((t1 - t0) / 0.1).round() as i32;
    for i in 1..=n {
        let t = t0 + 0.1 * f64::from(i);
        let (heading, position) = off(t);
        estimate(j, t, (position, 0.0, heading), (0.0, 0.0, 0.0));
    }
}

#[test]
fn one_good_report_in_a_divergence_does_not_end_it() {
    // the heading swings through the truth: off, one good report at 2.0 s, off again
    let mut j = judge();
    reports(&mut j, 0.0, 4.0, |t| {
        if (1.0..1.95).contains(&t) || t > 2.05 {
            (3.0, 0.0)
        } else {
            (0.0, 0.0)
        }
    });
    assert_eq!(j.divergences().len(), 1, "{:?}", j.divergences());
    let d = j.divergences()[0];
    assert!((d.start_s - 1.0).abs() < 1e-9 && d.end_s.is_none(), "{d:?}");
    // within the limits for just under the stated time: still lasting
    let mut j = judge();
    reports(&mut j, 0.0, 2.9, |t| {
        if (1.0..1.95).contains(&t) {
            (3.0, 0.0)
        } else {
            (0.0, 0.0)
        }
    });
    let d = j.divergences()[0];
    assert_eq!(d.end_s, None, "0.9 s of the {RECOVERED_AFTER_S} s: {d:?}");
}

#[test]
fn back_within_the_limits_for_the_stated_time_ends_a_divergence_at_its_first_good_report() {
    let mut j = judge();
    reports(&mut j, 0.0, 3.1, |t| {
        if (1.0..1.95).contains(&t) {
            (3.0, 0.0)
        } else {
            (0.0, 0.0)
        }
    });
    let d = j.divergences()[0];
    let end = d.end_s.expect("ended after 1 s within the limits");
    assert!((end - 2.0).abs() < 1e-9, "{d:?}");
    // a second divergence later is a second episode
    reports(&mut j, 3.2, 6.0, |t| {
        if t > 4.0 {
            (0.0, 0.5)
        } else {
            (0.0, 0.0)
        }
    });
    let ds = j.divergences();
    assert_eq!(ds.len(), 2, "{ds:?}");
    assert!(
        (ds[1].start_s - 4.1).abs() < 1e-9 && ds[1].end_s.is_none(),
        "{ds:?}"
    );
}

#[test]
fn a_divergence_keeps_its_worst_errors_and_when() {
    // heading error rising to 3.1 rad at 1.5 s and falling, position error 0.4 m at 1.2 s
    let mut j = judge();
    reports(&mut j, 0.0, 2.5, |t| {
        if t < 0.95 {
            return (0.0, 0.0);
        }
        let heading = 3.1 - (t - 1.5).abs();
        let position = if (t - 1.2).abs() < 0.05 { 0.4 } else { 0.1 };
        (heading, position)
    });
    let d = j.divergences()[0];
    assert!((d.worst_heading_error_rad - 3.1).abs() < 1e-9, "{d:?}");
    assert!((d.worst_heading_error_at_s - 1.5).abs() < 1e-9, "{d:?}");
    assert!((d.worst_position_error_m - 0.4).abs() < 1e-9, "{d:?}");
    assert!((d.worst_position_error_at_s - 1.2).abs() < 1e-9, "{d:?}");
    let text = d.describe();
    assert!(
        text.starts_with(
            "the estimate diverged while tracked from t = 1.0 s (heading error 2.60 rad / 149° at \
             its start, 3.10 rad / 178° at worst at t = 1.5 s; position error 0.10 m at its start, \
             0.40 m at worst at t = 1.2 s; at the estimate's age)"
        ),
        "{text}"
    );
}

#[test]
fn the_words_of_a_divergence_follow_its_worst_heading() {
    let divergence = |heading: f64, position: f64| {
        let mut j = judge();
        reports(&mut j, 0.0, 1.0, |t| {
            if t > 0.05 {
                (heading, position)
            } else {
                (0.0, 0.0)
            }
        });
        j.divergences()[0]
    };
    let backwards = divergence(3.07, 0.04).meaning();
    assert!(
        backwards.starts_with(
            "the estimate faces backwards (176°) from the start: check the marker offset"
        ),
        "{backwards}"
    );
    // just beyond 150° faces backwards, just within it has turned
    assert!(divergence(FACING_BACKWARDS_RAD + 0.01, 0.0)
        .meaning()
        .contains("faces backwards"));
    let turned = divergence(FACING_BACKWARDS_RAD - 0.01, 0.0).meaning();
    assert!(
        turned.starts_with(
            "the estimate's heading turned 149° from the truth (from 149° at the start): check \
             how the heading is fused"
        ),
        "{turned}"
    );
    // turning backwards from 63° is the heading's fusion, not an offset
    let mut j = judge();
    reports(&mut j, 0.0, 2.0, |t| {
        if t > 0.05 {
            (1.0 + t, 0.0)
        } else {
            (0.0, 0.0)
        }
    });
    let swung = j.divergences()[0].meaning();
    assert!(
        swung.starts_with(
            "the estimate's heading turned 172° from the truth (from 63° at the start)"
        ),
        "{swung}"
    );
    assert!(divergence(0.9, 0.0).meaning().contains("turned 52°"));
    let drifted = divergence(0.1, 0.35).meaning();
    assert!(
        drifted.starts_with("the estimate drifted 0.35 m from the truth with its heading right"),
        "{drifted}"
    );
    assert_eq!(angle(std::f64::consts::PI), "3.14 rad / 180°");
}

#[test]
fn the_estimate_is_judged_at_its_age_not_at_the_instant_it_was_reported() {
    // 0.4 m behind the robot at the same instant (0.1 s old at 4 m/s), 4 mm off at its age
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    for i in 0..30 {
        let s = EstimateSample {
            position_error_m: if i == 0 { 0.0 } else { 0.4 },
            heading_error_rad: 0.0,
            lag_s: 0.1,
            position_error_at_lag_m: 0.004,
            heading_error_at_lag_rad: 0.01,
            ..sample((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        };
        j.estimate(0.1 * f64::from(i), &s);
    }
    assert!(j.divergences().is_empty(), "{:?}", j.divergences());
    // and an estimate right now but facing backwards at its age diverged
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    for i in 0..5 {
        let s = EstimateSample {
            heading_error_at_lag_rad: if i == 0 { 0.0 } else { 3.0 },
            ..sample((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        };
        j.estimate(0.1 * f64::from(i), &s);
    }
    assert_eq!(j.divergences().len(), 1);
}

#[test]
fn the_cause_names_the_divergence_that_led_to_the_verdict() {
    // diverged 1.0–2.0 s, recovered (ended at 2.0 s), off the route from 4.0 s: within the
    // look-back (2 s) it is the cause, with its end
    let lost = |off_route_from: f64| {
        let mut j = judge();
        reports(&mut j, 0.0, off_route_from, |t| {
            if (1.0..1.95).contains(&t) {
                (3.0, 0.0)
            } else {
                (0.0, 0.0)
            }
        });
        drive(&mut j, off_route_from, 30.0, 21, |_| (0.0, 1.0))
            .unwrap()
            .cause
    };
    let c = lost(4.0);
    assert!(
        c.contains(": the estimate diverged while tracked from t = 1.0 s to 2.0 s (heading error 3.00 rad / 172° at its start"),
        "{c}"
    );
    assert!(
        c.contains("the estimate faces backwards (172°) from the start"),
        "{c}"
    );
    // more than the look-back before: not the cause
    let c = lost(4.2);
    assert!(!c.contains("diverged"), "{c}");
    assert!(c.contains("largest cross-track error"), "{c}");
    // two divergences: the one lasting when the robot went off, not the one long over
    let mut j = judge();
    reports(&mut j, 0.0, 8.0, |t| {
        if (1.0..1.95).contains(&t) {
            (3.0, 0.0)
        } else if t > 5.0 {
            (0.0, 0.5)
        } else {
            (0.0, 0.0)
        }
    });
    let c = drive(&mut j, 8.0, 30.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(
        c.contains("from t = 5.1 s (heading error 0.00 rad / 0° at its start, 0.00 rad / 0° at worst at t = 5.1 s; position error 0.50 m at its start, 0.50 m at worst"),
        "{c}"
    );
    assert!(c.contains("the estimate drifted 0.50 m"), "{c}");
}

#[test]
fn the_feed_lead_is_the_fed_route_ahead_of_the_robots_progress() {
    // standing at the start with the whole 2 m route fed: 2 m ahead from the first sample
    let mut j = judge();
    drive(&mut j, 0.0, 3.0, 21, |_| (-1.0, 0.0));
    let w = j.feed_lead().warning(0.7, Some(0.0)).expect("a warning");
    assert!(
        w.contains("for 3.0 s from t = 0.0 s (at most 2.00 m)"),
        "{w}"
    );
    // keeping up with a feed of one point ahead: 0.1 m ahead, no warning
    let mut j = judge();
    let mut t = 0.0_f64;
    while t < 8.0 {
        let x = -1.0 + 0.25 * t;
        let fed = (((x + 1.0) / 0.1).floor() as usize + 2).min(21);
        j.sample(t, (x, 0.0), 0.0, fed);
        t += 0.02;
    }
    assert_eq!(j.feed_lead().warning(0.25, Some(0.25)), None);
}
