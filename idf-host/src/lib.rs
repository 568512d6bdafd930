//! Host build of ESP-IDF C apps: builds an app written for the ESP32 (ESP-IDF's `CMakeLists.txt`
//! project with `main/` + `components/`, or PlatformIO's `src/` + `lib/` + `include/`) with
//! Debian's CMake and Ninja against a host ESP-IDF tree whose `project.cmake` stands in for
//! ESP-IDF's and whose components are this crate's FreeRTOS, UART, WiFi/netif/event, lwIP
//! socket and TinyCBOR stand-ins and Debian's libcjson, into a content-addressed cache. Its
//! `idf_component.yml` dependencies are resolved locally; its configuration comes from its
//! Kconfig files, `sdkconfig.defaults`, `sdkconfig` and [`BuildOptions::config`] through
//! kconfiglib, as idf.py makes it, into `sdkconfig.h`. The executable talks to the rig through
//! its environment: `HIL_UART_<n>` (device of `UART_NUM_n`) and `HIL_NET_MAP` (lab address
//! rewrites).

mod app;
mod cache;
mod cmake;
mod config;
mod exit;
pub mod fork_server;
mod manifest;
mod runtime;
pub mod vclock;
mod version;

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::process::Command;

pub use exit::{describe_exit, gdb_hint, signal_name};

/// Environment variable naming the device of `UART_NUM_n`: `HIL_UART_2=/dev/pts/7`.
pub fn uart_env_var(uart: u8) -> String {
    format!("HIL_UART_{uart}")
}

/// Environment variable of the address map applied in connect, sendto and bind.
pub const NET_MAP_ENV: &str = "HIL_NET_MAP";

/// Formats `HIL_NET_MAP` (`LABIP:PORT=HOSTIP:PORT,…`) from (lab, host) address pairs.
pub fn net_map(entries: &[(std::net::SocketAddrV4, std::net::SocketAddrV4)]) -> String {
    entries
        .iter()
        .map(|(lab, host)| format!("{lab}={host}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Why an app could not be built.
#[derive(Debug, thiserror::Error)]
pub enum IdfError {
    #[error(
        "no C compiler: `{cc}` could not be run ({source}); install gcc (scripts/setup) or set CC"
    )]
    NoCompiler { cc: String, source: io::Error },
    #[error("no app sources in {}: expected .c files under src/ (PlatformIO) or main/ (ESP-IDF)", .app.display())]
    NoSources { app: PathBuf },
    #[error("{}: {source}", .path.display())]
    Io { path: PathBuf, source: io::Error },
    /// `cmake` or `ninja` could not be run.
    #[error("`{tool}` could not be run ({source}): install cmake and ninja-build (scripts/setup)")]
    NoCmake { tool: String, source: io::Error },
    /// CMake stopped configuring the app: its messages, with file:line.
    #[error("configuring {} with CMake:\n{output}", .app.display())]
    Cmake { app: PathBuf, output: String },
    /// An `idf_component.yml` that cannot be used (path relative to the app).
    #[error("{}: {message}", .path.display())]
    Manifest { path: PathBuf, message: String },
    /// kconfiglib rejected a Kconfig file or a value (its message, with file:line).
    #[error("configuring {}: {message}", .app.display())]
    Config { app: PathBuf, message: String },
    /// Python or kconfiglib is missing.
    #[error("no Kconfig implementation: {message} (scripts/setup installs kconfiglib; HIL_PYTHON picks the interpreter)")]
    NoKconfig { message: String },
    #[error("compiling {}: `{cc}` {status}{hint}\n{output}", .app.display())]
    Compile {
        app: PathBuf,
        cc: String,
        status: String,
        output: String,
        hint: String,
    },
}

fn io_error(path: &Path) -> impl FnOnce(io::Error) -> IdfError + '_ {
    move |source| IdfError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// How to build an app beyond what its files say.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BuildOptions {
    /// `CONFIG_NAME` (the prefix may be left out) and value pairs applied after `sdkconfig`,
    /// like `idf.py menuconfig` choices: `("CONFIG_EXAMPLE_WIFI_SSID", "robotat")`. Strings may
    /// be given bare or quoted; bools as `y`/`n`. Names no Kconfig file defines are passed to
    /// `sdkconfig.h` as given.
    pub config: Vec<(String, String)>,
}

