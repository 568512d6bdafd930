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

use crate::drive::realtime::{RealFirmware, RealRobot};
use crate::drive::sim::{OnboardFirmware, WorldRobot};
use crate::error::RunError;
use crate::model::record::{summarise, summarise_fleet, RobotRun, RunOutput};
use crate::model::scenario::{Control, Scenario};
use crate::model::setup::{FleetRobot, RobotFirmware, Setup};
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
                crate::drive::realtime::run(&setup, &self.target, self.host_options(), &mut tick)?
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
            (target, _) => {
                crate::drive::realtime::run(&setup, target, self.host_options(), &mut tick)?
            }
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
    /// A `[[robots]]` scenario: every robot in one world — on the virtual clock (in-process
    /// reference firmwares, ESP-IDF apps as processes, parked robots), or on the real clock
    /// (processes: `exec:`, `idf:`, one `bench` ESP32; or in-process reference firmwares
    /// paced to the wall clock) — summarised robot by robot and as a whole.
    fn run_fleet(&self) -> Result<RunOutput, RunError> {
        let mut robots = Setup::resolve_fleet(self)?;
        let clock = fleet_clock(self, &robots);
        for r in &mut robots {
            // each robot's summary names the world's clock
            r.scenario.clock = Some(clock);
        }
        let in_process = robots.iter().all(|r| {
            matches!(
                r.firmware,
                RobotFirmware::Parked | RobotFirmware::Target(FirmwareTarget::Reference)
            )
        });
        let world = if clock == ClockKind::Real && !in_process {
            World::Real(real_firmwares(&robots)?)
        } else {
            World::Virtual(self.onboard_firmwares(&robots)?)
        };
        let wall = Instant::now();
        let lead = &robots[0].setup;
        let mut bar = crate::io::progress::Progress::new(
            self.progress,
            &self.name,
            &lead.route,
            self.file.assertions.max_cross_track_m,
        );
        let mut tick = |status: &crate::io::progress::Status| bar.update(status);
        let recorded = match world {
            World::Virtual(onboard) => {
                let world_robots = robots
                    .iter()
                    .zip(onboard)
                    .map(|(r, onboard)| WorldRobot {
                        name: Some(r.name.clone()),
                        setup: &r.setup,
                        onboard,
                    })
                    .collect();
                crate::drive::sim::run_world(world_robots, &self.file.world, clock, &mut tick)?
            }
            World::Real(firmwares) => {
                let real_robots = robots
                    .iter()
                    .zip(firmwares)
                    .map(|(r, firmware)| RealRobot {
                        name: Some(r.name.clone()),
                        setup: &r.setup,
                        firmware,
                        address: r
                            .address
                            .parse()
                            .ok()
                            .map(crate::io::realtime::wiring::loopback_of),
                    })
                    .collect();
                crate::drive::realtime::run_world(
                    real_robots,
                    &self.file.world,
                    self.host_options(),
                    &mut tick,
                )?
            }
        };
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
}

/// The firmwares of a fleet's world, by clock.
enum World {
    Virtual(Vec<OnboardFirmware>),
    Real(Vec<RealFirmware>),
}

impl Scenario {
    /// Each robot's firmware on the virtual clock (or the in-process ones paced to the wall
    /// clock): ESP-IDF apps built with the robot's own configuration values.
    fn onboard_firmwares(&self, robots: &[FleetRobot]) -> Result<Vec<OnboardFirmware>, RunError> {
        robots
            .iter()
            .map(|r| {
                Ok(match &r.firmware {
                    RobotFirmware::Parked => OnboardFirmware::Parked,
                    RobotFirmware::Target(FirmwareTarget::Reference) => OnboardFirmware::Reference,
                    RobotFirmware::Target(FirmwareTarget::Idf(dir)) => OnboardFirmware::Idf {
                        exe: build_app(dir, r)?,
                        gdb: self.gdb,
                    },
                    RobotFirmware::Target(target) => {
                        return Err(RunError::Config(format!(
                            "robot {:?}: firmware {target} runs on the real clock only",
                            r.name
                        )))
                    }
                })
            })
            .collect()
    }
}

/// The clock of a `[[robots]]` run: the real clock when a robot's firmware needs it (`exec:`,
/// `bench`), else the scenario's or `--clock`, else virtual.
fn fleet_clock(scenario: &Scenario, robots: &[FleetRobot]) -> ClockKind {
    let needs_real = robots.iter().any(|r| {
        matches!(
            r.firmware,
            RobotFirmware::Target(FirmwareTarget::Exec(_) | FirmwareTarget::Bench)
        )
    });
    match needs_real {
        true => ClockKind::Real,
        false => scenario
            .clock
            .or(scenario.file.clock)
            .unwrap_or(ClockKind::Virtual),
    }
}

/// Each robot's firmware process on the real clock: ESP-IDF apps built with the robot's own
/// configuration values; at most one ESP32 on the bench; the in-process reference firmware
/// cannot share the real clock with processes.
fn real_firmwares(robots: &[FleetRobot]) -> Result<Vec<RealFirmware>, RunError> {
    let benches: Vec<&str> = robots
        .iter()
        .filter(|r| r.firmware == RobotFirmware::Target(FirmwareTarget::Bench))
        .map(|r| r.name.as_str())
        .collect();
    if benches.len() > 1 {
        return Err(RunError::Config(format!(
            "robots {}: one ESP32 on the bench at most (the scenario has one [bench] wiring)",
            benches.join(", ")
        )));
    }
    robots
        .iter()
        .map(|r| {
            Ok(match &r.firmware {
                RobotFirmware::Parked => RealFirmware::Parked,
                _ if r.setup.control == Control::Remote => RealFirmware::Pc,
                RobotFirmware::Target(FirmwareTarget::Idf(dir)) => {
                    RealFirmware::Idf(build_app(dir, r)?)
                }
                RobotFirmware::Target(FirmwareTarget::Reference) => {
                    return Err(RunError::Config(format!(
                        "robot {:?}: the in-process reference firmware cannot share the real \
                         clock with firmware processes; run its host build as one: firmware = \
                         \"exec:target/release/robotat-firmware --quiet\" (cargo build --release \
                         -p robotat-firmware --features cli; it reads its wires from HIL_*)",
                        r.name
                    )))
                }
                RobotFirmware::Target(target) => {
                    RealFirmware::of(target)?.expect("exec: and bench are processes")
                }
            })
        })
        .collect()
}

/// A robot's ESP-IDF app, built with its own configuration values.
fn build_app(dir: &std::path::Path, r: &FleetRobot) -> Result<std::path::PathBuf, RunError> {
    let options = idf_host::BuildOptions {
        config: r.sdkconfig.clone(),
    };
    idf_host::build_with(dir, &options)
        .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))
}
