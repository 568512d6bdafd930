//! The view in the browser: a run watched live (`hil-runner run … --view`) or
//! a recorded one replayed (`hil-runner view RUN_DIR`), on one page.
//!
//! - [`ViewFrame`]: what the page draws at one instant (true pose, estimate,
//!   waypoints fed since the last frame, mocap state, cross-track error,
//!   events); [`FrameBuilder`] folds run steps into frames, one every
//!   [`FRAME_PERIOD`] of run time (20 a second).
//! - [`Scene`]: what does not move: the track as `hil-runner map` draws it,
//!   the mocap dead zones for the run's marker count and the planned route
//!   (an SVG, with the [`MapFrame`] that places metres on it).
//! - [`LiveFeed`]: the run's side (a [`crate::model::observer::StepObserver`]) and the
//!   browsers' side of a live run: a bounded history for late joiners and a
//!   bounded broadcast; a browser that reads slowly or not at all loses frames
//!   (counted), never slows the run.
//! - [`server`]: the HTTP server (axum on its own tokio runtime, server-sent
//!   events); [`replay`]: a run directory read back; [`runs`]: several run directories
//!   (overlaid, or their index); [`events`]: the events as the page lists them
//!   ([`ViewEvent`]: time, kind, plain words, robot).
//!
//! The page (`assets/`) is plain HTML, JS and CSS built into the binary: the map first
//! (zoom, pan, follow; the view kept in the address's hash), the side panel beside or
//! below it.

pub mod events;
pub mod replay;
pub mod runs;
pub mod server;

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde::Serialize;
use track::{MapFrame, MapSvg, PathStyle, Point, Route, Track};

use crate::model::observer::StepObserver;
use crate::model::summary::Summary;
use crate::model::timeline::trace_event;
use crate::model::trace::{HiddenSight, MocapRecord, TraceStep, UntrackedSent};
use crate::model::verdict::CONVERGED_M;
pub use events::ViewEvent;

/// Run time between two frames.
pub const FRAME_PERIOD: f64 = 0.05;
/// Frames kept for browsers that join late (20 a second: 50 minutes).
pub const MAX_HISTORY: usize = 60_000;
/// Frames queued per browser before it starts losing them.
pub const BROADCAST_FRAMES: usize = 256;
/// Events one frame carries at most (the rest are counted in `events_dropped`).
const MAX_EVENTS_PER_FRAME: usize = 50;

/// The mocap's answer for the robot, as the page shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MocapState {
    /// A tracked pose went out.
    Tracked,
    /// Untracked: zeros or no reply at all.
    Untracked,
    /// Untracked: the last tracked pose went out again (`freeze`).
    Frozen,
}

/// What the page draws at one instant.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewFrame {
    /// Run time (s).
    pub t: f64,
    /// True pose x, y, θ.
    pub pose: [f64; 3],
    /// The firmware's latest estimate x, y, θ (its telemetry), if it reported one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<[f64; 3]>,
    /// Waypoints fed since the previous frame.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub waypoints: Vec<[f32; 2]>,
    /// Waypoints fed so far.
    pub fed: usize,
    /// The mocap's latest answer for the robot.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mocap: Option<MocapState>,
    /// Cross-track error of the true position (m), once a waypoint is out.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cross_track_m: Option<f64>,
    /// Events since the previous frame.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<ViewEvent>,
    /// Events left out of this frame (a flood).
    #[serde(skip_serializing_if = "is_zero")]
    pub events_dropped: usize,
    /// Lines of sight to the robot's markers that other robots hid at its latest reply.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<HiddenSight>,
    /// With several robots: the robot drawn above (the first in the trace) and the others
    /// where they were last seen. Every robot's events are in `events`, each with its name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub others: Vec<OtherRobot>,
}

/// Another robot of the world in a frame: its name and true pose, its firmware's estimate
/// (once it converged, as the lead's), the mocap's latest answer for it and the lines of sight
/// to its markers that other robots hid at its latest reply.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct OtherRobot {
    pub name: String,
    pub pose: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimate: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mocap: Option<MocapState>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hidden: Vec<HiddenSight>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Folds run steps into [`ViewFrame`]s.
