//! An app's tree as the build sees it before CMake runs: the content of every file under it (the
//! cache key: sources, headers, CMake, Kconfig, sdkconfig, manifest and embedded files alike),
//! its `sdkconfig.defaults` and `sdkconfig`, the defines of `platformio.ini`'s `build_flags`,
//! and whether it includes `protocol_examples_common.h`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::{io_error, IdfError};

/// What the build reads of an app's tree itself (CMake reads the rest).
pub struct Tree {
    /// (path relative to the app, content) of every file, sorted.
    pub files: Vec<(String, Vec<u8>)>,
    /// `-D` flags of `platformio.ini`'s `build_flags`.
    pub defines: Vec<String>,
    /// `Kconfig.projbuild` and `Kconfig` at the app's root (top level menu).
    pub root_kconfig: Vec<PathBuf>,
    /// `sdkconfig.defaults` (then `sdkconfig.defaults.esp32`) present in the app.
    pub sdkconfig_defaults: Vec<PathBuf>,
    /// `sdkconfig`, when present.
    pub sdkconfig: Option<PathBuf>,
    /// A source or header includes `protocol_examples_common.h` (the runtime provides it).
    pub includes_examples_common: bool,
}

/// Directories that hold build output or version control, never the app's input.
const SKIPPED_DIRS: &[&str] = &["build", ".pio"];

impl Tree {
    pub fn scan(app_dir: &Path) -> Result<Tree, IdfError> {
        if !app_dir.is_dir() {
            return Err(IdfError::Io {
                path: app_dir.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "app directory not found",
                ),
            });
        }
        let files = files_under(app_dir)?;
        let has_project = app_dir.join("CMakeLists.txt").is_file();
        let has_sources = files.iter().any(|(rel, _)| {
            (rel.starts_with("main/") || rel.starts_with("src/")) && rel.ends_with(".c")
        });
        if !has_project && !has_sources {
            return Err(IdfError::NoSources {
                app: app_dir.to_path_buf(),
            });
        }
        let existing = |names: &[&str]| -> Vec<PathBuf> {
            names
                .iter()
                .map(|n| app_dir.join(n))
                .filter(|p| p.is_file())
                .collect()
        };
        let includes_examples_common = files.iter().any(|(rel, bytes)| {
            (rel.ends_with(".c") || rel.ends_with(".h"))
                && String::from_utf8_lossy(bytes).contains("protocol_examples_common.h")
        });
        let defines = match files.iter().find(|(rel, _)| rel == "platformio.ini") {
            Some((_, bytes)) => platformio_defines(&String::from_utf8_lossy(bytes)),
            None => Vec::new(),
        };
        Ok(Tree {
            defines,
            root_kconfig: existing(&["Kconfig.projbuild", "Kconfig"]),
            sdkconfig_defaults: existing(&["sdkconfig.defaults", "sdkconfig.defaults.esp32"]),
            sdkconfig: existing(&["sdkconfig"]).pop(),
            includes_examples_common,
            files,
        })
    }
}

/// (path relative to `dir`, content) of every file under `dir` but build output and hidden
/// directories, sorted.
pub fn files_under(dir: &Path) -> Result<Vec<(String, Vec<u8>)>, IdfError> {
    let mut files = Vec::new();
    collect(dir, dir, &mut files)?;
    files.sort();
    Ok(files)
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) -> Result<(), IdfError> {
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir).map_err(io_error(dir))? {
        entries.push(entry.map_err(io_error(dir))?.path());
    }
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !SKIPPED_DIRS.contains(&name) && !name.starts_with('.') {
                collect(root, &path, out)?;
            }
        } else if path.is_file() {
            let bytes = fs::read(&path).map_err(io_error(&path))?;
            let rel = path.strip_prefix(root).unwrap_or(&path);
            out.push((rel.to_string_lossy().into_owned(), bytes));
        }
    }
    Ok(())
}

/// The `-D…` tokens of `build_flags` (the line and its indented continuation lines).
fn platformio_defines(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_flags = false;
    for line in text.lines() {
        let continuation = line.starts_with(char::is_whitespace) && !line.trim().is_empty();
        let value = if let Some((_, value)) = line
            .split_once('=')
            .filter(|(k, _)| k.trim() == "build_flags")
        {
            in_flags = true;
            value
        } else if in_flags && continuation {
            line
        } else {
            in_flags = false;
            continue;
        };
        let tokens = value.split_whitespace().map(|t| t.replace("\\\"", "\""));
        out.extend(tokens.filter(|t| t.starts_with("-D") && t.len() > 2));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platformio_build_flags_give_their_defines() {
        let text = "[env:esp32]\nplatform = espressif32\nbuild_flags = -DAGENT=7 -Wall\n    -DSSID=\\\"lab\\\"\nlib_deps = x\n";
        assert_eq!(platformio_defines(text), ["-DAGENT=7", "-DSSID=\"lab\""]);
    }
}
