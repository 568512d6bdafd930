//! Every event of a run in words, with its time: the run's [`RunEvent`]s, as `events.json`
//! holds them and report.html lists them. A [`Timeline`] is fed as the run happens, step by
//! step, by the recorder: what a step carried ([`Timeline::observe`]: faults injected, the
//! firmware's and the mocap's events, mocap stalls), the recorder's own judgements of the
//! metrics sample ([`Timeline::sample`]: lane departures, off the route, mocap dead zones, the
//! route completed), of the mocap's tracking ([`Timeline::tracking`]: lost and why, regained)
//! and the verdict's divergences ([`Timeline::divergences`]). Nothing here judges a second
//! time: the lane, the route, the tracking and the estimate are judged where the summary and
//! the verdict judge them, and the timeline only says when their judgement changed.
//! [`end_events`] adds what only the finished run knows: the firmware's start and failure,
//! the console expectations, the run's end and its verdict.
//!
//! The events are in time order; [`spans`] pairs a start kind with its end kind (a stall,
//! tracking lost, a dead zone passage) for the plots' shaded spans.

use serde::{Deserialize, Serialize};

use crate::model::summary::Summary;
use crate::model::trace::TraceStep;
use crate::model::verdict::{angle, verdict_name, Divergence};

/// What an event is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    FirmwareStarted,
    FirmwareConnected,
    FirmwareDisconnected,
    /// What the firmware reported of itself (a timeout it counted, a hold for another robot…).
    FirmwareReport,
    FirmwareCrashed,
    FirmwareExited,
    FirmwareHung,
    LaneDepartureEntered,
    LaneDepartureLeft,
    /// The cross-track error beyond the verdict's `lost_distance_m`.
    OffRouteEntered,
    OffRouteLeft,
    DeadZoneEntered,
    DeadZoneLeft,
    TrackingLost,
    TrackingRegained,
    MocapStallStarted,
    MocapStallEnded,
    DivergenceStarted,
    DivergenceEnded,
    /// A fault the scenario injected (a serial fault, a dropped reply, a reset connection).
    FaultInjected,
    ExpectationMet,
    ExpectationFailed,
    RouteCompleted,
    RunEnded,
    Verdict,
    /// Anything else the trace recorded, in its own words (and, read back, a kind this
    /// build does not know).
    #[serde(other)]
    Note,
}

/// One event: when (run time, s), what, in words, and whose (several robots).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEvent {
    pub t: f64,
    pub kind: EventKind,
    pub text: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
}

/// Why the mocap stopped tracking the robot, as the recorder saw it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LostWhy {
    /// The reply carried zeros for the body.
    Zeros,
    /// The reply carried the last tracked pose again.
    Frozen,
    /// No reply at all.
    NoReply,
    /// Other robots hid its markers (their names).
    Occluded(Vec<String>),
}

/// What a metrics sample said, as the recorder judged it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleState {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub cross_track_m: f64,
    /// Outside its lane ([`crate::model::world::Metrics`]'s lane departure).
    pub out_of_lane: bool,
    /// Off the route by more than the verdict's `lost_distance_m` ([`crate::model::verdict::Judge`]).
    pub off_route: bool,
    pub completed: bool,
}

/// The events of one robot's run, as they happen.
pub struct Timeline {
    robot: Option<String>,
    /// The mocap's dead-zone cells (centre x, centre y, side), metres.
    dead_cells: Vec<(f64, f64, f64)>,
    out_of_lane: bool,
    off_route: bool,
    in_dead_zone: bool,
    completed: bool,
    stalled: bool,
    /// Divergences said to have started, and to have ended.
    divergences_started: usize,
    divergences_ended: usize,
    events: Vec<RunEvent>,
}

impl Timeline {
    pub fn new(robot: Option<String>, dead_cells: Vec<(f64, f64, f64)>) -> Timeline {
        Timeline {
            robot,
            dead_cells,
            out_of_lane: false,
            off_route: false,
            in_dead_zone: false,
            completed: false,
            stalled: false,
            divergences_started: 0,
            divergences_ended: 0,
            events: Vec::new(),
        }
    }

    fn push(&mut self, out: &mut Vec<RunEvent>, t: f64, kind: EventKind, text: String) {
        out.push(RunEvent {
            t,
            kind,
            text,
            robot: self.robot.clone(),
        });
    }

