//! An ESP-IDF app's LED strips in the trace: each `led_strip_refresh` of the host's
//! `espressif/led_strip` is an event of the firmware in trace.jsonl at the refresh's virtual
//! instant, `firmware: LED strip GPIO8: #ff0000, #00ff00, #102030` (idf-host's
//! tests/apps/led_strip, which refreshes at 0, 100, 250 and 350 ms and then returns).

mod common;
use common::{hil_runner, scratch};

#[test]
fn an_apps_led_strip_colours_are_trace_events_at_their_instants() {
    let out = scratch("led-strip-trace");
    let o = hil_runner(&[
        "run",
        "fixtures/scenarios/idf-route1.toml",
        "--firmware",
        "idf:idf-host/tests/apps/led_strip",
        "--set",
        "duration=1.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let all = String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
    // the app returns from app_main at 350 ms: a firmware that ends is a crashed run (exit 3)
    assert_eq!(o.status.code(), Some(3), "{all}");
    assert!(
        all.contains("firmware exited with status 0 at t = 0.350 s"),
        "{all}"
    );
    let trace = std::fs::read_to_string(out.join("trace.jsonl")).unwrap();
    let leds: Vec<(f64, Vec<String>)> = trace
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter_map(|v| {
            let events: Vec<String> = v["events"]
                .as_array()?
                .iter()
                .filter_map(|e| e.as_str())
                .filter(|e| e.contains("LED strip"))
                .map(str::to_string)
                .collect();
            (!events.is_empty()).then(|| (v["t"].as_f64().unwrap(), events))
        })
        .collect();
    let at = |t: f64, events: &[&str]| (t, events.iter().map(|e| e.to_string()).collect());
    assert_eq!(
        leds,
        [
            at(
                0.0,
                &["firmware: LED strip GPIO8: #000000, #000000, #000000"]
            ),
            at(
                0.1,
                &["firmware: LED strip GPIO8: #ff0000, #00ff00, #102030"]
            ),
            at(
                0.25,
                &[
                    "firmware: LED strip GPIO18: #01020304, #05060700",
                    "firmware: LED strip GPIO19: #09080706",
                    "firmware: LED strip GPIO21: #00000000ffff",
                ]
            ),
            at(
                0.35,
                &["firmware: LED strip GPIO8: #000000, #000000, #000000"]
            ),
        ]
    );
}
