//! What a run leaves, as data: the [`Record`] the loops keep, the finished [`RunOutput`]
//! (summary, record, set-up) and the process exit code of a summary. Writing a run's files is
//! the output layer's ([`crate::out::files`]).

use std::time::Duration;

use crate::model::failure::FirmwareFailure;
use crate::model::recorder::{EstimateSample, Recorded, Tracking, TrackingChange};
use crate::model::scenario::Scenario;
use crate::model::setup::{network_name, Setup};
use crate::model::summary::{self, AssertionResult, MocapCounts, SerialCounts, Summary};
use crate::model::trace::TraceStep;
use crate::model::verdict::{Divergence, VerdictReport};
use crate::model::warnings::{self, FeedLead};
use crate::model::world::Metrics;

/// What one run recorded.
pub struct Record {
    /// Run time at the end (simulated or elapsed).
    pub duration: Duration,
    pub trace: Vec<TraceStep>,
    pub waypoints_sent: usize,
    pub mocap: MocapCounts,
    pub serial: SerialCounts,
    pub metrics: Metrics,
    /// The firmware crashed or hung: how, and its last output.
    pub failure: Option<FirmwareFailure>,
    /// The verdict that ended the run early (left the platform, lost, stalled).
    pub stopped: Option<VerdictReport>,
    /// The firmware's reported estimate against the truth.
    pub estimate: Vec<EstimateSample>,
    pub tracking: Tracking,
    pub tracking_changes: Vec<TrackingChange>,
    /// The estimate's divergences from the truth while tracked ([`crate::model::verdict`]).
    pub divergences: Vec<Divergence>,
    /// How far the feed ran ahead of the robot.
    pub feed_lead: FeedLead,
    /// Every event of the run in words, in time order ([`crate::model::timeline`]); the
    /// finished run's own ([`RunOutput::events`]) come with the summary.
    pub events: Vec<crate::model::timeline::RunEvent>,
    /// When the 32U4 took each wheel command (s), on the real clock: its own clock, the
    /// command's last byte off the wire, not the loop's tick the trace records it at.
    pub command_times: Vec<f64>,
    /// The firmware's console (`firmware.log`), when it has one.
    pub console: Option<String>,
    /// The console's lines with the run time each was seen ([`crate::model::console`]), when it has one.
    pub console_lines: Option<Vec<crate::model::console::ConsoleLine>>,
    /// On the real clock: whether its firmware and serial thread ran real-time.
    pub host_scheduling: Option<crate::model::host::HostScheduling>,
}

impl Record {
    /// A record from what the recorder kept and the run's counters.
    pub fn new(
        duration: Duration,
        recorded: Recorded,
        waypoints_sent: usize,
        mocap: MocapCounts,
        serial: SerialCounts,
        failure: Option<FirmwareFailure>,
    ) -> Record {
        Record {
            duration,
            trace: recorded.trace,
            waypoints_sent,
            mocap,
            serial,
            metrics: recorded.metrics,
            failure,
            stopped: recorded.stopped,
            estimate: recorded.estimate,
            tracking: recorded.tracking,
            tracking_changes: recorded.tracking_changes,
            divergences: recorded.divergences,
            feed_lead: recorded.feed_lead,
            events: recorded.events,
            command_times: Vec::new(),
            console: None,
            console_lines: None,
            host_scheduling: None,
        }
    }
}

/// A finished run: summary, record and the setup it ran.
pub struct RunOutput {
    pub summary: Summary,
    pub record: Record,
    pub setup: Setup,
    /// With several robots: `summary` is the run's, `record` and `setup` those of the robot
    /// that decided its verdict (named in `summary.robot`), and here the other robots'.
    pub others: Vec<RobotRun>,
}

/// One robot of a run with several: its name, summary, record and set-up.
pub struct RobotRun {
    pub name: String,
    pub summary: Summary,
    pub record: Record,
    pub setup: Setup,
}

