//! What a search leaves beside its log: `minimal.toml`, the one-file reproducer of the
//! failure a search found, and the route prefixes its plans run on (`routes/prefix-N.csv`).
//! A fleet's reproducer is the `[[robots]]` scenario its minimal plan made (even when one
//! robot is left: a one-entry `[[robots]]` keeps the robot's name, rigid body and seeds, so
//! it fails the same way), its robots' route and app paths made absolute.

use std::path::{Path, PathBuf};

use crate::error::RunError;
use crate::model::search_space::{Outcome, Plan};
use crate::model::target::FirmwareTarget;
use crate::model::verdict::verdict_name;

/// What `minimal.toml` says: the scenario and overrides that make the minimal plan, what
/// fails and how the plan was shrunk.
#[derive(Clone, Copy)]
pub struct Reproducer<'a> {
    /// A fleet's: the scenario table the minimal plan made (else it is the scenario with
    /// `overrides`).
    pub table: Option<&'a toml::Table>,
    pub scenario_path: &'a Path,
    pub scenario_name: &'a str,
    /// The `--set` overrides that make the minimal plan's scenario.
    pub overrides: &'a [String],
    pub firmware: &'a FirmwareTarget,
    pub seed: u64,
    /// The search's output directory, where `minimal.toml` goes.
    pub out_dir: &'a Path,
    pub minimal: &'a Plan,
    pub outcome: &'a Outcome,
    /// The failing plan first found.
    pub original: &'a Plan,
    /// Confirmed shrinking steps.
    pub steps: usize,
}

/// Writes the first `count` points of `route` as `routes/prefix-COUNT.csv` under `out_dir`;
/// returns its absolute path.
pub fn write_route_prefix(
    out_dir: &Path,
    route: &track::Route,
    count: usize,
) -> Result<PathBuf, RunError> {
    let prefix = track::Route {
        points: route.points.iter().take(count.max(2)).copied().collect(),
    };
    let dir = out_dir.join("routes");
    std::fs::create_dir_all(&dir).map_err(|source| RunError::Output {
        path: dir.clone(),
        source,
    })?;
    let file = dir.join(format!("prefix-{count}.csv"));
    std::fs::write(&file, prefix.to_csv()).map_err(|source| RunError::Output {
        path: file.clone(),
        source,
    })?;
    Ok(std::fs::canonicalize(&file).unwrap_or(file))
}

