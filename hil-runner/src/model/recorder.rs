//! What both run loops (virtual and real clock) do with each step: keep it in the trace, sample
//! the metrics, compare the firmware's reported estimate with the truth, follow the mocap's
//! tracking, and let the [`Judge`] end the run early (left the platform, lost, stalled).
//! A [`StepObserver`] set on the run's [`Setup`] sees every step as it ends (the live view).

use std::time::Duration;

use fake_3pi::TruePose;
use robot_wire::wrap_angle;
use serde::{Deserialize, Serialize};
use track::Point;

use crate::model::feeder::RouteFeeder;
use crate::model::observer::StepObserver;
use crate::model::setup::Setup;
use crate::model::timeline::{LostWhy, RunEvent, SampleState, Timeline};
use crate::model::trace::{MocapRecord, TraceStep, UntrackedSent};
use crate::model::verdict::{Divergence, Judge, VerdictReport};
use crate::model::warnings::FeedLead;
use crate::model::world::Metrics;

/// How far back the estimate is also held against the truth: a firmware's estimate may be
/// the pose at its last odometry report, up to a control period old.
pub const ESTIMATE_LAG_WINDOW_S: f64 = 0.25;

/// The firmware's estimate against the truth at one telemetry report: at the same instant,
/// and at the instant of the last [`ESTIMATE_LAG_WINDOW_S`] it matches best (its age).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateSample {
    pub t: f64,
    /// The estimated pose.
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub position_error_m: f64,
    pub heading_error_rad: f64,
    /// How long before `t` the truth was nearest the estimate (s).
    pub lag_s: f64,
    /// The errors against the truth `lag_s` earlier.
    pub position_error_at_lag_m: f64,
    pub heading_error_at_lag_rad: f64,
}

/// Where tracking was lost or regained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingChange {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub tracked: bool,
}

/// The mocap's tracking over a run, for the summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    /// Run time of the first untracked answer, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_untracked_s: Option<f64>,
    /// The longest stretch from an untracked answer to the next tracked one (s).
    pub longest_untracked_s: f64,
    /// Untracked answers by what was sent: the last tracked pose, zeros, or nothing.
    pub untracked_frozen: u64,
    pub untracked_zeros: u64,
    pub untracked_silent: u64,
}

/// What the recorder kept of a run.
pub struct Recorded {
    pub trace: Vec<TraceStep>,
    pub metrics: Metrics,
    /// The verdict that ended the run early, if one did.
    pub stopped: Option<VerdictReport>,
    pub estimate: Vec<EstimateSample>,
    pub tracking: Tracking,
    pub tracking_changes: Vec<TrackingChange>,
    /// The estimate's divergences ([`Judge::divergences`]).
    pub divergences: Vec<Divergence>,
    /// How far the feed ran ahead of the robot ([`Judge::feed_lead`]).
    pub feed_lead: FeedLead,
    /// Every event in words, in time order ([`Timeline`]).
    pub events: Vec<RunEvent>,
}

/// Records a run step by step.
pub struct Recorder {
    agent: u32,
    trace: Vec<TraceStep>,
    metrics: Metrics,
    next_sample: Option<Duration>,
    judge: Judge,
    stopped: Option<VerdictReport>,
    estimate: Vec<EstimateSample>,
    tracking: Tracking,
    changes: Vec<TrackingChange>,
    untracked_since: Option<f64>,
    last_t: f64,
    /// The true poses of the last [`ESTIMATE_LAG_WINDOW_S`], oldest first.
    recent: std::collections::VecDeque<(f64, TruePose)>,
    observer: Option<StepObserver>,
    timeline: Timeline,
    /// The timeline's events of the step being ended, for the observer.
    fresh: Vec<RunEvent>,
}

