//! Configuration like idf.py: an app configured only through its Kconfig.projbuild gets the
//! defaults (int, string, bool, hex, a choice's first entry) and ESP-IDF's own, overridden by
//! sdkconfig.defaults, then sdkconfig, then build options; bad Kconfig files and values are
//! clear errors.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use idf_host::{build_with, BuildOptions, IdfError};
use test_support::TempDir;

/// A fresh copy of a test app in the temp dir, removed when the test ends however it ends.
fn copy_app(name: &str, tag: &str) -> (TempDir, PathBuf) {
    let dir = test_support::temp_dir(&format!("idf-host-config-{tag}-"));
    let dst = dir.path().to_path_buf();
    copy_dir(&common::app_dir(name), &dst);
    (dir, dst)
}

fn copy_dir(src: &Path, dst: &Path) {
    fs::create_dir_all(dst).unwrap();
    for entry in fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        let to = dst.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &to);
        } else {
            fs::copy(&path, &to).unwrap();
        }
    }
}

/// The app's output without the runtime's main_task lines (checked by `common::app_output`).
fn run(exe: &Path) -> String {
    let out = std::process::Command::new(exe).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    common::app_output(&String::from_utf8(out.stdout).unwrap())
}

fn set(pairs: &[(&str, &str)]) -> BuildOptions {
    BuildOptions {
        config: pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    }
}

const IDF_DEFAULTS: &str =
    "idf: hz=100 log=3 main_stack=3584 wifi_rx=10 sockets=10 mss=1440 target=esp32\n";

#[test]
fn kconfig_defaults_then_sdkconfig_defaults_then_sdkconfig_then_options() {
    let (_dir, app) = copy_app("kconfig", "layers");
    let exe = build_with(&app, &BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        run(&exe),
        format!(
            "agent=7\nssid=lab-net\ntelemetry=y port=8888\ncontroller=pid\nmask=0x1f\n{IDF_DEFAULTS}"
        )
    );

    fs::write(
        app.join("sdkconfig.defaults"),
        "CONFIG_ROBOT_AGENT_ID=42\nCONFIG_ROBOT_CONTROLLER_LQR=y\n# CONFIG_ROBOT_TELEMETRY is not set\nCONFIG_LOG_DEFAULT_LEVEL_DEBUG=y\nCONFIG_LAB_EXTRA=5\n",
    )
    .unwrap();
    let exe = build_with(&app, &BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        run(&exe),
        format!(
            "agent=42\nssid=lab-net\ntelemetry=n\ncontroller=lqr\nmask=0x1f\n{}extra=5\n",
            IDF_DEFAULTS.replace("log=3", "log=4")
        )
    );

    // sdkconfig wins over sdkconfig.defaults; it need only hold what it changes
    fs::write(
        app.join("sdkconfig"),
        "CONFIG_ROBOT_SSID=\"from-sdkconfig\"\nCONFIG_ROBOT_AGENT_ID=43\n",
    )
    .unwrap();
    let exe = build_with(&app, &BuildOptions::default()).unwrap();
    let out = run(&exe);
    assert!(
        out.starts_with("agent=43\nssid=from-sdkconfig\ntelemetry=n\ncontroller=lqr\n"),
        "{out}"
    );

    // build options win over both; the prefix may be left out, strings bare or quoted
    let options = set(&[
        ("CONFIG_ROBOT_AGENT_ID", "125"),
        ("ROBOT_SSID", "robotat"),
        ("CONFIG_ROBOT_TELEMETRY", "y"),
        ("CONFIG_ROBOT_TELEMETRY_PORT", "5005"),
        ("CONFIG_ROBOT_CONTROLLER_PID", "y"),
        ("CONFIG_FREERTOS_HZ", "1000"),
    ]);
    let exe = build_with(&app, &options).unwrap_or_else(|e| panic!("{e}"));
    let out = run(&exe);
    assert!(
        out.starts_with(
            "agent=125\nssid=robotat\ntelemetry=y port=5005\ncontroller=pid\nmask=0x1f\nidf: hz=1000 "
        ),
        "{out}"
    );
    let quoted = set(&[("CONFIG_ROBOT_SSID", "\"robotat\"")]);
    let exe_quoted = build_with(&app, &quoted).unwrap();
    assert!(run(&exe_quoted).contains("ssid=robotat\n"));

    // the generated header is part of the cache key: same options, same executable
    assert_eq!(build_with(&app, &options).unwrap(), exe);
    assert_ne!(build_with(&app, &BuildOptions::default()).unwrap(), exe);
}

#[test]
fn bad_values_and_bad_kconfig_are_clear_errors() {
    let (_dir, app) = copy_app("kconfig", "errors");
    let cases = [
        (
            ("CONFIG_ROBOT_TELEMETRY", "maybe"),
            "CONFIG_ROBOT_TELEMETRY is a bool (y or n)",
        ),
        (
            ("CONFIG_ROBOT_AGENT_ID", "500"),
            "--set-config CONFIG_ROBOT_AGENT_ID=500 not applied",
        ),
        (
            ("CONFIG_ROBOT_AGENT_ID", "seven"),
            "--set-config CONFIG_ROBOT_AGENT_ID=seven not applied",
        ),
        // no prompt: ESP-IDF's menuconfig cannot set it either
        (
            ("CONFIG_IDF_TARGET", "esp32s3"),
            "it has no prompt, or its dependencies are not met",
        ),
    ];
    for ((k, v), expected) in cases {
        let err = build_with(&app, &set(&[(k, v)])).unwrap_err();
        assert!(matches!(err, IdfError::Config { .. }), "{err}");
        assert!(err.to_string().contains(expected), "{k}={v}: {err}");
    }
    let err = build_with(&app, &set(&[("CONFIG_ROBOT_AGENT_ID", "500")])).unwrap_err();
    assert!(
        err.to_string().contains("main/Kconfig.projbuild:2"),
        "names where the option is defined: {err}"
    );

    // a Kconfig syntax error names the file and line
    let kconfig = app.join("main/Kconfig.projbuild");
    let text = fs::read_to_string(&kconfig).unwrap();
    fs::write(
        &kconfig,
        text.replace(
            "        default 0x1f\n",
            "        default 0x1f\n        frobnicate yes\n",
        ),
    )
    .unwrap();
    let err = build_with(&app, &BuildOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, IdfError::Config { .. }), "{msg}");
    assert!(msg.contains("main/Kconfig.projbuild:26"), "{msg}");
    assert!(
        !msg.contains(&*app.join("main").to_string_lossy()),
        "paths relative to the app: {msg}"
    );
}

#[test]
fn set_config_arguments_parse() {
    assert_eq!(
        BuildOptions::parse_config("CONFIG_EXAMPLE_WIFI_SSID=robotat lab"),
        Ok(("CONFIG_EXAMPLE_WIFI_SSID".into(), "robotat lab".into()))
    );
    assert_eq!(
        BuildOptions::parse_config("ESP_WIFI_SSID=\"x=y\""),
        Ok(("CONFIG_ESP_WIFI_SSID".into(), "\"x=y\"".into()))
    );
    assert!(BuildOptions::parse_config("CONFIG_X").is_err());
    assert!(BuildOptions::parse_config("CONFIG_A-B=1").is_err());
}
