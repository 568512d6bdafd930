//! Console expectations: what the firmware must print (`[[expect]]`) and what it must never
//! print (`[[fail_on]]`), checked against its console as the run recorded it, line by line with
//! the run time each line was seen (as Wokwi's `--expect-text`/`--fail-text` and
//! pytest-embedded's `dut.expect` do for a device's output).
//!
//! ```toml
//! [[expect]]
//! text = "connected to Robotat"     # a substring of one line
//! within_s = 5.0                    # optional: seen by t = 5 s of run time
//! [[expect]]
//! regex = 'goal \(-?\d+\.\d+, -?\d+\.\d+\)'   # or a regular expression (the `regex` crate's syntax)
//! [[fail_on]]
//! text = "Guru Meditation"          # any line holding it fails the run
//! ```
//!
//! The console is, per target: an `exec:`/`idf:` process's stdout and stderr
//! ([`crate::io::process`]); the bench ESP32's USB console when `bench.console` names its device
//! ([`crate::io::serial_console`], read on a thread); the reference firmware's own event lines.
//! Both readers share one bounded line reader ([`crate::io::line_reader`]) over the sans-IO
//! [`LineSplitter`] and [`ConsoleLog`] here, which hold the one set of limits.
//!
//! What a line's time `t` means:
//! - **real clock** (`exec:`, `bench`, `idf:` with `--clock real`): wall time since the run
//!   started when the rig's reader got the line (the firmware printed it at most one reader
//!   poll, 50 ms, earlier, plus pipe and serial buffering);
//! - **virtual clock, `idf:`**: the virtual instant of the app's turn in which it was printed.
//!   Code between two blocking calls takes no virtual time, so that instant is when the app
//!   printed it; before the clock moves on the runner waits until the output readers have taken
//!   every byte the app wrote (bounded by [`crate::io::process::SETTLE_LIMIT`] of wall time; past
//!   that a line is tagged with a later turn's instant, never an earlier one);
//! - **virtual clock, reference firmware**: the run time of the step that logged the event.
//!
//! Each expectation and each `fail_on` becomes one assertion in `summary.json` (`expect: "…"`,
//! `fail_on: "…"`; a regex as `/…/`) and one `<testcase>` in JUnit. `expect`: `value` is the run
//! time of the first matching line, `limit` is `within_s` (else the run's duration), `detail`
//! quotes the line. `fail_on`: `value` counts the matching lines, `limit` is 0.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::model::summary::AssertionResult;

/// One console line and the run time it was seen (s; see the module doc for what it means
/// on each clock).
#[derive(Clone, Debug, PartialEq)]
pub struct ConsoleLine {
    pub t: f64,
    pub text: String,
}

/// `[[expect]]`: a line the firmware must print, optionally by `within_s`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConsoleExpectation {
    /// A substring of one line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// A regular expression one line matches (the `regex` crate's syntax).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regex: Option<String>,
    /// The line must come by this run time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within_s: Option<f64>,
}

/// `[[fail_on]]`: a line that fails the run wherever it appears.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConsoleFailOn {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regex: Option<String>,
}

/// A compiled pattern: a substring or a regular expression.
#[derive(Clone, Debug)]
pub enum LinePattern {
    Text(String),
    Regex(regex::Regex),
}

impl LinePattern {
    /// The pattern of a `text`/`regex` pair: exactly one of them, a regex that compiles.
    pub fn new(text: Option<&str>, regex: Option<&str>) -> Result<LinePattern, String> {
        match (text, regex) {
            (Some(""), None) => Err("`text` is empty: it would match every line".into()),
            (Some(t), None) => Ok(LinePattern::Text(t.to_string())),
            (None, Some(r)) => regex::Regex::new(r)
                .map(LinePattern::Regex)
                .map_err(|e| format!("`regex` does not compile: {}", one_line(&e.to_string()))),
            (Some(_), Some(_)) => Err("give `text` or `regex`, not both".into()),
            (None, None) => Err("needs `text = \"…\"` (a substring) or `regex = \"…\"`".into()),
        }
    }

