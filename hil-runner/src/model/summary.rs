//! The run summary (`summary.json`) and the assertions checked against it.

use serde::{Deserialize, Serialize};

use crate::model::recorder::EstimateSample;
use crate::model::scenario::Assertions;
use crate::model::verdict::Verdict;
use crate::model::world::ErrorStats;

/// What a run did, as written to `summary.json`. With several robots (`[[robots]]`) the
/// top level is the run's: its verdict the worst robot's (or `collided`), its other figures
/// those of the robot that decided it (`robot`); `robots` holds every robot's own summary
/// and `world` the world's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub scenario: String,
    /// The robot these figures are of (several robots only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Its Robotat rigid body and its address on the lab network (several robots only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agent: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub address: Option<String>,
    pub firmware: String,
    pub clock: String,
    /// The Wi-Fi link between the firmware and the rig the run modelled (`network.profile`:
    /// `ideal`, `esp32-modem-sleep`, `esp32-no-sleep`, on either clock), or `bench`: the
    /// ESP32's own radio.
    #[serde(default)]
    pub network: String,
    pub seed: u64,
    /// Simulated (virtual clock) or elapsed (real clock) run time.
    pub duration_s: f64,
    /// Wall-clock time the run took.
    pub wall_s: f64,
    pub waypoints_sent: usize,
    pub completed: bool,
    pub cross_track_error_m: ErrorStats,
    pub lane_departures: u64,
    /// How the run ended: passed, failed, lost, left_platform, stalled, crashed, hung or
    /// interrupted ([`crate::model::verdict`] has the rules).
    pub verdict: Verdict,
    /// Run time of what decided the verdict (s).
    pub verdict_at_s: f64,
    /// Why, in one sentence.
    pub cause: String,
    /// The firmware's reported estimate (its telemetry) against the true pose at the same
    /// instant, from its first report within 0.2 m of the truth; absent without telemetry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_error_m: Option<MaxMean>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_error_rad: Option<MaxMean>,
    /// The estimate's age: how long before each report the truth was nearest it (median, s;
    /// looked for over the last 0.25 s). A firmware whose estimate is the pose at its last
    /// odometry report shows a control period or so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_lag_s: Option<f64>,
    /// The estimate against the truth at its age: what is left of the errors above when the
    /// age is allowed for (is the filter right, rather than is it current).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate_error_at_lag_m: Option<MaxMean>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_error_at_lag_rad: Option<MaxMean>,
    /// Every stretch of the estimate diverged from the truth while tracked, in order
    /// ([`crate::model::verdict`]: its start, end, worst errors at its age and when).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub divergences: Vec<crate::model::verdict::Divergence>,
    /// The waypoint feed rate (m/s): `feed_speed`, else `speed`.
    #[serde(default)]
    pub feed_speed_m_s: f64,
    /// The robot's achieved mean speed (m/s): the length of its true path from the first
    /// waypoint fed to the run's end, over that time ([`achieved_speed`]); absent before the
    /// first waypoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub achieved_speed_m_s: Option<f64>,
    /// On the real clock: the gaps between the wheel commands the 32U4 received — how far the
    /// host's scheduling moved the firmware's period (on the chip they are tick-exact).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_gaps_s: Option<CommandGaps>,
    /// On the real clock: whether the firmware's process and fake-3pi's serial thread ran
    /// under a real-time policy ([`crate::model::host`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host_scheduling: Option<crate::model::host::HostScheduling>,
    pub mocap: MocapCounts,
    pub serial: SerialCounts,
    pub assertions: Vec<AssertionResult>,
    /// Why the firmware stopped, when it crashed or hung.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub firmware_failure: Option<String>,
    /// The firmware's last console lines, when the run did not pass (also in `firmware.log`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub firmware_log_tail: Vec<String>,
    /// The run was ended early by SIGINT, SIGTERM or SIGHUP.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub interrupted: bool,
    /// The command line that ran it (CLI runs), to reproduce it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<String>,
    /// Every `--set` override, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<String>,
    /// What the run could not do as asked or came near failing, said before its figures are
    /// read: a route denser than the feeder sends ([`crate::model::feeder::rate_warning`]),
    /// the host's jitter ([`CommandGaps::warning`]) and [`crate::model::warnings`]' rules.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Every robot's summary, in the scenario's order (several robots only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<Summary>,
    /// The world's figures: smallest separation, near misses, collisions (several robots).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<crate::model::bodies::WorldFigures>,
}

/// The gaps between consecutive wheel commands (s), as the 32U4 saw them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandGaps {
    pub count: usize,
    pub median: f64,
    pub min: f64,
    pub max: f64,
    /// Gaps more than [`CommandGaps::OFF_S`] away from the median.
    pub off: usize,
}

