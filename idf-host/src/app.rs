//! Reading an app's tree: where its sources and headers are (PlatformIO `src/` + `include/` +
//! `lib/*`, or ESP-IDF `main/` + `components/*`, each ESP-IDF component described by its
//! `CMakeLists.txt`'s `idf_component_register` call when it has one), its Kconfig files and
//! sdkconfig files, and the defines of `platformio.ini`'s `build_flags`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::cmake;
use crate::{io_error, IdfError};

/// An app's sources, include directories, defines, configuration inputs and the content of
/// every file that matters.
pub struct App {
    pub sources: Vec<PathBuf>,
    include_dirs: Vec<PathBuf>,
    defines: Vec<String>,
    /// (path relative to the app, content) of every source, header and config file, sorted.
    pub files: Vec<(String, Vec<u8>)>,
    /// `Kconfig.projbuild` files (top level menu), in component order.
    pub projbuild: Vec<PathBuf>,
    /// Component `Kconfig` files ("Component config" menu), in component order.
    pub component_kconfig: Vec<PathBuf>,
    /// `sdkconfig.defaults` (then `sdkconfig.defaults.esp32`) present in the app.
    pub sdkconfig_defaults: Vec<PathBuf>,
    /// `sdkconfig`, when present.
    pub sdkconfig: Option<PathBuf>,
    /// The app uses ESP-IDF's `protocol_examples_common` (the runtime provides it).
    pub uses_examples_common: bool,
}

/// Library directories that hold examples or tests rather than the library.
const SKIPPED_DIRS: &[&str] = &["examples", "example", "test", "tests", ".pio", "build"];

/// The runtime's own implementation replaces a copy of this component.
const EXAMPLES_COMMON: &str = "protocol_examples_common";

