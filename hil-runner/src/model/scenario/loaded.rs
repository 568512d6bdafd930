//! A loaded scenario and how to run it — the library API's [`Scenario`]: the file as parsed,
//! the firmware target, the clock, the output directory and the options of a run. Loading
//! from a file is the input layer's ([`crate::io::input`]); running it, the drive layer's
//! ([`crate::drive::run`]).

use std::path::{Path, PathBuf};

use super::{KeyLocations, ScenarioFile};
use crate::model::observer::StepObserver;
use crate::model::target::{ClockKind, FirmwareTarget};

/// A loaded scenario and how to run it: the library API.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (the file stem), as written in the summary.
    pub name: String,
    /// The file it came from; relative paths in it resolve against its folder.
    pub path: PathBuf,
    pub file: ScenarioFile,
    pub(crate) target: FirmwareTarget,
    pub(crate) clock: Option<ClockKind>,
    pub(crate) out: Option<PathBuf>,
    pub(crate) progress: bool,
    pub(crate) gdb: bool,
    /// Real clock: the `SCHED_FIFO` priority of the firmware's process and serial thread.
    pub(crate) realtime_priority: Option<u8>,
    /// Where each key was written, for errors found at resolve time.
    pub(crate) locations: KeyLocations,
    /// The command line that ran it, for the summary.
    pub(crate) command: Option<String>,
    /// The `--set` overrides it was loaded with.
    pub(crate) overrides: Vec<String>,
    /// Sees every step as it ends (the live view).
    pub(crate) observer: Option<StepObserver>,
}

impl Scenario {
    /// A scenario shipped with the rig (`fixtures/scenarios/NAME.toml`,
    /// embedded in the crate, so it loads from any directory): `route1`,
    /// `remote-route2-slow`, `idf-route3`, … ([`crate::model::builtin::NAMES`]).
    pub fn builtin(name: &str) -> Result<Scenario, super::ScenarioError> {
        Scenario::builtin_with(name, &[])
    }

    /// [`Scenario::builtin`] with `--set key=value` overrides.
    pub fn builtin_with(
        name: &str,
        overrides: &[String],
    ) -> Result<Scenario, super::ScenarioError> {
        let (path, text) = crate::model::builtin::scenario(name)?;
        let located = super::parse_located(&path, text, overrides)?;
        Ok(Scenario::from_located(&path, located, overrides))
    }

    pub(crate) fn from_located(
        path: &Path,
        (file, locations): (ScenarioFile, KeyLocations),
        overrides: &[String],
    ) -> Scenario {
        let name = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        Scenario {
            name,
            path: path.to_path_buf(),
            file,
            target: FirmwareTarget::Reference,
            clock: None,
            out: None,
            progress: false,
            gdb: false,
            realtime_priority: Some(crate::model::host::DEFAULT_REALTIME_PRIORITY),
            locations,
            command: None,
            overrides: overrides.to_vec(),
            observer: None,
        }
    }

    /// The firmware under test (default: the reference firmware in-process).
    pub fn firmware(mut self, target: FirmwareTarget) -> Scenario {
        self.target = target;
        self
    }

    /// The clock (default: the scenario's `clock`, else virtual; `exec` and
    /// `bench` always run on the real one).
    pub fn clock(mut self, clock: ClockKind) -> Scenario {
        self.clock = Some(clock);
        self
    }

    /// Writes trace.jsonl, summary.json, route.svg and errors.svg there.
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Scenario {
        self.out = Some(dir.into());
        self
    }

    /// Shows a progress bar on stderr when it is a terminal.
    pub fn progress(mut self, on: bool) -> Scenario {
        self.progress = on;
        self
    }

    /// `exec`/`idf`: start the firmware stopped and print how to attach gdb.
    pub fn gdb(mut self, on: bool) -> Scenario {
        self.gdb = on;
        self
    }

    /// Real clock: the firmware's process (every thread of it) and fake-3pi's serial thread
    /// under `SCHED_FIFO` at this priority, so their wake-ups are on time on a busy host;
    /// `None`: the host's normal scheduling. Default
    /// [`crate::model::host::DEFAULT_REALTIME_PRIORITY`]; refused (no `CAP_SYS_NICE`, `ulimit
    /// -r` too low), the run goes on without it and its summary warns.
    pub fn realtime_priority(mut self, priority: Option<u8>) -> Scenario {
        self.realtime_priority = priority;
        self
    }

    /// Shows every step of the run, as it ends, to `observer` (the live view).
    pub fn observe(mut self, observer: StepObserver) -> Scenario {
        self.observer = Some(observer);
        self
    }

    /// The firmware under test.
    pub fn target(&self) -> &FirmwareTarget {
        &self.target
    }

    /// Whether the firmware process is to wait for a debugger.
    pub fn wants_gdb(&self) -> bool {
        self.gdb
    }

    /// What a real-clock run does to the host's side: gdb, real-time priority.
    pub(crate) fn host_options(&self) -> crate::model::host::HostOptions {
        crate::model::host::HostOptions {
            gdb: self.gdb,
            realtime_priority: self.realtime_priority,
        }
    }

    /// The clock this run will actually keep.
    pub fn effective_clock(&self) -> ClockKind {
        match self.target {
            FirmwareTarget::Reference | FirmwareTarget::Idf(_) => {
                self.clock.or(self.file.clock).unwrap_or(ClockKind::Virtual)
            }
            FirmwareTarget::Exec(_) | FirmwareTarget::Bench => ClockKind::Real,
        }
    }

    /// The command line that ran this scenario, recorded in the summary.
    pub fn command_line(mut self, command: impl Into<String>) -> Scenario {
        self.command = Some(command.into());
        self
    }
}
