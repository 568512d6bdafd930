//! Host build of ESP-IDF C apps: compiles an app written for the ESP32 (PlatformIO `src/` +
//! `include/`, or ESP-IDF `main/` + `components/` with their `CMakeLists.txt`) with the system
//! C compiler against this crate's FreeRTOS, UART, WiFi/netif/event, lwIP socket and TinyCBOR
//! stand-ins and Debian's libcjson, into a content-addressed cache. Its configuration comes from
//! its Kconfig files, `sdkconfig.defaults`, `sdkconfig` and [`BuildOptions::config`] through
//! kconfiglib, as idf.py makes it, into `sdkconfig.h`. The executable talks to the rig through
//! its environment: `HIL_UART_<n>` (device of `UART_NUM_n`) and `HIL_NET_MAP` (lab address
//! rewrites).

mod app;
mod cache;
mod cmake;
mod config;
mod exit;
mod runtime;
pub mod vclock;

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
    /// A `CMakeLists.txt` the reader does not understand (path relative to the app).
    #[error("{}:{line}: {message}", .path.display())]
    Project {
        path: PathBuf,
        line: usize,
        message: String,
    },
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

/// Compiles an ESP-IDF app (PlatformIO `src/`+`include/` or ESP-IDF `main/`) for the host
/// into a cache, rebuilding when sources change; compiler errors pass through as printed.
pub fn build(app_dir: &Path) -> Result<PathBuf, IdfError> {
    build_with(app_dir, &BuildOptions::default())
}

/// [`build`] with options: configuration values applied after the app's own.
pub fn build_with(app_dir: &Path, options: &BuildOptions) -> Result<PathBuf, IdfError> {
    let app = app::App::scan(app_dir)?;
    let generated = config::generate(app_dir, &app, &options.config)?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let mut flags = vec![
        format!("-I{}", generated.dir.display()),
        "-include".to_string(),
        generated.dir.join("sdkconfig.h").display().to_string(),
    ];
    flags.extend(app.compile_flags());
    let mut files = app.files.clone();
    files.push((
        "<generated>/sdkconfig.h".into(),
        generated.header.into_bytes(),
    ));
    let key = cache::key(&cc, &flags, runtime::FILES, &files);
    let dir = cache::root().join(&key);
    let exe = dir.join("app");
    if exe.is_file() {
        return Ok(exe);
    }
    let runtime_dir = dir.join("runtime");
    runtime::unpack(&runtime_dir)?;
    // unique per build in flight, so concurrent builds of one app never share a file
    static BUILDS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!("app.{}.{n}.tmp", std::process::id()));
    let mut cmd = Command::new(&cc);
    cmd.args(runtime::CFLAGS)
        .args(&flags[..3])
        .arg(format!("-I{}", runtime_dir.join("include").display()))
        .arg(format!("-I{}", runtime_dir.join("csrc").display()))
        .arg(format!("-I{}", runtime::CJSON_INCLUDE))
        .args(&flags[3..])
        .args(&app.sources)
        .args(runtime::SOURCES.iter().map(|s| runtime_dir.join(s)))
        .arg("-o")
        .arg(&tmp)
        .args(runtime::LIBS)
        .arg(runtime::wrap_flags());
    let out = cmd.output().map_err(|source| IdfError::NoCompiler {
        cc: cc.clone(),
        source,
    })?;
    let output = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if !out.status.success() {
        let _ = fs::remove_file(&tmp);
        let hint = if Path::new(runtime::CJSON_INCLUDE).join("cJSON.h").is_file() {
            String::new()
        } else {
            " (cJSON.h is missing: run scripts/setup to install libcjson-dev)".to_string()
        };
        return Err(IdfError::Compile {
            app: app_dir.to_path_buf(),
            cc,
            status: exit::describe_exit(out.status),
            output,
            hint,
        });
    }
    if !output.is_empty() {
        eprint!("{output}");
    }
    fs::rename(&tmp, &exe).map_err(io_error(&exe))?;
    Ok(exe)
}
