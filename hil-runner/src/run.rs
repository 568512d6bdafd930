//! A scenario ready to run — the library API — and what a run leaves:
//! the record, the summary, the files in the output directory and the exit
//! code.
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

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::{Duration, Instant};

use fake_3pi::{Fake3piConfig, ReportMode, SerialFaults, TruePose};
use fake_robotat::{AgentConfig, RobotatConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotat_firmware::FirmwareConfig;
use track::{Route, Track};

use crate::plots::{self, GoalSample};
use crate::recorder::{EstimateSample, Recorded, Tracking, TrackingChange};
use crate::scenario::{self, Control, RemoteSection, ScenarioError, ScenarioFile};
use crate::seeds::Seeds;
use crate::sim::OnboardFirmware;
use crate::summary::{self, MocapCounts, SerialCounts, Summary};
use crate::trace::{self, TraceStep};
use crate::verdict::VerdictReport;
use crate::world::Metrics;

/// Which firmware drives the robot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FirmwareTarget {
    /// The reference firmware, in-process.
    Reference,
    /// A host-built firmware process: the command line, with `{robotat}`,
    /// `{serial}`, `{waypoints}` and `{telemetry}` placeholders.
    Exec(String),
    /// An ESP-IDF app built for the host by `idf_host::build`, run like `Exec`.
    Idf(PathBuf),
    /// A real ESP32 wired to the rig (see the README).
    Bench,
}

impl FromStr for FirmwareTarget {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "reference" => Ok(FirmwareTarget::Reference),
            "bench" => Ok(FirmwareTarget::Bench),
            _ => match s.split_once(':') {
                Some(("exec", cmd)) if !cmd.trim().is_empty() => {
                    Ok(FirmwareTarget::Exec(cmd.to_string()))
                }
                Some(("idf", dir)) if !dir.is_empty() => Ok(FirmwareTarget::Idf(dir.into())),
                _ => Err(format!(
                    "unknown firmware `{s}` (expected reference, exec:CMD, idf:DIR or bench)"
                )),
            },
        }
    }
}

impl std::fmt::Display for FirmwareTarget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FirmwareTarget::Reference => f.write_str("reference"),
            FirmwareTarget::Exec(cmd) => write!(f, "exec:{cmd}"),
            FirmwareTarget::Idf(dir) => write!(f, "idf:{}", dir.display()),
            FirmwareTarget::Bench => f.write_str("bench"),
        }
    }
}

/// The clock a run keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockKind {
    /// Simulated time, as fast as the machine goes; deterministic.
    Virtual,
    /// Wall time.
    Real,
}

impl FromStr for ClockKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "virtual" => Ok(ClockKind::Virtual),
            "real" => Ok(ClockKind::Real),
            _ => Err(format!("unknown clock `{s}` (expected virtual or real)")),
        }
    }
}

impl std::fmt::Display for ClockKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ClockKind::Virtual => "virtual",
            ClockKind::Real => "real",
        })
    }
}

/// A run that could not be carried out (exit code 2), as opposed to a run
/// whose assertions failed (1) or whose firmware crashed (3): those still
/// give a [`Summary`].
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{0}")]
    Config(String),
    #[error("{0}")]
    Setup(String),
    #[error("simulation stalled: {0}")]
    Stalled(String),
    #[error("writing outputs to {path}: {source}")]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// A loaded scenario and how to run it: the library API.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (the file stem), as written in the summary.
    pub name: String,
    /// The file it came from; relative paths in it resolve against its folder.
    pub path: PathBuf,
    pub file: ScenarioFile,
    target: FirmwareTarget,
    clock: Option<ClockKind>,
    out: Option<PathBuf>,
    progress: bool,
    gdb: bool,
    /// Where each key was written, for errors found at resolve time.
    locations: scenario::KeyLocations,
    /// The command line that ran it, for the summary.
    command: Option<String>,
    /// The `--set` overrides it was loaded with.
    overrides: Vec<String>,
    /// Sees every step as it ends (the live view).
    observer: Option<crate::recorder::StepObserver>,
}

