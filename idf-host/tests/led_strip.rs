//! The host tree's `espressif/led_strip` (tests/apps/led_strip, a registry dependency in its
//! manifest): every refresh logs the strip's colours on both clocks and, on the virtual clock,
//! tells the rig (a LED_STRIP message at the instant of the refresh); the component's checks log
//! as ESP-IDF's. And which registry dependencies resolve to the host's copy.

mod common;

use std::fs;
use std::time::Duration;

use idf_host::vclock::{AppMessage, LedStrip};
use idf_host::{build, IdfError};

/// The app's stdout on the virtual clock, to the millisecond.
const EXPECTED: &[&str] = &[
    "I (0) main_task: Started on CPU0",
    "I (0) main_task: Calling app_main()",
    "rmt: ESP_OK",
    "I (0) led_strip: GPIO8: #000000, #000000, #000000",
    "clear: ESP_OK",
    "E (0) led_strip_rmt: led_strip_rmt_set_pixel(40): index out of maximum number of LEDs",
    "pixel 3 of 3: ESP_ERR_INVALID_ARG",
    "E (0) led_strip_rmt: led_strip_rmt_set_pixel_rgbw(64): led doesn't have 4 components",
    "rgbw on rgb: ESP_ERR_INVALID_ARG",
    // red; HSV 120° full: green; 0x110's low byte
    "I (100) led_strip: GPIO8: #ff0000, #00ff00, #102030",
    "refresh: ESP_OK",
    "spi: ESP_OK",
    "E (100) spi_common: spi_bus_initialize(907): SPI bus already initialized.",
    "E (100) led_strip_spi: led_strip_new_spi_device(193): create SPI bus failed",
    "spi bus again: ESP_ERR_INVALID_STATE",
    // RGBW: white shown last; set_pixel leaves it 0
    "I (250) led_strip: GPIO18: #01020304, #05060700",
    "refresh rgbw: ESP_OK",
    "2.x GRBW: ESP_OK",
    "2.x rgbw: ESP_OK",
    "I (250) led_strip: GPIO19: #09080706",
    "ws2816: ESP_OK",
    // HSV 240° in 16 bits: blue, four hex digits a component
    "I (250) led_strip: GPIO21: #00000000ffff",
    "E (250) rmt: rmt_new_tx_channel(261): invalid GPIO number 34",
    "E (250) led_strip_rmt: led_strip_new_rmt_device(168): create RMT TX channel failed",
    "gpio 34: ESP_ERR_INVALID_ARG",
    "E (250) led_strip_rmt: led_strip_new_rmt_device(133): invalid order argument",
    "bad order: ESP_ERR_INVALID_ARG",
    "E (250) spi_common: spi_bus_initialize(906): invalid host_id",
    "E (250) led_strip_spi: led_strip_new_spi_device(193): create SPI bus failed",
    "spi1: ESP_ERR_INVALID_ARG",
    "E (250) led_strip: led_strip_refresh(133): invalid argument",
    "NULL: ESP_ERR_INVALID_ARG",
    "I (350) led_strip: GPIO8: #000000, #000000, #000000",
    "clear: ESP_OK",
    "del: ESP_OK",
    "del spi: ESP_OK",
    "spi after del: ESP_OK",
    "I (350) main_task: Returned from app_main()",
];

fn strip(gpio: u8, components: u8, bytes_per_color: u8, colors: &[u8]) -> LedStrip {
    LedStrip {
        gpio,
        components,
        bytes_per_color,
        colors: colors.to_vec(),
    }
}

#[test]
fn led_strip_refreshes_are_logged_and_told_to_the_rig_on_the_virtual_clock() {
    let rig = common::rig::ScriptedRig::start("led_strip", Vec::new());
    let (lines, said) = rig.run_to_exit();
    assert_eq!(lines, EXPECTED);
    let shown: Vec<(Duration, LedStrip)> = said
        .into_iter()
        .filter_map(|(t, m)| match m {
            AppMessage::LedStrip(s) => Some((t, s)),
            _ => None,
        })
        .collect();
    let ms = Duration::from_millis;
    assert_eq!(
        shown,
        [
            (ms(0), strip(8, 3, 1, &[0; 9])),
            (
                ms(100),
                strip(8, 3, 1, &[255, 0, 0, 0, 255, 0, 0x10, 0x20, 0x30])
            ),
            (ms(250), strip(18, 4, 1, &[1, 2, 3, 4, 5, 6, 7, 0])),
            (ms(250), strip(19, 4, 1, &[9, 8, 7, 6])),
            (ms(250), strip(21, 3, 2, &[0, 0, 0, 0, 0xff, 0xff])),
            (ms(350), strip(8, 3, 1, &[0; 9])),
        ]
    );
}