    /// Keeps `new` and returns them (the live view's share).
    fn keep(&mut self, new: Vec<RunEvent>) -> Vec<RunEvent> {
        self.events.extend(new.iter().cloned());
        new
    }

    /// What a step carried: its events in words (faults, the firmware's and the mocap's),
    /// a mocap stall's start and end.
    pub fn observe(&mut self, step: &TraceStep) -> Vec<RunEvent> {
        let mut out = Vec::new();
        let stalled_now = step
            .events
            .iter()
            .any(|e| e.starts_with("robotat: stalled"));
        let replied = step
            .mocap
            .iter()
            .any(|m| matches!(m, crate::model::trace::MocapRecord::Reply { .. }));
        if stalled_now && !self.stalled {
            self.stalled = true;
            self.push(
                &mut out,
                step.t,
                EventKind::MocapStallStarted,
                "mocap stalled: pose requests get no reply (fault)".into(),
            );
        } else if self.stalled && replied && !stalled_now {
            self.stalled = false;
            self.push(
                &mut out,
                step.t,
                EventKind::MocapStallEnded,
                "mocap replies again after its stall".into(),
            );
        }
        for e in &step.events {
            if let Some((kind, text)) = in_words(e) {
                self.push(&mut out, step.t, kind, text);
            }
        }
        self.keep(out)
    }

    /// A metrics sample as the recorder judged it: lane departures, off the route, the
    /// mocap's dead zones entered and left, the route completed.
    pub fn sample(&mut self, s: SampleState) -> Vec<RunEvent> {
        let mut out = Vec::new();
        let at = format!("at ({:.2}, {:.2})", s.x, s.y);
        if s.out_of_lane != self.out_of_lane {
            self.out_of_lane = s.out_of_lane;
            let (kind, text) = if s.out_of_lane {
                (
                    EventKind::LaneDepartureEntered,
                    format!("left its lane {at}, {:.3} m off the route", s.cross_track_m),
                )
            } else {
                (
                    EventKind::LaneDepartureLeft,
                    format!("back in its lane {at}"),
                )
            };
            self.push(&mut out, s.t, kind, text);
        }
        if s.off_route != self.off_route {
            self.off_route = s.off_route;
            let (kind, text) = if s.off_route {
                (
                    EventKind::OffRouteEntered,
                    format!(
                        "off the route {at}: {:.2} m from it (the lost rule's distance)",
                        s.cross_track_m
                    ),
                )
            } else {
                (EventKind::OffRouteLeft, format!("back near the route {at}"))
            };
            self.push(&mut out, s.t, kind, text);
        }
        let dead = self.dead_cells.iter().any(|&(cx, cy, side)| {
            (s.x - cx).abs() <= side / 2.0 && (s.y - cy).abs() <= side / 2.0
        });
        if dead != self.in_dead_zone {
            self.in_dead_zone = dead;
            let (kind, text) = if dead {
                (
                    EventKind::DeadZoneEntered,
                    format!("entered a mocap dead zone {at} (the cameras cannot see its markers)"),
                )
            } else {
                (
                    EventKind::DeadZoneLeft,
                    format!("out of the mocap dead zone {at}"),
                )
            };
            self.push(&mut out, s.t, kind, text);
        }
        if s.completed && !self.completed {
            self.completed = true;
            self.push(
                &mut out,
                s.t,
                EventKind::RouteCompleted,
                format!("reached the route's end {at}"),
            );
        }
        self.keep(out)
    }

    /// The mocap's tracking changed at `(t, x, y)` (the recorder's tracking changes).
    pub fn tracking(
        &mut self,
        t: f64,
        (x, y): (f64, f64),
        tracked: bool,
        why: Option<LostWhy>,
    ) -> Vec<RunEvent> {
        let mut out = Vec::new();
        let at = format!("at ({x:.2}, {y:.2})");
        if tracked {
            self.push(
                &mut out,
                t,
                EventKind::TrackingRegained,
                format!("the mocap tracks the robot again {at}"),
            );
        } else {
            let dead = if self.in_dead_zone {
                " in a mocap dead zone"
            } else {
                ""
            };
            let why = match why {
                Some(LostWhy::Zeros) => "its reply carries zeros".to_string(),
                Some(LostWhy::Frozen) => "its reply repeats the last tracked pose (frozen)".into(),
                Some(LostWhy::NoReply) => "no reply comes for the robot".into(),
                Some(LostWhy::Occluded(by)) => {
                    format!("its markers are hidden by {}", by.join(", "))
                }
                None => "untracked".into(),
            };
            self.push(
                &mut out,
                t,
                EventKind::TrackingLost,
                format!("the mocap lost the robot{dead} {at}: {why}"),
            );
        }
        self.keep(out)
    }