pub struct FrameBuilder {
    route: Route,
    agent: Option<u32>,
    next_at: f64,
    fed: usize,
    mocap: Option<MocapState>,
    estimate: Option<[f64; 3]>,
    converged: bool,
    waypoints: Vec<[f32; 2]>,
    events: Vec<ViewEvent>,
    events_dropped: usize,
    hidden: Vec<HiddenSight>,
    /// Several robots: the one the frames follow (the first seen) and the others.
    lead: Option<String>,
    others: std::collections::BTreeMap<String, OtherState>,
    /// Each robot's rigid body, by name, when known (else a reply's first body is its own).
    agents: std::collections::BTreeMap<String, u32>,
}

/// Another robot as the frames have seen it so far.
#[derive(Default)]
struct OtherState {
    shown: OtherRobot,
    converged: bool,
}

/// The mocap's answer for body `agent` (`None`: a reply's first body) in one record.
fn mocap_state(agent: Option<u32>, record: &MocapRecord) -> Option<MocapState> {
    match record {
        MocapRecord::Reply { bodies, .. } => {
            let body = match agent {
                Some(id) => bodies.iter().find(|b| b.id == id),
                None => bodies.first(),
            }?;
            Some(match (body.tracked, body.untracked_sent) {
                (true, _) => MocapState::Tracked,
                (false, Some(UntrackedSent::Frozen)) => MocapState::Frozen,
                (false, _) => MocapState::Untracked,
            })
        }
        MocapRecord::Untracked { ids } if agent.map_or(true, |id| ids.contains(&id)) => {
            Some(MocapState::Untracked)
        }
        _ => None,
    }
}

/// The firmware's estimate in a step's telemetry once it has come within [`CONVERGED_M`] of
/// the true pose (`converged` remembers it did).
fn converged_estimate(step: &TraceStep, converged: &mut bool) -> Option<[f64; 3]> {
    let tel = step.telemetry?;
    let off = (tel.x - step.pose[0]).hypot(tel.y - step.pose[1]);
    *converged |= off < CONVERGED_M;
    converged.then_some([tel.x, tel.y, tel.theta_k])
}

impl FrameBuilder {
    /// Frames of a run along `route` (for the cross-track error) of the mocap body `agent`
    /// (`None`: the first body of each reply).
    pub fn new(route: Route, agent: Option<u32>) -> FrameBuilder {
        FrameBuilder {
            route,
            agent,
            next_at: 0.0,
            fed: 0,
            mocap: None,
            estimate: None,
            converged: false,
            waypoints: Vec::new(),
            events: Vec::new(),
            events_dropped: 0,
            hidden: Vec::new(),
            lead: None,
            others: std::collections::BTreeMap::new(),
            agents: std::collections::BTreeMap::new(),
        }
    }

    /// Knows each robot's rigid body by name (a recorded fleet's summary has them).
    pub fn with_agents(mut self, agents: impl IntoIterator<Item = (String, u32)>) -> FrameBuilder {
        self.agents = agents.into_iter().collect();
        self
    }

    /// Takes a step in; a frame when one is due.
    pub fn push(&mut self, step: &TraceStep, events: &[ViewEvent]) -> Option<ViewFrame> {
        self.note_events(step, events);
        if let Some(name) = &step.robot {
            if self.lead.get_or_insert_with(|| name.clone()) != name {
                self.absorb_other(name, step);
                return None;
            }
        }
        self.absorb(step);
        if step.t + 1e-9 < self.next_at {
            return None;
        }
        // on a grid of run time, so steps every 20 ms still give a frame every 50 ms on average
        self.next_at = ((step.t + 1e-9) / FRAME_PERIOD).floor() * FRAME_PERIOD + FRAME_PERIOD;
        Some(self.frame(step))
    }

    /// [`FrameBuilder::push`] for a recorded step: its trace's event strings in words.
    pub fn push_recorded(&mut self, step: &TraceStep) -> Option<ViewFrame> {
        let events: Vec<ViewEvent> = step
            .events
            .iter()
            .filter_map(|e| trace_event(step.t, e, step.robot.as_deref()))
            .collect();
        self.push(step, &events)
    }

    /// The frame of the last step, whether due or not (the run's end).
    pub fn flush(&mut self, step: &TraceStep) -> ViewFrame {
        self.frame(step)
    }

