//! `--set key=value` overrides: placing one dotted key and its TOML value
//! into the scenario's document.

use std::borrow::Cow;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::ScenarioError;

/// Sets one dotted `key=value` in `table`; the value is parsed from
/// `source` (`v = VALUE`, padded), or taken as a string when it is not TOML.
pub(super) fn apply_override<'i>(
    table: &mut DeTable<'i>,
    assignment: &str,
    source: &'i str,
) -> Result<(), ScenarioError> {
    let fail = |message: &str| ScenarioError::Override {
        assignment: assignment.to_string(),
        message: message.to_string(),
    };
    let (key, raw) = assignment
        .split_once('=')
        .ok_or_else(|| fail("expected key=value"))?;
    let key = key.trim();
    let region = (source.len() - raw.trim().len())..source.len();
    let value = DeTable::parse(source)
        .ok()
        .and_then(|t| {
            let mut t = t.into_inner();
            (t.len() == 1).then(|| t.remove("v")).flatten()
        })
        .unwrap_or_else(|| {
            Spanned::new(
                region.clone(),
                DeValue::String(Cow::Owned(raw.trim().to_string())),
            )
        });
    let mut parts: Vec<&str> = key.split('.').map(str::trim).collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(fail("empty key"));
    }
    let Some(last) = parts.pop() else {
        return Err(fail("empty key"));
    };
    let mut node = table;
    let mut parts = parts.into_iter();
    while let Some(part) = parts.next() {
        let entry = node
            .entry(Spanned::new(region.clone(), Cow::Owned(part.to_string())))
            .or_insert_with(|| Spanned::new(region.clone(), DeValue::Table(DeTable::new())));
        node = match entry.get_mut() {
            DeValue::Table(t) => t,
            // `robots.NAME.key`: the table of the array whose `name` is NAME
            DeValue::Array(items) => {
                let Some(name) = parts.next() else {
                    return Err(fail(&format!(
                        "`{part}` is a list: name one of its entries"
                    )));
                };
                items
                    .iter_mut()
                    .find_map(|item| match item.get_mut() {
                        DeValue::Table(t)
                            if t.get("name").is_some_and(
                                |n| matches!(n.get_ref(), DeValue::String(s) if s == name),
                            ) =>
                        {
                            Some(t)
                        }
                        _ => None,
                    })
                    .ok_or_else(|| fail(&format!("no robot named {name:?} in `{part}`")))?
            }
            _ => return Err(fail(&format!("`{part}` is not a table"))),
        };
    }
    // Removed first: an insert would keep the file's key and its place.
    node.remove(last);
    node.insert(Spanned::new(region, Cow::Owned(last.to_string())), value);
    Ok(())
}

/// The TOML source an override's value is parsed from: `v = VALUE`, after
/// `pad` spaces (so that its spans lie where the caller placed it).
pub(super) fn value_source(assignment: &str, pad: usize) -> String {
    let value = assignment.split_once('=').map_or("", |(_, v)| v.trim());
    format!("{}v = {value}", " ".repeat(pad))
}

#[cfg(test)]
mod tests {
    use fake_robotat::Framing;

    use crate::model::scenario::testing::place;
    use crate::model::scenario::ScenarioError;

    #[test]
    fn overrides_set_nested_keys() {
        let text = "route = \"route1\"\nspeed = 0.7\n[assertions]\ncompleted = true\n";
        let f = place(
            text,
            &[
                "speed=0.2",
                "assertions.max_cross_track_m=0.3",
                "route=route2",
                "mocap.framing=object",
            ],
        )
        .unwrap();
        assert_eq!(f.speed, 0.2);
        assert_eq!(f.assertions.max_cross_track_m, Some(0.3));
        assert_eq!(f.assertions.completed, Some(true));
        assert_eq!(f.route, "route2");
        assert_eq!(f.mocap.framing, Framing::Object);
    }

    #[test]
    fn bad_override_names_it() {
        let text = "route = \"route1\"\n";
        let err = place(text, &["speed=fast"]).unwrap_err().to_string();
        assert!(err.starts_with("--set speed=fast:"), "{err}");
        let err = place(text, &["seed=2", "duration=1e300"])
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("--set duration=1e300: duration = 1e300"),
            "{err}"
        );
        let err = place(text, &["mocap.frame_rate_hz=0"])
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("--set mocap.frame_rate_hz=0:"), "{err}");
        assert!(matches!(
            place(text, &["speed"]),
            Err(ScenarioError::Override { .. })
        ));
        assert!(matches!(
            place(text, &["route.x=1"]),
            Err(ScenarioError::Override { .. })
        ));
    }
}
