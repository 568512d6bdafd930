//! `hil-runner view RUN_DIR…`: a recorded run served with play, pause, speed and seek;
//! several overlaid on one page; a directory of run directories as an index of its runs.

use std::path::{Path, PathBuf};

use super::say;
use crate::model::setup::InputKind;
use crate::out::view::runs::{Catalogue, FoundRun};
use crate::out::view::server::{Source, ViewServer};

/// How deep under a directory of runs their directories are looked for (`runs/NAME/` and
/// `compare`'s `DIR/runs/NAME/`).
const SEARCH_DEPTH: usize = 3;

/// `hil-runner view RUN_DIR…`: serves the recorded run(s) until a signal.
pub(super) fn view_recorded(dirs: Vec<PathBuf>, bind: String) -> Result<i32, String> {
    let (scene, source, what) = match dirs.as_slice() {
        [dir] if !dir.join("summary.json").exists() && dir.is_dir() => index_of(dir)?,
        [dir] => one_run(dir)?,
        _ => overlay_of(&dirs)?,
    };
    crate::io::signals::install();
    let server = ViewServer::start(&bind, scene, source)?;
    say(format!("view on {}", server.url()));
    say(format!("{what}; Ctrl-C stops"));
    while crate::io::signals::interrupted().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    server.stop();
    Ok(0)
}

fn one_run(dir: &Path) -> Result<(String, Source, String), String> {
    let recording = crate::out::view::replay::Recording::load(dir, &crate::io::input::read_input)?;
    let served = recording.served()?;
    let what = format!(
        "{}: {} frames over {:.1} s",
        dir.display(),
        recording.frames.len(),
        recording.summary.duration_s
    );
    Ok((
        served.scene.clone(),
        Source::Replay(std::sync::Arc::new(served)),
        what,
    ))
}

/// `view A B…`: every run named, overlaid; each called by its directory's own name (its
/// whole path where two share a name).
fn overlay_of(dirs: &[PathBuf]) -> Result<(String, Source, String), String> {
    let short = |dir: &PathBuf| {
        dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let names: Vec<String> = dirs.iter().map(short).collect();
    let found = dirs
        .iter()
        .zip(&names)
        .map(|(dir, name)| {
            let shared = names.iter().filter(|n| *n == name).count() > 1;
            found_run(
                dir,
                if shared {
                    dir.display().to_string()
                } else {
                    name.clone()
                },
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let title = format!("{} runs side by side", found.len());
    serve_catalogue("overlay", title, found)
}

/// `view runs/`: the run directories under `dir`, for the index.
fn index_of(dir: &Path) -> Result<(String, Source, String), String> {
    let mut dirs = Vec::new();
    run_dirs(dir, SEARCH_DEPTH, &mut dirs);
    dirs.sort();
    if dirs.is_empty() {
        return Err(format!(
            "{}: no summary.json here nor in a run directory under it",
            dir.display()
        ));
    }
    let found = dirs
        .iter()
        .map(|d| {
            let name = d.strip_prefix(dir).unwrap_or(d).display().to_string();
            found_run(d, name)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let title = format!("{}: {} runs", dir.display(), found.len());
    serve_catalogue("index", title, found)
}

fn serve_catalogue(
    mode: &'static str,
    title: String,
    found: Vec<FoundRun>,
) -> Result<(String, Source, String), String> {
    let what = format!("{} runs", found.len());
    let scene = serde_json::json!({ "mode": "runs", "title": title }).to_string();
    let catalogue = Catalogue::new(mode, title, found, crate::io::input::read_input);
    Ok((scene, Source::Runs(std::sync::Arc::new(catalogue)), what))
}

/// The directories under `dir` (down to `depth` levels) that hold a summary.json.
fn run_dirs(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if !path.is_dir() {
            continue;
        }
        if path.join("summary.json").is_file() {
            out.push(path);
        } else if depth > 1 {
            run_dirs(&path, depth - 1, out);
        }
    }
}

/// A run directory's summary and when it was written; errors name the file.
fn found_run(dir: &Path, name: String) -> Result<FoundRun, String> {
    let path = dir.join("summary.json");
    let text = crate::io::input::read_input(&path, InputKind::Summary)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let summary = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let date = std::fs::metadata(&path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or_else(|| "–".to_string(), |d| utc_minute(d.as_secs()));
    Ok(FoundRun {
        dir: dir.to_path_buf(),
        name,
        summary,
        date,
    })
}

/// Seconds since 1970 as `YYYY-MM-DD HH:MM UTC` (the civil calendar of days since the epoch).
fn utc_minute(secs: u64) -> String {
    let (year, month, day, rest) = super::utc_calendar(secs);
    let (hour, minute) = (rest / 3600, rest % 3600 / 60);
    format!("{year:04}-{month:02}-{day:02} {hour:02}:{minute:02} UTC")
}

#[cfg(test)]
mod tests {
    #[test]
    fn dates_are_the_utc_calendar() {
        assert_eq!(super::utc_minute(0), "1970-01-01 00:00 UTC");
        assert_eq!(super::utc_minute(951_782_400), "2000-02-29 00:00 UTC");
        assert_eq!(super::utc_minute(1_798_116_300), "2026-12-24 12:45 UTC");
    }
}