impl Scenario {
    /// Loads a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        Scenario::load_with(path, &[])
    }

    /// Loads a scenario file and applies `--set key=value` overrides.
    pub fn load_with(
        path: impl AsRef<Path>,
        overrides: &[String],
    ) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let located = scenario::load_located(path, overrides)?;
        Ok(Scenario::from_located(path, located, overrides))
    }

    /// A scenario shipped with the rig (`fixtures/scenarios/NAME.toml`,
    /// embedded in the crate, so it loads from any directory): `route1`,
    /// `remote-route2-slow`, `idf-route3`, … ([`crate::builtin::NAMES`]).
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        Scenario::builtin_with(name, &[])
    }

    /// [`Scenario::builtin`] with `--set key=value` overrides.
    pub fn builtin_with(name: &str, overrides: &[String]) -> Result<Scenario, ScenarioError> {
        let (path, text) = crate::builtin::scenario(name)?;
        let located = scenario::parse_located(&path, text, overrides)?;
        Ok(Scenario::from_located(&path, located, overrides))
    }

    fn from_located(
        path: &Path,
        (file, locations): (ScenarioFile, scenario::KeyLocations),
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

    /// Shows every step of the run, as it ends, to `observer` (the live view).
    pub fn observe(mut self, observer: crate::recorder::StepObserver) -> Scenario {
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

    /// The clock this run will actually keep.
    pub fn effective_clock(&self) -> ClockKind {
        match self.target {
            FirmwareTarget::Reference | FirmwareTarget::Idf(_) => {
                self.clock.or(self.file.clock).unwrap_or(ClockKind::Virtual)
            }
            FirmwareTarget::Exec(_) | FirmwareTarget::Bench => ClockKind::Real,
        }
    }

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
        let mut bar = crate::progress::Progress::new(
            self.progress,
            &self.name,
            &setup.route,
            self.file.assertions.max_cross_track_m,
        );
        let mut tick = |status: &crate::progress::Status| bar.update(status);
        let record = match (&self.target, self.effective_clock()) {
            (FirmwareTarget::Reference, ClockKind::Real) if setup.control == Control::Remote => {
                crate::realtime::run(&setup, &self.target, self.gdb, &mut tick)?
            }
            (FirmwareTarget::Reference, clock) => {
                crate::sim::run(&setup, OnboardFirmware::Reference, clock, &mut tick)?
            }
            (FirmwareTarget::Idf(dir), ClockKind::Virtual) => {
                let exe = idf_host::build(dir)
                    .map_err(|e| RunError::Setup(format!("idf build {}: {e}", dir.display())))?;
                let app = OnboardFirmware::Idf { exe, gdb: self.gdb };
                crate::sim::run(&setup, app, ClockKind::Virtual, &mut tick)?
            }
            (target, _) => crate::realtime::run(&setup, target, self.gdb, &mut tick)?,
        };
        bar.finish();
        let wall_s = wall.elapsed().as_secs_f64();
        let summary = self.summarise(&setup, &record, wall_s);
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

    fn summarise(&self, setup: &Setup, record: &Record, wall_s: f64) -> Summary {
        let errors = record.metrics.errors();
        let completed = record.metrics.completed();
        let departures = record.metrics.lane_departures();
        let mut assertions = summary::check(&self.file.assertions, errors, completed, departures);
        assertions.extend(crate::console::check(
            &self.file.expect,
            &self.file.fail_on,
            record.console_lines.as_deref(),
            record.duration.as_secs_f64(),
        ));
        let failed = assertions.iter().find(|a| !a.ok).map(|a| match &a.detail {
            Some(detail) => format!("assertion {} failed: {detail}", a.name),
            None => format!(
                "assertion {} failed: {:.3} against the limit {:.3}",
                a.name, a.value, a.limit
            ),
        });
        let signal = crate::signals::interrupted().map(|s| s.name());
        let duration_s = record.duration.as_secs_f64();
        let verdict = crate::verdict::decide(
            record.stopped.as_ref(),
            record.failure.as_deref(),
            signal,
            failed,
            duration_s,
        );
        let (estimate, heading) = match crate::recorder::estimate_stats(&record.estimate) {
            Some((e, h)) => (Some(e), Some(h)),
            None => (None, None),
        };
        let (lag, estimate_at_lag, heading_at_lag) =
            match crate::recorder::estimate_at_lag_stats(&record.estimate) {
                Some((l, e, h)) => (Some(l), Some(e), Some(h)),
                None => (None, None, None),
            };
        let mut mocap = record.mocap;
        let t = &record.tracking;
        mocap.first_untracked_s = t.first_untracked_s;
        mocap.longest_untracked_s = t.longest_untracked_s;
        mocap.untracked_frozen = t.untracked_frozen;
        mocap.untracked_zeros = t.untracked_zeros;
        mocap.untracked_silent = t.untracked_silent;
        let log_tail = match (&record.console, verdict.verdict) {
            (_, crate::verdict::Verdict::Passed) | (None, _) => Vec::new(),
            (Some(log), _) => tail(log, LOG_TAIL_LINES),
        };
        Summary {
            scenario: self.name.clone(),
            firmware: self.target.to_string(),
            clock: self.effective_clock().to_string(),
            network: network_name(&self.target, setup).into(),
            seed: setup.seed,
            duration_s: record.duration.as_secs_f64(),
            wall_s,
            waypoints_sent: record.waypoints_sent,
            completed,
            cross_track_error_m: errors,
            lane_departures: departures,
            verdict: verdict.verdict,
            verdict_at_s: verdict.at_s,
            cause: verdict.cause,
            estimate_error_m: estimate,
            heading_error_rad: heading,
            estimate_lag_s: lag,
            estimate_error_at_lag_m: estimate_at_lag,
            heading_error_at_lag_rad: heading_at_lag,
            feed_speed_m_s: setup.feed_speed,
            achieved_speed_m_s: summary::achieved_speed(record.metrics.path()),
            mocap,
            serial: record.serial,
            assertions,
            firmware_failure: record.failure.clone(),
            firmware_log_tail: log_tail,
            interrupted: signal.is_some(),
            command: self.command.clone(),
            overrides: self.overrides.clone(),
        }
    }

    /// The command line that ran this scenario, recorded in the summary.
    pub fn command_line(mut self, command: impl Into<String>) -> Scenario {
        self.command = Some(command.into());
        self
    }
}

/// Console lines kept in the summary of a run that did not pass.
const LOG_TAIL_LINES: usize = 20;

/// The last `n` lines of `log`.
fn tail(log: &str, n: usize) -> Vec<String> {
    let lines: Vec<&str> = log.lines().collect();
    lines[lines.len().saturating_sub(n)..]
        .iter()
        .map(|l| l.to_string())
        .collect()
}

/// Everything a run needs, resolved from a scenario: loaded track and route,
/// the components' configurations, start pose and seeds.
#[derive(Clone, Debug)]
pub struct Setup {
    pub seed: u64,
    pub seeds: Seeds,
    pub control: Control,
    pub track: Track,
    pub route: Route,
    /// The controller's maximum speed where the rig sets it (m/s).
    pub speed: f64,
    /// The waypoint feed rate (m/s): `feed_speed`, else `speed`.
    pub feed_speed: f64,
    pub duration: Duration,
    pub completion_radius_m: f64,
    pub start: TruePose,
    pub agent: u32,
    pub robot: Fake3piConfig,
    pub robotat: RobotatConfig,
    pub firmware: FirmwareConfig,
    pub remote: RemoteSection,
    pub bench: scenario::BenchSection,
    pub verdict_rules: scenario::VerdictRules,
    /// Sees every step as it ends (the live view); `None` for plain runs.
    pub observer: Option<crate::recorder::StepObserver>,
    /// The Wi-Fi link between the firmware and the rig (virtual clock).
    pub link: crate::link::LinkConfig,
}

impl Setup {
    /// Resolves `scenario`: loads the track and route and assembles and
    /// checks the components' configurations.
    pub fn resolve(scenario: &Scenario) -> Result<Setup, RunError> {
        let f = &scenario.file;
        let invalid = |message: String| {
            RunError::Scenario(ScenarioError::Invalid {
                path: scenario.path.clone(),
                message,
            })
        };
        let at =
            |key: &str, message: String| RunError::Scenario(scenario.locations.error(key, message));
        // Checked at load too; again here for scenarios changed in code.
        if let Some(p) = scenario::check(f).into_iter().next() {
            return Err(at(&p.key, p.message));
        }
        let dir = scenario.path.parent().unwrap_or(Path::new("."));
        let track = match f.track.as_str() {
            "builtin" => Track::builtin(),
            path => Track::load(&dir.join(path)).map_err(|e| at("track", format!("track: {e}")))?,
        };
        let route = load_route(dir, &f.route).map_err(|e| at("route", format!("route: {e}")))?;
        scenario::check_route(&route.points)
            .map_err(|e| at("route", format!("route {}: {e}", f.route)))?;
        let seeds = Seeds::split(f.seed);
        let mut robot = f.robot.model.clone();
        if f.faults.serial != SerialFaults::default() {
            robot.faults = f.faults.serial.clone();
        }
        if f.control == Control::Remote {
            robot.report = ReportMode::Off;
        }
        robot.validate().map_err(|e| invalid(e.to_string()))?;
        let mut firmware = f.firmware.clone();
        firmware.v_max = f.speed;
        let (agent, marker_offset_rad) = match f.control {
            Control::Onboard => (firmware.agent, firmware.marker_offset_rad),
            Control::Remote => (f.remote.agent, f.remote.marker_offset_rad),
        };
        let mut mocap = f.mocap.model.clone();
        if mocap.agents.is_empty() {
            mocap.agents.push(AgentConfig {
                id: agent,
                marker_yaw_offset_rad: marker_offset_rad,
                ..AgentConfig::default()
            });
        }
        let robotat = RobotatConfig {
            framing: f.mocap.framing,
            mocap,
            faults: f.faults.robotat.clone(),
            ..RobotatConfig::default()
        };
        robotat
            .validate()
            .map_err(|e| invalid(format!("mocap: {e}")))?;
        let (p0, p1) = (route.points[0], route.points[1]);
        let along = (p1.y - p0.y).atan2(p1.x - p0.x);
        let mut start = match f.robot.start {
            Some(s) => TruePose {
                x: s.x,
                y: s.y,
                theta: s.theta.unwrap_or(along),
            },
            None => TruePose {
                x: p0.x,
                y: p0.y,
                theta: along,
            },
        };
        if f.control == Control::Remote && f.remote.random_heading {
            start.theta = ChaCha8Rng::seed_from_u64(seeds.runner).random_range(-PI..PI);
        }
        Ok(Setup {
            seed: f.seed,
            seeds,
            control: f.control,
            track,
            route,
            speed: f.speed,
            feed_speed: f.feed_speed.unwrap_or(f.speed),
            duration: Duration::from_secs_f64(f.duration),
            completion_radius_m: f.assertions.completion_radius_m,
            start,
            agent,
            robot,
            robotat,
            firmware,
            remote: f.remote.clone(),
            bench: f.bench.clone(),
            verdict_rules: f.verdict_rules(),
            observer: scenario.observer.clone(),
            link: link_config(&f.network, &scenario.target, f.control),
        })
    }
}

/// The network a run of `target` meets, as the summary names it: the link's profile, or
/// `bench` for an ESP32's own radio.
pub fn network_name(target: &FirmwareTarget, setup: &Setup) -> &'static str {
    match target {
        FirmwareTarget::Bench => "bench",
        _ => setup.link.profile.name(),
    }
}

