//! The verdict of a run and the rules that give it: what went wrong, when, and a cause a student
//! can act on. The [`Judge`] is fed the run as it happens — mocap replies (tracked or not), the
//! firmware's reported estimate against the true pose, and the metrics samples — and ends a run
//! early when the robot leaves the platform, is lost, or stalls.
//!
//! Rules (also in hil-runner's README):
//! - **left_platform**: the robot's centre is more than 0.1 m outside the 3.8 × 4.8 m platform:
//!   the whole robot (97 mm across) is off the canvas (a real robot falls off the table). The
//!   run stops.
//! - **lost**: the cross-track error stays above `lost_distance_m` (default 0.5 m, more than a
//!   two-lane road) for `lost_after_s` (default 5 s). The run stops. The verdict's time is when
//!   the robot went off.
//! - **stalled**: waypoints have been fed at least 0.3 m beyond the robot's progress along the
//!   route, and that progress has not grown by 5 cm for `stall_after_s` (default 10 s). The run stops.
//! - The cause of a departure names, in this order: an estimate that diverged from the truth
//!   while the robot was tracked (the firmware's telemetry, once its position had been within
//!   0.2 m of the truth, more than 0.8 rad or 0.3 m off in three reports in a row:
//!   more than its lag between two odometry reports on the tightest curve); tracking lost
//!   (an untracked mocap reply or none) and not regained since, with the dead band it happened
//!   in; otherwise the largest error.
//! - crashed, hung and interrupted come from the firmware's supervision and the signals; failed
//!   is an assertion that does not hold; passed, everything held.

use serde::{Deserialize, Serialize};

use robot_wire::wrap_angle;

use crate::model::failure::{FailureKind, FirmwareFailure};
use crate::model::scenario::VerdictRules;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Passed,
    Failed,
    Lost,
    LeftPlatform,
    Stalled,
    /// Robots touched more often than `assertions.max_collisions` allows (several robots).
    Collided,
    Crashed,
    Hung,
    Interrupted,
}

impl Verdict {
    /// How bad it is, for the verdict of several robots (the worst robot's): passed, failed,
    /// stalled, lost, left the platform, collided, hung, crashed, interrupted.
    pub fn severity(self) -> u8 {
        match self {
            Verdict::Passed => 0,
            Verdict::Failed => 1,
            Verdict::Stalled => 2,
            Verdict::Lost => 3,
            Verdict::LeftPlatform => 4,
            Verdict::Collided => 5,
            Verdict::Hung => 6,
            Verdict::Crashed => 7,
            Verdict::Interrupted => 8,
        }
    }
}

/// A verdict with when it happened and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerdictReport {
    pub verdict: Verdict,
    /// Run time of what decided it (the robot went off, left, stopped progressing…).
    pub at_s: f64,
    pub cause: String,
}

/// Half the platform's size (x, y), metres.
pub const PLATFORM_HALF: (f64, f64) = (1.9, 2.4);
/// How far beyond the platform's edge the robot's centre must be to have left it.
pub const OFF_PLATFORM_M: f64 = 0.1;
/// The estimate counts from its first report this near the truth (m): a firmware reports zeros
/// before its first pose. The estimate must once come this near before it can diverge; the
/// recorder and the view count and show it from then on.
pub const CONVERGED_M: f64 = 0.2;
const DIVERGED_RAD: f64 = 0.8;
const DIVERGED_M: f64 = 0.3;
/// Progress along the route below this is no progress.
const PROGRESS_STEP_M: f64 = 0.05;
/// Waypoints fed this far beyond the robot's progress: it has somewhere to go.
const FED_AHEAD_M: f64 = 0.3;

/// The run as the judge sees it, fed as it happens.
pub struct Judge {
    rules: VerdictRules,
    /// Cumulative arc length at each route point.
    arc: Vec<f64>,
    points: Vec<(f64, f64)>,
    progress_m: f64,
    progress_at: f64,
    off_since: Option<f64>,
    max_error: (f64, f64),
    tracked: Option<bool>,
    /// Untracked since (t, x, y), until a tracked reply.
    untracked_since: Option<(f64, f64, f64)>,
    converged: bool,
    /// Reports in a row off the truth while tracked, and since when.
    off_reports: u32,
    off_first: Option<(f64, f64, f64)>,
    /// Diverged since (t, heading error, position error), until it is good again.
    diverged_since: Option<(f64, f64, f64)>,
}