impl Recorder {
    pub fn new(setup: &Setup) -> Recorder {
        let route: Vec<(f64, f64)> = setup.route.points.iter().map(|p| (p.x, p.y)).collect();
        Recorder {
            agent: setup.agent,
            trace: Vec::new(),
            metrics: Metrics::new(setup.route.clone(), setup.completion_radius_m),
            next_sample: None,
            judge: Judge::new(setup.verdict_rules, &route),
            stopped: None,
            estimate: Vec::new(),
            tracking: Tracking::default(),
            changes: Vec::new(),
            untracked_since: None,
            last_t: 0.0,
            recent: std::collections::VecDeque::new(),
            observer: setup.observer.clone(),
            timeline: Timeline::new(None, crate::model::setup::dead_cells(setup)),
            fresh: Vec::new(),
        }
    }

    /// When the metrics are sampled next (once the first waypoint is out).
    pub fn next_sample(&self) -> Option<Duration> {
        self.next_sample
    }

    /// The latest metrics sample.
    pub fn last_sample(&self) -> Option<crate::model::world::PathSample> {
        self.metrics.path().last().copied()
    }

    /// A waypoint fed: recorded in `step` (a record the firmware would refuse, off any
    /// platform, is no goal).
    pub fn fed(&mut self, bytes: [u8; 8], step: &mut TraceStep) {
        let Some(p) = robot_wire::decode_waypoint(&bytes) else {
            return;
        };
        step.waypoint = Some([p.x as f32, p.y as f32]);
    }

    /// Ends a step at `t` with the true `pose`: records what the links carried, samples the
    /// metrics when due. Returns whether the run is over: the route completed, or a verdict
    /// ended it.
    pub fn end_step(
        &mut self,
        track: &track::Track,
        t: Duration,
        step: TraceStep,
        pose: TruePose,
        feeder: &RouteFeeder,
    ) -> bool {
        let ts = t.as_secs_f64();
        self.last_t = ts;
        while self
            .recent
            .front()
            .is_some_and(|(at, _)| *at < ts - ESTIMATE_LAG_WINDOW_S)
        {
            self.recent.pop_front();
        }
        self.recent.push_back((ts, pose));
        self.fresh = self.timeline.observe(&step);
        for record in &step.mocap {
            self.mocap(ts, record, pose, &step.hidden);
        }
        if let Some(tel) = step.telemetry {
            self.telemetry(ts, (tel.x, tel.y, tel.theta_k), pose);
            let diverged = self.timeline.divergences(self.judge.divergences());
            self.fresh.extend(diverged);
        }
        let sampled = match self.next_sample {
            Some(at) => at <= t,
            None => feeder.first_sent_at().is_some(),
        };
        if sampled {
            self.metrics.sample(track, t, pose, feeder.all_sent());
            self.next_sample = Some(t + Metrics::PERIOD);
            let error = self.metrics.path().last().map_or(0.0, |s| s.cross_track_m);
            if self.stopped.is_none() {
                self.stopped = self
                    .judge
                    .sample(ts, (pose.x, pose.y), error, feeder.sent());
            }
            let judged = self.timeline.sample(SampleState {
                t: ts,
                x: pose.x,
                y: pose.y,
                cross_track_m: error,
                out_of_lane: self.metrics.out_of_lane(),
                off_route: self.judge.off_route(),
                completed: self.metrics.completed(),
            });
            self.fresh.extend(judged);
        }
        if let Some(observer) = &self.observer {
            observer.see(&step, &self.fresh);
        }
        if sampled || !step.is_idle() {
            self.trace.push(step);
        }
        self.metrics.completed() || self.stopped.is_some()
    }

    /// Adds an event to the last step kept (or a step of its own at `t`).
    pub fn event(&mut self, t: Duration, pose: TruePose, event: String) {
        let step = TraceStep {
            t: t.as_secs_f64(),
            pose: [pose.x, pose.y, pose.theta],
            events: vec![event],
            ..TraceStep::default()
        };
        let events = self.timeline.observe(&step);
        if let Some(observer) = &self.observer {
            observer.see(&step, &events);
        }
        self.trace.push(step);
    }

