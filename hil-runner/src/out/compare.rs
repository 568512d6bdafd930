//! `hil-runner compare`'s files in its output directory: `compare.json` (the
//! [`Comparison`], field by field in the README) and `compare.html`
//! ([`crate::out::compare_html`]), next to `runs/`, each run's own directory.

use std::path::Path;

use crate::model::compare::Comparison;

/// What a comparison writes into its output directory (`runs/` holds the run directories).
pub const COMPARE_FILES: &[&str] = &["compare.json", "compare.html", "runs"];

/// `compare.json` as written: pretty JSON and a newline.
pub fn compare_json(comparison: &Comparison) -> String {
    serde_json::to_string_pretty(comparison).expect("a comparison serialises") + "\n"
}

/// Writes `compare.json` and `compare.html` (`html`) into `dir`.
pub fn write_comparison(dir: &Path, comparison: &Comparison, html: &str) -> Result<(), String> {
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|e| format!("--out {}: {e}", path.display()))
    };
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    write("compare.json", &compare_json(comparison))?;
    write("compare.html", html)
}