/// What one code directory (PlatformIO `src/`, a `lib/*`, `main/`, a component) contributes.
#[derive(Default)]
struct Unit {
    sources: Vec<PathBuf>,
    headers: Vec<PathBuf>,
    include_dirs: Vec<PathBuf>,
    projbuild: Vec<PathBuf>,
    kconfig: Vec<PathBuf>,
    extra_files: Vec<PathBuf>,
    requires: Vec<String>,
}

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
        let mut units = Vec::new();
        let mut uses_examples_common = false;
        let src = app_dir.join("src");
        if src.is_dir() {
            units.push(legacy_unit(&src, false)?);
        }
        let main = app_dir.join("main");
        if main.is_dir() {
            units.push(component_unit(app_dir, &main)?);
        }
        for lib in sorted_entries(&app_dir.join("lib"))? {
            if lib.is_dir() {
                units.push(legacy_unit(&lib, true)?);
            }
        }
        for comp in sorted_entries(&app_dir.join("components"))? {
            if !comp.is_dir() {
                continue;
            }
            if comp.file_name().is_some_and(|n| n == EXAMPLES_COMMON) {
                uses_examples_common = true;
                continue;
            }
            units.push(component_unit(app_dir, &comp)?);
        }
        let mut sources = Vec::new();
        let mut headers = Vec::new();
        let mut include_dirs = Vec::new();
        let mut projbuild = Vec::new();
        let mut component_kconfig = Vec::new();
        let mut extra_files = Vec::new();
        for top in [app_dir.join("Kconfig.projbuild"), app_dir.join("Kconfig")] {
            if top.is_file() {
                projbuild.push(top);
            }
        }
        // main's include dirs first, then the app's include/, then libraries and components
        let (first, rest) = units.split_at(
            units
                .len()
                .min(usize::from(src.is_dir()) + usize::from(main.is_dir())),
        );
        for u in first {
            include_dirs.extend(u.include_dirs.iter().cloned());
        }
        include_dirs.push(app_dir.join("include"));
        for u in rest {
            include_dirs.extend(u.include_dirs.iter().cloned());
        }
        for u in units {
            uses_examples_common |= u.requires.iter().any(|r| r == EXAMPLES_COMMON);
            sources.extend(u.sources);
            headers.extend(u.headers);
            projbuild.extend(u.projbuild);
            component_kconfig.extend(u.kconfig);
            extra_files.extend(u.extra_files);
        }
        include_dirs.retain(|d| d.is_dir());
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
        let defaults: Vec<PathBuf> = ["sdkconfig.defaults", "sdkconfig.defaults.esp32"]
            .iter()
            .map(|n| app_dir.join(n))
            .filter(|p| p.is_file())
            .collect();
        let sdkconfig = Some(app_dir.join("sdkconfig")).filter(|p| p.is_file());
        let mut inputs: Vec<PathBuf> = sources.iter().chain(&headers).cloned().collect();
        inputs.extend(projbuild.iter().chain(&component_kconfig).cloned());
        inputs.extend(extra_files);
        inputs.extend(defaults.iter().cloned());
        inputs.extend(sdkconfig.iter().cloned());
        for name in ["platformio.ini", "CMakeLists.txt", "main/idf_component.yml"] {
            let p = app_dir.join(name);
            if p.is_file() {
                inputs.push(p);
            }
        }
        inputs.sort();
        inputs.dedup();
        let mut files = Vec::new();
        for path in &inputs {
            let bytes = fs::read(path).map_err(io_error(path))?;
            let rel = path
                .strip_prefix(app_dir)
                .unwrap_or(path)
                .to_string_lossy()
                .into_owned();
            if !uses_examples_common && mentions_examples_common(&rel, &bytes) {
                uses_examples_common = true;
            }
            files.push((rel, bytes));
        }
        let defines = defines(app_dir)?;
        Ok(App {
            sources,
            include_dirs,
            defines,
            files,
            projbuild,
            component_kconfig,
            sdkconfig_defaults: defaults,
            sdkconfig,
            uses_examples_common,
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

/// Whether a file brings in protocol_examples_common: its header included, or the component
/// named in the project's CMakeLists (EXTRA_COMPONENT_DIRS) or main's idf_component.yml.
fn mentions_examples_common(rel: &str, bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    if rel.ends_with(".c") || rel.ends_with(".h") {
        text.contains("protocol_examples_common.h")
    } else if rel == "CMakeLists.txt" || rel.ends_with("idf_component.yml") {
        text.contains(EXAMPLES_COMMON)
    } else {
        false
    }
}

/// A directory without a CMakeLists.txt: every `.c` under it, headers in it, `include/`, `src/`.
fn legacy_unit(dir: &Path, lib: bool) -> Result<Unit, IdfError> {
    let mut u = Unit::default();
    collect(dir, &mut u.sources, &mut u.headers)?;
    u.include_dirs.push(dir.to_path_buf());
    u.include_dirs.push(dir.join("include"));
    if lib {
        u.include_dirs.push(dir.join("src"));
    } else {
        kconfig_files(dir, &mut u);
    }
    Ok(u)
}

fn kconfig_files(dir: &Path, u: &mut Unit) {
    let projbuild = dir.join("Kconfig.projbuild");
    if projbuild.is_file() {
        u.projbuild.push(projbuild);
    }
    let kconfig = dir.join("Kconfig");
    if kconfig.is_file() {
        u.kconfig.push(kconfig);
    }
}

/// An ESP-IDF component (`main/` or `components/<name>/`): as its CMakeLists.txt says, or
/// like a library when it has none.
fn component_unit(app_dir: &Path, dir: &Path) -> Result<Unit, IdfError> {
    let cmake_file = dir.join("CMakeLists.txt");
    if !cmake_file.is_file() {
        let mut u = legacy_unit(dir, false)?;
        if dir.file_name().is_some_and(|n| n != "main") {
            u.include_dirs.push(dir.join("src"));
        }
        return Ok(u);
    }
    let text = fs::read_to_string(&cmake_file).map_err(io_error(&cmake_file))?;
    let rel_file = cmake_file
        .strip_prefix(app_dir)
        .unwrap_or(&cmake_file)
        .to_path_buf();
    let project_error = |line: usize, message: String| IdfError::Project {
        path: rel_file.clone(),
        line,
        message,
    };
    let reg = cmake::read(&text, dir).map_err(|e| project_error(e.line, e.message))?;
    let mut u = Unit {
        extra_files: vec![cmake_file.clone()],
        ..Unit::default()
    };
    let mut sources = Vec::new();
    for s in &reg.srcs {
        let path = cmake::resolve(dir, s);
        if !path.is_file() {
            return Err(project_error(reg.line, format!("SRCS `{s}`: no such file")));
        }
        sources.push(path);
    }
    for d in &reg.src_dirs {
        let path = cmake::resolve(dir, d);
        if !path.is_dir() {
            return Err(project_error(
                reg.line,
                format!("SRC_DIRS `{d}`: no such directory"),
            ));
        }
        for f in sorted_entries(&path)? {
            let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if f.is_file() && (name.ends_with(".c") || is_other_source(name)) {
                sources.push(f);
            }
        }
    }
    let excluded: Vec<PathBuf> = reg
        .exclude_srcs
        .iter()
        .map(|e| normalize(&cmake::resolve(dir, e)))
        .collect();
    sources.retain(|s| !excluded.contains(&normalize(s)));
    for s in &sources {
        let name = s.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if is_other_source(name) {
            return Err(project_error(
                reg.line,
                format!(
                    "`{}`: the host build compiles C only (.c), not C++ or assembly",
                    s.strip_prefix(dir).unwrap_or(s).display()
                ),
            ));
        }
    }
    u.sources = sources
        .into_iter()
        .filter(|s| s.extension().is_some_and(|e| e == "c"))
        .collect();
    for d in reg.include_dirs.iter().chain(&reg.priv_include_dirs) {
        let path = cmake::resolve(dir, d);
        if !path.is_dir() {
            return Err(project_error(
                reg.line,
                format!("include directory `{d}`: no such directory"),
            ));
        }
        u.include_dirs.push(path);
    }
    collect(dir, &mut Vec::new(), &mut u.headers)?;
    match &reg.kconfig {
        Some(k) => u.kconfig.push(cmake::resolve(dir, k)),
        None => {
            let k = dir.join("Kconfig");
            if k.is_file() {
                u.kconfig.push(k);
            }
        }
    }
    match &reg.kconfig_projbuild {
        Some(k) => u.projbuild.push(cmake::resolve(dir, k)),
        None => {
            let k = dir.join("Kconfig.projbuild");
            if k.is_file() {
                u.projbuild.push(k);
            }
        }
    }
    for k in u.kconfig.iter().chain(&u.projbuild) {
        if !k.is_file() {
            return Err(project_error(
                reg.line,
                format!("Kconfig file `{}`: no such file", k.display()),
            ));
        }
    }
    u.requires = reg.requires.into_iter().chain(reg.priv_requires).collect();
    Ok(u)
}

fn is_other_source(name: &str) -> bool {
    [".cpp", ".cc", ".cxx", ".S", ".s"]
        .iter()
        .any(|e| name.ends_with(e))
}

/// `a/./b.c` and `a/b.c` compare equal.
fn normalize(p: &Path) -> PathBuf {
    p.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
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

/// `-D` flags from `platformio.ini` build_flags (`CONFIG_*` values go through sdkconfig.h).
fn defines(app_dir: &Path) -> Result<Vec<String>, IdfError> {
    let mut out = Vec::new();
    let ini = app_dir.join("platformio.ini");
    if ini.is_file() {
        let text = fs::read_to_string(&ini).map_err(io_error(&ini))?;
        out.extend(platformio_defines(&text));
    }
    Ok(out)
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
    fn platformio_build_flags_give_their_defines() {
        let text = "[env:esp32]\nplatform = espressif32\nbuild_flags = -DAGENT=7 -Wall\n    -DSSID=\\\"lab\\\"\nlib_deps = x\n";
        assert_eq!(platformio_defines(text), ["-DAGENT=7", "-DSSID=\"lab\""]);
    }
}
