//! The app's configuration, like idf.py's: kconfiglib (run by `python3`, `$HIL_PYTHON` to pick
//! another) reads the runtime's Kconfig (ESP-IDF's options with their 5.x defaults), the app's
//! `Kconfig.projbuild` and component `Kconfig` files, applies `sdkconfig.defaults`, `sdkconfig`
//! and the build's `--set-config` values, and writes `sdkconfig.h`. The result is cached by the
//! content of everything that goes in, so an unchanged app costs no Python run.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::app::App;
use crate::{cache, io_error, runtime, IdfError};

/// The generated configuration: the directory holding `sdkconfig.h` (and the merged
/// `sdkconfig`), and the header's text.
pub struct Generated {
    pub dir: PathBuf,
    pub header: String,
}

/// Runtime files the generator needs (paths relative to the crate).
const KCONFIG: &str = "kconfig/Kconfig";
const KCONFIG_EXAMPLES: &str = "kconfig/Kconfig.examples";
const SCRIPT: &str = "kconfig/genconfig.py";

/// Generates (or finds in the cache) the app's `sdkconfig.h` with `overrides` applied last.
pub fn generate(
    app_dir: &Path,
    app: &App,
    overrides: &[(String, String)],
) -> Result<Generated, IdfError> {
    let python = std::env::var("HIL_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let runtime_files: Vec<(&str, &str)> = runtime::FILES
        .iter()
        .copied()
        .filter(|(p, _)| p.starts_with("kconfig/"))
        .collect();
    let mut inputs: Vec<(String, Vec<u8>)> = Vec::new();
    let kconfig_paths = app
        .projbuild
        .iter()
        .chain(&app.component_kconfig)
        .chain(&app.sdkconfig_defaults)
        .chain(&app.sdkconfig);
    for p in kconfig_paths {
        inputs.push((
            p.to_string_lossy().into_owned(),
            fs::read(p).map_err(io_error(p))?,
        ));
    }
    for (k, v) in overrides {
        inputs.push((format!("--set {k}"), v.as_bytes().to_vec()));
    }
    inputs.push(("examples".into(), vec![u8::from(app.uses_examples_common)]));
    let key = cache::key(&python, &[], &runtime_files, &inputs);
    let dir = cache::root().join("config").join(&key);
    let header_path = dir.join("sdkconfig.h");
    if let Ok(header) = fs::read_to_string(&header_path) {
        return Ok(Generated { dir, header });
    }
    static RUNS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.with_extension(format!("{}.{n}.tmp", std::process::id()));
    let _ = fs::remove_dir_all(&tmp);
    runtime::unpack_only(&tmp, |p| p.starts_with("kconfig/"))?;
    let mut cmd = Command::new(&python);
    cmd.arg(tmp.join(SCRIPT))
        .arg("--app")
        .arg(app_dir)
        .arg("--kconfig")
        .arg(tmp.join(KCONFIG));
    for p in &app.projbuild {
        cmd.arg("--projbuild").arg(absolute(p));
    }
    if app.uses_examples_common {
        cmd.arg("--late").arg(tmp.join(KCONFIG_EXAMPLES));
    }
    for p in &app.component_kconfig {
        cmd.arg("--component").arg(absolute(p));
    }
    for p in &app.sdkconfig_defaults {
        cmd.arg("--defaults").arg(absolute(p));
    }
    if let Some(p) = &app.sdkconfig {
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
        .arg(tmp.join("sdkconfig"));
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
    let header = fs::read_to_string(tmp.join("sdkconfig.h")).map_err(io_error(&tmp))?;
    if fs::rename(&tmp, &dir).is_err() {
        // another build made the same configuration first: same inputs, same header
        let _ = fs::remove_dir_all(&tmp);
    }
    Ok(Generated { dir, header })
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}
