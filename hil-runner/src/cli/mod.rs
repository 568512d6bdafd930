//! The command line: `run` a scenario (`--view` to watch it in a browser),
//! `view` a recorded run, `search` fault plans for one that breaks a firmware, `merge` the
//! shards of a run or a search, `compare` one scenario across firmwares and clocks,
//! plan a `route`, draw the `map`, `idf build` an ESP-IDF app for the host and
//! `bench check` the bench set-up. Exit codes: 0 all assertions hold, 1 an
//! assertion failed (`search`: a failure found), 2 usage or config error, 3 the
//! firmware crashed or hung (`bench check`: 0 every step passed, 1 one failed,
//! 2 usage or config error; `merge`: 0 merged, 1 a shard missing, duplicated or
//! unfinished, 2 usage error; `compare`: 0 all agree, 1 verdicts disagree or a figure
//! differs, 2 usage or config error, 3 every firmware crashed or hung).

use std::io::Write;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use clap::{Parser, Subcommand};
use track::Point;

mod bench;
mod ci;
mod compare;
mod flags;
mod idf;
mod jobs;
mod live;
mod map;
mod merge;
mod route;
mod run;
mod search;
mod view;

use bench::{bench_check, BenchCommand};
use compare::{compare, CompareArgs};
use idf::{idf_build, IdfCommand};
use map::map;
use merge::{merge, MergeArgs};
use route::route;
use run::{run, RunArgs};
use search::{search, SearchArgs};
use view::view_recorded;

#[derive(Parser)]
#[command(
    name = "hil-runner",
    version,
    about = "Runs firmware around the Guatemala track against the fake Robotat and the fake 3pi"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs a scenario and writes trace.jsonl, summary.json, route.svg, errors.svg.
    Run(RunArgs),
    /// Plans a route on the lane graph and reports its tightest radius.
    Route {
        /// Start, `X,Y` in metres.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        from: Point,
        /// End, `X,Y` in metres.
        #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
        to: Point,
        /// Point spacing in metres.
        #[arg(long, default_value_t = 0.1, value_parser = flags::number(&flags::SPACING_M))]
        spacing: f64,
        /// Writes the route as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Draws the track with its zones and the mocap dead zones shaded.
    Map {
        #[arg(long)]
        out: PathBuf,
        /// Marker layout on the robot: 3 or 4 markers.
        #[arg(long, default_value_t = 4)]
        markers: u32,
        /// Size of a visibility cell in metres.
        #[arg(long, default_value_t = 0.05, value_parser = flags::number(&flags::CELL_M))]
        cell: f64,
    },
    /// Serves the view of a recorded run (trace.jsonl, summary.json) with play, pause,
    /// speed and seek; of several, overlaid on one map; of a directory of runs, an index to
    /// pick them from. Prints `view on http://IP:PORT/` and serves until Ctrl-C.
    View {
        /// A run's output directory; several to overlay them; or a directory holding run
        /// directories, for their index.
        #[arg(required = true, value_name = "RUN_DIR")]
        dirs: Vec<PathBuf>,
        /// IP:PORT to listen on (port 0: a free one).
        #[arg(long, default_value = DEFAULT_VIEW)]
        bind: String,
    },
    /// ESP-IDF apps on the host.
    Idf {
        #[command(subcommand)]
        command: IdfCommand,
    },
    /// A real ESP32 on the bench.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// Searches fault plans on the virtual clock for one that breaks the firmware and shrinks
    /// it to a one-file reproducer (DIR/minimal.toml).
    Search(SearchArgs),
    /// Merges the `--out` directories of a sharded `run` or `search` (`--shard I/N`) into
    /// OUT_DIR: junit.xml and runs.json, or search.jsonl, summary.json, runs.json, minimal.toml.
    Merge(MergeArgs),
    /// Runs one scenario and seed on every firmware × clock (`--repeat N` on the real clock)
    /// into DIR/runs/ and compares them: DIR/compare.json, DIR/compare.html.
    Compare(CompareArgs),
}

/// Where the view listens unless told: loopback.
pub(crate) const DEFAULT_VIEW: &str = "127.0.0.1:8700";

/// `X,Y` in metres (robot-wire's validating parser).
fn parse_point(s: &str) -> Result<Point, String> {
    let p = robot_wire::parse_point(s).map_err(|e| e.to_string())?;
    Ok(Point { x: p.x, y: p.y })
}

/// Runs the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let level = match &cli.command {
        Command::Run(args) if args.quiet => "error",
        Command::Run(args) => match args.verbose {
            0 => "warn",
            1 => "info",
            2 => "debug",
            _ => "trace",
        },
        _ => "warn",
    };
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| level.into()),
        )
        .with_writer(std::io::stderr)
        .try_init();
    let result = match cli.command {
        Command::Run(args) => run(args),
        Command::Route {
            from,
            to,
            spacing,
            csv,
        } => route(from, to, spacing, csv),
        Command::Map { out, markers, cell } => map(out, markers, cell),
        Command::View { dirs, bind } => view_recorded(dirs, bind),
        Command::Idf {
            command: IdfCommand::Build { dir, set_config },
        } => idf_build(dir, set_config),
        Command::Search(args) => search(args),
        Command::Merge(args) => merge(args),
        Command::Compare(args) => compare(args),
        Command::Bench {
            command:
                BenchCommand::Check {
                    scenario,
                    set,
                    wait_s,
                },
        } => bench_check(scenario, &set, wait_s),
    };
    match result {
        Ok(code) => code,
        Err(message) => {
            complain(&message);
            2
        }
    }
}

/// `args` as one shell command line (quoted where needed), to copy and run again.
pub(crate) fn shell_words(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints a line on stdout; a closed stdout (`| head`) is not an error.
pub(crate) fn say(line: String) {
    let _ = writeln!(std::io::stdout(), "{}", printable(&line));
}

/// Prints an error line on stderr, `hil-runner: …`.
pub(crate) fn complain(message: &str) {
    let _ = writeln!(std::io::stderr(), "hil-runner: {}", printable(message));
}

/// `text` safe for a terminal: control characters other than newline and tab (a NUL, an
/// escape sequence from a scenario's strings or a firmware's output) shown as Rust escapes.
pub(crate) fn printable(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\n' | '\t' => c.to_string(),
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// `YYYYMMDD-HHMMSS` (UTC) for default output directories.
pub(crate) fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (year, month, day, rest) = utc_calendar(secs);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

/// Seconds since 1970 as the UTC calendar: year, month, day and the seconds into that day
/// (H. Hinnant's civil date from days since 1970-01-01).
pub(crate) fn utc_calendar(secs: u64) -> (i64, i64, i64, u64) {
    let (days, rest) = (secs / 86_400, secs % 86_400);
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day, rest)
}