    fn absorb(&mut self, step: &TraceStep) {
        let agent = step
            .robot
            .as_ref()
            .and_then(|name| self.agents.get(name).copied())
            .or(self.agent);
        for record in &step.mocap {
            if let Some(state) = mocap_state(agent, record) {
                self.mocap = Some(state);
                self.hidden.clone_from(&step.hidden);
            }
        }
        if let Some(estimate) = converged_estimate(step, &mut self.converged) {
            self.estimate = Some(estimate);
        }
        if let Some(w) = step.waypoint {
            self.waypoints.push(w);
            self.fed += 1;
        }
    }

    /// Another robot's step: where it is, its estimate, its mocap answer, its events.
    fn absorb_other(&mut self, name: &str, step: &TraceStep) {
        let agent = self.agents.get(name).copied();
        let other = self.others.entry(name.to_string()).or_default();
        other.shown.name = name.to_string();
        other.shown.pose = step.pose;
        for record in &step.mocap {
            if let Some(state) = mocap_state(agent, record) {
                other.shown.mocap = Some(state);
                other.shown.hidden.clone_from(&step.hidden);
            }
        }
        if let Some(estimate) = converged_estimate(step, &mut other.converged) {
            other.shown.estimate = Some(estimate);
        }
    }

    /// A step's events, each with its robot's name when there are several.
    fn note_events(&mut self, step: &TraceStep, events: &[ViewEvent]) {
        for e in events {
            if self.events.len() < MAX_EVENTS_PER_FRAME {
                let mut e = e.clone();
                if e.robot.is_none() {
                    e.robot.clone_from(&step.robot);
                }
                self.events.push(e);
            } else {
                self.events_dropped += 1;
            }
        }
    }

    fn frame(&mut self, step: &TraceStep) -> ViewFrame {
        let p = Point {
            x: step.pose[0],
            y: step.pose[1],
        };
        let cross_track_m = (self.fed > 0)
            .then(|| self.route.cross_track_error(p))
            .filter(|e| e.is_finite());
        ViewFrame {
            t: step.t,
            pose: step.pose,
            estimate: self.estimate,
            waypoints: std::mem::take(&mut self.waypoints),
            fed: self.fed,
            mocap: self.mocap,
            cross_track_m,
            events: std::mem::take(&mut self.events),
            events_dropped: std::mem::take(&mut self.events_dropped),
            hidden: self.hidden.clone(),
            robot: self.lead.clone(),
            others: self.others.values().map(|o| o.shown.clone()).collect(),
        }
    }
}

/// What does not move on the page.
#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    /// Scenario name and how it runs (`route1 · reference · virtual clock`).
    pub title: String,
    /// The map: track, dead zones and planned route.
    pub svg: String,
    pub frame: MapFrame,
    /// `live` or `replay`.
    pub mode: &'static str,
    /// Route points fed in all (for "12/63 waypoints").
    pub route_points: usize,
    /// The planned route (x, y), for its direction arrows.
    pub route: Vec<[f64; 2]>,
    /// The `max_cross_track_m` limit, if asserted (drawn on the error plot).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_cross_track_m: Option<f64>,
    /// Where each camera of the mocap stands (x, y): a hidden line of sight is drawn to it.
    pub cameras: Vec<[f64; 2]>,
}

impl Scene {
    /// The scene of a run on `track` along `route` with these dead-zone cells.
    pub fn new(
        title: String,
        track: &Track,
        route: &Route,
        dead_cells: &[(f64, f64, f64)],
        mode: &'static str,
        max_cross_track_m: Option<f64>,
    ) -> Scene {
        let mut map = MapSvg::new(track);
        if !dead_cells.is_empty() {
            map = map.shade_cells(dead_cells, "mocap dead zone");
        }
        let (svg, frame) = map
            .polyline(&route.points, PathStyle::planned(), "planned route")
            .finish_with_frame();
        Scene {
            title,
            svg,
            frame,
            mode,
            route_points: route.points.len(),
            route: route.points.iter().map(|p| [p.x, p.y]).collect(),
            max_cross_track_m,
            cameras: camera_positions(&fake_robotat::CameraLayout::builtin()),
        }
    }

    /// The scene of a resolved run.
    pub fn of_setup(
        title: String,
        setup: &crate::model::setup::Setup,
        mode: &'static str,
    ) -> Scene {
        let mut scene = Scene::new(
            title,
            &setup.track,
            &setup.route,
            &crate::model::setup::dead_cells(setup),
            mode,
            None,
        );
        scene.cameras = camera_positions(&setup.robotat.mocap.cameras);
        scene
    }
}

