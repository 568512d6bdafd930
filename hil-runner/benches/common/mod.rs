//! What the run benchmarks share: timing a scenario's run a bounded number of times.

use std::time::{Duration, Instant};

use hil_runner::Scenario;

/// Wall times (s, sorted) of up to `runs` runs of `scenario`, stopping after `bound`
/// whatever the count, and the simulated seconds of a run; a run that fails ends the
/// bench (exit 1) with its error named by `name`.
pub fn timed_runs(
    name: &str,
    scenario: &Scenario,
    runs: usize,
    bound: Duration,
) -> (Vec<f64>, f64) {
    let started = Instant::now();
    let mut walls = Vec::with_capacity(runs);
    let mut simulated = 0.0;
    while walls.len() < runs && started.elapsed() < bound {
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
    (walls, simulated)
}
