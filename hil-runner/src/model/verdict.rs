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
//!   while the robot was tracked; tracking lost (an untracked mocap reply or none) and not
//!   regained since, with the dead band it happened in; otherwise the largest error.
//! - A **divergence** ([`Divergence`]) is judged on the estimate against the truth at the
//!   estimate's age (the instant it is for, [`EstimateSample`]'s `…_at_lag` figures, as the
//!   summary's `estimate_error_at_lag_m`), not at the instant it was reported: a firmware's
//!   estimate a control period old is not wrong, only old. It starts, once the estimate's
//!   position had been within 0.2 m of the truth, with the first of three reports in a row more
//!   than 0.8 rad or 0.3 m off while the robot was tracked (more than its lag between two
//!   odometry reports on the tightest curve). It ends only when the estimate has been within
//!   both limits for [`RECOVERED_AFTER_S`] (1.0 s: ten telemetry reports at the reference
//!   firmware's 10 Hz, longer than a heading swinging through the truth stays near it, so a
//!   good report or two in the middle of a divergence does not end it); its end is the first
//!   of those good reports. A report exactly at a limit neither counts nor clears.
//! - The cause names the divergence that led to the verdict: the first one still open at the
//!   verdict's time or ended at most [`CAUSE_LOOK_BACK_S`] before it (2 s: the recovery's 1 s
//!   and the second a robot at 0.5 m/s needs to come back 0.5 m), if it began before tracking
//!   was lost; with its start (and end), its heading and position errors at the estimate's
//!   age at its start and at their worst (and when), radians beside degrees, and what it
//!   means ([`Divergence::meaning`]).
//! - crashed, hung and interrupted come from the firmware's supervision and the signals; failed
//!   is an assertion that does not hold; passed, everything held.

use serde::{Deserialize, Serialize};

use crate::model::failure::{FailureKind, FirmwareFailure};
use crate::model::recorder::EstimateSample;
use crate::model::scenario::VerdictRules;
use crate::model::warnings::FeedLead;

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
/// The estimate is off when its heading is more than this off the truth at its age (rad)…
pub const DIVERGED_RAD: f64 = 0.8;
/// …or its position more than this (m).
pub const DIVERGED_M: f64 = 0.3;
/// Reports off in a row that start a divergence.
const DIVERGED_REPORTS: u32 = 3;
/// A divergence ends once the estimate has been within its limits this long (s).
pub const RECOVERED_AFTER_S: f64 = 1.0;
/// A divergence that ended at most this long before the verdict's time still explains it (s).
pub const CAUSE_LOOK_BACK_S: f64 = 2.0;
/// A heading error beyond this (150°) is an estimate facing backwards (rad).
pub const FACING_BACKWARDS_RAD: f64 = 150.0 * std::f64::consts::PI / 180.0;
/// Progress along the route below this is no progress.
const PROGRESS_STEP_M: f64 = 0.05;
/// Waypoints fed this far beyond the robot's progress: it has somewhere to go.
const FED_AHEAD_M: f64 = 0.3;

/// One stretch of the estimate diverged from the truth while tracked: from the first of the
/// reports that started it to the first of the good reports that ended it, with its errors at
/// the estimate's age at its start and at their worst, and when they were reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Divergence {
    pub start_s: f64,
    /// `None` while it lasts (at the run's end: it never ended).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
    /// The errors of the report that started it.
    pub start_heading_error_rad: f64,
    pub start_position_error_m: f64,
    pub worst_heading_error_rad: f64,
    pub worst_heading_error_at_s: f64,
    pub worst_position_error_m: f64,
    pub worst_position_error_at_s: f64,
}

impl Divergence {
    fn starting(t: f64, heading_rad: f64, position_m: f64) -> Divergence {
        Divergence {
            start_s: t,
            end_s: None,
            start_heading_error_rad: heading_rad,
            start_position_error_m: position_m,
            worst_heading_error_rad: heading_rad,
            worst_heading_error_at_s: t,
            worst_position_error_m: position_m,
            worst_position_error_at_s: t,
        }
    }