impl CommandGaps {
    /// A gap this far from the median (s) is the host's doing: a chip's periodic task keeps
    /// its period to the tick, and the 32U4's view of it to the wire's microseconds.
    pub const OFF_S: f64 = 0.002;

    /// Gaps a run needs before the spread says anything of a period.
    pub const ENOUGH: usize = 10;

    /// The warning when the host moved the firmware's period: `wheel commands every 101.4 ms
    /// (median), 96.2–140.4 ms: 12 of 126 gaps more than 2 ms off it — the host's scheduling; a
    /// chip keeps its period to the tick`.
    pub fn warning(&self) -> Option<String> {
        (self.off > 0 && self.count >= CommandGaps::ENOUGH).then(|| {
            format!(
                "wheel commands every {:.1} ms (median), {:.1}–{:.1} ms: {} of {} gaps more than \
                 {:.0} ms off it — the host's scheduling; a chip keeps its period to the tick",
                self.median * 1e3,
                self.min * 1e3,
                self.max * 1e3,
                self.off,
                self.count,
                CommandGaps::OFF_S * 1e3
            )
        })
    }

    /// The gaps between the command times `times` (s, in order); `None` below three commands.
    pub fn of(times: &[f64]) -> Option<CommandGaps> {
        if times.len() < 3 {
            return None;
        }
        let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        let median = gaps[gaps.len() / 2];
        Some(CommandGaps {
            count: gaps.len(),
            median,
            min: gaps[0],
            max: gaps[gaps.len() - 1],
            off: gaps
                .iter()
                .filter(|g| (*g - median).abs() > CommandGaps::OFF_S)
                .count(),
        })
    }
}

/// fake-robotat's view of the run, and the robot's tracking over it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MocapCounts {
    pub requests: u64,
    pub replies: u64,
    pub dropped: u64,
    pub untracked: u64,
    /// Run time of the first untracked answer for the robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_untracked_s: Option<f64>,
    /// The longest stretch from an untracked answer to the next tracked one (s).
    #[serde(default)]
    pub longest_untracked_s: f64,
    /// Untracked answers by what the untracked mode sent: the last tracked pose (`freeze`),
    /// zeros (`zeros`), no reply (`silent`).
    #[serde(default)]
    pub untracked_frozen: u64,
    #[serde(default)]
    pub untracked_zeros: u64,
    #[serde(default)]
    pub untracked_silent: u64,
}

/// fake-3pi's view of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SerialCounts {
    pub commands: u64,
    pub reports: u64,
    pub decode_errors: u64,
}

/// One checked assertion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AssertionResult {
    pub name: String,
    pub ok: bool,
    pub value: f64,
    pub limit: f64,
    /// What was found, in words (console assertions: the line and when it was seen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

impl AssertionResult {
    /// A console assertion ([`crate::model::console`]) with what it found.
    pub fn console(name: String, ok: bool, value: f64, limit: f64, detail: String) -> Self {
        AssertionResult {
            name,
            ok,
            value,
            limit,
            detail: Some(detail),
        }
    }
}

impl Summary {
    /// Every assertion holds.
    pub fn passed(&self) -> bool {
        self.assertions.iter().all(|a| a.ok)
    }

    /// The summary as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("summaries serialise")
    }

    /// A copy with every float rounded to `decimals` and `wall_s` zeroed, for
    /// snapshots that must not move with the last bits or with machine speed.
    pub fn rounded(&self, decimals: i32) -> Summary {
        let r = |v: f64| round(v, decimals);
        let mut s = self.clone();
        s.wall_s = 0.0;
        s.duration_s = r(s.duration_s);
        let e = &mut s.cross_track_error_m;
        (e.max, e.mean, e.p95) = (r(e.max), r(e.mean), r(e.p95));
        s.verdict_at_s = r(s.verdict_at_s);
        for m in [
            &mut s.estimate_error_m,
            &mut s.heading_error_rad,
            &mut s.estimate_error_at_lag_m,
            &mut s.heading_error_at_lag_rad,
        ]
        .into_iter()
        .flatten()
        {
            (m.max, m.mean) = (r(m.max), r(m.mean));
        }
        s.estimate_lag_s = s.estimate_lag_s.map(r);
        for d in &mut s.divergences {
            d.start_s = r(d.start_s);
            d.end_s = d.end_s.map(r);
            d.start_heading_error_rad = r(d.start_heading_error_rad);
            d.start_position_error_m = r(d.start_position_error_m);
            d.worst_heading_error_rad = r(d.worst_heading_error_rad);
            d.worst_heading_error_at_s = r(d.worst_heading_error_at_s);
            d.worst_position_error_m = r(d.worst_position_error_m);
            d.worst_position_error_at_s = r(d.worst_position_error_at_s);
        }
        s.feed_speed_m_s = r(s.feed_speed_m_s);
        s.achieved_speed_m_s = s.achieved_speed_m_s.map(r);
        if let Some(g) = s.command_gaps_s.as_mut() {
            (g.median, g.min, g.max) = (r(g.median), r(g.min), r(g.max));
        }
        s.mocap.first_untracked_s = s.mocap.first_untracked_s.map(r);
        s.mocap.longest_untracked_s = r(s.mocap.longest_untracked_s);
        for a in &mut s.assertions {
            (a.value, a.limit) = (r(a.value), r(a.limit));
        }
        s
    }
}