/// The link of a run: the scenario's `network.profile`, else modem sleep for firmware on an
/// ESP32 (ESP-IDF apps, `exec:`, bench: ESP-IDF's default for a station) and the ideal network
/// for the reference firmware and the remote PC.
pub fn link_config(
    network: &crate::link::NetworkSection,
    target: &FirmwareTarget,
    control: Control,
) -> crate::link::LinkConfig {
    use crate::link::Profile;
    let default = match (target, control) {
        (_, Control::Remote) | (FirmwareTarget::Reference, _) => Profile::Ideal,
        (FirmwareTarget::Idf(_) | FirmwareTarget::Exec(_) | FirmwareTarget::Bench, _) => {
            Profile::Esp32ModemSleep
        }
    };
    crate::link::LinkConfig {
        profile: network.profile.unwrap_or(default),
        beacon_interval: Duration::from_secs_f64(network.beacon_interval_ms / 1000.0),
        dtim_period: network.dtim_period,
        awake_after_packet: Duration::from_secs_f64(network.awake_after_packet_ms / 1000.0),
    }
}

/// `route1`…`route3` or a CSV path relative to `dir`.
fn load_route(dir: &Path, spec: &str) -> Result<Route, String> {
    if let Some(n) = spec
        .strip_prefix("route")
        .and_then(|n| n.parse::<u8>().ok())
    {
        return Route::builtin(n).ok_or_else(|| format!("no built-in route {n} (1..=3)"));
    }
    Route::load_csv(&dir.join(spec)).map_err(|e| e.to_string())
}

