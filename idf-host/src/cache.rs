//! The build cache: one directory per content hash of compiler, options, runtime and the app's
//! files, under the workspace's target directory; components from outside the app (an
//! `EXTRA_COMPONENT_DIRS` or manifest path elsewhere) are recorded with their own hash beside
//! the executable and checked on every hit.

use std::fs;
use std::path::{Path, PathBuf};

use crate::{app, io_error, IdfError};

/// File of a cache entry listing `hash\tdirectory` of the components outside the app.
const OUTSIDE: &str = "outside";

use robot_wire::hash::Fnv1a;

/// FNV-1a, 64 bit, over length-delimited fields: a stable content hash (the cache key need not
/// resist attacks).
struct Fields(Fnv1a);

impl Fields {
    fn write(&mut self, bytes: &[u8]) {
        self.0.write(bytes);
        // length-delimit fields so ("ab","c") and ("a","bc") differ
        self.0.write(&(bytes.len() as u64).to_le_bytes());
    }
}

/// Cache key of a build: hex hash of everything that goes into it.
pub fn key(
    cc: &str,
    flags: &[String],
    runtime: &[(&str, &str)],
    app_files: &[(String, Vec<u8>)],
) -> String {
    let mut h = Fields(Fnv1a::new());
    h.write(cc.as_bytes());
    for f in flags {
        h.write(f.as_bytes());
    }
    for (path, text) in runtime {
        h.write(path.as_bytes());
        h.write(text.as_bytes());
    }
    for (path, bytes) in app_files {
        h.write(path.as_bytes());
        h.write(bytes);
    }
    format!("{:016x}", h.0.finish())
}

/// `$HIL_IDF_CACHE`, else `<target dir>/idf-host` (CARGO_TARGET_DIR, or the directory holding
/// CACHEDIR.TAG above the running executable), else `<tmp>/idf-host`.
pub fn root() -> PathBuf {
    if let Some(dir) = std::env::var_os("HIL_IDF_CACHE") {
        return PathBuf::from(dir);
    }
    if let Some(dir) = std::env::var_os("CARGO_TARGET_DIR") {
        return PathBuf::from(dir).join("idf-host");
    }
    let target = std::env::current_exe().ok().and_then(|exe| {
        exe.ancestors()
            .skip(1)
            .find(|d| d.join("CACHEDIR.TAG").is_file())
            .map(PathBuf::from)
    });
    target.unwrap_or_else(std::env::temp_dir).join("idf-host")
}

/// Records the component directories outside the app beside a built executable.
pub fn record_outside(entry: &Path, dirs: &[PathBuf]) -> Result<(), IdfError> {
    let mut text = String::new();
    for dir in dirs {
        text.push_str(&format!("{}\t{}\n", dir_key(dir)?, dir.display()));
    }
    let path = entry.join(OUTSIDE);
    fs::write(&path, text).map_err(io_error(&path))
}

/// Whether the components outside the app recorded with an entry are as they were built.
pub fn outside_unchanged(entry: &Path) -> Result<bool, IdfError> {
    let Ok(text) = fs::read_to_string(entry.join(OUTSIDE)) else {
        return Ok(false);
    };
    for line in text.lines() {
        let Some((hash, dir)) = line.split_once('\t') else {
            return Ok(false);
        };
        let dir = Path::new(dir);
        if !dir.is_dir() || dir_key(dir)? != hash {
            return Ok(false);
        }
    }
    Ok(true)
}

fn dir_key(dir: &Path) -> Result<String, IdfError> {
    Ok(key("", &[], &[], &app::files_under(dir)?))
}
