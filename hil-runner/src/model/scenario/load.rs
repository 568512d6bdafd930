//! Loading: parsing a scenario's text, applying its `--set` overrides,
//! deserialising it with every error placed at its key, and checking it.

use std::ops::Range;
use std::path::Path;

use fake_robotat::Framing;
use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::overrides::{apply_override, value_source};
use super::validation::check;
use super::{KeyLocations, MocapSection, RobotSection, ScenarioError, ScenarioFile, StartPose};

/// Parses scenario `text` (named `path` in errors), then applies `overrides`.
pub fn parse(path: &Path, text: &str, overrides: &[String]) -> Result<ScenarioFile, ScenarioError> {
    parse_located(path, text, overrides).map(|(file, _)| file)
}

/// Scenario `text` with `overrides` applied, as a TOML table (for writing a scenario back out,
/// e.g. `hil-runner search`'s reproducer). Checked like [`parse`] first, so errors have places.
pub fn overridden_table(
    path: &Path,
    text: &str,
    overrides: &[String],
) -> Result<toml::Table, ScenarioError> {
    parse_located(path, text, overrides)?;
    let invalid = |message: String| ScenarioError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let sources: Vec<String> = overrides.iter().map(|a| value_source(a, 0)).collect();
    let mut doc = DeTable::parse(text).map_err(|e| invalid(e.message().to_string()))?;
    for (assignment, source) in overrides.iter().zip(&sources) {
        apply_override(doc.get_mut(), assignment, source)?;
    }
    toml::Table::deserialize(toml::de::Deserializer::from(doc))
        .map_err(|e| invalid(e.message().to_string()))
}

/// [`parse`], also giving where each key was written. Every value is
/// checked ([`check`]); an error names the offending key's line and column
/// (from toml's spans) or its `--set` override.
pub fn parse_located(
    path: &Path,
    text: &str,
    overrides: &[String],
) -> Result<(ScenarioFile, KeyLocations), ScenarioError> {
    let mut at = KeyLocations::new(path, text);
    let mut doc =
        DeTable::parse(text).map_err(|e| at.error_at_span(e.span(), e.message().to_string()))?;
    // Each override's value is parsed from its own source, padded with
    // spaces so that its spans lie past the file's text, one region each:
    // a span then tells which override a problem came from.
    let mut sources = Vec::with_capacity(overrides.len());
    let mut base = text.len() + 1;
    for assignment in overrides {
        let source = value_source(assignment, base);
        at.overrides.push((assignment.clone(), base..source.len()));
        base = source.len() + 1;
        sources.push(source);
    }
    for (assignment, source) in overrides.iter().zip(&sources) {
        apply_override(doc.get_mut(), assignment, source)?;
    }
    at.collect(doc.get_ref(), "");
    if let Some(span) = non_finite(doc.get_ref()) {
        let what = &text.get(span.clone()).unwrap_or("the value");
        return Err(at.error_at_span(Some(span), format!("{what}: values must be finite numbers")));
    }
    let has_route = doc.get_ref().contains_key("route");
    let file = deserialize(doc).map_err(|(span, message)| at.error_at_span(span, message))?;
    let routed_robots = file.is_fleet() && file.robots.iter().all(|r| r.route.is_some());
    if !has_route && !routed_robots {
        return Err(at.error_at(
            0,
            "no `route`: a scenario must say what it runs (route = \"route1\"…\"route3\" or a CSV path)".into(),
        ));
    }
    if let Some(p) = check(&file).into_iter().next() {
        return Err(at.error(&p.key, p.message));
    }
    Ok((file, at))
}

type SpannedError = (Option<Range<usize>>, String);

fn spanned(e: toml::de::Error) -> SpannedError {
    (e.span(), e.message().to_string())
}

/// Deserialises a scenario document. `[robot]` and `[mocap]` are split
/// here, on the spanned document, so errors in them keep their key's place.
fn deserialize(doc: Spanned<DeTable<'_>>) -> Result<ScenarioFile, SpannedError> {
    let span = doc.span();
    let mut table = doc.into_inner();
    let robot = table.remove("robot");
    let mocap = table.remove("mocap");
    let latency_profile_given = names_key(&table, &["faults", "robotat", "latency_profile"]);
    let mut file =
        ScenarioFile::deserialize(toml::de::Deserializer::from(Spanned::new(span, table)))
            .map_err(spanned)?;
    file.faults.robotat_latency_profile_given = latency_profile_given;
    if let Some(robot) = robot {
        let (start, rest) = split(robot, "start")?;
        file.robot = RobotSection {
            start: start.map(value::<StartPose>).transpose()?,
            model: value(rest)?,
        };
    }
    if let Some(mocap) = mocap {
        let (framing, rest) = split(mocap, "framing")?;
        let (greeting, rest) = split(rest, "greeting")?;
        file.mocap = MocapSection {
            framing: framing
                .map(value::<Framing>)
                .transpose()?
                .unwrap_or_default(),
            greeting: greeting
                .map(value::<bool>)
                .transpose()?
                .unwrap_or(fake_robotat::RobotatConfig::default().greeting),
            model: value(rest)?,
        };
    }
    Ok(file)
}

/// Whether `table` holds the key at dotted `path` (each step but the last a table).
fn names_key(table: &DeTable<'_>, path: &[&str]) -> bool {
    let Some((last, steps)) = path.split_last() else {
        return false;
    };
    let mut table = table;
    for step in steps {
        match table.get(*step).map(|v| v.get_ref()) {
            Some(DeValue::Table(inner)) => table = inner,
            _ => return false,
        }
    }
    table.contains_key(*last)
}