fn round(v: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (v * f).round() / f
}

/// The mean speed along a sampled true path (m/s): its length over the time it spans; `None`
/// for fewer than two samples or no time between them.
pub fn achieved_speed(path: &[crate::model::world::PathSample]) -> Option<f64> {
    let (first, last) = (path.first()?, path.last()?);
    let span = last.t - first.t;
    if span <= 0.0 {
        return None;
    }
    let length: f64 = path
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum();
    Some(length / span)
}

/// Checks `limits` against a run's figures.
pub fn check(
    limits: &Assertions,
    errors: ErrorStats,
    completed: bool,
    lane_departures: u64,
) -> Vec<AssertionResult> {
    let mut out = Vec::new();
    let mut push = |name: &str, ok: bool, value: f64, limit: f64| {
        out.push(AssertionResult {
            name: name.into(),
            ok,
            value,
            limit,
            detail: None,
        })
    };
    if let Some(limit) = limits.max_cross_track_m {
        push("max_cross_track_m", errors.max <= limit, errors.max, limit);
    }
    if let Some(limit) = limits.mean_cross_track_m {
        push(
            "mean_cross_track_m",
            errors.mean <= limit,
            errors.mean,
            limit,
        );
    }
    if let Some(limit) = limits.min_mean_cross_track_m {
        push(
            "min_mean_cross_track_m",
            errors.mean >= limit,
            errors.mean,
            limit,
        );
    }
    if let Some(want) = limits.completed {
        let v = |b: bool| if b { 1.0 } else { 0.0 };
        push("completed", completed == want, v(completed), v(want));
    }
    if let Some(limit) = limits.max_lane_departures {
        push(
            "max_lane_departures",
            lane_departures <= limit,
            lane_departures as f64,
            limit as f64,
        );
    }
    out
}

/// Max and mean of the estimate's errors: position (m) and heading (rad).
pub fn estimate_stats(samples: &[EstimateSample]) -> Option<(MaxMean, MaxMean)> {
    if samples.is_empty() {
        return None;
    }
    let stats = |f: fn(&EstimateSample) -> f64| max_mean(samples, f);
    Some((
        stats(|s| s.position_error_m),
        stats(|s| s.heading_error_rad),
    ))
}

/// The estimate held against the truth at its own age: the median lag (s), and the max and
/// mean of the errors there, position (m) and heading (rad).
pub fn estimate_at_lag_stats(samples: &[EstimateSample]) -> Option<(f64, MaxMean, MaxMean)> {
    if samples.is_empty() {
        return None;
    }
    let mut lags: Vec<f64> = samples.iter().map(|s| s.lag_s).collect();
    lags.sort_by(f64::total_cmp);
    let stats = |f: fn(&EstimateSample) -> f64| max_mean(samples, f);
    Some((
        lags[lags.len() / 2],
        stats(|s| s.position_error_at_lag_m),
        stats(|s| s.heading_error_at_lag_rad),
    ))
}

/// The max and mean of `f` over `samples` (not empty).
fn max_mean(samples: &[EstimateSample], f: fn(&EstimateSample) -> f64) -> MaxMean {
    MaxMean {
        max: samples.iter().map(f).fold(0.0, f64::max),
        mean: samples.iter().map(f).sum::<f64>() / samples.len() as f64,
    }
}

