//! A scenario run end to end — the library API's `run`: resolve the set-up, pick the loop
//! for the target and the clock (the virtual-clock loop, [`crate::drive::sim`], or the
//! real-clock one, [`crate::drive::realtime`]), summarise and write the outputs.
//!
//! ```no_run
//! use hil_runner::{FirmwareTarget, Scenario};
//!
//! let summary = Scenario::builtin("route1")?
//!     .firmware(FirmwareTarget::Reference)
//!     .run()?;
//! assert!(summary.passed(), "{}", summary.to_json());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::time::Instant;

use crate::drive::sim::OnboardFirmware;
use crate::error::RunError;
use crate::model::record::{summarise, RunOutput};
use crate::model::scenario::{Control, Scenario};
use crate::model::setup::Setup;
use crate::model::summary::Summary;
use crate::model::target::{ClockKind, FirmwareTarget};

impl Scenario {
    /// Runs the scenario and returns its summary (writing the outputs when an
    /// output directory is set).
    pub fn run(&self) -> Result<Summary, RunError> {
        Ok(self.run_full()?.summary)
    }

    /// Runs the scenario and returns the summary with the full record.
    pub fn run_full(&self) -> Result<RunOutput, RunError> {
        let setup = Setup::resolve(self)?;
        let console_checks = !(self.file.expect.is_empty() && self.file.fail_on.is_empty());
        if self.target == FirmwareTarget::Bench && console_checks && setup.bench.console.is_none() {
            return Err(RunError::Config(
                "[[expect]]/[[fail_on]] on the bench need the ESP32's USB console: set \
                 bench.console (e.g. --set bench.console=/dev/ttyUSB1)"
                    .into(),
            ));
        }
        let wall = Instant::now();
        let mut bar = crate::io::progress::Progress::new(
            self.progress,
            &self.name,
            &setup.route,
            self.file.assertions.max_cross_track_m,
        );
        let mut tick = |status: &crate::io::progress::Status| bar.update(status);
        let record = match (&self.target, self.effective_clock()) {
            (FirmwareTarget::Reference, ClockKind::Real) if setup.control == Control::Remote => {
                crate::drive::realtime::run(&setup, &self.target, self.gdb, &mut tick)?
            }
            (FirmwareTarget::Reference, clock) => {
                crate::drive::sim::run(&setup, OnboardFirmware::Reference, clock, &mut tick)?
            }
            (FirmwareTarget::Idf(dir), ClockKind::Virtual) => {
                let exe = idf_host::build(dir)
                    .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))?;
                let app = OnboardFirmware::Idf { exe, gdb: self.gdb };
                crate::drive::sim::run(&setup, app, ClockKind::Virtual, &mut tick)?
            }
            (target, _) => crate::drive::realtime::run(&setup, target, self.gdb, &mut tick)?,
        };
        bar.finish();
        let wall_s = wall.elapsed().as_secs_f64();
        let signal = crate::io::signals::interrupted().map(|s| s.name());
        let summary = summarise(self, &setup, &record, wall_s, signal);
        let output = RunOutput {
            summary,
            record,
            setup,
        };
        if let Some(dir) = &self.out {
            output.write(dir)?;
        }
        Ok(output)
    }
}
