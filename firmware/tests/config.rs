//! Configuration: a scenario's `[firmware]` TOML section deserialises into
//! `FirmwareConfig` with the documented defaults, unknown keys and bad values
//! are refused with a message, and the host binary's flags and env fallbacks.

use robotat_firmware::control::{PidGains, Point};
use robotat_firmware::{ControllerKind, FirmwareConfig};
use std::process::Command;

#[test]
fn an_empty_section_is_the_field_firmware() {
    let config: FirmwareConfig = toml::from_str("").unwrap();
    assert_eq!(config, FirmwareConfig::default());
    assert_eq!(
        (
            config.agent,
            config.marker_offset_rad,
            config.v_max,
            config.clamp_rpm
        ),
        (125, 3.2, 0.5, 850.0)
    );
    assert_eq!(config.controller, ControllerKind::Pid);
    assert_eq!(
        config.pid,
        PidGains {
            alpha: 50.0,
            kp_o: 2.0,
            ki_o: 0.0001,
            kd_o: -1.0
        }
    );
    assert_eq!(
        (config.ekf.sigma_drho, config.ekf.sigma_theta),
        (0.018_937_577, 0.016_285_3)
    );
    assert_eq!(
        (
            config.geometry.wheel_radius_mm,
            config.geometry.half_axle_mm
        ),
        (16.0, 39.5)
    );
    assert_eq!(config.first_goal, Point { x: 0.0, y: 0.0 });
    assert!(config.validate().is_ok());
}

#[test]
fn a_partial_section_overrides_only_its_keys() {
    let config: FirmwareConfig = toml::from_str(
        r#"
        agent = 7
        controller = "lookahead"
        first_goal = { x = 0.5, y = -1.0 }
        [pid]
        alpha = 1000.0
        [lookahead]
        lookahead_m = 0.2
        "#,
    )
    .unwrap();
    assert_eq!(
        (config.agent, config.controller),
        (7, ControllerKind::Lookahead)
    );
    assert_eq!(config.first_goal, Point { x: 0.5, y: -1.0 });
    assert_eq!((config.pid.alpha, config.pid.kp_o), (1000.0, 2.0));
    assert_eq!(config.lookahead.lookahead_m, 0.2);
    assert_eq!(config.lookahead.max_lateral_accel, 1.2);
}

#[test]
fn unknown_keys_and_bad_values_are_refused() {
    let error = toml::from_str::<FirmwareConfig>("agnet = 3")
        .unwrap_err()
        .to_string();
    assert!(error.contains("agnet"), "{error}");
    assert!(toml::from_str::<FirmwareConfig>(r#"controller = "mpc""#).is_err());
    let error = FirmwareConfig {
        v_max: f64::NAN,
        ..FirmwareConfig::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(
        error.to_string(),
        "firmware config: `v_max` must be a positive number"
    );
    let error = FirmwareConfig {
        command_period_ms: 0,
        ..FirmwareConfig::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(error.field, "command_period_ms");
    let mut ekf = FirmwareConfig::default().ekf;
    ekf.heading_drift_rad_per_m = -0.1;
    let error = FirmwareConfig {
        ekf,
        ..FirmwareConfig::default()
    }
    .validate()
    .unwrap_err();
    assert_eq!(error.field, "ekf.heading_drift_rad_per_m");
}

fn firmware_binary() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_robotat-firmware"));
    for var in [
        "HIL_ROBOTAT",
        "HIL_SERIAL",
        "HIL_WAYPOINTS",
        "HIL_TELEMETRY",
    ] {
        command.env_remove(var);
    }
    command
}

#[test]
fn help_lists_every_flag() {
    let output = firmware_binary().arg("--help").output().unwrap();
    assert!(output.status.success());
    let help = String::from_utf8_lossy(&output.stdout);
    for flag in [
        "--robotat",
        "--serial",
        "--waypoints-bind",
        "--telemetry",
        "--agent",
        "--marker-offset",
        "--controller",
        "--gains",
        "--alpha",
        "--kp-o",
        "--ki-o",
        "--kd-o",
        "--v-max",
        "--first-goal",
        "--config",
        "HIL_ROBOTAT",
        "HIL_SERIAL",
        "HIL_WAYPOINTS",
        "HIL_TELEMETRY",
    ] {
        assert!(help.contains(flag), "{flag} missing from --help");
    }
}

#[test]
fn bad_flags_exit_2_with_a_message() {
    for (args, expected) in [
        (
            &["--serial", "/dev/null", "--robotat", "nowhere"][..],
            "--robotat",
        ),
        (
            &["--serial", "/dev/null", "--controller", "mpc"][..],
            "--controller",
        ),
        (&["--serial", "/dev/null", "--v-max", "-1"][..], "v_max"),
        (
            &["--serial", "/dev/null", "--first-goal", "1;2"][..],
            "--first-goal",
        ),
        (
            &["--serial", "/dev/null", "--config", "/nonexistent.toml"][..],
            "/nonexistent.toml",
        ),
        (&[][..], "--serial"),
    ] {
        let output = firmware_binary().args(args).output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn env_fallbacks_stand_in_for_flags() {
    // Everything from the environment, bound to loopback, for a tenth of a second.
    let output = firmware_binary()
        .args(["--duration-s", "0.1"])
        .env("HIL_SERIAL", "/nonexistent-serial")
        .env("HIL_ROBOTAT", "127.0.0.1:1")
        .env("HIL_WAYPOINTS", "127.0.0.1:0")
        .env("HIL_TELEMETRY", "127.0.0.1:9")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("serial /nonexistent-serial") && stderr.contains("robotat 127.0.0.1:1"),
        "{stderr}"
    );
}