/// The summary of a run of several robots (`robots`, each with its view of `scenario` and its
/// record; `world`, the world's figures): every robot's own summary, the world's assertion
/// (`max_collisions`) and the verdict of the worst robot — or `collided` when the robots
/// touched more often than allowed and no robot did worse. Its figures are those of the
/// robot that decided the verdict; that robot's index comes back beside it.
pub fn summarise_fleet(
    scenario: &Scenario,
    robots: &[(&crate::model::setup::FleetRobot, &Record)],
    world: &crate::model::bodies::WorldFigures,
    wall_s: f64,
    signal: Option<&'static str>,
) -> (Summary, usize) {
    use crate::model::verdict::Verdict;
    let summaries: Vec<Summary> = robots
        .iter()
        .map(|(robot, record)| {
            let mut s = summarise(&robot.scenario, &robot.setup, record, wall_s, signal);
            s.robot = Some(robot.name.clone());
            s.agent = Some(robot.agent);
            s.address = Some(robot.address.clone());
            if robot.firmware == crate::model::setup::RobotFirmware::Parked {
                // an obstacle: judged by nothing of its own
                s.firmware = "parked".into();
                s.assertions.clear();
                s.verdict = Verdict::Passed;
                s.cause = "parked: no firmware, an obstacle".into();
            }
            s
        })
        .collect();
    let worst = (0..summaries.len())
        .min_by_key(|&i| std::cmp::Reverse(summaries[i].verdict.severity()))
        .expect("a fleet has robots");
    let mut top = summaries[worst].clone();
    top.scenario = scenario.name.clone();
    (top.agent, top.address) = (None, None);
    let mut firmwares: Vec<&str> = Vec::new();
    for s in &summaries {
        if !firmwares.contains(&s.firmware.as_str()) {
            firmwares.push(&s.firmware);
        }
    }
    top.firmware = firmwares.join(", ");
    top.duration_s = summaries.iter().map(|s| s.duration_s).fold(0.0, f64::max);
    let limit = scenario.file.assertions.max_collisions;
    top.assertions.push(AssertionResult {
        name: "max_collisions".into(),
        ok: world.collisions <= limit,
        value: world.collisions as f64,
        limit: limit as f64,
        detail: None,
    });
    let beyond = world.contacts.get(limit as usize);
    if let Some(c) = beyond.filter(|_| top.verdict.severity() < Verdict::Collided.severity()) {
        top.verdict = Verdict::Collided;
        top.verdict_at_s = c.t;
        top.cause = format!(
            "{} and {} collided at ({:.2}, {:.2}) at {:.1} s ({} contact{} against at most {limit})",
            c.robots[0],
            c.robots[1],
            c.x,
            c.y,
            c.t,
            world.collisions,
            if world.collisions == 1 { "" } else { "s" },
        );
    } else if top.verdict != Verdict::Passed {
        let name = top.robot.clone().unwrap_or_default();
        top.cause = format!("{name}: {}", top.cause);
    }
    top.warnings = fleet_warnings(&summaries);
    top.robots = summaries;
    top.world = Some(world.clone());
    (top, worst)
}

/// Every robot's warnings for the top of a fleet's summary, each named by its robots: one line
/// per text, in the order first seen, `taxi, bus: …` when several robots have it.
fn fleet_warnings(summaries: &[Summary]) -> Vec<String> {
    let mut lines: Vec<(Vec<&str>, &str)> = Vec::new();
    for s in summaries {
        let name = s.robot.as_deref().unwrap_or_default();
        for w in &s.warnings {
            match lines.iter_mut().find(|(_, text)| text == w) {
                Some((names, _)) => names.push(name),
                None => lines.push((vec![name], w)),
            }
        }
    }
    lines
        .into_iter()
        .map(|(names, text)| format!("{}: {text}", names.join(", ")))
        .collect()
}

impl RunOutput {
    /// Every robot's name and record, in the scenario's order.
    pub fn robot_records(&self) -> Vec<(&str, &crate::model::record::Record)> {
        let decided = self.summary.robot.as_deref().unwrap_or("");
        let mut all: Vec<(&str, &crate::model::record::Record)> = vec![(decided, &self.record)];
        all.extend(self.others.iter().map(|o| (o.name.as_str(), &o.record)));
        let order = |name: &str| {
            self.summary
                .robots
                .iter()
                .position(|s| s.robot.as_deref() == Some(name))
        };
        all.sort_by_key(|(name, _)| order(name));
        all
    }

