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

use crate::drive::sim::{OnboardFirmware, WorldRobot};
use crate::error::RunError;
use crate::model::record::{summarise, summarise_fleet, RobotRun, RunOutput};
use crate::model::scenario::{Control, Scenario};
use crate::model::setup::{RobotFirmware, Setup};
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
        if self.file.is_fleet() {
            return self.run_fleet();
        }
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
            others: Vec::new(),
        };
        if let Some(dir) = &self.out {
            output.write(dir)?;
        }
        Ok(output)
    }
}

impl Scenario {
    /// A `[[robots]]` scenario: every robot in one world on the virtual clock (in-process
    /// reference firmwares, ESP-IDF apps as processes, parked robots), summarised robot by
    /// robot and as a whole.
    fn run_fleet(&self) -> Result<RunOutput, RunError> {
        let robots = Setup::resolve_fleet(self)?;
        if self.effective_fleet_clock() == ClockKind::Real {
            return Err(RunError::Config(
                "several robots run on the virtual clock only, for now: use --clock virtual \
                 (exec: and bench robots, which need the real clock, cannot join yet)"
                    .into(),
            ));
        }
        let mut onboard = Vec::with_capacity(robots.len());
        for r in &robots {
            onboard.push(match &r.firmware {
                RobotFirmware::Parked => OnboardFirmware::Parked,
                RobotFirmware::Target(FirmwareTarget::Reference) => OnboardFirmware::Reference,
                RobotFirmware::Target(FirmwareTarget::Idf(dir)) => {
                    let options = idf_host::BuildOptions {
                        config: r.sdkconfig.clone(),
                    };
                    let exe = idf_host::build_with(dir, &options).map_err(|e| {
                        RunError::Setup(format!("idf build {}: {e}", dir.display()))
                    })?;
                    OnboardFirmware::Idf { exe, gdb: self.gdb }
                }
                RobotFirmware::Target(target) => {
                    return Err(RunError::Config(format!(
                        "robot {:?}: firmware {target} needs the real clock; several robots \
                         run on the virtual clock only, for now",
                        r.name
                    )))
                }
            });
        }
        let wall = Instant::now();
        let lead = &robots[0].setup;
        let mut bar = crate::io::progress::Progress::new(
            self.progress,
            &self.name,
            &lead.route,
            self.file.assertions.max_cross_track_m,
        );
        let mut tick = |status: &crate::io::progress::Status| bar.update(status);
        let world_robots = robots
            .iter()
            .zip(onboard)
            .map(|(r, onboard)| WorldRobot {
                name: Some(r.name.clone()),
                setup: &r.setup,
                onboard,
            })
            .collect();
        let recorded = crate::drive::sim::run_world(
            world_robots,
            &self.file.world,
            ClockKind::Virtual,
            &mut tick,
        )?;
        bar.finish();
        let wall_s = wall.elapsed().as_secs_f64();
        let signal = crate::io::signals::interrupted().map(|s| s.name());
        let pairs: Vec<_> = robots.iter().zip(&recorded.robots).collect();
        let (summary, worst) = summarise_fleet(self, &pairs, &recorded.world, wall_s, signal);
        let mut runs: Vec<RobotRun> = robots
            .into_iter()
            .zip(recorded.robots)
            .zip(&summary.robots)
            .map(|((r, record), s)| RobotRun {
                name: r.name,
                summary: s.clone(),
                record,
                setup: r.setup,
            })
            .collect();
        let decided = runs.remove(worst);
        let output = RunOutput {
            summary,
            record: decided.record,
            setup: decided.setup,
            others: runs,
        };
        if let Some(dir) = &self.out {
            output.write(dir)?;
        }
        Ok(output)
    }

    /// The clock of a `[[robots]]` run: the scenario's or `--clock`, else virtual.
    fn effective_fleet_clock(&self) -> ClockKind {
        self.clock.or(self.file.clock).unwrap_or(ClockKind::Virtual)
    }
}
