//! How much faster than real time a virtual-clock run goes (issue target:
//! route 1 at ≥ 100× real time): runs route1–3 with the reference firmware
//! in-process a bounded number of times and prints simulated seconds, the
//! median and fastest wall time and the speed factor (simulated / wall).
//!
//! `cargo bench -p hil-runner --bench virtual_clock`

use std::path::Path;
use std::time::{Duration, Instant};

use hil_runner::Scenario;

/// Runs per route: enough for a stable median, bounded in time.
const RUNS: usize = 15;
/// Stop measuring a route after this long, whatever the count.
const TIME_BOUND: Duration = Duration::from_secs(20);

fn main() {
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/scenarios");
    println!("route    simulated_s  median_wall_ms  min_wall_ms  speed_factor(median)");
    for name in ["route1", "route2", "route3"] {
        let scenario = match Scenario::load(scenarios.join(format!("{name}.toml"))) {
            Ok(s) => s.progress(false),
            Err(e) => {
                eprintln!("{name}: {e}");
                std::process::exit(2);
            }
        };
        let started = Instant::now();
        let mut walls = Vec::with_capacity(RUNS);
        let mut simulated = 0.0;
        while walls.len() < RUNS && started.elapsed() < TIME_BOUND {
            let t0 = Instant::now();
            match scenario.run() {
                Ok(summary) => simulated = summary.duration_s,
                Err(e) => {
                    eprintln!("{name}: {e}");
                    std::process::exit(1);
                }
            }
            walls.push(t0.elapsed().as_secs_f64());
        }
        walls.sort_by(f64::total_cmp);
        let median = walls[walls.len() / 2];
        println!(
            "{name}   {simulated:>10.2}  {:>14.3}  {:>11.3}  {:>10.0}x",
            median * 1e3,
            walls[0] * 1e3,
            simulated / median
        );
    }
}
