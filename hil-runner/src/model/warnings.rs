//! The warnings of a run (`summary.json`'s `warnings`): what a student should know before
//! reading its figures, even when it passed. Each rule is a pure function over the run's
//! figures, with its threshold a named constant (also in hil-runner's README, "Outputs"):
//! - [`FeedLead::warning`]: the feed outpacing the robot — the last waypoint fed more than
//!   [`FEED_AHEAD_WARN_M`] ahead of the robot's progress along the route for more than
//!   [`FEED_AHEAD_WARN_S`];
//! - [`near_limits`]: on a passing run, a figure within [`NEAR_LIMIT_FRACTION`] of its
//!   assertion's limit;
//! - [`lane_departures`]: lane departures on a passing run;
//! - [`network_defaulted`]: the scenario did not say `network.profile` and the run modelled a
//!   Wi-Fi link all the same (an ESP32's firmware: modem sleep). A defaulted ideal network is
//!   no warning: it adds nothing to the run (every shipped fleet and search demo runs the
//!   reference firmware so), and `network` in the summary names it.
//!
//! The feeder's rate ([`crate::model::feeder::rate_warning`]) and the host's jitter on the
//! real clock ([`crate::model::summary::CommandGaps::warning`]) are warnings too.

use crate::model::summary::AssertionResult;

/// The last waypoint fed this far ahead of the robot's progress along the route (m): a metre,
/// a goal far enough ahead for a firmware steering at it to cut corners (the reference
/// firmware, top speed 0.5 m/s, fed at 0.7 m/s falls 1.6–2.2 m behind on route1–3); no run of
/// the shipped scenarios at a 0.2–0.5 m/s feed comes near it.
pub const FEED_AHEAD_WARN_M: f64 = 1.0;
/// …for longer than this (s): a corner's slow-down is shorter.
pub const FEED_AHEAD_WARN_S: f64 = 2.0;
/// A figure nearer its limit than this fraction of the limit is nearly at it.
pub const NEAR_LIMIT_FRACTION: f64 = 0.1;

/// How far the fed waypoints ran ahead of the robot's progress along the route over a run:
/// fed one metrics sample at a time by the [`crate::model::verdict::Judge`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FeedLead {
    /// More than [`FEED_AHEAD_WARN_M`] ahead since.
    ahead_since: Option<f64>,
    /// The longest stretch more than [`FEED_AHEAD_WARN_M`] ahead: its start and length (s).
    longest: Option<(f64, f64)>,
    /// The most it was ahead (m).
    most_m: f64,
}

impl FeedLead {
    /// At `t` the last waypoint fed was `lead_m` ahead of the robot's progress along the route,
    /// or `None`: the robot was off the route, where its progress is not its pace (a stretch
    /// ahead ends there).
    pub fn sample(&mut self, t: f64, lead_m: Option<f64>) {
        let Some(lead_m) = lead_m else {
            self.ahead_since = None;
            return;
        };
        self.most_m = self.most_m.max(lead_m);
        if lead_m > FEED_AHEAD_WARN_M {
            let since = *self.ahead_since.get_or_insert(t);
            if self.longest.map_or(true, |(_, s)| t - since > s) {
                self.longest = Some((since, t - since));
            }
        } else {
            self.ahead_since = None;
        }
    }

    /// The warning when the feed outpaced the robot (more than [`FEED_AHEAD_WARN_M`] ahead for
    /// more than [`FEED_AHEAD_WARN_S`]), naming the feed rate and the robot's mean speed.
    pub fn warning(&self, feed_speed_m_s: f64, achieved_m_s: Option<f64>) -> Option<String> {
        let (since, stretch) = self.longest.filter(|(_, s)| *s > FEED_AHEAD_WARN_S)?;
        let achieved = achieved_m_s.map_or("unknown".into(), |v| format!("{v:.2} m/s"));
        Some(format!(
            "the feed outpaced the robot: waypoints fed at {feed_speed_m_s:.2} m/s, the robot's \
             mean speed {achieved}; the last waypoint fed was more than {FEED_AHEAD_WARN_M:.1} m \
             ahead of its progress along the route for {stretch:.1} s from t = {since:.1} s (at \
             most {:.2} m): the firmware steers for a goal far ahead and may cut corners — feed \
             no faster than its top speed (`feed_speed`)",
            self.most_m
        ))
    }
}

/// On a passing run, every assertion whose figure came within [`NEAR_LIMIT_FRACTION`] of its
/// limit: above 90 % of a maximum, below 110 % of a minimum (`min_…`). `completed` and the
/// console's assertions (with a `detail`) are yes or no, never near.
pub fn near_limits(assertions: &[AssertionResult], passed: bool) -> Vec<String> {
    if !passed {
        return Vec::new();
    }
    assertions
        .iter()
        .filter(|a| a.ok && a.detail.is_none() && a.name != "completed")
        .filter(|a| {
            if a.name.starts_with("min_") {
                a.value < a.limit * (1.0 + NEAR_LIMIT_FRACTION)
            } else {
                a.value > a.limit * (1.0 - NEAR_LIMIT_FRACTION)
            }
        })
        .map(|a| {
            format!(
                "assertion {} nearly reached: {:.4} against the limit {:.4} (within {:.0} %)",
                a.name,
                a.value,
                a.limit,
                NEAR_LIMIT_FRACTION * 100.0
            )
        })
        .collect()
}

