//! `hil-runner bench check`: the bench set-up checked step by step.

use std::path::PathBuf;

use clap::Subcommand;

use super::{flags, say};

#[derive(Subcommand)]
pub(super) enum BenchCommand {
    /// Checks step by step what `run --firmware bench` needs and says what to do for each
    /// failure: the serial device, the console, the lab addresses and ports, the ESP32.
    Check {
        /// A scenario whose `[bench]` section to check (default: the built-in bench defaults).
        scenario: Option<PathBuf>,
        /// Overrides a scenario key, e.g. `--set bench.serial=/dev/ttyUSB1` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Also waits up to S seconds for a wheel command from the ESP32 on the serial line.
        #[arg(long, value_name = "S", value_parser = flags::number(&flags::WAIT_S))]
        wait_s: Option<f64>,
    },
}

pub(super) fn bench_check(
    scenario: Option<PathBuf>,
    set: &[String],
    wait_s: Option<f64>,
) -> Result<i32, String> {
    let wait = wait_s.map(std::time::Duration::from_secs_f64);
    let file = match &scenario {
        Some(path) => crate::io::input::load_file(path, set),
        None => crate::model::scenario::parse(
            std::path::Path::new("bench check"),
            "route = \"route1\"\n",
            set,
        ),
    }
    .map_err(|e| e.to_string())?;
    say("bench check (hil-runner/README.md, \"A real ESP32: bench\"):".into());
    let steps = crate::io::bench::check(&file.bench, file.robot.model.baud, wait);
    for step in &steps {
        say(step.lines());
    }
    let failed = steps.iter().filter(|s| !s.ok).count();
    if wait.is_none() {
        say("  (the ESP32 itself: add --wait-s 5 to wait for its wheel commands)".into());
    }
    if failed == 0 {
        say(format!("all {} steps passed", steps.len()));
        Ok(0)
    } else {
        say(format!("{failed} of {} steps failed", steps.len()));
        Ok(1)
    }
}