/// What one run recorded.
pub struct Record {
    /// Run time at the end (simulated or elapsed).
    pub duration: Duration,
    pub trace: Vec<TraceStep>,
    pub goals: Vec<GoalSample>,
    pub waypoints_sent: usize,
    pub mocap: MocapCounts,
    pub serial: SerialCounts,
    pub metrics: Metrics,
    /// The firmware crashed or hung: how, and its last output.
    pub failure: Option<String>,
    /// The verdict that ended the run early (left the platform, lost, stalled).
    pub stopped: Option<VerdictReport>,
    /// The firmware's reported estimate against the truth.
    pub estimate: Vec<EstimateSample>,
    pub tracking: Tracking,
    pub tracking_changes: Vec<TrackingChange>,
    /// The firmware's console (`firmware.log`), when it has one.
    pub console: Option<String>,
    /// The console's lines with the run time each was seen ([`crate::console`]), when it has one.
    pub console_lines: Option<Vec<crate::console::ConsoleLine>>,
}

impl Record {
    /// A record from what the recorder kept and the run's counters.
    pub fn new(
        duration: Duration,
        recorded: Recorded,
        waypoints_sent: usize,
        mocap: MocapCounts,
        serial: SerialCounts,
        failure: Option<String>,
    ) -> Record {
        Record {
            duration,
            trace: recorded.trace,
            goals: recorded.goals,
            waypoints_sent,
            mocap,
            serial,
            metrics: recorded.metrics,
            failure,
            stopped: recorded.stopped,
            estimate: recorded.estimate,
            tracking: recorded.tracking,
            tracking_changes: recorded.tracking_changes,
            console: None,
            console_lines: None,
        }
    }
}