    /// Takes in a report off the truth at `t`.
    fn report(&mut self, t: f64, heading_rad: f64, position_m: f64) {
        if heading_rad > self.worst_heading_error_rad {
            (self.worst_heading_error_rad, self.worst_heading_error_at_s) = (heading_rad, t);
        }
        if position_m > self.worst_position_error_m {
            (self.worst_position_error_m, self.worst_position_error_at_s) = (position_m, t);
        }
    }

    /// The divergence as a cause: `the estimate diverged while tracked from t = 7.4 s (heading
    /// error 3.01 rad / 172° at its start, 3.07 rad / 176° at worst at t = 7.9 s; position error
    /// 0.01 m at its start, 0.04 m at worst at t = 7.5 s; at the estimate's age): the estimate
    /// faces backwards (176°): check the marker offset …`.
    pub fn describe(&self) -> String {
        let until = self
            .end_s
            .map_or(String::new(), |end| format!(" to {end:.1} s"));
        format!(
            "the estimate diverged while tracked from t = {:.1} s{until} (heading error {} at its \
             start, {} at worst at t = {:.1} s; position error {:.2} m at its start, {:.2} m at \
             worst at t = {:.1} s; at the estimate's age): {}",
            self.start_s,
            angle(self.start_heading_error_rad),
            angle(self.worst_heading_error_rad),
            self.worst_heading_error_at_s,
            self.start_position_error_m,
            self.worst_position_error_m,
            self.worst_position_error_at_s,
            self.meaning()
        )
    }

    /// What the divergence means, by its heading errors: facing backwards from its start
    /// (both more than 150°: a constant offset, the marker offset's), turned (at worst more
    /// than 0.8 rad: the heading's fusion), else a position drifting with the heading right
    /// (the mocap's corrections).
    pub fn meaning(&self) -> String {
        let degrees = self.worst_heading_error_rad.to_degrees();
        if self.start_heading_error_rad > FACING_BACKWARDS_RAD {
            format!(
                "the estimate faces backwards ({degrees:.0}°) from the start: check the marker \
                 offset (firmware.marker_offset_rad against the rigid body's marker yaw offset)"
            )
        } else if self.worst_heading_error_rad > DIVERGED_RAD {
            format!(
                "the estimate's heading turned {degrees:.0}° from the truth (from {:.0}° at the \
                 start): check how the heading is fused (late or stale mocap poses, the mocap \
                 heading's weight against the gyro's, the gyro's sign)",
                self.start_heading_error_rad.to_degrees()
            )
        } else {
            format!(
                "the estimate drifted {:.2} m from the truth with its heading right: check that \
                 the mocap's corrections reach the filter (odometry alone drifts)",
                self.worst_position_error_m
            )
        }
    }
}

/// An angle as causes say it: radians beside degrees, `3.07 rad / 176°`.
pub fn angle(rad: f64) -> String {
    format!("{rad:.2} rad / {:.0}°", rad.to_degrees())
}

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
    /// Reports in a row off the truth while tracked, fewer than start a divergence, and the
    /// divergence they would start.
    off_reports: u32,
    pending: Option<Divergence>,
    /// Every divergence so far, in order; the last may still last (no `end_s`).
    divergences: Vec<Divergence>,
    /// The estimate within its limits since, while a divergence lasts.
    within_since: Option<f64>,
    /// How far the waypoints fed ran ahead of the robot's progress.
    feed_lead: FeedLead,
}