    pub fn matches(&self, line: &str) -> bool {
        match self {
            LinePattern::Text(t) => line.contains(t.as_str()),
            LinePattern::Regex(r) => r.is_match(line),
        }
    }

    /// As the assertion's name shows it: `"text"` or `/regex/`.
    pub fn label(&self) -> String {
        match self {
            LinePattern::Text(t) => format!("{t:?}"),
            LinePattern::Regex(r) => format!("/{}/", r.as_str()),
        }
    }
}

/// The regex crate's multi-line error message as one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// What is wrong with the `[[expect]]` and `[[fail_on]]` tables: dotted key and message, for
/// [`crate::model::scenario::check`].
pub fn problems(
    expect: &[ConsoleExpectation],
    fail_on: &[ConsoleFailOn],
    longest_s: f64,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (i, e) in expect.iter().enumerate() {
        let key = format!("expect[{i}]");
        if let Err(m) = LinePattern::new(e.text.as_deref(), e.regex.as_deref()) {
            let at = if e.regex.is_some() && e.text.is_none() {
                format!("{key}.regex")
            } else {
                key.clone()
            };
            out.push((at, format!("{key}: {m}")));
        }
        if let Some(w) = e.within_s {
            if !(w.is_finite() && w > 0.0 && w <= longest_s) {
                out.push((
                    format!("{key}.within_s"),
                    format!("{key}.within_s = {w}: must be in (0, {longest_s}] s"),
                ));
            }
        }
    }
    for (i, f) in fail_on.iter().enumerate() {
        let key = format!("fail_on[{i}]");
        if let Err(m) = LinePattern::new(f.text.as_deref(), f.regex.as_deref()) {
            let at = if f.regex.is_some() && f.text.is_none() {
                format!("{key}.regex")
            } else {
                key.clone()
            };
            out.push((at, format!("{key}: {m}")));
        }
    }
    out
}

/// The console assertions of a run: one per `[[expect]]`, then one per `[[fail_on]]`.
/// `lines` is `None` when the run recorded no console.
pub fn check(
    expect: &[ConsoleExpectation],
    fail_on: &[ConsoleFailOn],
    lines: Option<&[ConsoleLine]>,
    duration_s: f64,
) -> Vec<AssertionResult> {
    let mut out = Vec::new();
    let none: &[ConsoleLine] = &[];
    let console = lines.unwrap_or(none);
    let span = match console.len() {
        1 => "1 line".to_string(),
        n => format!("{n} lines"),
    };
    for e in expect {
        let limit = e.within_s.unwrap_or(duration_s);
        let result = match LinePattern::new(e.text.as_deref(), e.regex.as_deref()) {
            Err(m) => AssertionResult::console(format!("expect: {m}"), false, 0.0, limit, m),
            Ok(p) => {
                let name = format!("expect: {}", p.label());
                match (lines, console.iter().find(|l| p.matches(&l.text))) {
                    (None, _) => AssertionResult::console(
                        name,
                        false,
                        duration_s,
                        limit,
                        "no console was recorded".into(),
                    ),
                    (_, Some(l)) => {
                        let ok = e.within_s.map_or(true, |w| l.t <= w);
                        let late = if ok { "" } else { ", later than within_s" };
                        let detail = format!("seen at t = {:.3} s{late}: {}", l.t, l.text);
                        AssertionResult::console(name, ok, l.t, limit, detail)
                    }
                    (_, None) => AssertionResult::console(
                        name,
                        false,
                        duration_s,
                        limit,
                        format!("not seen in the console ({span} over {duration_s:.3} s)"),
                    ),
                }
            }
        };
        out.push(result);
    }
    for f in fail_on {
        let result = match LinePattern::new(f.text.as_deref(), f.regex.as_deref()) {
            Err(m) => AssertionResult::console(format!("fail_on: {m}"), false, 0.0, 0.0, m),
            Ok(p) => {
                let name = format!("fail_on: {}", p.label());
                let hits: Vec<&ConsoleLine> =
                    console.iter().filter(|l| p.matches(&l.text)).collect();
                let detail = match (lines, hits.first()) {
                    (None, _) => "no console was recorded".to_string(),
                    (_, Some(l)) => format!(
                        "{} matching line(s), the first at t = {:.3} s: {}",
                        hits.len(),
                        l.t,
                        l.text
                    ),
                    (_, None) => format!("not in the console ({span})"),
                };
                AssertionResult::console(
                    name,
                    lines.is_some() && hits.is_empty(),
                    hits.len() as f64,
                    0.0,
                    detail,
                )
            }
        };
        out.push(result);
    }
    out
}