/// A finished run: summary, record and the setup it ran.
pub struct RunOutput {
    pub summary: Summary,
    pub record: Record,
    pub setup: Setup,
}

impl RunOutput {
    /// The run's events, one line each: `t event`.
    pub fn event_log(&self) -> Vec<String> {
        self.record
            .trace
            .iter()
            .flat_map(|s| s.events.iter().map(move |e| format!("{:9.3} {e}", s.t)))
            .collect()
    }

    /// Writes trace.jsonl, summary.json, route.svg, errors.svg and report.html into `dir`
    /// (and firmware.log when the firmware has a console).
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RunError::Output { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let p = dir.join("trace.jsonl");
        let mut w = std::io::BufWriter::new(std::fs::File::create(&p).map_err(io(&p))?);
        trace::write_jsonl(&mut w, &self.record.trace).map_err(io(&p))?;
        let p = dir.join("summary.json");
        std::fs::write(&p, self.summary.to_json() + "\n").map_err(io(&p))?;
        if let Some(console) = &self.record.console {
            let p = dir.join("firmware.log");
            std::fs::write(&p, console).map_err(io(&p))?;
        }
        let s = &self.summary;
        let title = format!(
            "{} · {} · seed {} · {} · {} — {} · cross-track max {:.3} m, mean {:.3} m",
            s.scenario,
            s.firmware,
            s.seed,
            s.clock,
            s.network,
            verdict_name(s.verdict),
            s.cross_track_error_m.max,
            s.cross_track_error_m.mean
        );
        let path = self.record.metrics.path();
        let p = dir.join("route.svg");
        let dead = dead_cells(&self.setup);
        let svg = plots::route_svg(&plots::RoutePlot {
            track: &self.setup.track,
            title: format!("{title}\n{}", s.cause),
            planned: &self.setup.route.points,
            path,
            estimate: &self.record.estimate,
            tracking: &self.record.tracking_changes,
            dead_cells: &dead,
        });
        std::fs::write(&p, &svg).map_err(io(&p))?;
        let route_svg = svg;
        #[cfg(feature = "plots")]
        let errors_svg = {
            let p = dir.join("errors.svg");
            let a = &self.summary.assertions;
            let limits = a
                .iter()
                .filter(|a| a.name == "max_cross_track_m" || a.name == "mean_cross_track_m")
                .map(|a| (a.name.clone(), a.limit))
                .collect();
            let svg = plots::errors_svg(&plots::ErrorsPlot {
                title,
                path,
                goals: &self.record.goals,
                estimate: &self.record.estimate,
                limits,
            })
            .map_err(|e| RunError::Output {
                path: p.clone(),
                source: std::io::Error::other(e),
            })?;
            std::fs::write(&p, &svg).map_err(io(&p))?;
            svg
        };
        #[cfg(not(feature = "plots"))]
        let errors_svg = {
            let _ = (title, path);
            String::new()
        };
        let p = dir.join("report.html");
        let html = crate::report_html::report_html(&crate::report_html::RunReport {
            summary: &self.summary,
            trace: &self.record.trace,
            console: self.record.console.as_deref(),
            route_svg: &route_svg,
            errors_svg: &errors_svg,
        });
        std::fs::write(&p, html).map_err(io(&p))?;
        Ok(())
    }
}

