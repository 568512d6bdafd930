//! How a world's cost grows with its robots (target: `fleet-20.toml`, 20 in-process
//! reference robots, at ≥ 100× real time): runs the first N robots of
//! `fixtures/scenarios/fleet-20.toml` for N = 1, 2, 5, 10, 20, each a bounded number of
//! times at a fixed simulated duration (every robot's stretch driven, then the world held
//! to `duration` so each N simulates the same time), and prints the median wall time, the
//! speed factor and the peak memory of one run (measured in a child process of its own).
//!
//! `cargo bench -p hil-runner --bench fleet`

use std::path::Path;
use std::time::Duration;

use hil_runner::Scenario;

mod common;

/// Runs per fleet size: enough for a stable median, bounded in time.
const RUNS: usize = 9;
/// Stop measuring a size after this long, whatever the count.
const TIME_BOUND: Duration = Duration::from_secs(20);
const SIZES: [usize; 5] = [1, 2, 5, 10, 20];

/// The first `n` robots of fleet-20, its stretches fed at 0.4 m/s.
fn fleet(n: usize) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/scenarios/fleet-20.toml");
    let mut s = Scenario::load(path).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(2)
    });
    s.file.robots.truncate(n);
    s.progress(false)
}

fn main() {
    // a child run: one fleet of N robots, to measure its peak memory alone
    if let Some(n) = std::env::args().skip_while(|a| a != "--one").nth(1) {
        let n: usize = n.parse().expect("--one N");
        fleet(n).run().expect("the fleet runs");
        return;
    }
    println!("robots  simulated_s  median_wall_ms  speed_factor  peak_rss_mb");
    let exe = std::env::current_exe().expect("the bench's own path");
    for n in SIZES {
        let scenario = fleet(n);
        let (walls, simulated) =
            common::timed_runs(&format!("{n} robots"), &scenario, RUNS, TIME_BOUND);
        let median = walls[walls.len() / 2];
        let rss_mb = peak_rss_of_child(&exe, n);
        println!(
            "{n:>6}  {simulated:>11.2}  {:>14.2}  {:>11.0}x  {rss_mb:>11.1}",
            median * 1e3,
            simulated / median
        );
    }
}

/// The peak resident memory (MB) of a child process running one fleet of `n` robots.
fn peak_rss_of_child(exe: &Path, n: usize) -> f64 {
    let status = std::process::Command::new(exe)
        .args(["--one", &n.to_string()])
        .status()
        .expect("running the child");
    assert!(status.success(), "the child run failed");
    // the largest child so far: sizes ascend, so this is this child's
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage fills the struct it is given
    let usage = unsafe {
        libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr());
        usage.assume_init()
    };
    usage.ru_maxrss as f64 / 1024.0
}