impl BuildOptions {
    /// Parses `CONFIG_X=VALUE` (a `--set-config` argument).
    pub fn parse_config(arg: &str) -> Result<(String, String), String> {
        let (k, v) = arg
            .split_once('=')
            .ok_or_else(|| format!("`{arg}`: expected CONFIG_NAME=VALUE"))?;
        let k = k.trim();
        let name = k.strip_prefix("CONFIG_").unwrap_or(k);
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("`{arg}`: `{k}` is not a config name"));
        }
        Ok((format!("CONFIG_{name}"), v.to_string()))
    }
}

/// Builds an ESP-IDF app (an ESP-IDF CMake project, or PlatformIO `src/`+`include/`) for the
/// host into a cache, rebuilding when any of its files changes; CMake's and the compiler's
/// errors pass through as printed.
pub fn build(app_dir: &Path) -> Result<PathBuf, IdfError> {
    build_with(app_dir, &BuildOptions::default())
}

/// [`build`] with options: configuration values applied after the app's own.
pub fn build_with(app_dir: &Path, options: &BuildOptions) -> Result<PathBuf, IdfError> {
    let tree = app::Tree::scan(app_dir)?;
    let version = version::resolve(app_dir, &tree, options)?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    // what the build is given beyond the files: the runtime's flags, the app's defines, options
    let mut inputs: Vec<String> = runtime::CFLAGS.iter().map(|f| f.to_string()).collect();
    inputs.extend(runtime::LIBS.iter().map(|f| f.to_string()));
    inputs.push(runtime::wrap_flags());
    inputs.extend(tree.defines.iter().cloned());
    inputs.extend(options.config.iter().map(|(k, v)| format!("--set {k}={v}")));
    inputs.push(format!("idf {version}"));
    let key = cache::key(&cc, &inputs, runtime::FILES, &tree.files);
    let entry = cache::root().join(&key);
    let exe = entry.join("app");
    if exe.is_file() && cache::outside_unchanged(&entry)? {
        return Ok(exe);
    }
    Command::new(&cc)
        .arg("--version")
        .output()
        .map_err(|source| IdfError::NoCompiler {
            cc: cc.clone(),
            source,
        })?;
    let runtime_root = runtime::unpacked()?;
    let idf_path = runtime_root.join("idf");
    // unique per build in flight, so concurrent builds of one app never share a directory
    static BUILDS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let work = cache::root()
        .join("work")
        .join(format!("{key}.{}.{n}", std::process::id()));
    let _ = fs::remove_dir_all(&work);
    let result = build_in(app_dir, &tree, &version, &work, &idf_path, &cc, options).and_then(
        |(built, outside, sdkconfig)| {
            fs::create_dir_all(&entry).map_err(io_error(&entry))?;
            cache::record_outside(&entry, &outside)?;
            // the configuration it was built with, beside it (the pytest service's `app.sdkconfig`)
            let beside = entry.join("sdkconfig");
            fs::copy(&sdkconfig, &beside).map_err(io_error(&beside))?;
            fs::rename(&built, &exe).map_err(io_error(&exe))
        },
    );
    let _ = fs::remove_dir_all(&work);
    result.map(|()| exe)
}

/// Configures (discover: components and their manifests' dependencies until none is new;
/// Kconfig; generate) and builds the app in `work`: the executable, the component
/// directories outside the app and the host tree, and the `sdkconfig` it was built with.
fn build_in(
    app_dir: &Path,
    tree: &app::Tree,
    version: &version::IdfVersion,
    work: &Path,
    idf_path: &Path,
    cc: &str,
    options: &BuildOptions,
) -> Result<(PathBuf, Vec<PathBuf>, PathBuf), IdfError> {
    let app_abs = std::path::absolute(app_dir).unwrap_or_else(|_| app_dir.to_path_buf());
    let project = cmake::Project::new(&app_abs, work, idf_path, cc, &tree.defines, version)?;
    let mut deps: Vec<PathBuf> = Vec::new();
    let components = loop {
        let components = project.configure(cmake::Stage::Discover, &deps)?;
        let found = manifest::dependencies(&app_abs, &components.dirs(), idf_path, version)?;
        if found.iter().all(|d| deps.contains(d)) {
            break components;
        }
        deps = found;
    };
    let runtime_root = idf_path.parent().unwrap_or(idf_path);
    let generated = config::generate(
        app_dir,
        tree,
        &components,
        runtime_root,
        version,
        &options.config,
    )?;
    project.configure(
        cmake::Stage::Generate {
            sdkconfig_dir: &generated.dir,
        },
        &deps,
    )?;
    let built = project.build()?;
    let outside = components
        .dirs()
        .into_iter()
        .filter(|d| !d.starts_with(&app_abs) && !d.starts_with(runtime_root))
        .collect();
    Ok((built, outside, generated.dir.join("sdkconfig")))
}
