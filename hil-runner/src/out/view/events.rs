//! The view's events: the run's timeline ([`crate::model::timeline`]), each with its run
//! time, a kind, plain words and (with several robots) its robot's name — handed to a live
//! view by the recorder as they happen, read back from a run directory's `events.json`
//! ([`parse_events_json`]), or, for a recording without one, its trace's event strings put in
//! words as the timeline puts them ([`crate::model::timeline::trace_event`]).

/// One event as the page lists it: the timeline's.
pub type ViewEvent = crate::model::timeline::RunEvent;

/// `events.json`: a JSON array of `{"t", "kind", "text", "robot"?}`; errors say what is wrong.
pub fn parse_events_json(text: &str) -> Result<Vec<ViewEvent>, String> {
    let events: Vec<ViewEvent> = serde_json::from_str(text).map_err(|e| e.to_string())?;
    if let Some(bad) = events.iter().find(|e| !e.t.is_finite()) {
        return Err(format!("event `{}`: time is not a number", bad.text));
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_json_is_read_and_bad_input_named() {
        let events = parse_events_json(
            r#"[{"t": 1.5, "kind": "lane_departure", "text": "left the lane", "robot": "bus"},
                {"t": 2, "kind": "verdict", "text": "passed"}]"#,
        )
        .unwrap();
        assert_eq!(events.len(), 2);
        assert_eq!(events[0].robot.as_deref(), Some("bus"));
        assert_eq!(events[1].robot, None);
        assert_eq!(
            serde_json::to_string(&events[1]).unwrap(),
            r#"{"t":2.0,"kind":"verdict","text":"passed"}"#
        );
        let e = parse_events_json(r#"[{"t": "soon", "kind": "x", "text": "y"}]"#).unwrap_err();
        assert!(e.contains("invalid type"), "{e}");
        assert!(parse_events_json("{}").is_err());
    }
}
