//! The view's events: each with its run time, a kind, plain words and (with several robots)
//! its robot's name. The trace's event strings become kind `rig`, their Rust debug shapes
//! (`3pi: Fault { at: 500ms, fault: BitFlipped }`) put in words ([`plain_words`]); a run
//! directory's `events.json` (the run's timeline, written beside the report) replaces them in
//! a replay when present ([`parse_events_json`]).

use serde::{Deserialize, Serialize};

/// One event as the page lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewEvent {
    /// Run time (s).
    pub t: f64,
    /// What happened, `snake_case` (`rig` for the trace's own event strings).
    pub kind: String,
    /// In plain words.
    pub text: String,
    /// The robot it happened to, with several.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
}

impl ViewEvent {
    /// A trace event string of run time `t`, of `robot` when there are several.
    pub fn of_trace(t: f64, raw: &str, robot: Option<&str>) -> ViewEvent {
        ViewEvent {
            t,
            kind: "rig".into(),
            text: plain_words(raw),
            robot: robot.map(str::to_string),
        }
    }
}

/// `events.json`: a JSON array of `{"t", "kind", "text", "robot"?}`; errors say what is wrong.
pub fn parse_events_json(text: &str) -> Result<Vec<ViewEvent>, String> {
    let events: Vec<ViewEvent> = serde_json::from_str(text).map_err(|e| e.to_string())?;
    if let Some(bad) = events.iter().find(|e| !e.t.is_finite()) {
        return Err(format!("event `{}`: time is not a number", bad.text));
    }
    Ok(events)
}

/// A trace event string in plain words: `3pi: Fault { at: 500ms, fault: BitFlipped }` →
/// `3pi: serial fault injected: bit flipped`; text of no known shape is kept as it is.
pub fn plain_words(raw: &str) -> String {
    let (prefix, body) = match raw.split_once(": ") {
        Some((p, b)) if !p.contains(' ') && starts_upper(b) => (Some(p), b),
        _ => (None, raw),
    };
    let Some(words) = debug_in_words(body) else {
        return raw.to_string();
    };
    match prefix {
        Some(p) => format!("{p}: {words}"),
        None => words,
    }
}

fn starts_upper(s: &str) -> bool {
    s.chars().next().is_some_and(|c| c.is_ascii_uppercase())
}

/// `Name { field: value, … }` or `Name` (a Rust debug value) in words; `None` for anything else.
fn debug_in_words(s: &str) -> Option<String> {
    let s = s.trim();
    let (name, fields) = match s.split_once(" { ") {
        Some((name, rest)) => (name, Some(rest.strip_suffix(" }")?)),
        None => (s, None),
    };
    if !starts_upper(name) || !name.chars().all(|c| c.is_ascii_alphanumeric()) {
        return None;
    }
    let mut parts: Vec<String> = Vec::new();
    for field in fields.map(split_top_level).unwrap_or_default() {
        let (key, value) = field.split_once(": ")?;
        // the device's own clock: the event's run time is beside it already
        if key == "at" && value.ends_with('s') {
            continue;
        }
        let value = debug_in_words(value).unwrap_or_else(|| value.to_string());
        parts.push(match key {
            "fault" | "reason" => value,
            "bytes" => format!("{value} bytes"),
            _ => format!("{} {value}", key.replace('_', " ")),
        });
    }
    let head = match name {
        "Fault" => "serial fault injected".to_string(),
        "CommandRejected" => "command rejected".to_string(),
        "GarbageSkipped" => "garbage skipped".to_string(),
        "WatchdogStop" => "watchdog stopped the wheels".to_string(),
        other => camel_to_words(other),
    };
    Some(if parts.is_empty() {
        head
    } else {
        format!("{head}: {}", parts.join(", "))
    })
}

/// `a: 1, b: X { c: 2 }` split at its top-level commas.
fn split_top_level(s: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let mut depth = 0i32;
    let mut start = 0;
    for (i, c) in s.char_indices() {
        match c {
            '{' | '[' | '(' => depth += 1,
            '}' | ']' | ')' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(s[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(s[start..].trim());
    parts.retain(|p| !p.is_empty());
    parts
}

/// `BitFlipped` → `bit flipped`.
fn camel_to_words(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_ascii_uppercase() {
            if i > 0 {
                out.push(' ');
            }
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_device_events_read_as_words() {
        let cases = [
            (
                "3pi: Fault { at: 500ms, fault: BitFlipped }",
                "3pi: serial fault injected: bit flipped",
            ),
            (
                "3pi: Fault { at: 1.2s, fault: Split { at: 12 } }",
                "3pi: serial fault injected: split: at 12",
            ),
            (
                "3pi: CommandRejected { at: 2s, reason: NotFinite }",
                "3pi: command rejected: not finite",
            ),
            (
                "3pi: GarbageSkipped { at: 3s, bytes: 5 }",
                "3pi: garbage skipped: 5 bytes",
            ),
            (
                "3pi: WatchdogStop { at: 4.5s }",
                "3pi: watchdog stopped the wheels",
            ),
            ("robotat: firmware connected", "robotat: firmware connected"),
            ("robotat: reply dropped [3]", "robotat: reply dropped [3]"),
            ("firmware: process ended", "firmware: process ended"),
        ];
        for (raw, words) in cases {
            assert_eq!(plain_words(raw), words, "{raw}");
        }
    }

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