/// On a passing run with lane departures: how many, and when the first was.
pub fn lane_departures(count: u64, first_s: Option<f64>, passed: bool) -> Option<String> {
    let first = first_s.filter(|_| passed && count > 0)?;
    Some(format!(
        "{count} lane departure{} on a passing run, the first at t = {first:.1} s",
        if count == 1 { "" } else { "s" }
    ))
}

/// When the scenario did not choose `network.profile` (`chosen`) and the default it got
/// (`network`, as the summary names it) delays packets: every profile but `ideal` (and `bench`,
/// the ESP32's own radio, no model).
pub fn network_defaulted(chosen: bool, network: &str) -> Option<String> {
    (!chosen && network != "ideal" && network != "bench").then(|| {
        format!(
            "network.profile not set: the run modelled the default for a firmware on an ESP32, \
             {network} (its packets wait for the station to wake); say network.profile to choose \
             it (ideal: no Wi-Fi delays)"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assertion(name: &str, ok: bool, value: f64, limit: f64) -> AssertionResult {
        AssertionResult {
            name: name.into(),
            ok,
            value,
            limit,
            detail: None,
        }
    }

    #[test]
    fn a_feed_ahead_for_long_enough_is_a_warning_naming_both_speeds() {
        // 1.2 m ahead from t = 1 s to t = 3 s: exactly 2 s is not more than it
        let mut lead = FeedLead::default();
        for i in 0..=200 {
            let t = f64::from(i) * 0.02;
            let ahead = if (1.0..=3.0).contains(&t) { 1.2 } else { 0.2 };
            lead.sample(t, Some(ahead));
        }
        assert_eq!(lead.warning(0.7, Some(0.47)), None, "{lead:?}");
        // then 1.5 m ahead from t = 5 s to 8 s: the longest stretch, the most ahead
        for i in 250..=450 {
            let t = f64::from(i) * 0.02;
            let ahead = if (5.0..=8.0).contains(&t) { 1.5 } else { 0.8 };
            lead.sample(t, Some(ahead));
        }
        let w = lead.warning(0.7, Some(0.47)).expect("a warning");
        for part in [
            "waypoints fed at 0.70 m/s",
            "mean speed 0.47 m/s",
            "more than 1.0 m ahead",
            "for 3.0 s from t = 5.0 s",
            "at most 1.50 m",
        ] {
            assert!(w.contains(part), "{part}: {w}");
        }
        // exactly the distance is not ahead of it
        let mut lead = FeedLead::default();
        for i in 0..500 {
            lead.sample(f64::from(i) * 0.02, Some(FEED_AHEAD_WARN_M));
        }
        assert_eq!(lead.warning(0.7, None), None);
        // off the route a second in the middle: two stretches of 1.5 s, neither long enough
        let mut lead = FeedLead::default();
        for i in 0..=200 {
            let t = f64::from(i) * 0.02;
            let off_route = (1.5..2.5).contains(&t);
            lead.sample(t, (!off_route).then_some(1.2));
        }
        assert_eq!(lead.warning(0.7, None), None, "{lead:?}");
    }

    #[test]
    fn a_figure_within_a_tenth_of_its_limit_on_a_passing_run_is_a_warning() {
        let assertions = [
            assertion("max_cross_track_m", true, 0.095, 0.1),
            assertion("mean_cross_track_m", true, 0.089, 0.1),
            assertion("min_mean_cross_track_m", true, 0.105, 0.1),
            assertion("completed", true, 1.0, 1.0),
            AssertionResult::console("expect".into(), true, 1.0, 1.0, "seen".into()),
        ];
        let w = near_limits(&assertions, true);
        assert_eq!(w.len(), 2, "{w:?}");
        assert_eq!(
            w[0],
            "assertion max_cross_track_m nearly reached: 0.0950 against the limit 0.1000 (within 10 %)"
        );
        assert!(
            w[1].starts_with("assertion min_mean_cross_track_m"),
            "{w:?}"
        );
        // a failed run's figures are its verdict's business
        assert!(near_limits(&assertions, false).is_empty());
        // no departures allowed and none made: nothing near
        assert!(near_limits(&[assertion("max_lane_departures", true, 0.0, 0.0)], true).is_empty());
    }

    #[test]
    fn lane_departures_and_a_defaulted_network_are_warnings() {
        assert_eq!(
            lane_departures(2, Some(4.21), true).as_deref(),
            Some("2 lane departures on a passing run, the first at t = 4.2 s")
        );
        assert_eq!(
            lane_departures(1, Some(4.0), true).as_deref(),
            Some("1 lane departure on a passing run, the first at t = 4.0 s")
        );
        assert_eq!(lane_departures(2, Some(4.2), false), None);
        assert_eq!(lane_departures(0, None, true), None);
        let w = network_defaulted(false, "esp32-modem-sleep").unwrap();
        assert!(
            w.starts_with(
                "network.profile not set: the run modelled the default for a firmware on an ESP32, esp32-modem-sleep"
            ),
            "{w}"
        );
        assert_eq!(network_defaulted(true, "esp32-modem-sleep"), None);
        assert_eq!(network_defaulted(false, "ideal"), None);
        assert_eq!(network_defaulted(false, "bench"), None);
    }
}
