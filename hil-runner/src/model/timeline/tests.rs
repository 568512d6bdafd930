use super::*;
use crate::model::trace::{MocapBody, MocapRecord};

fn step(t: f64, events: &[&str], replied: bool) -> TraceStep {
    TraceStep {
        t,
        events: events.iter().map(|e| e.to_string()).collect(),
        mocap: if replied {
            vec![MocapRecord::Reply {
                bodies: vec![MocapBody {
                    id: 125,
                    tracked: true,
                    pose: [0.0; 7],
                    untracked_sent: None,
                }],
                latency_s: 0.0,
                request_link_s: None,
                reply_link_s: None,
            }]
        } else {
            Vec::new()
        },
        ..TraceStep::default()
    }
}

fn sample(t: f64, x: f64, out_of_lane: bool, off_route: bool) -> SampleState {
    SampleState {
        t,
        x,
        y: 0.0,
        cross_track_m: if off_route { 0.6 } else { 0.02 },
        out_of_lane,
        off_route,
        completed: false,
    }
}

fn kinds(events: &[RunEvent]) -> Vec<(f64, EventKind)> {
    events.iter().map(|e| (e.t, e.kind)).collect()
}

#[test]
fn faults_are_said_in_words() {
    assert_eq!(
        in_words("3pi: Fault { at: 500ms, fault: BitFlipped }"),
        Some((
            EventKind::FaultInjected,
            "3pi: a bit flipped in an odometry report (fault)".into()
        ))
    );
    let (kind, text) = in_words("3pi: Fault { at: 1.2s, fault: Split { at: 7 } }").unwrap();
    assert_eq!(kind, EventKind::FaultInjected);
    assert_eq!(
        text,
        "3pi: an odometry report was split in two writes (cut at byte 7) (fault)"
    );
    assert_eq!(
        in_words("robotat: reply dropped [125]").unwrap().0,
        EventKind::FaultInjected
    );
    assert_eq!(
        in_words("robotat: firmware connected").unwrap().0,
        EventKind::FirmwareConnected
    );
    assert_eq!(
        in_words("firmware: process ended").unwrap().0,
        EventKind::FirmwareExited
    );
    let (kind, text) = in_words("3pi: GarbageSkipped { at: 2s, bytes: 3 }").unwrap();
    assert_eq!(
        (kind, text.as_str()),
        (
            EventKind::Note,
            "3pi: 3 bytes of garbage skipped on the serial line"
        )
    );
    // said once by the stall's start, not once per request
    assert_eq!(in_words("robotat: stalled, no reply [125]"), None);
    assert_eq!(
        in_words("something new"),
        Some((EventKind::Note, "something new".into()))
    );
}

#[test]
fn a_stall_is_one_span_from_its_first_unanswered_request_to_the_next_reply() {
    let mut tl = Timeline::new(None, Vec::new());
    tl.observe(&step(2.9, &[], true));
    let started = tl.observe(&step(3.0, &["robotat: stalled, no reply [125]"], false));
    assert_eq!(kinds(&started), [(3.0, EventKind::MocapStallStarted)]);
    assert!(tl
        .observe(&step(3.5, &["robotat: stalled, no reply [125]"], false))
        .is_empty());
    let ended = tl.observe(&step(4.02, &[], true));
    assert_eq!(kinds(&ended), [(4.02, EventKind::MocapStallEnded)]);
    let events = tl.finish();
    assert_eq!(
        spans(
            &events,
            EventKind::MocapStallStarted,
            EventKind::MocapStallEnded,
            10.0
        ),
        [(3.0, 4.02)]
    );
}