    fn mocap(
        &mut self,
        t: f64,
        record: &MocapRecord,
        pose: TruePose,
        hidden: &[crate::model::trace::HiddenSight],
    ) {
        let mut why = LostWhy::NoReply;
        let tracked = match record {
            MocapRecord::Reply { bodies, .. } => {
                let Some(body) = bodies.iter().find(|b| b.id == self.agent) else {
                    return;
                };
                match body.untracked_sent {
                    Some(UntrackedSent::Zeros) => {
                        self.tracking.untracked_zeros += 1;
                        why = LostWhy::Zeros;
                    }
                    Some(UntrackedSent::Frozen) => {
                        self.tracking.untracked_frozen += 1;
                        why = LostWhy::Frozen;
                    }
                    None => {}
                }
                body.tracked
            }
            MocapRecord::Untracked { ids } if ids.contains(&self.agent) => {
                self.tracking.untracked_silent += 1;
                false
            }
            _ => return,
        };
        self.judge.mocap(t, tracked, pose.x, pose.y);
        match (tracked, self.untracked_since) {
            (false, None) => {
                self.untracked_since = Some(t);
                self.tracking.first_untracked_s.get_or_insert(t);
                self.change(t, pose, false);
                if !hidden.is_empty() {
                    let mut by: Vec<String> = hidden.iter().map(|h| h.by.clone()).collect();
                    by.dedup();
                    why = LostWhy::Occluded(by);
                }
                let lost = self
                    .timeline
                    .tracking(t, (pose.x, pose.y), false, Some(why));
                self.fresh.extend(lost);
            }
            (true, Some(since)) => {
                self.tracking.longest_untracked_s =
                    self.tracking.longest_untracked_s.max(t - since);
                self.untracked_since = None;
                self.change(t, pose, true);
                let regained = self.timeline.tracking(t, (pose.x, pose.y), true, None);
                self.fresh.extend(regained);
            }
            _ => {}
        }
    }

    fn change(&mut self, t: f64, pose: TruePose, tracked: bool) {
        self.changes.push(TrackingChange {
            t,
            x: pose.x,
            y: pose.y,
            tracked,
        });
    }

    /// The estimate against the truth now and at its age, for the judge and (once it has
    /// converged, [`Judge::converged`]) the estimate's figures.
    fn telemetry(&mut self, t: f64, estimate: (f64, f64, f64), pose: TruePose) {
        let off = |p: &TruePose| (estimate.0 - p.x).hypot(estimate.1 - p.y);
        let (at, nearest) = self
            .recent
            .iter()
            .min_by(|a, b| off(&a.1).total_cmp(&off(&b.1)))
            .copied()
            .unwrap_or((t, pose));
        let sample = EstimateSample {
            t,
            x: estimate.0,
            y: estimate.1,
            theta: estimate.2,
            position_error_m: off(&pose),
            heading_error_rad: wrap_angle(estimate.2 - pose.theta).abs(),
            lag_s: t - at,
            position_error_at_lag_m: off(&nearest),
            heading_error_at_lag_rad: wrap_angle(estimate.2 - nearest.theta).abs(),
        };
        self.judge.estimate(t, &sample);
        if self.judge.converged() {
            self.estimate.push(sample);
        }
    }

    pub fn finish(mut self) -> Recorded {
        if let Some(since) = self.untracked_since {
            self.tracking.longest_untracked_s =
                self.tracking.longest_untracked_s.max(self.last_t - since);
        }
        Recorded {
            trace: self.trace,
            metrics: self.metrics,
            stopped: self.stopped,
            estimate: self.estimate,
            tracking: self.tracking,
            tracking_changes: self.changes,
            divergences: self.judge.divergences().to_vec(),
            feed_lead: self.judge.feed_lead(),
            events: self.timeline.finish(),
        }
    }
}

/// The points of the estimated path.
pub fn estimated_path(samples: &[EstimateSample]) -> Vec<Point> {
    samples.iter().map(|s| Point { x: s.x, y: s.y }).collect()
}