/// The cameras' places on the platform (x, y).
fn camera_positions(layout: &fake_robotat::CameraLayout) -> Vec<[f64; 2]> {
    layout
        .cameras
        .iter()
        .map(|c| [c.position[0], c.position[1]])
        .collect()
}

/// How the run ended, for the page.
#[derive(Clone, Debug, Serialize)]
pub struct RunEnd {
    pub verdict: String,
    pub at_s: f64,
    pub cause: String,
    pub passed: bool,
    /// The summary's `warnings`, shown under the verdict.
    pub warnings: Vec<String>,
    /// `report.html`'s path, when the run wrote one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub report: Option<String>,
}

impl RunEnd {
    pub fn of_summary(summary: &Summary, report: Option<String>) -> RunEnd {
        RunEnd {
            verdict: crate::model::verdict::verdict_name(summary.verdict),
            at_s: summary.verdict_at_s,
            cause: summary.cause.clone(),
            passed: summary.verdict == crate::model::verdict::Verdict::Passed,
            warnings: summary.warnings.clone(),
            report,
        }
    }
}

/// One message to the browsers of a live run (already JSON).
#[derive(Clone, Debug)]
pub enum Message {
    Frame(Arc<str>),
    End(Arc<str>),
}

struct FeedState {
    history: VecDeque<Arc<str>>,
    end: Option<Arc<str>>,
    /// The run's report.html, once it is written.
    report: Option<Arc<str>>,
}

/// A live run's frames: pushed by the run, read by the browsers.
pub struct LiveFeed {
    state: Mutex<FeedState>,
    sender: tokio::sync::broadcast::Sender<Message>,
    /// Frames a slow browser did not get (all browsers together).
    pub dropped: AtomicU64,
    /// Browsers connected now.
    pub watching: AtomicUsize,
    /// Browsers that connected in all.
    pub connected: AtomicUsize,
    pub frames: AtomicU64,
}

