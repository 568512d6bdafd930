//! The files of sharded runs and searches, and of their merge: a run shard's `summary.json`
//! (which scenarios it ran, where), the merged `junit.xml` (every shard's test suites), the
//! `runs.json` index, and a merged search's `search.jsonl` (lines ordered by plan index).

use serde::{Deserialize, Serialize};

/// `summary.json` at the top of a `run --shard I/N --out DIR`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunShard {
    /// `I/N`.
    pub shard: String,
    /// Scenarios in all the shards together.
    pub scenarios: usize,
    /// This shard's, in the order of the whole list.
    pub runs: Vec<ShardRun>,
}

/// One scenario of a run shard.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShardRun {
    /// 0-based position in the whole, sorted list of scenario paths.
    pub position: usize,
    /// The run's name (its JUnit test suite, its directory).
    pub scenario: String,
    /// The scenario file as resolved from the command line.
    pub file: String,
    /// Its run directory, relative to the shard's directory.
    pub dir: String,
}

/// One entry of `runs.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    pub scenario: String,
    pub file: String,
    /// `I/N`.
    pub shard: String,
    /// The run directory.
    pub dir: String,
    /// From the run's summary.json; `None` for a scenario that did not run.
    pub firmware: Option<String>,
    /// The verdict, or `not run` (no summary.json: a config or setup error).
    pub verdict: String,
    pub cross_track_max_m: Option<f64>,
    pub cross_track_mean_m: Option<f64>,
    pub completed: Option<bool>,
}

impl RunEntry {
    /// The entry of `run` in shard `shard` whose directory is `dir`, from the run's
    /// summary.json (`summary`, if there is one).
    pub fn of(
        run: &ShardRun,
        shard: &str,
        dir: String,
        summary: Option<&serde_json::Value>,
    ) -> RunEntry {
        let get = |key: &str| summary.and_then(|s| s.get(key));
        let cross = |key: &str| {
            get("cross_track_error_m")
                .and_then(|c| c.get(key))
                .and_then(serde_json::Value::as_f64)
        };
        RunEntry {
            scenario: run.scenario.clone(),
            file: run.file.clone(),
            shard: shard.to_string(),
            dir,
            firmware: get("firmware").and_then(|v| v.as_str()).map(str::to_string),
            verdict: get("verdict")
                .and_then(|v| v.as_str())
                .unwrap_or("not run")
                .to_string(),
            cross_track_max_m: cross("max"),
            cross_track_mean_m: cross("mean"),
            completed: get("completed").and_then(serde_json::Value::as_bool),
        }
    }
}

/// A JUnit file's totals (the `<testsuites>` attributes) and its test suites, each as its
/// XML text.
#[derive(Clone, Debug, Default)]
pub struct JunitParts {
    pub tests: u64,
    pub failures: u64,
    pub errors: u64,
    pub skipped: u64,
    pub time: f64,
    pub suites: Vec<String>,
}

/// The totals and test suites of a JUnit file hil-runner wrote, else why not.
pub fn junit_parts(xml: &str) -> Result<JunitParts, String> {
    let head_at = xml.find("<testsuites ").ok_or("no <testsuites> element")?;
    let head_end = head_at
        + xml[head_at..]
            .find('>')
            .ok_or("unterminated <testsuites>")?;
    let head = &xml[head_at..head_end];
    let attr = |name: &str| -> Result<&str, String> {
        let key = format!(" {name}=\"");
        let at = head
            .find(&key)
            .ok_or_else(|| format!("<testsuites> has no {name}"))?
            + key.len();
        let len = head[at..].find('"').ok_or("unterminated attribute")?;
        Ok(&head[at..at + len])
    };
    let count = |name: &str| -> Result<u64, String> {
        attr(name)?
            .parse()
            .map_err(|_| format!("<testsuites {name}> is not a count"))
    };
    let mut parts = JunitParts {
        tests: count("tests")?,
        failures: count("failures")?,
        errors: count("errors")?,
        skipped: count("skipped")?,
        time: attr("time")?
            .parse()
            .map_err(|_| "<testsuites time> is not a number".to_string())?,
        suites: Vec::new(),
    };
    let end_tag = "</testsuite>\n";
    let mut rest = &xml[head_end..];
    while let Some(start) = rest.find("<testsuite ") {
        let len = rest[start..]
            .find(end_tag)
            .ok_or("unterminated <testsuite>")?
            + end_tag.len();
        parts
            .suites
            .push(format!("  {}", &rest[start..start + len]));
        rest = &rest[start + len..];
    }
    Ok(parts)
}

/// One JUnit file of `suites` (XML texts, in order) with `totals`' sums; `name` is the
/// `<testsuites>` name.
pub fn junit_of_parts(name: &str, totals: &JunitParts, suites: &[String]) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" time=\"{:.3}\">\n{}</testsuites>\n",
        track::escape_xml(name),
        totals.tests,
        totals.failures,
        totals.errors,
        totals.skipped,
        totals.time,
        suites.concat()
    )
}

/// The `<testsuites>` name of shard `shard`'s JUnit file.
pub fn junit_name(shard: &str) -> String {
    format!("hil-runner shard {shard}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn junit_parts_round_trip() {
        let xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"hil-runner\" tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"0\" time=\"1.500\">\n  <testsuite name=\"a\" tests=\"2\">\n    <testcase/>\n  </testsuite>\n  <testsuite name=\"b\" tests=\"1\">\n  </testsuite>\n</testsuites>\n";
        let parts = junit_parts(xml).unwrap();
        assert_eq!((parts.tests, parts.failures, parts.suites.len()), (3, 1, 2));
        assert!(parts.suites[1].starts_with("  <testsuite name=\"b\""));
        let again = junit_of_parts("hil-runner", &parts, &parts.suites);
        assert_eq!(again, xml);
        assert!(junit_parts("<html/>").is_err());
    }
}
