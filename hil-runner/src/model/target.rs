//! Which firmware drives the robot and which clock a run keeps: the two choices every layer
//! of a run reads.

use std::path::PathBuf;
use std::str::FromStr;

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
