//! What a search leaves beside its log: `minimal.toml`, the one-file reproducer of the
//! failure a search found, and the route prefixes its plans run on (`routes/prefix-N.csv`).

use std::path::{Path, PathBuf};

use crate::error::RunError;
use crate::model::search_space::{Outcome, Plan};
use crate::model::target::FirmwareTarget;
use crate::model::verdict::verdict_name;

/// What `minimal.toml` says: the scenario and overrides that make the minimal plan, what
/// fails and how the plan was shrunk.
#[derive(Clone, Copy)]
pub struct Reproducer<'a> {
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
    let mut table = crate::model::scenario::overridden_table(scenario_path, &text, overrides)?;
    // paths in the scenario are relative to its folder; the reproducer lives elsewhere
    let dir = scenario_path
        .parent()
        .map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.to_path_buf()))
        .unwrap_or_default();
    // a route prefix the search wrote stays beside the reproducer (`routes/…`), so DIR can move
    let out = std::fs::canonicalize(out_dir).unwrap_or_else(|_| out_dir.to_path_buf());
    for key in ["route", "track"] {
        if let Some(toml::Value::String(v)) = table.get(key) {
            let builtin = v == "builtin" || (v.starts_with("route") && !v.ends_with(".csv"));
            let path = Path::new(v);
            let fixed = if let Ok(inside) = path.strip_prefix(&out) {
                Some(inside.to_path_buf())
            } else if !builtin && path.is_relative() {
                Some(dir.join(v))
            } else {
                None
            };
            if let Some(fixed) = fixed {
                table.insert(key.into(), toml::Value::String(fixed.display().to_string()));
            }
        }
    }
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
    header.push_str(&format!(
        "# The faults that matter: {}.\n",
        if kinds.is_empty() {
            "none (the run seed or start pose alone)".to_string()
        } else {
            kinds.join(", ")
        }
    ));
    header.push_str(&format!(
        "# Shrunk in {steps} confirmed steps from a plan with {} fault kinds ({}); every step was re-run and failed the same way.\n",
        original.faults.len(),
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
