//! The verdict's rules on made-up runs: each rule, the order of the causes, and how
//! [`decide`] weighs a signal, a firmware's failure (by its kind), a stop and the assertions.

use super::*;

/// A straight route along x from (−1, 0) to (1, 0), points 0.1 m apart.
fn route() -> Vec<(f64, f64)> {
    (0..=20).map(|i| (-1.0 + 0.1 * f64::from(i), 0.0)).collect()
}

fn judge() -> Judge {
    Judge::new(VerdictRules::default(), &route())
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
            j.estimate(t, (0.0, 0.0, heading), (0.0, 0.0, 0.0));
        }
    }
    let v = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap();
    assert_eq!(v.verdict, Verdict::Lost);
    assert!(
        v.cause
            .contains("the estimate diverged while tracked at t = 1.0 s (heading error 3.00 rad"),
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
        j.estimate(f64::from(i) * 0.1, (0.0, 0.0, 0.0), (-0.45, -1.76, 1.57));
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
    j.estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    j.estimate(0.1, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    j.estimate(0.2, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    j.estimate(0.3, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    j.estimate(0.4, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    // a heading lagging 0.7 rad on a tight curve is not divergence either
    for i in 5..20 {
        j.estimate(f64::from(i) * 0.1, (0.0, 0.0, 0.7), (0.0, 0.0, 0.0));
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
        j.estimate(0.0, first, (x0, 2.0, 1.0));
        for i in 1..4 {
            j.estimate(0.1 * f64::from(i), (x0 + off, 2.0, 1.0), (x0, 2.0, 1.0));
        }
        drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause
    };
    // at the truth: converged, then diverged from the first report off (a sum of the two
    // would never converge; a summed heading would be off from t = 0)
    let c = cause((1.0, 2.0, 1.0), 1.0, 0.5);
    assert!(c.contains("diverged while tracked at t = 0.1 s"), "{c}");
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
    j.estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    j.estimate(0.1, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(!c.contains("diverged"), "{c}");
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    for i in 0..4 {
        let heading = if i == 0 { 0.0 } else { 2.0 };
        j.estimate(0.1 * f64::from(i), (0.0, 0.0, heading), (0.0, 0.0, 0.0));
    }
    // tracking lost, the heading still off: the divergence stands
    j.mocap(0.5, false, 0.0, 0.0);
    j.estimate(0.5, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0));
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(c.contains("diverged while tracked at t = 0.1 s"), "{c}");
}

#[test]
fn a_report_exactly_at_the_divergence_limit_neither_counts_nor_clears() {
    // off, off, exactly DIVERGED_M off (neither more than it nor within it), off: three in a row
    let mut j = judge();
    j.mocap(0.0, true, 0.0, 0.0);
    j.estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0));
    for (i, off) in [0.5, 0.5, DIVERGED_M, 0.5].into_iter().enumerate() {
        j.estimate(0.1 * (i + 1) as f64, (off, 0.0, 0.0), (0.0, 0.0, 0.0));
    }
    let c = drive(&mut j, 4.0, 20.0, 21, |_| (0.0, 1.0)).unwrap().cause;
    assert!(c.contains("diverged while tracked at t = 0.1 s"), "{c}");
}