/// The verdict's name as `summary.json` spells it.
pub fn verdict_name(v: crate::verdict::Verdict) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The mocap's dead zones for the run's robot, as map cells (10 cm).
pub(crate) fn dead_cells(setup: &Setup) -> Vec<(f64, f64, f64)> {
    const CELL_M: f64 = 0.1;
    let mocap = &setup.robotat.mocap;
    if mocap.visibility != fake_robotat::VisibilityMode::Cameras {
        return Vec::new();
    }
    let Some(agent) = mocap.agents.iter().find(|a| a.id == setup.agent) else {
        return Vec::new();
    };
    let map = fake_robotat::VisibilityMap::compute(
        &mocap.cameras,
        &agent.markers,
        agent.marker_height_m,
        CELL_M,
    );
    // dead bands shifted by mocap.band_depth_m: a cell is as the model's cell nearer its edge
    let shift = mocap.band_depth_m;
    map.cells()
        .filter(|(x, y, tracked)| {
            if shift == 0.0 {
                !tracked
            } else {
                !map.is_tracked(*x, fake_robotat::mocap::band_shifted_y(*y, shift))
            }
        })
        .map(|(x, y, _)| (x, y, CELL_M))
        .collect()
}

/// The process exit code of a finished run: 3 the firmware crashed or hung,
/// 1 an assertion failed, 0 all held. (2, usage or config error, is for runs
/// that could not start.)
pub fn exit_code(summary: &Summary) -> i32 {
    use crate::verdict::Verdict;
    match summary.verdict {
        _ if summary.firmware_failure.is_some() => 3,
        Verdict::Crashed | Verdict::Hung => 3,
        // a robot that got lost, left the platform or stalled failed its run
        Verdict::Lost | Verdict::LeftPlatform | Verdict::Stalled | Verdict::Failed => 1,
        _ if !summary.passed() => 1,
        _ => 0,
    }
}

impl From<fake_robotat::Counters> for MocapCounts {
    fn from(c: fake_robotat::Counters) -> Self {
        MocapCounts {
            requests: c.requests,
            replies: c.replies,
            dropped: c.dropped,
            untracked: c.untracked,
            ..MocapCounts::default()
        }
    }
}

impl From<fake_3pi::Counters> for SerialCounts {
    fn from(c: fake_3pi::Counters) -> Self {
        SerialCounts {
            commands: c.commands,
            reports: c.reports,
            decode_errors: c.decode_errors,
        }
    }
}