    /// The verdict's divergences so far ([`crate::model::verdict::Judge::divergences`]): those
    /// begun or ended since the last look.
    pub fn divergences(&mut self, all: &[Divergence]) -> Vec<RunEvent> {
        let mut out = Vec::new();
        for d in all.iter().skip(self.divergences_started) {
            self.divergences_started += 1;
            self.push(
                &mut out,
                d.start_s,
                EventKind::DivergenceStarted,
                format!(
                    "the estimate diverged from the truth while tracked (heading error {}, position error {:.2} m)",
                    angle(d.start_heading_error_rad),
                    d.start_position_error_m
                ),
            );
        }
        let ended: Vec<(f64, f64)> = all
            .iter()
            .skip(self.divergences_ended)
            .map_while(|d| d.end_s.map(|end| (end, d.worst_heading_error_rad)))
            .collect();
        for (end, worst) in ended {
            self.divergences_ended += 1;
            self.push(
                &mut out,
                end,
                EventKind::DivergenceEnded,
                format!(
                    "the estimate is back with the truth (its heading error was {} at worst)",
                    angle(worst)
                ),
            );
        }
        self.keep(out)
    }

    /// Every event so far, in time order.
    pub fn finish(mut self) -> Vec<RunEvent> {
        self.events.sort_by(|a, b| a.t.total_cmp(&b.t));
        self.events
    }
}

/// A trace event string of run time `t` (of `robot`, with several) as an event in words;
/// `None` for what another event already says ([`in_words`]). How a recording without its
/// `events.json` is read back.
pub fn trace_event(t: f64, raw: &str, robot: Option<&str>) -> Option<RunEvent> {
    let (kind, text) = in_words(raw)?;
    Some(RunEvent {
        t,
        kind,
        text,
        robot: robot.map(str::to_string),
    })
}

/// A trace event in words, with its kind; `None` for what another event already says (the
/// stall's and the untracked replies' one per request).
pub fn in_words(event: &str) -> Option<(EventKind, String)> {
    use EventKind::*;
    if event.starts_with("robotat: stalled") || event.starts_with("robotat: untracked, no reply") {
        return None;
    }
    let said = |kind, text: &str| Some((kind, text.to_string()));
    if let Some(rest) = event.strip_prefix("3pi: ") {
        return Some(device_in_words(rest));
    }
    match event {
        "robotat: firmware connected" => {
            return said(FirmwareConnected, "the firmware connected to the mocap")
        }
        "robotat: firmware disconnected" => {
            return said(
                FirmwareDisconnected,
                "the firmware closed its mocap connection",
            )
        }
        "robotat: connection reset" => {
            return said(FaultInjected, "mocap: the connection was reset (fault)")
        }
        "firmware: process ended" => return said(FirmwareExited, "the firmware's process ended"),
        _ => {}
    }
    if event.starts_with("robotat: reply dropped") {
        return said(FaultInjected, "mocap: a pose reply was dropped (fault)");
    }
    if let Some(rest) = event.strip_prefix("firmware: ") {
        return Some((FirmwareReport, format!("the firmware: {rest}")));
    }
    Some((Note, event.to_string()))
}