#[test]
fn led_strip_refreshes_are_logged_on_the_real_clock() {
    let _turn = realtime_turn::take();
    let exe = common::build("led_strip");
    let mut app = common::spawn(&exe, &[]);
    app.expect_line(
        "main_task: Returned from app_main()",
        Duration::from_secs(20),
    );
    // the same lines; each log line's ms at or after the virtual clock's, late by at most
    // LATE_TICKS ticks
    assert_eq!(app.seen.len(), EXPECTED.len(), "{:#?}", app.seen);
    let split = |l: &str| -> (Option<u32>, String) {
        match l.split_once(" (").and_then(|(lvl, rest)| {
            let (ms, text) = rest.split_once(") ")?;
            Some((ms.parse::<u32>().ok()?, format!("{lvl} {text}")))
        }) {
            Some((ms, text)) => (Some(ms), text),
            None => (None, l.to_string()),
        }
    };
    for (seen, want) in app.seen.iter().zip(EXPECTED) {
        let ((got_ms, got), (want_ms, wanted)) = (split(seen), split(want));
        assert_eq!(got, wanted);
        if let (Some(g), Some(w)) = (got_ms, want_ms) {
            assert!(
                (w..=w + 10 * common::LATE_TICKS).contains(&g),
                "{seen:?}: {w} ms expected"
            );
        }
    }
}

/// A scratch app whose main component uses led_strip, with `manifest` as its idf_component.yml.
fn app_with_manifest(tag: &str, manifest: &str) -> (test_support::TempDir, std::path::PathBuf) {
    let dir = test_support::temp_dir(&format!("idf-host-led-strip-{tag}-"));
    let app = dir.path().to_path_buf();
    fs::create_dir_all(app.join("main")).unwrap();
    fs::write(
        app.join("main/app.c"),
        "#include \"led_strip.h\"\nvoid app_main(void) {\n    led_strip_handle_t s;\n    \
         led_strip_config_t c = {.strip_gpio_num = 5, .max_leds = 1};\n    \
         led_strip_rmt_config_t r = {0};\n    led_strip_new_rmt_device(&c, &r, &s);\n    \
         led_strip_set_pixel(s, 0, 1, 2, 3);\n    led_strip_refresh(s);\n}\n",
    )
    .unwrap();
    fs::write(app.join("main/idf_component.yml"), manifest).unwrap();
    (dir, app)
}

#[test]
fn registry_led_strip_resolves_to_the_host_copy_and_other_registry_components_do_not() {
    for manifest in [
        "dependencies:\n  espressif/led_strip: \"^2\"\n",
        "dependencies:\n  espressif/led_strip: \"*\"\n",
        "dependencies:\n  led_strip:\n    version: \"~3.0.1\"\n",
    ] {
        let (_dir, app) = app_with_manifest("ok", manifest);
        let exe = build(&app).unwrap_or_else(|e| panic!("{manifest}: {e}"));
        let out = std::process::Command::new(exe).output().unwrap();
        assert!(
            String::from_utf8_lossy(&out.stdout).contains(") led_strip: GPIO5: #010203\n"),
            "{manifest}: {out:?}"
        );
    }
    // a version the host's copy does not follow
    let (_dir, app) = app_with_manifest("v4", "dependencies:\n  espressif/led_strip: \"^4\"\n");
    let err = build(&app).unwrap_err();
    assert!(matches!(err, IdfError::Manifest { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.starts_with("main/idf_component.yml: dependency `espressif/led_strip: ^4`: the host tree's copy follows 2.0.0, ")
            && text.contains("3.0.3 (")
            && text.ends_with("none of which satisfies it"),
        "{text}"
    );
    // any other registry component keeps the error, which names the host's
    let (_dir, app) = app_with_manifest(
        "other",
        "dependencies:\n  espressif/led_strip: \"^3\"\n  espressif/button: \"^4\"\n",
    );
    let text = build(&app).unwrap_err().to_string();
    assert!(
        text.starts_with("main/idf_component.yml: dependency `espressif/button` comes from the ESP Component Registry, which the host build cannot fetch")
            && text.contains("override_path")
            && text.ends_with("(the host tree provides `espressif/led_strip`)"),
        "{text}"
    );
}
