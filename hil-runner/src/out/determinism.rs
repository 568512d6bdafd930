//! `run --check-determinism`: two runs of one scenario with one seed on the virtual clock must
//! write the same `trace.jsonl`, byte for byte. Here: the first line where two traces part,
//! and its words — the line number and both lines, shortened to what a log can show.

use std::path::Path;

/// Where two traces part: the 1-based line and each trace's line there (`None`: that trace
/// had ended).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    pub line: usize,
    pub first: Option<String>,
    pub second: Option<String>,
}

/// How much of a differing line the message keeps, in characters.
pub const SHOWN_CHARS: usize = 160;

/// The first line where `a` and `b` differ, or `None` when they are equal.
pub fn first_difference(a: &str, b: &str) -> Option<Difference> {
    if a == b {
        return None;
    }
    let (mut la, mut lb) = (a.split('\n'), b.split('\n'));
    let mut line = 0;
    loop {
        line += 1;
        let (x, y) = (la.next(), lb.next());
        if x != y {
            return Some(Difference {
                line,
                first: x.map(str::to_string),
                second: y.map(str::to_string),
            });
        }
        if x.is_none() {
            // unreachable for unequal texts; said plainly rather than looped on
            return Some(Difference {
                line,
                first: None,
                second: None,
            });
        }
    }
}

/// `line` cut to [`SHOWN_CHARS`] characters around its first difference from `other`, with
/// `…` where text was cut.
fn shorten(line: &str, other: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    if chars.len() <= SHOWN_CHARS {
        return line.to_string();
    }
    let same = chars
        .iter()
        .zip(other.chars())
        .take_while(|(a, b)| **a == *b)
        .count();
    let start = same.saturating_sub(SHOWN_CHARS / 4);
    let end = (start + SHOWN_CHARS).min(chars.len());
    let start = end.saturating_sub(SHOWN_CHARS);
    let mut out = String::new();
    if start > 0 {
        out.push('…');
    }
    out.extend(&chars[start..end]);
    if end < chars.len() {
        out.push('…');
    }
    out
}

impl Difference {
    /// `trace.jsonl differs from its rerun at line N: first: … / rerun: …`.
    pub fn message(&self) -> String {
        let show = |line: &Option<String>, other: &Option<String>| match line {
            Some(l) => shorten(l, other.as_deref().unwrap_or("")),
            None => "(the trace had ended)".to_string(),
        };
        format!(
            "not deterministic: trace.jsonl of the same seed differs at line {}: first run: {} | rerun: {}",
            self.line,
            show(&self.first, &self.second),
            show(&self.second, &self.first)
        )
    }
}

/// The first difference of the `trace.jsonl` files in `first` and `second`, else why they
/// could not be read.
pub fn compare_traces(first: &Path, second: &Path) -> Result<Option<Difference>, String> {
    let read = |dir: &Path| {
        let path = dir.join("trace.jsonl");
        std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))
    };
    Ok(first_difference(&read(first)?, &read(second)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_traces_have_no_difference() {
        assert_eq!(first_difference("a\nb\n", "a\nb\n"), None);
    }

    #[test]
    fn the_first_differing_line_is_named_with_both_lines() {
        let d = first_difference("a\nb\nc\n", "a\nB\nc\n").unwrap();
        assert_eq!(
            d,
            Difference {
                line: 2,
                first: Some("b".into()),
                second: Some("B".into())
            }
        );
        let m = d.message();
        assert!(m.contains("line 2: first run: b | rerun: B"), "{m}");
        let shorter = first_difference("a\nb\n", "a\n").unwrap();
        assert_eq!((shorter.line, shorter.second.as_deref()), (2, Some("")));
        let ended = first_difference("a\n", "a\nmore\n").unwrap();
        assert_eq!(ended.line, 2);
    }

    #[test]
    fn long_lines_are_shortened_around_the_difference() {
        let a = format!("{{\"t\":1.0,{}\"x\":1}}", "\"pad\":0,".repeat(100));
        let b = a.replace("\"x\":1", "\"x\":2");
        let m = first_difference(&a, &b).unwrap().message();
        assert!(m.contains("\"x\":1") && m.contains("\"x\":2"), "{m}");
        assert!(
            m.contains('…') && m.chars().count() < 2 * SHOWN_CHARS + 200,
            "{m}"
        );
    }
}
