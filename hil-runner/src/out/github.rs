//! What a run shows a GitHub Actions job, as text: the Markdown table a run appends to
//! `$GITHUB_STEP_SUMMARY`, and the `::error file=…,line=…::` workflow commands that put a
//! failed assertion on its scenario line and a crashed or hung firmware on its log. Pure:
//! the command line reads the environment and writes the files.

/// One run's row of the step summary.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    pub scenario: String,
    /// `None` for a scenario that did not run.
    pub firmware: Option<String>,
    pub verdict: String,
    pub cross_track_max_m: Option<f64>,
    pub cross_track_mean_m: Option<f64>,
    /// The run directory.
    pub path: String,
}

/// The Markdown table of `rows`, under a heading naming `title`.
pub fn step_summary(title: &str, rows: &[SummaryRow]) -> String {
    let metres = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
    let mut out = format!(
        "### {}\n\n| scenario | firmware | verdict | cross-track max (m) | cross-track mean (m) | path |\n|---|---|---|---:|---:|---|\n",
        cell(title)
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | `{}` |\n",
            cell(&r.scenario),
            cell(r.firmware.as_deref().unwrap_or("–")),
            cell(&r.verdict),
            metres(r.cross_track_max_m),
            metres(r.cross_track_mean_m),
            r.path.replace(['`', '\n', '\r'], "_").replace('|', "\\|")
        ));
    }
    out.push('\n');
    out
}

/// `text` as one Markdown table cell: no line breaks, `|` escaped.
fn cell(text: &str) -> String {
    text.replace(['\n', '\r'], " ").replace('|', "\\|")
}

/// `::error file=FILE,line=LINE,title=TITLE::MESSAGE`, escaped as the runner expects
/// (`%`, CR and LF in the message; also `:` and `,` in the properties).
pub fn error_command(file: &str, line: Option<usize>, title: &str, message: &str) -> String {
    let mut props = format!("file={}", property(file));
    if let Some(line) = line {
        props.push_str(&format!(",line={line}"));
    }
    props.push_str(&format!(",title={}", property(title)));
    format!("::error {props}::{}", data(message))
}

fn data(text: &str) -> String {
    text.replace('%', "%25")
        .replace('\r', "%0D")
        .replace('\n', "%0A")
}

fn property(text: &str) -> String {
    data(text).replace(':', "%3A").replace(',', "%2C")
}

/// The scenario key that sets the limit of the assertion named `assertion`
/// (`max_cross_track_m` → `assertions.max_cross_track_m`, `expect: …` → `expect`).
pub fn assertion_key(assertion: &str) -> String {
    match assertion.split_once(": ") {
        Some((kind @ ("expect" | "fail_on"), _)) => kind.to_string(),
        _ => format!("assertions.{assertion}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_a_row_per_run_and_escapes_cells() {
        let rows = [
            SummaryRow {
                scenario: "route1[seed=3]".into(),
                firmware: Some("reference".into()),
                verdict: "passed".into(),
                cross_track_max_m: Some(0.0412),
                cross_track_mean_m: Some(0.01),
                path: "runs/ci/route1-seed-3".into(),
            },
            SummaryRow {
                scenario: "a|b".into(),
                firmware: None,
                verdict: "not run".into(),
                cross_track_max_m: None,
                cross_track_mean_m: None,
                path: "runs/ci/a".into(),
            },
        ];
        let md = step_summary("hil-runner run", &rows);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "### hil-runner run");
        assert_eq!(
            lines[4],
            "| route1[seed=3] | reference | passed | 0.041 | 0.010 | `runs/ci/route1-seed-3` |"
        );
        assert_eq!(lines[5], "| a\\|b | – | not run | – | – | `runs/ci/a` |");
    }

    #[test]
    fn error_commands_escape_properties_and_message() {
        assert_eq!(
            error_command("s.toml", Some(12), "max_cross_track_m", "0.2 > 0.1\nsecond"),
            "::error file=s.toml,line=12,title=max_cross_track_m::0.2 > 0.1%0Asecond"
        );
        assert_eq!(
            error_command("a,b:c", None, "t", "100%"),
            "::error file=a%2Cb%3Ac,title=t::100%25"
        );
    }

    #[test]
    fn assertions_map_to_their_keys() {
        assert_eq!(assertion_key("completed"), "assertions.completed");
        assert_eq!(assertion_key("expect: /ready/"), "expect");
        assert_eq!(assertion_key("fail_on: panic"), "fail_on");
    }
}
