//! The configuration as a scenario file gives it: TOML with serde defaults, text forms of the
//! report mode and edition, unknown keys and bad values refused with a message.

use fake_3pi::{Edition, Fake3piConfig, ReportMode};

#[test]
fn empty_section_is_the_documented_default() {
    let config: Fake3piConfig = toml::from_str("").unwrap();
    assert_eq!(config, Fake3piConfig::default());
    assert_eq!(config.report, ReportMode::Reply);
    assert_eq!(config.clamp_rpm, 850.0);
    assert_eq!(config.watchdog_ms, None);
    assert!(config.validate().is_ok());
}

#[test]
fn scenario_keys_deserialise() {
    let config: Fake3piConfig = toml::from_str(
        r#"
        edition = "turtle"
        report = "periodic:50"
        time_constant_ms = 20.0
        watchdog_ms = 500
        wire_timing = true
        [faults]
        split_probability = 1.0
        split_gap_ms = 150.0
        "#,
    )
    .unwrap();
    assert_eq!(config.edition, Edition::Turtle);
    assert_eq!(config.report, ReportMode::Periodic { ms: 50 });
    assert_eq!(config.watchdog_ms, Some(500));
    assert_eq!(config.faults.split_probability, 1.0);
    assert_eq!(
        config.faults.delay_ms, 50.0,
        "unset fault keys keep their defaults"
    );
    let text = toml::to_string(&config).unwrap();
    assert_eq!(toml::from_str::<Fake3piConfig>(&text).unwrap(), config);
}

#[test]
fn text_forms() {
    for (text, mode) in [
        ("reply", ReportMode::Reply),
        ("off", ReportMode::Off),
        ("periodic:100", ReportMode::Periodic { ms: 100 }),
    ] {
        assert_eq!(text.parse::<ReportMode>().unwrap(), mode);
        assert_eq!(mode.to_string(), text);
    }
    for bad in ["periodic:0", "periodic:", "periodic:x", "sometimes"] {
        assert!(bad.parse::<ReportMode>().is_err(), "{bad}");
    }
    assert_eq!("hyper".parse::<Edition>().unwrap(), Edition::Hyper);
    assert!("deluxe".parse::<Edition>().is_err());
}

#[test]
fn unknown_keys_and_bad_values_are_refused() {
    let err = toml::from_str::<Fake3piConfig>("clamp = 3").unwrap_err();
    assert!(err.to_string().contains("unknown field `clamp`"), "{err}");
    let err = toml::from_str::<Fake3piConfig>("report = \"fast\"").unwrap_err();
    assert!(err.to_string().contains("unknown report mode"), "{err}");
    let bad = Fake3piConfig {
        wheel_radius_m: -0.016,
        ..Fake3piConfig::default()
    };
    assert_eq!(bad.validate().unwrap_err().field, "wheel_radius_m");
    let mut bad = Fake3piConfig::default();
    bad.faults.bit_flip_probability = 1.5;
    assert_eq!(
        bad.validate().unwrap_err().field,
        "faults.bit_flip_probability"
    );
}