impl Judge {
    pub fn new(rules: VerdictRules, route: &[(f64, f64)]) -> Judge {
        let mut arc = Vec::with_capacity(route.len());
        let mut s = 0.0;
        for (i, p) in route.iter().enumerate() {
            if i > 0 {
                let q = route[i - 1];
                s += (p.0 - q.0).hypot(p.1 - q.1);
            }
            arc.push(s);
        }
        Judge {
            rules,
            arc,
            points: route.to_vec(),
            progress_m: 0.0,
            progress_at: 0.0,
            off_since: None,
            max_error: (0.0, 0.0),
            tracked: None,
            untracked_since: None,
            converged: false,
            off_reports: 0,
            off_first: None,
            diverged_since: None,
        }
    }

    /// A pose request's fate at `t`: a reply with the body tracked or not (`Some`), or no
    /// reply because the body is untracked (`Some(false)`); `(x, y)` the true position.
    pub fn mocap(&mut self, t: f64, tracked: bool, x: f64, y: f64) {
        self.tracked = Some(tracked);
        if tracked {
            self.untracked_since = None;
        } else if self.untracked_since.is_none() {
            self.untracked_since = Some((t, x, y));
        }
    }

    /// The firmware reported its estimate `(x, y, θ)`; the truth at that instant is `truth`.
    pub fn estimate(&mut self, t: f64, estimate: (f64, f64, f64), truth: (f64, f64, f64)) {
        let position = (estimate.0 - truth.0).hypot(estimate.1 - truth.1);
        let heading = wrap_angle(estimate.2 - truth.2).abs();
        if position < CONVERGED_M {
            self.converged = true;
        }
        let off = self.converged
            && self.tracked == Some(true)
            && (heading > DIVERGED_RAD || position > DIVERGED_M);
        if off {
            self.off_reports += 1;
            let first = *self.off_first.get_or_insert((t, heading, position));
            if self.off_reports >= 3 && self.diverged_since.is_none() {
                self.diverged_since = Some(first);
            }
        } else if heading < DIVERGED_RAD && position < DIVERGED_M {
            self.off_reports = 0;
            self.off_first = None;
            self.diverged_since = None;
        }
    }

    /// A metrics sample at `t`: the true position, its cross-track error, and how many route
    /// points have been fed. Returns the verdict that ends the run, if any.
    pub fn sample(
        &mut self,
        t: f64,
        (x, y): (f64, f64),
        cross_track_m: f64,
        fed: usize,
    ) -> Option<VerdictReport> {
        if cross_track_m > self.max_error.0 {
            self.max_error = (cross_track_m, t);
        }
        if x.abs() > PLATFORM_HALF.0 + OFF_PLATFORM_M || y.abs() > PLATFORM_HALF.1 + OFF_PLATFORM_M
        {
            return Some(VerdictReport {
                verdict: Verdict::LeftPlatform,
                at_s: t,
                cause: format!(
                    "left the platform at t = {t:.1} s at ({x:.2}, {y:.2}){}",
                    self.why(t)
                ),
            });
        }
        if cross_track_m > self.rules.lost_distance_m {
            let since = *self.off_since.get_or_insert(t);
            if t - since >= self.rules.lost_after_s {
                return Some(VerdictReport {
                    verdict: Verdict::Lost,
                    at_s: since,
                    cause: format!(
                        "off the route by more than {:.2} m from t = {since:.1} s and not back within {:.0} s{}",
                        self.rules.lost_distance_m,
                        self.rules.lost_after_s,
                        self.why(since)
                    ),
                });
            }
        } else {
            self.off_since = None;
        }
        let progress = self.progress(x, y);
        if progress >= self.progress_m + PROGRESS_STEP_M {
            self.progress_m = progress;
            self.progress_at = t;
        }
        let fed_to = fed
            .checked_sub(1)
            .and_then(|i| self.arc.get(i))
            .copied()
            .unwrap_or(0.0);
        let waiting = fed_to > self.progress_m + FED_AHEAD_M;
        if !waiting {
            // nothing fed ahead: the robot waits for waypoints, the stall clock does not run
            self.progress_at = t;
        }
        if waiting && t - self.progress_at >= self.rules.stall_after_s {
            return Some(VerdictReport {
                verdict: Verdict::Stalled,
                at_s: self.progress_at,
                cause: format!(
                    "no progress along the route for {:.0} s from t = {:.1} s at ({x:.2}, {y:.2}), {:.1} m along it, with waypoints fed to {fed_to:.1} m{}",
                    t - self.progress_at,
                    self.progress_at,
                    self.progress_m,
                    self.why(self.progress_at)
                ),
            });
        }
        None
    }