/// `minimal.toml`: the scenario with the minimal plan applied, and a comment block on what
/// fails, when, and how the plan was shrunk.
pub fn write_reproducer(r: &Reproducer<'_>) -> Result<(), RunError> {
    let Reproducer {
        table: made,
        scenario_path,
        scenario_name,
        overrides,
        firmware,
        seed,
        out_dir,
        minimal,
        outcome,
        original,
        steps,
    } = *r;
    let text = std::fs::read_to_string(scenario_path).map_err(|source| RunError::Output {
        path: scenario_path.to_path_buf(),
        source,
    })?;
    let mut table = match made {
        Some(t) => t.clone(),
        None => crate::model::scenario::overridden_table(scenario_path, &text, overrides)?,
    };
    // paths in the scenario are relative to its folder; the reproducer lives elsewhere
    let dir = scenario_path
        .parent()
        .map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf()))
        .unwrap_or_default();
    // a route prefix the search wrote stays beside the reproducer (`routes/…`), so DIR can move
    let out = std::fs::canonicalize(out_dir).unwrap_or_else(|_| out_dir.to_path_buf());
    rebase_paths(&mut table, &dir, &out);
    let body =
        toml::to_string(&table).map_err(|e| RunError::Config(format!("minimal.toml: {e}")))?;
    let kinds: Vec<String> = minimal
        .kinds()
        .iter()
        .map(|k| {
            serde_json::to_value(k)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default()
        })
        .collect();
    let mut header = String::new();
    let firmware = firmware.to_string();
    header.push_str(&format!(
        "# Minimal reproducer found by `hil-runner search` (seed {}) for {} on {}.\n",
        seed, firmware, scenario_name
    ));
    header.push_str(&format!(
        "# It fails: verdict = \"{}\" at t = {:.2} s — {}\n",
        verdict_name(outcome.verdict),
        outcome.verdict_at_s,
        outcome.cause.replace('\n', " ")
    ));
    if minimal.is_fleet() {
        header.push_str(&fleet_lines(minimal, original, outcome));
    } else {
        header.push_str(&format!(
            "# The faults that matter: {}.\n",
            if kinds.is_empty() {
                "none (the run seed or start pose alone)".to_string()
            } else {
                kinds.join(", ")
            }
        ));
    }
    header.push_str(&format!(
        "# Shrunk in {steps} confirmed steps from a plan with {} fault kinds ({}); every step was re-run and failed the same way.\n",
        original.kinds().len(),
        original
            .kinds()
            .iter()
            .map(|k| format!("{k:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    header.push_str(&format!(
        "# Reproduce: hil-runner run minimal.toml --firmware {firmware}\n\n"
    ));
    let p = out_dir.join("minimal.toml");
    std::fs::write(&p, header + &body).map_err(|source| RunError::Output { path: p, source })
}

/// Makes `table`'s paths hold from the reproducer's folder: a path in the scenario (relative
/// to its folder `dir`) made absolute, one the search wrote under `out` made relative to it,
/// a built-in route left as it is; for a fleet also each robot's `route` and `idf:` folder.
fn rebase_paths(table: &mut toml::Table, dir: &Path, out: &Path) {
    let fix = |v: &str| {
        let builtin = v == "builtin" || (v.starts_with("route") && !v.ends_with(".csv"));
        let path = Path::new(v);
        if let Ok(inside) = path.strip_prefix(out) {
            Some(inside.display().to_string())
        } else if !builtin && path.is_relative() {
            Some(dir.join(v).display().to_string())
        } else {
            None
        }
    };
    for key in ["route", "track"] {
        if let Some(fixed) = table.get(key).and_then(toml::Value::as_str).and_then(fix) {
            table.insert(key.into(), toml::Value::String(fixed));
        }
    }
    // a fleet's robots: their routes, and their apps' folders (`idf:DIR`)
    if let Some(toml::Value::Array(robots)) = table.get_mut("robots") {
        for robot in robots.iter_mut().filter_map(toml::Value::as_table_mut) {
            if let Some(fixed) = robot
                .get("route")
                .and_then(toml::Value::as_str)
                .and_then(fix)
            {
                robot.insert("route".into(), toml::Value::String(fixed));
            }
            let app = robot
                .get("firmware")
                .and_then(toml::Value::as_str)
                .and_then(|f| f.strip_prefix("idf:"))
                .filter(|d| Path::new(d).is_relative())
                .map(|d| format!("idf:{}", dir.join(d).display()));
            if let Some(app) = app {
                robot.insert("firmware".into(), toml::Value::String(app));
            }
        }
    }
}

/// A fleet reproducer's header lines: which robots are left and fail, and the faults that
/// matter, the world's and each robot's.
fn fleet_lines(minimal: &Plan, original: &Plan, outcome: &Outcome) -> String {
    let name = |f: &crate::model::search_space::Fault| {
        serde_json::to_value(f.kind())
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    };
    let mut faults: Vec<String> = minimal
        .faults
        .iter()
        .map(|f| format!("{} (world)", name(f)))
        .collect();
    for r in &minimal.robots {
        faults.extend(r.faults.iter().map(|f| format!("{} ({})", name(f), r.name)));
        if r.start_offset.is_some() {
            faults.push(format!("start offset ({})", r.name));
        }
    }
    let left: Vec<&str> = minimal.robots.iter().map(|r| r.name.as_str()).collect();
    let mut text = format!(
        "# Robots: {} of {} left ({}); removed: {}. Failing: {}.\n",
        left.len(),
        original.robots.len(),
        left.join(", "),
        if minimal.removed.is_empty() {
            "none".to_string()
        } else {
            minimal.removed.join(", ")
        },
        outcome.failing.join(", ")
    );
    text.push_str(&format!(
        "# The faults that matter: {}.\n",
        if faults.is_empty() {
            "none (the run seed alone)".to_string()
        } else {
            faults.join(", ")
        }
    ));
    text
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn paths_hold_from_the_reproducers_folder() {
        let mut t = table(
            "route = \"r.csv\"\ntrack = \"builtin\"\n\
             [[robots]]\nname = \"a\"\nroute = \"../routes/a.csv\"\nfirmware = \"idf:apps/x\"\n\
             [[robots]]\nname = \"b\"\nroute = \"route2\"\nfirmware = \"idf:/abs/y\"\n\
             [[robots]]\nname = \"c\"\nroute = \"/out/routes/prefix-5.csv\"\n",
        );
        super::rebase_paths(&mut t, Path::new("/s/demos"), Path::new("/out"));
        assert_eq!(t["route"].as_str(), Some("/s/demos/r.csv"));
        assert_eq!(t["track"].as_str(), Some("builtin"));
        let robots = t["robots"].as_array().unwrap();
        let key = |i: usize, k: &str| robots[i][k].as_str().unwrap().to_string();
        assert_eq!(key(0, "route"), "/s/demos/../routes/a.csv");
        assert_eq!(key(0, "firmware"), "idf:/s/demos/apps/x");
        assert_eq!(key(1, "route"), "route2");
        assert_eq!(key(1, "firmware"), "idf:/abs/y");
        assert_eq!(key(2, "route"), "routes/prefix-5.csv");
    }
}