/// Lines of the firmware's output kept for the failure report (the last ones).
pub const KEPT_LINES: usize = 20;
/// A line longer than this is cut (the rest is counted, not kept).
pub const MAX_LINE_BYTES: usize = 2048;
/// The console log keeps at most this many bytes of lines (the first).
pub const CONSOLE_LOG_BYTES: usize = 10 * 1024 * 1024;

/// Splits a firmware's output bytes into console lines, sans-IO: a line ends at `\n`, is cut
/// at [`MAX_LINE_BYTES`] (the cut says how many bytes it lost) and is [`clean`]ed.
#[derive(Debug, Default)]
pub struct LineSplitter {
    line: Vec<u8>,
    cut: usize,
}

impl LineSplitter {
    /// Takes `bytes`; gives each line they complete to `emit`.
    pub fn push(&mut self, bytes: &[u8], mut emit: impl FnMut(String)) {
        let mut rest = bytes;
        while !rest.is_empty() {
            let (part, newline) = match rest.iter().position(|&b| b == b'\n') {
                Some(i) => (&rest[..i], Some(i)),
                None => (rest, None),
            };
            let room = MAX_LINE_BYTES - self.line.len();
            let kept = room.min(part.len());
            self.line.extend_from_slice(&part[..kept]);
            self.cut += part.len() - kept;
            match newline {
                Some(i) => {
                    emit(self.take());
                    rest = &rest[i + 1..];
                }
                None => rest = &[],
            }
        }
    }

    /// The unterminated last line, if there is one (at the end of the stream). A cut line is
    /// never empty: bytes are cut only once it holds [`MAX_LINE_BYTES`].
    pub fn finish(&mut self) -> Option<String> {
        (!self.line.is_empty()).then(|| self.take())
    }

    fn take(&mut self) -> String {
        let mut text = clean(&self.line);
        if self.cut > 0 {
            text.push_str(&format!(" …[line cut, {} more bytes]", self.cut));
        }
        self.line.clear();
        self.cut = 0;
        text
    }
}

/// A console line as text: invalid UTF-8 replaced, ANSI colour codes (ESP-IDF's log colours)
/// and carriage returns removed, other control characters shown as `·`.
pub fn clean(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\u{1b}' && chars.peek() == Some(&'[') {
            // CSI … final byte in @..~
            chars.next();
            for c in chars.by_ref() {
                if ('@'..='~').contains(&c) {
                    break;
                }
            }
        } else if c == '\r' {
        } else if c.is_control() && c != '\t' {
            out.push('·');
        } else {
            out.push(c);
        }
    }
    out
}

/// A firmware's console as the rig keeps it, bounded whatever the firmware prints: the first
/// [`CONSOLE_LOG_BYTES`] of lines with the run time each was seen (`firmware.log`, the console
/// expectations), the last [`KEPT_LINES`] (the failure report), and how much did not fit.
#[derive(Debug, Default)]
pub struct ConsoleLog {
    last: VecDeque<String>,
    log: Vec<ConsoleLine>,
    log_bytes: usize,
    dropped_lines: u64,
    dropped_bytes: u64,
}

impl ConsoleLog {
    /// Keeps `text`, seen at run time `t`, if there is room.
    pub fn push(&mut self, t: f64, text: String) {
        if self.last.len() == KEPT_LINES {
            self.last.pop_front();
        }
        if self.log_bytes + text.len() + 1 > CONSOLE_LOG_BYTES {
            self.dropped_lines += 1;
            self.dropped_bytes += text.len() as u64 + 1;
        } else {
            self.log_bytes += text.len() + 1;
            self.log.push(ConsoleLine {
                t,
                text: text.clone(),
            });
        }
        self.last.push_back(text);
    }