    /// Why the robot went wrong around `t`, as a clause to append ("; …"), or nothing.
    fn why(&self, t: f64) -> String {
        let diverged = self
            .diverged_since
            .filter(|d| d.0 <= t + self.rules.lost_after_s);
        let untracked = self.untracked_since.filter(|u| u.0 <= t + 1.0);
        match (diverged, untracked) {
            (Some((at, heading, position)), u) if u.map_or(true, |u| at <= u.0) => format!(
                ": the estimate diverged while tracked at t = {at:.1} s (heading error {heading:.2} rad, position error {position:.2} m)"
            ),
            (_, Some((at, x, y))) => format!(
                ": tracking lost at t = {at:.1} s {} and not regained",
                dead_band(x, y)
            ),
            _ => format!(
                " (largest cross-track error {:.2} m at t = {:.1} s)",
                self.max_error.0, self.max_error.1
            ),
        }
    }

    /// Arc length of the robot's projection on the route, searched near its last progress so a
    /// route that comes back close to itself does not make it jump.
    fn progress(&self, x: f64, y: f64) -> f64 {
        let mut best = (f64::INFINITY, self.progress_m);
        for i in 1..self.points.len() {
            let (s0, s1) = (self.arc[i - 1], self.arc[i]);
            if s1 < self.progress_m - 0.5 || s0 > self.progress_m + 1.5 {
                continue;
            }
            let (a, b) = (self.points[i - 1], self.points[i]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let u = if len2 > 0.0 {
                (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = (a.0 + u * dx - x).hypot(a.1 + u * dy - y);
            if d < best.0 {
                best = (d, s0 + u * (s1 - s0));
            }
        }
        best.1
    }
}

/// Where on the platform a dead zone is: the mocap's dead bands lie along the top and bottom edges.
pub fn dead_band(x: f64, y: f64) -> String {
    let band = if y >= PLATFORM_HALF.1 - 1.0 {
        "in the top dead band"
    } else if y <= -(PLATFORM_HALF.1 - 1.0) {
        "in the bottom dead band"
    } else {
        "away from the dead bands"
    };
    format!("{band} at ({x:.2}, {y:.2})")
}

/// The verdict of a finished run, from what stopped it (if anything), the firmware's failure
/// (its kind: hung and never started are `hung`, crashed and exited `crashed`), a signal and
/// the assertions, in that order of weight.
pub fn decide(
    stopped: Option<&VerdictReport>,
    failure: Option<&FirmwareFailure>,
    interrupted: Option<&str>,
    failed_assertion: Option<String>,
    duration_s: f64,
) -> VerdictReport {
    if let Some(signal) = interrupted {
        return VerdictReport {
            verdict: Verdict::Interrupted,
            at_s: duration_s,
            cause: format!("interrupted by {signal} at t = {duration_s:.1} s"),
        };
    }
    if let Some(failure) = failure {
        let text = &failure.text;
        let first_line = text.lines().next().unwrap_or(text);
        let first_line = first_line.split("; its last output").next().unwrap_or("");
        return VerdictReport {
            verdict: match failure.kind {
                FailureKind::Hung | FailureKind::NeverStarted => Verdict::Hung,
                FailureKind::Crashed | FailureKind::Exited => Verdict::Crashed,
            },
            at_s: duration_s,
            cause: first_line.trim().to_string(),
        };
    }
    if let Some(stop) = stopped {
        return stop.clone();
    }
    match failed_assertion {
        Some(what) => VerdictReport {
            verdict: Verdict::Failed,
            at_s: duration_s,
            cause: what,
        },
        None => VerdictReport {
            verdict: Verdict::Passed,
            at_s: duration_s,
            cause: "every assertion holds".into(),
        },
    }
}

/// The verdict's name as `summary.json` spells it.
pub fn verdict_name(v: Verdict) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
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
            v.cause.contains(
                "the estimate diverged while tracked at t = 1.0 s (heading error 3.00 rad"
            ),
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
            v.cause.contains("largest cross-track error 1.00 m"),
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
}
