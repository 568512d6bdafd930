//! The app's configuration, like idf.py's: kconfiglib (run by `python3`, `$HIL_PYTHON` to pick
//! another, with `IDF_PATH` the host tree and `IDF_TARGET=esp32` for Kconfig's `$IDF_PATH`
//! sources) reads the runtime's Kconfig (ESP-IDF's options with their 5.x defaults), the
//! `Kconfig.projbuild` and `Kconfig` files of the components CMake found, applies
//! `sdkconfig.defaults`, `sdkconfig` and the build's `--set-config` values, and writes
//! `sdkconfig.h` and `sdkconfig.cmake`. The result is cached by the content of everything that
//! goes in, so an unchanged app costs no Python run.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::app::Tree;
use crate::cmake::Components;
use crate::version::IdfVersion;
use crate::{cache, io_error, runtime, IdfError};

/// The generated configuration: the directory holding `sdkconfig.h`, `sdkconfig.cmake` and the
/// merged `sdkconfig`.
pub struct Generated {
    pub dir: PathBuf,
}

/// Runtime files the generator needs (paths relative to the crate).
const KCONFIG: &str = "kconfig/Kconfig";
const KCONFIG_EXAMPLES: &str = "kconfig/Kconfig.examples";
const SCRIPT: &str = "kconfig/genconfig.py";

/// Generates (or finds in the cache) the app's `sdkconfig.h` with `overrides` applied last;
/// `runtime_root` is the unpacked runtime (its `idf/` is `IDF_PATH`).
pub fn generate(
    app_dir: &Path,
    tree: &Tree,
    components: &Components,
    runtime_root: &Path,
    version: &IdfVersion,
    overrides: &[(String, String)],
) -> Result<Generated, IdfError> {
    let python = std::env::var("HIL_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let runtime_files: Vec<(&str, &str)> = runtime::FILES
        .iter()
        .copied()
        .filter(|(p, _)| p.starts_with("kconfig/") || p.starts_with("idf/"))
        .collect();
    let projbuild: Vec<PathBuf> = tree
        .root_kconfig
        .iter()
        .cloned()
        .chain(components.list.iter().filter_map(|c| c.projbuild.clone()))
        .collect();
    let component_kconfig: Vec<PathBuf> = components
        .list
        .iter()
        .filter_map(|c| c.kconfig.clone())
        .collect();
    let uses_examples_common = components.uses_examples_common || tree.includes_examples_common;
    let mut inputs: Vec<(String, Vec<u8>)> = Vec::new();
    let kconfig_paths = projbuild
        .iter()
        .chain(&component_kconfig)
        .chain(&tree.sdkconfig_defaults)
        .chain(&tree.sdkconfig);
    for p in kconfig_paths {
        inputs.push((
            p.to_string_lossy().into_owned(),
            fs::read(p).map_err(io_error(p))?,
        ));
    }
    for (k, v) in overrides {
        inputs.push((format!("--set {k}"), v.as_bytes().to_vec()));
    }
    inputs.push(("examples".into(), vec![u8::from(uses_examples_common)]));
    inputs.push(("idf".into(), version.to_string().into_bytes()));
    let key = cache::key(&python, &[], &runtime_files, &inputs);
    let dir = cache::root().join("config").join(&key);
    let header_path = dir.join("sdkconfig.h");
    if header_path.is_file() {
        return Ok(Generated { dir });
    }
    static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.with_extension(format!("{}.{n}.tmp", std::process::id()));
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir_all(&tmp).map_err(io_error(&tmp))?;
    let mut cmd = Command::new(&python);
    cmd.env("IDF_PATH", runtime_root.join("idf"))
        .env("IDF_TARGET", "esp32")
        .env("HIL_IDF_VERSION", version.to_string())
        .env("HIL_IDF_VERSION_MAJOR", version.major.to_string())
        .env("HIL_IDF_VERSION_MINOR", version.minor.to_string())
        .env(
            "HIL_IDF_VERSION_PATCH",
            version.patch.unwrap_or(0).to_string(),
        )
        .arg(runtime_root.join(SCRIPT))
        .arg("--app")
        .arg(app_dir)
        .arg("--kconfig")
        .arg(runtime_root.join(KCONFIG));
    for p in &projbuild {
        cmd.arg("--projbuild").arg(absolute(p));
    }
    if uses_examples_common {
        cmd.arg("--late").arg(runtime_root.join(KCONFIG_EXAMPLES));
    }
    for p in &component_kconfig {
        cmd.arg("--component").arg(absolute(p));
    }
    for p in &tree.sdkconfig_defaults {
        cmd.arg("--defaults").arg(absolute(p));
    }
    if let Some(p) = &tree.sdkconfig {
        cmd.arg("--config").arg(absolute(p));
    }
    for (k, v) in overrides {
        cmd.arg("--set").arg(format!("{k}={v}"));
    }
    cmd.arg("--top")
        .arg(tmp.join("Kconfig.top"))
        .arg("--header")
        .arg(tmp.join("sdkconfig.h"))
        .arg("--sdkconfig")
        .arg(tmp.join("sdkconfig"))
        .arg("--cmake")
        .arg(tmp.join("sdkconfig.cmake"));
    let out = cmd.output().map_err(|source| IdfError::NoKconfig {
        message: format!("`{python}` could not be run ({source})"),
    })?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    match out.status.code() {
        Some(0) => {}
        Some(3) => {
            let _ = fs::remove_dir_all(&tmp);
            return Err(IdfError::NoKconfig {
                message: stderr.trim().to_string(),
            });
        }
        _ => {
            let _ = fs::remove_dir_all(&tmp);
            return Err(IdfError::Config {
                app: app_dir.to_path_buf(),
                message: stderr.trim().to_string(),
            });
        }
    }
    if !stderr.is_empty() {
        eprint!("{stderr}");
    }
    if fs::rename(&tmp, &dir).is_err() {
        // another build made the same configuration first: same inputs, same header
        let _ = fs::remove_dir_all(&tmp);
    }
    Ok(Generated { dir })
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
