//! How much faster than real time a virtual-clock run goes (targets: route 1
//! at ≥ 100× real time with the reference firmware in-process, ≥ 50× with
//! the ESP-IDF example app as a host process): runs route1–3 with each a
//! bounded number of times and prints simulated seconds, the median and
//! fastest wall time and the speed factor (simulated / wall). The app's
//! runs include starting its process; its build is cached before timing.
//!
//! `cargo bench -p hil-runner --bench virtual_clock`

use std::path::Path;
use std::time::Duration;

use hil_runner::{FirmwareTarget, Scenario};

mod common;

/// Runs per route: enough for a stable median, bounded in time.
const RUNS: usize = 15;
/// Stop measuring a route after this long, whatever the count.
const TIME_BOUND: Duration = Duration::from_secs(20);

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let app = root.join("idf-host/examples/robotat-idf-app");
    if let Err(e) = idf_host::build(&app) {
        eprintln!("{e}");
        std::process::exit(2);
    }
    println!(
        "scenario     firmware   simulated_s  median_wall_ms  min_wall_ms  speed_factor(median)"
    );
    let runs = [
        ("route1", FirmwareTarget::Reference),
        ("route2", FirmwareTarget::Reference),
        ("route3", FirmwareTarget::Reference),
        ("idf-route1", FirmwareTarget::Idf(app.clone())),
        ("idf-route2", FirmwareTarget::Idf(app.clone())),
        ("idf-route3", FirmwareTarget::Idf(app)),
    ];
    for (name, firmware) in runs {
        let label = match firmware {
            FirmwareTarget::Reference => "reference",
            _ => "idf-app",
        };
        let path = root.join("fixtures/scenarios").join(format!("{name}.toml"));
        let scenario = match Scenario::load(path) {
            Ok(s) => s.progress(false).firmware(firmware),
            Err(e) => {
                eprintln!("{name}: {e}");
                std::process::exit(2);
            }
        };
        let (walls, simulated) = common::timed_runs(name, &scenario, RUNS, TIME_BOUND);
        let median = walls[walls.len() / 2];
        println!(
            "{name:<12} {label:<10} {simulated:>10.2}  {:>14.3}  {:>11.3}  {:>10.0}x",
            median * 1e3,
            walls[0] * 1e3,
            simulated / median
        );
    }
}