impl LiveFeed {
    pub fn new() -> Arc<LiveFeed> {
        let (sender, _) = tokio::sync::broadcast::channel(BROADCAST_FRAMES);
        Arc::new(LiveFeed {
            state: Mutex::new(FeedState {
                history: VecDeque::new(),
                end: None,
                report: None,
            }),
            sender,
            dropped: AtomicU64::new(0),
            watching: AtomicUsize::new(0),
            connected: AtomicUsize::new(0),
            frames: AtomicU64::new(0),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, FeedState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A frame of the run: kept for late joiners, sent to every browser (never waits).
    pub fn push(&self, frame: &ViewFrame) {
        let Ok(json) = serde_json::to_string(frame) else {
            return;
        };
        let json: Arc<str> = json.into();
        let mut state = self.lock();
        if state.history.len() >= MAX_HISTORY {
            state.history.pop_front();
        }
        state.history.push_back(json.clone());
        self.frames.fetch_add(1, Ordering::Relaxed);
        // no receiver is not an error: nobody watches yet
        let _ = self.sender.send(Message::Frame(json));
    }

    /// The run is over; `report` is its report.html, served from now on.
    pub fn finish(&self, end: &RunEnd, report: Option<String>) {
        let Ok(json) = serde_json::to_string(end) else {
            return;
        };
        let json: Arc<str> = json.into();
        let mut state = self.lock();
        state.end = Some(json.clone());
        state.report = report.map(Into::into);
        let _ = self.sender.send(Message::End(json));
    }

    /// What a browser joining now gets: the frames so far, the end if it came, and the
    /// stream of what follows (subscribed under the same lock, so nothing falls between).
    pub fn join(
        &self,
    ) -> (
        Vec<Arc<str>>,
        Option<Arc<str>>,
        tokio::sync::broadcast::Receiver<Message>,
    ) {
        let state = self.lock();
        let receiver = self.sender.subscribe();
        (
            state.history.iter().cloned().collect(),
            state.end.clone(),
            receiver,
        )
    }

    /// The run's report.html, once the run is over and wrote one.
    pub fn report(&self) -> Option<Arc<str>> {
        self.lock().report.clone()
    }

    /// Waits up to `limit` for every browser to have read the end (each stream closes
    /// after it).
    pub fn wait_delivered(&self, limit: Duration) {
        let start = Instant::now();
        while self.watching.load(Ordering::Relaxed) > 0 && start.elapsed() < limit {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// The run's side of a live view: folds each step into frames, and on the virtual clock
/// paces the run so that run time goes `speed` times as fast as the wall clock.
pub fn live_observer(
    feed: Arc<LiveFeed>,
    route: Route,
    agent: u32,
    pace: Option<f64>,
) -> StepObserver {
    let mut builder = FrameBuilder::new(route, Some(agent));
    let mut started: Option<Instant> = None;
    StepObserver::new(move |step: &TraceStep, events: &[ViewEvent]| {
        if let Some(speed) = pace {
            let start = *started.get_or_insert_with(Instant::now);
            let due = Duration::from_secs_f64((step.t / speed).max(0.0));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                // bounded: one step never waits more than a frame's worth and a second
                std::thread::sleep(wait.min(Duration::from_secs(1)));
            }
        }
        if let Some(frame) = builder.push(step, events) {
            feed.push(&frame);
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::trace::MocapBody;

    fn step(t: f64) -> TraceStep {
        TraceStep {
            t,
            pose: [t, 0.0, 0.0],
            ..TraceStep::default()
        }
    }

    #[test]
    fn steps_every_20_ms_give_20_frames_a_second() {
        let mut b = FrameBuilder::new(Route::builtin(1).unwrap(), None);
        let frames = (0..500)
            .filter(|i| b.push_recorded(&step(*i as f64 * 0.02)).is_some())
            .count();
        assert_eq!(frames, 200, "10 s of run time");
    }

    #[test]
    fn frames_come_every_50_ms_and_carry_what_happened_between() {
        let route = Route::builtin(1).unwrap();
        let mut b = FrameBuilder::new(route, Some(7));
        assert!(
            b.push_recorded(&step(0.0)).is_some(),
            "the first step is a frame"
        );
        let mut s = step(0.01);
        s.waypoint = Some([1.0, 2.0]);
        s.events.push("hello".into());
        s.mocap.push(MocapRecord::Reply {
            bodies: vec![MocapBody {
                id: 7,
                tracked: false,
                pose: [0.0; 7],
                untracked_sent: Some(UntrackedSent::Frozen),
            }],
            latency_s: 0.0,
            request_link_s: None,
            reply_link_s: None,
        });
        assert!(b.push_recorded(&s).is_none());
        let f = b.push_recorded(&step(0.05)).expect("due at 50 ms");
        assert_eq!(f.waypoints, vec![[1.0, 2.0]]);
        assert_eq!(f.fed, 1);
        assert_eq!(
            f.events,
            vec![trace_event(0.01, "hello", None).expect("a note")]
        );
        assert_eq!(f.mocap, Some(MocapState::Frozen));
        assert!(f.cross_track_m.is_some());
        let f = b.push_recorded(&step(0.2)).unwrap();
        assert!(f.waypoints.is_empty() && f.events.is_empty());
        assert_eq!(f.fed, 1);
    }

    #[test]
    fn a_browser_that_never_reads_loses_frames_and_the_run_goes_on() {
        let feed = LiveFeed::new();
        let (_, _, mut never_read) = feed.join();
        let route = Route::builtin(1).unwrap();
        // push never waits: with a subscriber that never reads, a waiting push would never
        // return; on its own thread every push must
        let (pushed, done) = std::sync::mpsc::channel();
        let pusher = {
            let feed = feed.clone();
            std::thread::spawn(move || {
                let mut b = FrameBuilder::new(route, None);
                for i in 0..(BROADCAST_FRAMES * 4) {
                    let f = b.flush(&step(i as f64 * 0.05));
                    feed.push(&f);
                }
                let _ = pushed.send(());
            })
        };
        done.recv_timeout(Duration::from_secs(120))
            .expect("every push returned while the subscriber read nothing");
        pusher.join().unwrap();
        match never_read.try_recv() {
            Err(tokio::sync::broadcast::error::TryRecvError::Lagged(n)) => {
                assert_eq!(n as usize, BROADCAST_FRAMES * 3)
            }
            other => panic!("expected lag, got {other:?}"),
        }
        let (history, end, _) = feed.join();
        assert_eq!(
            history.len(),
            BROADCAST_FRAMES * 4,
            "late joiners get it all"
        );
        assert!(end.is_none());
    }
}
