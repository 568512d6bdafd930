//! `--junit FILE`: the run's assertions as a JUnit XML test suite, one test
//! case per assertion (plus one for the firmware staying alive), for CI
//! dashboards.

use crate::summary::Summary;

/// The JUnit XML of a run.
pub fn junit_xml(summary: &Summary) -> String {
    let mut cases = String::new();
    let mut failures = 0;
    let mut case = |name: &str, failure: Option<String>| {
        cases.push_str(&format!(
            "    <testcase classname=\"hil-runner.{}\" name=\"{}\"",
            escape(&summary.scenario),
            escape(name)
        ));
        match failure {
            Some(message) => {
                failures += 1;
                cases.push_str(&format!(
                    ">\n      <failure message=\"{}\"/>\n    </testcase>\n",
                    escape(&message)
                ));
            }
            None => cases.push_str("/>\n"),
        }
    };
    case("firmware_alive", summary.firmware_failure.clone());
    for a in &summary.assertions {
        let failure = (!a.ok).then(|| format!("value {} against limit {}", a.value, a.limit));
        case(&a.name, failure);
    }
    let tests = summary.assertions.len() + 1;
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n  <testsuite name=\"{}\" tests=\"{tests}\" failures=\"{failures}\" time=\"{:.3}\">\n{cases}  </testsuite>\n</testsuites>\n",
        escape(&summary.scenario),
        summary.wall_s
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::summary::AssertionResult;

    #[test]
    fn failed_assertions_become_failures() {
        let mut s: Summary =
            serde_json::from_str(include_str!("../tests/data/summary.json")).unwrap();
        s.assertions = vec![
            AssertionResult {
                name: "max_cross_track_m".into(),
                ok: false,
                value: 0.2,
                limit: 0.1,
            },
            AssertionResult {
                name: "completed".into(),
                ok: true,
                value: 1.0,
                limit: 1.0,
            },
        ];
        let xml = junit_xml(&s);
        assert!(xml.contains("tests=\"3\" failures=\"1\""), "{xml}");
        assert!(xml.contains("<failure message=\"value 0.2 against limit 0.1\"/>"));
    }
}