    /// Every robot's events in words with the finished run's (the firmware's start and
    /// failure, the expectations, the end and the verdict), in time order: `events.json`.
    /// With several robots each event names its robot, and the world's contacts and the
    /// run's own verdict close the list.
    pub fn events(&self) -> Vec<crate::model::timeline::RunEvent> {
        use crate::model::timeline::{end_events, EventKind, RunEvent};
        let fleet = !self.others.is_empty();
        let mut all = Vec::new();
        for (name, record) in self.robot_records() {
            let robot = fleet.then(|| name.to_string());
            let own = self
                .summary
                .robots
                .iter()
                .find(|s| fleet && s.robot.as_deref() == Some(name))
                .unwrap_or(&self.summary);
            // the firmware's start first, the run's end last
            let mut end = end_events(own, record.failure.as_ref().map(|f| f.kind));
            let start = end.remove(0);
            let events = std::iter::once(start)
                .chain(record.events.iter().cloned())
                .chain(end);
            all.extend(events.map(|e| RunEvent {
                robot: robot.clone(),
                ..e
            }));
        }
        if let Some(world) = self.summary.world.as_ref().filter(|_| fleet) {
            for c in &world.contacts {
                all.push(RunEvent {
                    t: c.t,
                    kind: EventKind::Note,
                    text: format!(
                        "{} and {} touched at ({:.2}, {:.2})",
                        c.robots[0], c.robots[1], c.x, c.y
                    ),
                    robot: None,
                });
            }
            let s = &self.summary;
            all.push(RunEvent {
                t: s.duration_s,
                kind: EventKind::Verdict,
                text: format!(
                    "the run's verdict {}: {}",
                    crate::model::verdict::verdict_name(s.verdict),
                    s.cause
                ),
                robot: None,
            });
        }
        for e in &mut all {
            // to the microsecond: the trace's times without their float noise
            e.t = (e.t * 1e6).round() / 1e6;
        }
        // stable: a robot's own order stays within an instant, the run's verdict last
        all.sort_by(|a, b| a.t.total_cmp(&b.t));
        all
    }

    /// The run's events, one line each: `t event`.
    pub fn event_log(&self) -> Vec<String> {
        self.record
            .trace
            .iter()
            .flat_map(|s| s.events.iter().map(move |e| format!("{:9.3} {e}", s.t)))
            .collect()
    }
}

/// The process exit code of a finished run: 3 the firmware crashed or hung,
/// 1 an assertion failed, 0 all held. (2, usage or config error, is for runs
/// that could not start.)
pub fn exit_code(summary: &Summary) -> i32 {
    use crate::model::verdict::Verdict;
    match summary.verdict {
        _ if summary.firmware_failure.is_some() => 3,
        Verdict::Crashed | Verdict::Hung => 3,
        // a robot that got lost, left the platform or stalled failed its run
        Verdict::Lost
        | Verdict::LeftPlatform
        | Verdict::Stalled
        | Verdict::Failed
        | Verdict::Collided => 1,
        _ if !summary.passed() => 1,
        _ => 0,
    }
}

impl From<fake_robotat::Counters> for MocapCounts {
    fn from(c: fake_robotat::Counters) -> Self {
        MocapCounts {
            requests: c.requests,
            replies: c.replies,
            dropped: c.dropped,
            untracked: c.untracked,
            ..MocapCounts::default()
        }
    }
}