/// Takes `key` out of the table `section`.
fn split<'i>(
    section: Spanned<DeValue<'i>>,
    key: &str,
) -> Result<(Option<Spanned<DeValue<'i>>>, Spanned<DeValue<'i>>), SpannedError> {
    let span = section.span();
    match section.into_inner() {
        DeValue::Table(mut t) => {
            let taken = t.remove(key);
            Ok((taken, Spanned::new(span, DeValue::Table(t))))
        }
        other => Err((
            Some(span),
            format!("expected a table, found {}", other.type_str()),
        )),
    }
}

fn value<T: serde::de::DeserializeOwned>(v: Spanned<DeValue<'_>>) -> Result<T, SpannedError> {
    T::deserialize(toml::de::ValueDeserializer::from(v)).map_err(spanned)
}

/// The span of the first float that is NaN or infinite.
fn non_finite(table: &DeTable<'_>) -> Option<Range<usize>> {
    fn walk(v: &Spanned<DeValue<'_>>) -> Option<Range<usize>> {
        match v.get_ref() {
            DeValue::Float(f) => {
                let n: f64 = f.as_str().replace('_', "").parse().unwrap_or(f64::NAN);
                (!n.is_finite()).then(|| v.span())
            }
            DeValue::Table(t) => t.values().find_map(walk),
            DeValue::Array(items) => items.iter().find_map(walk),
            _ => None,
        }
    }
    table.values().find_map(walk)
}

#[cfg(test)]
mod tests {
    use fake_robotat::Framing;

    use crate::model::scenario::testing::{line_col, place};
    use crate::model::scenario::Control;

    #[test]
    fn an_empty_file_says_it_needs_a_route() {
        let err = place("", &[]).unwrap_err().to_string();
        assert!(err.starts_with("s.toml:1:1: no `route`"), "{err}");
        let f = place("", &["route=route2"]).unwrap();
        assert_eq!(f.route, "route2");
        let f = place("route = \"route1\"\n", &[]).unwrap();
        assert_eq!(f.speed, 0.7);
        assert_eq!(f.control, Control::Onboard);
        assert_eq!(f.remote.loop_ms, 300);
    }

    #[test]
    fn values_in_component_sections_point_at_their_key() {
        let cases = [
            ("[mocap]\nframing = \"xml\"\n", (4, 1)),
            ("[mocap]\nframe_rate_hz = 1000.0\n", (4, 1)),
            ("[mocap]\nuntracked = \"gone\"\n", (4, 1)),
            (
                "[mocap]\nframe_rate_hz = 180.0\nnoise = { position_sigma_mm = -1.0 }\n",
                (5, 11),
            ),
            ("[[mocap.agents]]\nid = 0\n", (4, 1)),
            ("[robot]\nwheel_radius_m = -0.016\n", (4, 1)),
            ("[robot]\nreport = \"sometimes\"\n", (4, 1)),
            ("[robot]\nstart = { x = 1e30, y = 0.0 }\n", (4, 1)),
            (
                "[robot]\nstart = { x = 0.0, y = 0.0, theta = nan }\n",
                (4, 29),
            ),
            ("[faults.serial]\nsplit_probability = 1.5\n", (4, 1)),
            ("[faults.robotat]\ndrop_probability = -0.1\n", (4, 1)),
            (
                "[faults.robotat]\nstalls = [{ start_s = 4.0, end_s = 3.0 }]\n",
                (4, 11),
            ),
            ("[firmware]\ncommand_period_ms = 0\n", (4, 1)),
            ("[remote]\nloop_ms = 0\n", (4, 1)),
            ("[assertions]\nmax_cross_track_m = inf\n", (4, 1)),
            ("[network]\nprofile = \"lte\"\n", (4, 1)),
            ("[mocap]\nband_depth_m = 1.5\n", (4, 1)),
            ("[network]\ndtim_period = 0\n", (4, 1)),
            ("[network]\nbeacon_interval_ms = 1.0\n", (4, 1)),
            ("[network]\nawake_after_packet_ms = -5.0\n", (4, 1)),
            ("[network]\nbeacon = 100.0\n", (4, 1)),
        ];
        for (section, want) in cases {
            let text = format!("route = \"route1\"\n\n{section}");
            assert_eq!(line_col(&text), want, "{section}");
        }
    }

    #[test]
    fn misspelt_component_keys_are_errors() {
        for text in [
            "route = \"route1\"\n[robot]\nwheel_radius = 0.02\n",
            "route = \"route1\"\n[mocap]\nframingg = \"object\"\n",
        ] {
            let err = place(text, &[]).unwrap_err().to_string();
            assert!(err.contains("unknown field"), "{text}: {err}");
            assert!(err.starts_with("s.toml:3:1:"), "{text}: {err}");
        }
        let ok = "route = \"route1\"\n[robot]\nstart = { x = 1.0, y = 2.0 }\nedition = \"turtle\"\n[mocap]\nframing = \"object\"\nuntracked = \"zeros\"\n";
        let f = place(ok, &[]).unwrap();
        assert_eq!(f.robot.start.map(|s| (s.x, s.theta)), Some((1.0, None)));
        assert_eq!(f.robot.model.edition, fake_3pi::Edition::Turtle);
        assert_eq!(f.mocap.framing, Framing::Object);
        assert_eq!(f.mocap.model.untracked, fake_robotat::UntrackedMode::Zeros);
    }

    #[test]
    fn bad_key_reports_line_and_column() {
        let text = "route = \"route1\"\n\n[assertions]\nmax_cross_trak_m = 0.1\n";
        assert_eq!(line_col(text), (4, 1));
    }

    #[test]
    fn bad_type_reports_its_key() {
        let text = "route = \"route1\"\nspeed = \"fast\"\n";
        let err = place(text, &[]).unwrap_err().to_string();
        assert!(err.starts_with("s.toml:2:1:"), "{err}");
    }
}