impl Judge {
    pub fn new(rules: VerdictRules, route: &[(f64, f64)]) -> Judge {
        Judge {
            rules,
            arc: arc_lengths(route),
            points: route.to_vec(),
            progress_m: 0.0,
            progress_at: 0.0,
            off_since: None,
            max_error: (0.0, 0.0),
            tracked: None,
            untracked_since: None,
            converged: false,
            off_reports: 0,
            pending: None,
            divergences: Vec::new(),
            within_since: None,
            feed_lead: FeedLead::default(),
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

    /// The firmware reported its estimate at `t`, held against the truth at the same instant
    /// (for convergence) and at its age (for divergence).
    pub fn estimate(&mut self, t: f64, sample: &EstimateSample) {
        let position = sample.position_error_at_lag_m;
        let heading = sample.heading_error_at_lag_rad;
        if sample.position_error_m < CONVERGED_M {
            self.converged = true;
        }
        let within = heading < DIVERGED_RAD && position < DIVERGED_M;
        let off = self.converged
            && self.tracked == Some(true)
            && (heading > DIVERGED_RAD || position > DIVERGED_M);
        if !within {
            self.within_since = None;
        }
        let lasting = self.divergences.last_mut().filter(|d| d.end_s.is_none());
        match lasting {
            Some(d) if off => d.report(t, heading, position),
            Some(d) if within => {
                let since = *self.within_since.get_or_insert(t);
                if t - since >= RECOVERED_AFTER_S {
                    d.end_s = Some(since);
                    self.within_since = None;
                }
            }
            Some(_) => {}
            None if off => {
                self.off_reports += 1;
                self.pending
                    .get_or_insert(Divergence::starting(t, heading, position))
                    .report(t, heading, position);
                if self.off_reports >= DIVERGED_REPORTS {
                    self.divergences.extend(self.pending.take());
                    self.off_reports = 0;
                }
            }
            None if within => {
                self.off_reports = 0;
                self.pending = None;
            }
            None => {}
        }
    }

    /// The robot is off the route by more than the lost rule's distance.
    pub fn off_route(&self) -> bool {
        self.off_since.is_some()
    }

    /// The estimate's position has once been within [`CONVERGED_M`] of the truth.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// Every divergence of the estimate so far, in order.
    pub fn divergences(&self) -> &[Divergence] {
        &self.divergences
    }

    /// How far the waypoints fed ran ahead of the robot's progress along the route.
    pub fn feed_lead(&self) -> FeedLead {
        self.feed_lead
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
        let on_route = cross_track_m <= self.rules.lost_distance_m;
        self.feed_lead
            .sample(t, on_route.then_some(fed_to - self.progress_m));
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

    /// Why the robot went wrong around `t`, as a clause to append ("; …"), or nothing: the
    /// divergence that led to it (the first still lasting or ended at most
    /// [`CAUSE_LOOK_BACK_S`] before `t`) if it began before tracking was lost, else tracking
    /// lost, else the largest error.
    fn why(&self, t: f64) -> String {
        let diverged = self
            .divergences
            .iter()
            .find(|d| d.end_s.map_or(true, |end| end >= t - CAUSE_LOOK_BACK_S));
        let untracked = self.untracked_since.filter(|u| u.0 <= t + 1.0);
        match (diverged, untracked) {
            (Some(d), u) if u.map_or(true, |u| d.start_s <= u.0) => format!(": {}", d.describe()),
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

    /// Arc length of the robot's projection on the route ([`progress_along`]).
    fn progress(&self, x: f64, y: f64) -> f64 {
        progress_along(&self.points, &self.arc, self.progress_m, x, y)
    }
}

/// The cumulative arc length at each point of `route`.
pub fn arc_lengths(route: &[(f64, f64)]) -> Vec<f64> {
    let mut arc = Vec::with_capacity(route.len());
    let mut s = 0.0;
    for (i, p) in route.iter().enumerate() {
        if i > 0 {
            let q = route[i - 1];
            s += (p.0 - q.0).hypot(p.1 - q.1);
        }
        arc.push(s);
    }
    arc
}

/// Arc length of `(x, y)`'s projection on the route (`points`, their arc lengths `arc`),
/// searched near the progress `last` so a route that comes back close to itself does not make
/// it jump.
pub fn progress_along(points: &[(f64, f64)], arc: &[f64], last: f64, x: f64, y: f64) -> f64 {
    let mut best = (f64::INFINITY, last);
    for i in 1..points.len() {
        let (s0, s1) = (arc[i - 1], arc[i]);
        if s1 < last - 0.5 || s0 > last + 1.5 {
            continue;
        }
        let (a, b) = (points[i - 1], points[i]);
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
mod tests;