impl From<fake_3pi::Counters> for SerialCounts {
    fn from(c: fake_3pi::Counters) -> Self {
        SerialCounts {
            commands: c.commands,
            reports: c.reports,
            decode_errors: c.decode_errors,
        }
    }
}
/// The summary of a finished run of `scenario`: its figures, assertions and verdict.
/// `signal` names the signal that interrupted the run, if one did.
pub fn summarise(
    scenario: &Scenario,
    setup: &Setup,
    record: &Record,
    wall_s: f64,
    signal: Option<&'static str>,
) -> Summary {
    let errors = record.metrics.errors();
    let completed = record.metrics.completed();
    let departures = record.metrics.lane_departures();
    let mut assertions = summary::check(&scenario.file.assertions, errors, completed, departures);
    assertions.extend(crate::model::console::check(
        &scenario.file.expect,
        &scenario.file.fail_on,
        record.console_lines.as_deref(),
        record.duration.as_secs_f64(),
    ));
    let failed = assertions.iter().find(|a| !a.ok).map(|a| match &a.detail {
        Some(detail) => format!("assertion {} failed: {detail}", a.name),
        None => format!(
            "assertion {} failed: {:.3} against the limit {:.3}",
            a.name, a.value, a.limit
        ),
    });
    let duration_s = record.duration.as_secs_f64();
    let verdict = crate::model::verdict::decide(
        record.stopped.as_ref(),
        record.failure.as_ref(),
        signal,
        failed,
        duration_s,
    );
    let (estimate, heading) = match crate::model::summary::estimate_stats(&record.estimate) {
        Some((e, h)) => (Some(e), Some(h)),
        None => (None, None),
    };
    let (lag, estimate_at_lag, heading_at_lag) =
        match crate::model::summary::estimate_at_lag_stats(&record.estimate) {
            Some((l, e, h)) => (Some(l), Some(e), Some(h)),
            None => (None, None, None),
        };
    let mut mocap = record.mocap;
    let t = &record.tracking;
    mocap.first_untracked_s = t.first_untracked_s;
    mocap.longest_untracked_s = t.longest_untracked_s;
    mocap.untracked_frozen = t.untracked_frozen;
    mocap.untracked_zeros = t.untracked_zeros;
    mocap.untracked_silent = t.untracked_silent;
    let log_tail = match (&record.console, verdict.verdict) {
        (_, crate::model::verdict::Verdict::Passed) | (None, _) => Vec::new(),
        (Some(log), _) => tail(log, LOG_TAIL_LINES),
    };
    // on the real clock, the 32U4's view of the firmware's period (its own receipt times:
    // the loop's 5 ms ticks would add their own quantisation)
    let command_gaps = (scenario.effective_clock() == crate::model::target::ClockKind::Real)
        .then(|| summary::CommandGaps::of(&record.command_times))
        .flatten();
    let passed = verdict.verdict == crate::model::verdict::Verdict::Passed;
    let network = network_name(&scenario.target, setup);
    let achieved_speed = summary::achieved_speed(record.metrics.path());
    let warnings =
        crate::model::feeder::rate_warning(&setup.route, setup.feed_speed, setup.duration)
            .into_iter()
            .chain(command_gaps.and_then(|g| g.warning()))
            .chain(record.host_scheduling.as_ref().and_then(|h| h.warning()))
            .chain(record.feed_lead.warning(setup.feed_speed, achieved_speed))
            .chain(warnings::near_limits(&assertions, passed))
            .chain(warnings::lane_departures(
                departures,
                record.metrics.first_lane_departure_s(),
                passed,
            ))
            .chain(warnings::network_defaulted(
                scenario.file.network.profile.is_some(),
                network,
            ))
            .collect();
    Summary {
        scenario: scenario.name.clone(),
        robot: None,
        agent: None,
        address: None,
        firmware: scenario.target.to_string(),
        clock: scenario.effective_clock().to_string(),
        network: network.into(),
        seed: setup.seed,
        duration_s: record.duration.as_secs_f64(),
        wall_s,
        waypoints_sent: record.waypoints_sent,
        completed,
        cross_track_error_m: errors,
        lane_departures: departures,
        verdict: verdict.verdict,
        verdict_at_s: verdict.at_s,
        cause: verdict.cause,
        estimate_error_m: estimate,
        heading_error_rad: heading,
        estimate_lag_s: lag,
        estimate_error_at_lag_m: estimate_at_lag,
        heading_error_at_lag_rad: heading_at_lag,
        feed_speed_m_s: setup.feed_speed,
        achieved_speed_m_s: achieved_speed,
        command_gaps_s: command_gaps,
        host_scheduling: record.host_scheduling.clone(),
        mocap,
        serial: record.serial,
        assertions,
        firmware_failure: record.failure.as_ref().map(|f| f.text.clone()),
        firmware_log_tail: log_tail,
        interrupted: signal.is_some(),
        command: scenario.command.clone(),
        overrides: scenario.overrides.clone(),
        divergences: record.divergences.clone(),
        warnings,
        robots: Vec::new(),
        world: None,
    }
}

/// Console lines kept in the summary of a run that did not pass.
const LOG_TAIL_LINES: usize = 20;

/// The last `n` lines of `log`.
fn tail(log: &str, n: usize) -> Vec<String> {
    let lines: Vec<&str> = log.lines().collect();
    lines[lines.len().saturating_sub(n)..]
        .iter()
        .map(|l| l.to_string())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fleets_warnings_are_named_by_their_robots_and_said_once() {
        let robot = |name: &str, warnings: &[&str]| {
            let mut s: Summary =
                serde_json::from_str(include_str!("../../tests/data/summary.json")).unwrap();
            s.robot = Some(name.into());
            s.warnings = warnings.iter().map(|w| w.to_string()).collect();
            s
        };
        let summaries = [
            robot("taxi", &["slow feed", "near the limit"]),
            robot("bus", &["near the limit"]),
            robot("car", &[]),
            robot("van", &["slow feed"]),
        ];
        assert_eq!(
            fleet_warnings(&summaries),
            ["taxi, van: slow feed", "taxi, bus: near the limit"]
        );
        assert!(fleet_warnings(&summaries[2..3]).is_empty());
    }
}