    /// The last lines, at most [`KEPT_LINES`].
    pub fn last_lines(&self) -> Vec<String> {
        self.last.iter().cloned().collect()
    }

    /// The kept lines with their run times.
    pub fn lines(&self) -> &[ConsoleLine] {
        &self.log
    }

    /// `firmware.log`: the kept lines, then a line saying how much more there was.
    pub fn text(&self) -> String {
        let mut log: String = self.log.iter().map(|l| format!("{}\n", l.text)).collect();
        if self.dropped_lines > 0 {
            log.push_str(&format!(
                "[hil-runner: firmware.log is full at {} MiB; {} more lines ({} bytes) not kept]\n",
                CONSOLE_LOG_BYTES >> 20,
                self.dropped_lines,
                self.dropped_bytes
            ));
        }
        log
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines() -> Vec<ConsoleLine> {
        [
            (0.0, "I (0) app: boot"),
            (2.1, "I (2100) app: connected to Robotat"),
            (3.0, "W (3000) app: goal (0.50, -1.20)"),
        ]
        .into_iter()
        .map(|(t, s)| ConsoleLine { t, text: s.into() })
        .collect()
    }

    fn expect(
        text: Option<&str>,
        regex: Option<&str>,
        within_s: Option<f64>,
    ) -> ConsoleExpectation {
        ConsoleExpectation {
            text: text.map(Into::into),
            regex: regex.map(Into::into),
            within_s,
        }
    }

    #[test]
    fn expectations_find_their_line_and_its_time() {
        let l = lines();
        let r = check(
            &[
                expect(Some("connected to Robotat"), None, Some(3.0)),
                expect(Some("connected to Robotat"), None, Some(2.0)),
                expect(None, Some(r"goal \(-?\d+\.\d+, -?\d+\.\d+\)"), None),
                expect(Some("never printed"), None, None),
            ],
            &[],
            Some(&l),
            12.5,
        );
        let got: Vec<(&str, bool, f64, f64)> = r
            .iter()
            .map(|a| (a.name.as_str(), a.ok, a.value, a.limit))
            .collect();
        assert_eq!(
            got,
            [
                ("expect: \"connected to Robotat\"", true, 2.1, 3.0),
                ("expect: \"connected to Robotat\"", false, 2.1, 2.0),
                (
                    r"expect: /goal \(-?\d+\.\d+, -?\d+\.\d+\)/",
                    true,
                    3.0,
                    12.5
                ),
                ("expect: \"never printed\"", false, 12.5, 12.5),
            ]
        );
        assert!(r[1]
            .detail
            .as_deref()
            .unwrap()
            .contains("later than within_s"));
        assert!(r[3].detail.as_deref().unwrap().contains("not seen"));
    }

    #[test]
    fn fail_on_counts_matching_lines() {
        let l = lines();
        let fail = |t: &str| ConsoleFailOn {
            text: Some(t.into()),
            regex: None,
        };
        let r = check(&[], &[fail("W ("), fail("Guru Meditation")], Some(&l), 12.5);
        assert_eq!((r[0].ok, r[0].value), (false, 1.0));
        assert!(r[0].detail.as_deref().unwrap().contains("t = 3.000 s"));
        assert_eq!((r[1].ok, r[1].value), (true, 0.0));
        // without a console, nothing can be said to be absent
        let r = check(&[], &[fail("x")], None, 1.0);
        assert!(!r[0].ok);
    }

    #[test]
    fn bad_tables_are_named() {
        let p = problems(
            &[
                expect(None, Some("goal ("), None),
                expect(Some("a"), Some("b"), None),
                expect(None, None, None),
                expect(Some("x"), None, Some(-1.0)),
            ],
            &[ConsoleFailOn::default()],
            86_400.0,
        );
        let keys: Vec<&str> = p.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "expect[0].regex",
                "expect[1]",
                "expect[2]",
                "expect[3].within_s",
                "fail_on[0]"
            ]
        );
        assert!(p[0].1.contains("does not compile"), "{}", p[0].1);
    }

    #[test]
    fn colour_codes_and_controls_are_cleaned() {
        assert_eq!(clean(b"\x1b[0;32mI (10) app: ok\x1b[0m"), "I (10) app: ok");
        assert_eq!(clean(b"a\x07b"), "a·b");
    }

    #[test]
    fn lines_split_at_newlines_across_reads_and_the_last_comes_at_the_end() {
        let mut split = LineSplitter::default();
        let mut got = Vec::new();
        split.push(b"a\nb", |l| got.push(l));
        assert_eq!(got, ["a"]);
        split.push(b"c\r\n\nd", |l| got.push(l));
        assert_eq!(got, ["a", "bc", ""], "a CR before the newline is dropped");
        assert_eq!(split.finish().as_deref(), Some("d"));
        assert_eq!(split.finish(), None, "nothing twice");
    }

    #[test]
    fn a_long_line_is_cut_at_the_limit_saying_how_much_it_lost() {
        let mut split = LineSplitter::default();
        let mut got = Vec::new();
        let long = vec![b'x'; MAX_LINE_BYTES + 5];
        split.push(&long[..100], |l| got.push(l));
        split.push(&long[100..], |l| got.push(l));
        split.push(b"\nshort\n", |l| got.push(l));
        assert_eq!(got.len(), 2);
        assert_eq!(
            got[0],
            format!("{} …[line cut, 5 more bytes]", "x".repeat(MAX_LINE_BYTES))
        );
        assert_eq!(got[1], "short", "the cut does not carry over");
        let mut exact = LineSplitter::default();
        exact.push(&long[..MAX_LINE_BYTES], |_| {});
        assert_eq!(
            exact.finish(),
            Some("x".repeat(MAX_LINE_BYTES)),
            "at the limit: whole"
        );
    }

    #[test]
    fn the_log_keeps_the_first_bytes_and_the_last_lines_and_counts_the_rest() {
        let mut log = ConsoleLog::default();
        let line = "y".repeat(1023); // 1 KiB with its newline
        let fit = CONSOLE_LOG_BYTES / 1024;
        for i in 0..fit + 3 {
            log.push(i as f64, line.clone());
        }
        assert_eq!(
            log.lines().len(),
            fit,
            "the first {fit} lines fill it exactly"
        );
        assert_eq!(log.lines()[1].t, 1.0);
        assert_eq!(log.last_lines().len(), KEPT_LINES);
        let text = log.text();
        assert!(
            text.ends_with("[hil-runner: firmware.log is full at 10 MiB; 3 more lines (3072 bytes) not kept]\n"),
            "{}",
            &text[text.len() - 120..]
        );
        assert_eq!(
            text.len(),
            CONSOLE_LOG_BYTES + text.lines().last().unwrap().len() + 1
        );
        let mut small = ConsoleLog::default();
        small.push(0.5, "one".into());
        assert_eq!(small.text(), "one\n", "no note when everything fits");
    }

    /// A line is kept while it and its newline fit: the last byte of the log goes to an empty
    /// line's newline, and once the log is full to the byte even that does not fit (cargo
    /// mutants: `+ 1` as `- 1` or `* 1` passed the test above, whose lines are 1 KiB).
    #[test]
    fn a_line_is_kept_while_it_and_its_newline_fit_and_refused_one_byte_over() {
        let mut log = ConsoleLog::default();
        let fit = CONSOLE_LOG_BYTES / 1024;
        for i in 0..fit - 1 {
            log.push(i as f64, "y".repeat(1023));
        }
        // 1024 bytes left: 1022 and a newline leave one byte, an empty line's newline
        log.push(1.0, "z".repeat(1022));
        log.push(2.0, String::new());
        assert_eq!(log.lines().len(), fit + 1);
        assert_eq!(
            log.text().len(),
            CONSOLE_LOG_BYTES,
            "full to the byte, no note"
        );
        log.push(3.0, String::new());
        assert_eq!(
            log.lines().len(),
            fit + 1,
            "an empty line needs its newline's byte"
        );
        assert!(
            log.text()
                .ends_with("firmware.log is full at 10 MiB; 1 more lines (1 bytes) not kept]\n"),
            "{}",
            &log.text()[CONSOLE_LOG_BYTES - 10..]
        );
    }
}