/// fake-3pi's event (its debug text after `3pi: `) in words.
fn device_in_words(debug: &str) -> (EventKind, String) {
    use EventKind::*;
    let field = |name: &str| -> Option<&str> {
        let start = debug.find(&format!("{name}: "))? + name.len() + 2;
        let rest = &debug[start..];
        let end = rest.find([',', '}']).unwrap_or(rest.len());
        Some(rest[..end].trim())
    };
    if debug.starts_with("Fault") {
        let fault = field("fault").unwrap_or("");
        let text = match fault {
            "BitFlipped" => "a bit flipped in an odometry report".to_string(),
            "ByteDropped" => "a byte of an odometry report was lost".into(),
            "Concatenated" => "an odometry report was held back and sent with the next".into(),
            "Delayed" => "an odometry report was sent late".into(),
            f if f.starts_with("Split") => {
                let at = debug
                    .split("Split { at: ")
                    .nth(1)
                    .and_then(|r| r.split(' ').next())
                    .unwrap_or("?");
                format!("an odometry report was split in two writes (cut at byte {at})")
            }
            other => format!("serial fault {other}"),
        };
        return (FaultInjected, format!("3pi: {text} (fault)"));
    }
    if debug.starts_with("WatchdogStop") {
        return (
            Note,
            "3pi: no wheel command for too long: the watchdog stopped the wheels".into(),
        );
    }
    if debug.starts_with("CommandRejected") {
        let reason = field("reason").unwrap_or("?");
        return (
            Note,
            format!("3pi: a wheel command was rejected ({reason})"),
        );
    }
    if debug.starts_with("GarbageSkipped") {
        let bytes = field("bytes").unwrap_or("?");
        return (
            Note,
            format!("3pi: {bytes} bytes of garbage skipped on the serial line"),
        );
    }
    (Note, format!("3pi: {debug}"))
}

/// What only the finished run knows, for one robot's `summary`: the firmware's start (at
/// 0 s), its failure, the console expectations met or failed, the run's end and the verdict
/// (at the run's end; its text says when it was decided).
pub fn end_events(
    summary: &Summary,
    failure: Option<crate::model::failure::FailureKind>,
) -> Vec<RunEvent> {
    use crate::model::failure::FailureKind;
    let robot = summary.robot.clone();
    let event = |t: f64, kind, text: String| RunEvent {
        t,
        kind,
        text,
        robot: robot.clone(),
    };
    let end = summary.duration_s;
    let mut out = vec![event(
        0.0,
        EventKind::FirmwareStarted,
        format!("the firmware {} started", summary.firmware),
    )];
    if let (Some(kind), Some(text)) = (failure, &summary.firmware_failure) {
        let first = text.lines().next().unwrap_or_default().to_string();
        let kind = match kind {
            FailureKind::Crashed => EventKind::FirmwareCrashed,
            FailureKind::Exited => EventKind::FirmwareExited,
            FailureKind::Hung | FailureKind::NeverStarted => EventKind::FirmwareHung,
        };
        out.push(event(end, kind, first));
    }
    for a in summary
        .assertions
        .iter()
        .filter(|a| a.name.starts_with("expect") || a.name.starts_with("fail_on"))
    {
        let detail = a.detail.clone().unwrap_or_default();
        let (t, kind) = match (a.ok, a.name.starts_with("expect")) {
            (true, true) => (a.value.min(end), EventKind::ExpectationMet),
            (false, true) => (end, EventKind::ExpectationFailed),
            (true, false) => (end, EventKind::ExpectationMet),
            (false, false) => (a.value.min(end), EventKind::ExpectationFailed),
        };
        let word = if a.ok { "met" } else { "failed" };
        out.push(event(t, kind, format!("{} {word}: {detail}", a.name)));
    }
    out.push(event(
        end,
        EventKind::RunEnded,
        format!("the run ended at {end:.1} s"),
    ));
    let verdict = verdict_name(summary.verdict);
    let decided = if (summary.verdict_at_s - end).abs() < 0.05 {
        String::new()
    } else {
        format!(" (decided at {:.1} s)", summary.verdict_at_s)
    };
    out.push(event(
        end,
        EventKind::Verdict,
        format!("verdict {verdict}{decided}: {}", summary.cause),
    ));
    out
}

/// The spans from each `start` kind to the next `end` kind (or the run's end at `until`), in
/// time order: a stall, tracking lost, a dead zone passage, a divergence.
pub fn spans(events: &[RunEvent], start: EventKind, end: EventKind, until: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut open: Option<f64> = None;
    for e in events {
        if e.kind == start && open.is_none() {
            open = Some(e.t);
        } else if e.kind == end {
            if let Some(s) = open.take() {
                out.push((s, e.t));
            }
        }
    }
    out.extend(open.map(|s| (s, until.max(s))));
    out
}

/// Every event as `events.json` holds them: a JSON array, one event a line.
pub fn to_json(events: &[RunEvent]) -> String {
    let mut s = String::from("[\n");
    for (i, e) in events.iter().enumerate() {
        s.push_str(&serde_json::to_string(e).unwrap_or_default());
        s.push_str(if i + 1 < events.len() { ",\n" } else { "\n" });
    }
    s.push_str("]\n");
    s
}

#[cfg(test)]
mod tests;