/// A maximum and a mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MaxMean {
    pub max: f64,
    pub mean: f64,
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use fake_3pi::TruePose;
    use robot_wire::Telemetry;

    use super::*;

    #[test]
    fn command_gaps_count_what_strayed_from_the_median() {
        assert_eq!(
            CommandGaps::of(&[0.0, 0.1]),
            None,
            "two commands, one gap: too few"
        );
        // a late wake (0.305) and the short gap after it (0.395), as delay-until gives them
        let g = CommandGaps::of(&[0.0, 0.1, 0.2, 0.305, 0.4, 0.5]).unwrap();
        assert_eq!(g.count, 5);
        assert_eq!(g.warning(), None, "five gaps say nothing of a period");
        assert!((g.median - 0.1).abs() < 1e-9, "{g:?}");
        assert!(
            (g.min - 0.095).abs() < 1e-9 && (g.max - 0.105).abs() < 1e-9,
            "{g:?}"
        );
        assert_eq!(g.off, 2);
        // within 2 ms is the tick's, not the host's
        let g = CommandGaps::of(&[0.0, 0.1, 0.2019, 0.3, 0.4]).unwrap();
        assert_eq!(g.off, 0, "{g:?}");
        let times: Vec<f64> = (0..12).map(|k| f64::from(k) * 0.1).chain([1.205]).collect();
        let g = CommandGaps::of(&times).unwrap();
        assert_eq!(
            g.warning().as_deref(),
            Some(
                "wheel commands every 100.0 ms (median), 100.0–105.0 ms: 1 of 12 gaps more than \
                 2 ms off it — the host's scheduling; a chip keeps its period to the tick"
            )
        );
    }
    use crate::model::feeder::RouteFeeder;
    use crate::model::recorder::Recorder;
    use crate::model::scenario::Scenario;
    use crate::model::setup::Setup;
    use crate::model::trace::TraceStep;

    #[test]
    fn achieved_speed_is_path_length_over_time() {
        use crate::model::world::PathSample;
        let at = |t: f64, x: f64| PathSample {
            t,
            x,
            y: 0.0,
            cross_track_m: 0.0,
        };
        assert_eq!(achieved_speed(&[]), None);
        assert_eq!(achieved_speed(&[at(1.0, 0.0)]), None);
        // 0.3 m out and 0.1 m back in 2 s, with a stop: 0.2 m/s
        let path = [at(0.0, 0.0), at(1.0, 0.3), at(1.5, 0.3), at(2.0, 0.2)];
        let v = achieved_speed(&path).unwrap();
        assert!((v - 0.2).abs() < 1e-12, "{v}");
    }

    #[test]
    fn assertions_compare_against_limits() {
        let limits = Assertions {
            max_cross_track_m: Some(0.1),
            mean_cross_track_m: Some(0.05),
            completed: Some(true),
            max_lane_departures: Some(0),
            ..Assertions::default()
        };
        let errors = ErrorStats {
            max: 0.12,
            mean: 0.03,
            p95: 0.08,
        };
        let r = check(&limits, errors, true, 1);
        let ok: Vec<(&str, bool)> = r.iter().map(|a| (a.name.as_str(), a.ok)).collect();
        assert_eq!(
            ok,
            [
                ("max_cross_track_m", false),
                ("mean_cross_track_m", true),
                ("completed", true),
                ("max_lane_departures", false)
            ]
        );
    }

    #[test]
    fn an_estimate_that_is_the_truth_100_ms_old_has_that_age_and_no_error_at_it() {
        let no_files =
            |p: &std::path::Path, _| Err(std::io::Error::other(format!("{}", p.display())));
        let setup = Setup::resolve_with(&Scenario::builtin("route1").unwrap(), &no_files).unwrap();
        let feeder = RouteFeeder::new(&setup.route, setup.feed_speed);
        let mut recorder = Recorder::new(&setup);
        // the robot drives along x at 0.5 m/s; every 100 ms it reports where it was 100 ms ago
        let truth = |t: f64| TruePose {
            x: 0.5 * t,
            y: 0.2,
            theta: 0.0,
        };
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let telemetry = (k % 10 == 0 && k >= 10).then(|| {
                let then = truth(t - 0.1);
                Telemetry {
                    x: then.x,
                    y: then.y,
                    theta_k: 0.0,
                    xg: 0.0,
                    yg: 0.0,
                }
            });
            let step = TraceStep {
                t,
                telemetry,
                ..TraceStep::default()
            };
            recorder.end_step(
                &setup.track,
                Duration::from_secs_f64(t),
                step,
                truth(t),
                &feeder,
            );
        }
        let samples = recorder.finish().estimate;
        assert_eq!(samples.len(), 29);
        let (now, _) = estimate_stats(&samples).unwrap();
        assert!((now.mean - 0.05).abs() < 1e-9, "0.1 s at 0.5 m/s: {now:?}");
        let (lag, at_lag, heading) = estimate_at_lag_stats(&samples).unwrap();
        assert!((lag - 0.1).abs() < 1e-9, "{lag}");
        assert!(at_lag.max < 1e-9 && heading.max < 1e-12, "{at_lag:?}");
    }
}
