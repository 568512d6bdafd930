//! Reading an app's tree: where its sources and headers are (PlatformIO `src/` + `include/` +
//! `lib/*`, or ESP-IDF `main/` + `components/*`), and the defines of its `sdkconfig` and
//! `platformio.ini` `build_flags`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::{io_error, IdfError};

/// An app's sources, include directories, defines and the content of every file that matters.
pub struct App {
    pub sources: Vec<PathBuf>,
    include_dirs: Vec<PathBuf>,
    defines: Vec<String>,
    /// (path relative to the app, content) of every source, header and config file, sorted.
    pub files: Vec<(String, Vec<u8>)>,
}

/// Library directories that hold examples or tests rather than the library.
const SKIPPED_DIRS: &[&str] = &["examples", "example", "test", "tests", ".pio", "build"];

impl App {
    pub fn scan(app_dir: &Path) -> Result<App, IdfError> {
        if !app_dir.is_dir() {
            return Err(IdfError::Io {
                path: app_dir.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "app directory not found",
                ),
            });
        }
        let mut code_dirs = Vec::new();
        let mut include_dirs = Vec::new();
        for top in ["src", "main"] {
            let dir = app_dir.join(top);
            if dir.is_dir() {
                code_dirs.push(dir.clone());
                include_dirs.push(dir.clone());
                include_dirs.push(dir.join("include"));
            }
        }
        include_dirs.push(app_dir.join("include"));
        for libs in ["lib", "components"] {
            for lib in sorted_entries(&app_dir.join(libs))? {
                if lib.is_dir() {
                    code_dirs.push(lib.clone());
                    include_dirs.push(lib.clone());
                    include_dirs.push(lib.join("include"));
                    include_dirs.push(lib.join("src"));
                }
            }
        }
        include_dirs.retain(|d| d.is_dir());
        let mut sources = Vec::new();
        let mut headers = Vec::new();
        for dir in &code_dirs {
            collect(dir, &mut sources, &mut headers)?;
        }
        let include = app_dir.join("include");
        if include.is_dir() {
            collect(&include, &mut Vec::new(), &mut headers)?;
        }
        if sources.is_empty() {
            return Err(IdfError::NoSources {
                app: app_dir.to_path_buf(),
            });
        }
        sources.sort();
        sources.dedup();
        headers.sort();
        headers.dedup();
        let mut files = Vec::new();
        let configs =
            ["sdkconfig", "sdkconfig.defaults", "platformio.ini"].map(|c| app_dir.join(c));
        for path in sources
            .iter()
            .chain(&headers)
            .chain(configs.iter().filter(|p| p.is_file()))
        {
            let bytes = fs::read(path).map_err(io_error(path))?;
            let rel = path
                .strip_prefix(app_dir)
                .unwrap_or(path)
                .to_string_lossy()
                .into_owned();
            files.push((rel, bytes));
        }
        let defines = defines(app_dir)?;
        Ok(App {
            sources,
            include_dirs,
            defines,
            files,
        })
    }

    /// The app's -I and -D flags.
    pub fn compile_flags(&self) -> Vec<String> {
        let includes = self
            .include_dirs
            .iter()
            .map(|d| format!("-I{}", d.display()));
        includes.chain(self.defines.iter().cloned()).collect()
    }
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>, IdfError> {
    if !dir.is_dir() {
        return Ok(Vec::new());
    }
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir).map_err(io_error(dir))? {
        entries.push(entry.map_err(io_error(dir))?.path());
    }
    entries.sort();
    Ok(entries)
}

fn collect(
    dir: &Path,
    sources: &mut Vec<PathBuf>,
    headers: &mut Vec<PathBuf>,
) -> Result<(), IdfError> {
    for path in sorted_entries(dir)? {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !SKIPPED_DIRS.contains(&name) && !name.starts_with('.') {
                collect(&path, sources, headers)?;
            }
        } else if name.ends_with(".c") {
            sources.push(path);
        } else if name.ends_with(".h") {
            headers.push(path);
        }
    }
    Ok(())
}

/// `-D` flags from `sdkconfig` (else `sdkconfig.defaults`) and from `platformio.ini` build_flags.
fn defines(app_dir: &Path) -> Result<Vec<String>, IdfError> {
    let mut out = Vec::new();
    for name in ["sdkconfig", "sdkconfig.defaults"] {
        let path = app_dir.join(name);
        if path.is_file() {
            let text = fs::read_to_string(&path).map_err(io_error(&path))?;
            out.extend(sdkconfig_defines(&text));
            break;
        }
    }
    let ini = app_dir.join("platformio.ini");
    if ini.is_file() {
        let text = fs::read_to_string(&ini).map_err(io_error(&ini))?;
        out.extend(platformio_defines(&text));
    }
    Ok(out)
}

/// `CONFIG_X=y` → `-DCONFIG_X=1`; other values verbatim; `# CONFIG_X is not set` adds nothing.
fn sdkconfig_defines(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("CONFIG_"))
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| {
            if v == "y" {
                format!("-D{k}=1")
            } else {
                format!("-D{k}={v}")
            }
        })
        .collect()
}

/// The `-D…` tokens of `build_flags` (the line and its indented continuation lines).
fn platformio_defines(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_flags = false;
    for line in text.lines() {
        let continuation = line.starts_with(char::is_whitespace) && !line.trim().is_empty();
        let value = if let Some((key, value)) = line
            .split_once('=')
            .filter(|(k, _)| k.trim() == "build_flags")
        {
            let _ = key;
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
    fn sdkconfig_values_become_defines() {
        let text = "# comment\nCONFIG_FREERTOS_HZ=100\nCONFIG_LOG_COLORS=y\n# CONFIG_X is not set\nCONFIG_SSID=\"lab\"\n";
        assert_eq!(
            sdkconfig_defines(text),
            [
                "-DCONFIG_FREERTOS_HZ=100",
                "-DCONFIG_LOG_COLORS=1",
                "-DCONFIG_SSID=\"lab\""
            ]
        );
    }

    #[test]
    fn platformio_build_flags_give_their_defines() {
        let text = "[env:esp32]\nplatform = espressif32\nbuild_flags = -DAGENT=7 -Wall\n    -DSSID=\\\"lab\\\"\nlib_deps = x\n";
        assert_eq!(platformio_defines(text), ["-DAGENT=7", "-DSSID=\"lab\""]);
    }
}