#[test]
fn samples_give_each_change_once_at_its_time() {
    let mut tl = Timeline::new(None, vec![(1.0, 0.0, 0.1)]);
    assert!(tl.sample(sample(0.0, 0.0, false, false)).is_empty());
    assert_eq!(
        kinds(&tl.sample(sample(0.5, 0.2, true, false))),
        [(0.5, EventKind::LaneDepartureEntered)]
    );
    assert!(tl.sample(sample(0.52, 0.3, true, false)).is_empty());
    assert_eq!(
        kinds(&tl.sample(sample(0.6, 0.4, true, true))),
        [(0.6, EventKind::OffRouteEntered)]
    );
    assert_eq!(
        kinds(&tl.sample(sample(0.7, 0.5, false, false))),
        [
            (0.7, EventKind::LaneDepartureLeft),
            (0.7, EventKind::OffRouteLeft)
        ]
    );
    assert_eq!(
        kinds(&tl.sample(sample(0.8, 0.98, false, false))),
        [(0.8, EventKind::DeadZoneEntered)]
    );
    let lost = tl.tracking(0.81, (0.98, 0.0), false, Some(LostWhy::Zeros));
    assert_eq!(kinds(&lost), [(0.81, EventKind::TrackingLost)]);
    assert!(
        lost[0].text.contains("in a mocap dead zone"),
        "{}",
        lost[0].text
    );
    assert!(lost[0].text.contains("zeros"), "{}", lost[0].text);
    assert_eq!(
        kinds(&tl.sample(sample(0.9, 1.2, false, false))),
        [(0.9, EventKind::DeadZoneLeft)]
    );
    let back = tl.tracking(0.95, (1.2, 0.0), true, None);
    assert_eq!(kinds(&back), [(0.95, EventKind::TrackingRegained)]);
    let mut done = sample(1.0, 1.3, false, false);
    done.completed = true;
    assert_eq!(kinds(&tl.sample(done)), [(1.0, EventKind::RouteCompleted)]);
    assert!(tl.sample(done).is_empty(), "completed once");
}

#[test]
fn the_verdicts_divergences_are_the_timelines() {
    use crate::model::recorder::EstimateSample;
    use crate::model::verdict::Judge;
    let mut judge = Judge::new(
        crate::model::scenario::VerdictRules::default(),
        &[(0.0, 0.0), (1.0, 0.0)],
    );
    let mut tl = Timeline::new(None, Vec::new());
    let report = |t: f64, heading: f64| EstimateSample {
        t,
        x: 0.0,
        y: 0.0,
        theta: 0.0,
        position_error_m: 0.01,
        heading_error_rad: heading,
        lag_s: 0.0,
        position_error_at_lag_m: 0.01,
        heading_error_at_lag_rad: heading,
    };
    judge.mocap(0.0, true, 0.0, 0.0);
    let mut said = Vec::new();
    for k in 0..60 {
        let t = f64::from(k) * 0.1;
        // off from 1.0 s to 2.0 s, good after
        let heading = if (1.0..2.0).contains(&t) { 3.0 } else { 0.0 };
        judge.estimate(t, &report(t, heading));
        said.extend(tl.divergences(judge.divergences()));
    }
    let d = judge.divergences();
    assert_eq!(d.len(), 1);
    assert_eq!(
        kinds(&said),
        [
            (d[0].start_s, EventKind::DivergenceStarted),
            (d[0].end_s.unwrap(), EventKind::DivergenceEnded)
        ]
    );
    assert!(
        said[0].text.contains("°"),
        "degrees beside radians: {}",
        said[0].text
    );
}

#[test]
fn the_finished_run_adds_its_start_expectations_end_and_verdict() {
    let mut s: Summary =
        serde_json::from_str(include_str!("../../../tests/data/summary.json")).unwrap();
    s.duration_s = 12.0;
    s.assertions
        .push(crate::model::summary::AssertionResult::console(
            "expect: ready".into(),
            true,
            1.5,
            12.0,
            "seen at t = 1.500 s: ready".into(),
        ));
    let events = end_events(&s, None);
    let k = kinds(&events);
    assert_eq!(k.first(), Some(&(0.0, EventKind::FirmwareStarted)));
    assert!(k.contains(&(1.5, EventKind::ExpectationMet)), "{k:?}");
    assert_eq!(
        &k[k.len() - 2..],
        [(12.0, EventKind::RunEnded), (12.0, EventKind::Verdict)]
    );
    assert!(events.last().unwrap().text.contains(&s.cause));
    let json = to_json(&events);
    let back: Vec<RunEvent> = serde_json::from_str(&json).unwrap();
    assert_eq!(back, events);
    assert!(json.contains("\"kind\":\"firmware_started\""), "{json}");
    assert!(
        !json.contains("\"robot\""),
        "robot left out when none: {json}"
    );
}
