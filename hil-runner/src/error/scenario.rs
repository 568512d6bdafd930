//! How a bad scenario is reported: [`ScenarioError`], and the
//! [`KeyLocations`] that place a problem at its key's line and column in the
//! file or at the `--set` override that wrote it.

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// A scenario that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A problem at a place in the file: bad syntax, a value of the wrong
    /// type, an unknown key, a value out of its range, a missing `route`.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// A problem with a `--set key=value` override.
    #[error("--set {assignment}: {message}")]
    Override { assignment: String, message: String },
    /// A problem with no place in the file (a scenario built in code).
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// Where each key of a loaded scenario was written: a place in the file
/// (line and column) or a `--set` override.
#[derive(Clone, Debug, Default)]
pub struct KeyLocations {
    path: PathBuf,
    text: String,
    /// Each override's assignment and the byte range its value takes in the
    /// document's coordinates (past the end of the file's text).
    pub(crate) overrides: Vec<(String, Range<usize>)>,
    /// Every key: dotted name, span of the key, span of its value.
    keys: Vec<(String, Range<usize>, Range<usize>)>,
}

impl KeyLocations {
    /// No keys yet, for `text` read from `path`.
    pub(crate) fn new(path: &Path, text: &str) -> Self {
        KeyLocations {
            path: path.to_path_buf(),
            text: text.to_string(),
            ..KeyLocations::default()
        }
    }

    /// The error for a problem with `key` (or the nearest enclosing key
    /// written in the file or set by `--set`).
    pub fn error(&self, key: &str, message: String) -> ScenarioError {
        let mut name = key;
        loop {
            if let Some((_, span, _)) = self.keys.iter().find(|(k, _, _)| k == name) {
                return self.error_at(span.start, message);
            }
            match name.rfind(['.', '[']) {
                Some(cut) => name = &name[..cut],
                None => {
                    return ScenarioError::Invalid {
                        path: self.path.clone(),
                        message,
                    }
                }
            }
        }
    }

    /// The 1-based line where `key`'s value was set in the file; `None` for a key left to its
    /// default or set last by `--set` (an override comes after the file's text).
    pub fn line_of(&self, key: &str) -> Option<usize> {
        let (_, span, _) = self.keys.iter().rev().find(|(k, _, _)| k == key)?;
        (span.start < self.text.len()).then(|| line_column(&self.text, span.start).0)
    }

    /// The error for a toml error at `span`: placed at the innermost key
    /// whose name or value holds it.
    pub(crate) fn error_at_span(
        &self,
        span: Option<Range<usize>>,
        message: String,
    ) -> ScenarioError {
        let Some(span) = span else {
            return self.error_at(0, message);
        };
        let at = span.start;
        let key = self
            .keys
            .iter()
            .filter(|(_, k, v)| {
                k.contains(&at) || (v.start <= at && span.end <= v.end.max(v.start + 1))
            })
            .max_by_key(|(_, k, v)| (k.start.max(v.start), usize::MAX - v.len()));
        self.error_at(key.map_or(at, |(_, k, _)| k.start), message)
    }

    pub(crate) fn error_at(&self, at: usize, message: String) -> ScenarioError {
        if at > self.text.len() {
            if let Some((assignment, _)) = self
                .overrides
                .iter()
                .find(|(_, r)| r.start <= at && at <= r.end)
            {
                return ScenarioError::Override {
                    assignment: assignment.clone(),
                    message,
                };
            }
        }
        let (line, column) = line_column(&self.text, at);
        ScenarioError::Syntax {
            path: self.path.clone(),
            line,
            column,
            message,
        }
    }

    pub(crate) fn collect(&mut self, table: &DeTable<'_>, prefix: &str) {
        for (k, v) in table.iter() {
            let name = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            self.keys.push((name.clone(), k.span(), v.span()));
            self.collect_value(v, &name);
        }
    }

    fn collect_value(&mut self, v: &Spanned<DeValue<'_>>, name: &str) {
        match v.get_ref() {
            DeValue::Table(t) => self.collect(t, name),
            DeValue::Array(items) => {
                // Tables in arrays are places of their own (`stalls[0]`); a
                // scalar in an array is placed at the array's key.
                for (i, item) in items
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.get_ref().is_table())
                {
                    let name = format!("{name}[{i}]");
                    self.keys.push((name.clone(), item.span(), item.span()));
                    self.collect_value(item, &name);
                }
            }
            _ => {}
        }
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn offsets_become_lines_and_columns_from_one() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        // columns count characters, not bytes
        assert_eq!(line_column(text, 9), (2, 3));
    }
}
