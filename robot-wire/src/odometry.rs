//! The odometry report, 32U4 to firmware (SPEC §4): one compact JSON line
//! `{"x":…,"y":…,"theta":…,"drho":…,"dtheta":…}\n` per report, the 32U4's own
//! dead-reckoned pose since power-on (mm, mm, rad) and the motion since the
//! previous report (m, rad). [`OdometryReport::encode`] writes the line the
//! fake 32U4 sends; [`OdometryReader`] cuts the serial stream into lines and
//! reads each, as the firmware does. Both work in fixed buffers.

use core::f64::consts::PI;
use core::fmt::{self, Write as _};

use crate::json::{named_numbers, JsonError, Scanner};
use crate::{math, FixedText};

/// One report of the 32U4: pose since power-on (mm, mm, rad wrapped to (−π, π]) and the
/// distance (m) and heading change (rad) since the previous report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OdometryReport {
    pub x_mm: f64,
    pub y_mm: f64,
    pub theta: f64,
    pub drho: f64,
    pub dtheta: f64,
}

/// Longest report line, newline included (SPEC §4: at most 90 bytes).
pub const MAX_REPORT_BYTES: usize = 90;

/// An encoded report line in a fixed buffer.
pub type OdometryLine = FixedText<MAX_REPORT_BYTES>;

impl OdometryReport {
    /// The wire form: `{"x":…,"y":…,"theta":…,"drho":…,"dtheta":…}\n`, compact, fixed
    /// decimals (x, y: 1; theta: 4; drho, dtheta: 5). Values are clamped so the line never
    /// exceeds [`MAX_REPORT_BYTES`]: |x|, |y| ≤ 999999.9 mm, |drho|, |dtheta| ≤ 9999.99999;
    /// a non-finite value is sent as 0.
    pub fn encode(&self) -> OdometryLine {
        let mut line = OdometryLine::new();
        // Five clamped numbers of these widths always fit the 90 bytes.
        let _ = writeln!(
            line,
            "{{\"x\":{:.1},\"y\":{:.1},\"theta\":{:.4},\"drho\":{:.5},\"dtheta\":{:.5}}}",
            fixed(self.x_mm, 10.0, 999_999.9),
            fixed(self.y_mm, 10.0, 999_999.9),
            fixed(self.theta, 1e4, PI),
            fixed(self.drho, 1e5, 9_999.999_99),
            fixed(self.dtheta, 1e5, 9_999.999_99),
        );
        line
    }
}

/// `value` clamped to ±`limit` and rounded to 1/`scale`, without a negative zero.
fn fixed(value: f64, scale: f64, limit: f64) -> f64 {
    let clamped = if value.is_finite() {
        value.clamp(-limit, limit)
    } else {
        0.0
    };
    math::round(clamped * scale) / scale + 0.0
}

/// Why a report line was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportError {
    Malformed,
    MissingKey,
    Implausible,
    TooLong,
}

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ReportError::Malformed => "odometry line is not a JSON object",
            ReportError::MissingKey => "odometry report lacks drho or dtheta",
            ReportError::Implausible => "odometry report step is implausible",
            ReportError::TooLong => "odometry line longer than the line buffer",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ReportError {}

/// A report moving more than this per step is refused (the 3pi+ tops at 1.5 m/s).
const MAX_STEP_M: f64 = 1.0;
const MAX_STEP_RAD: f64 = 2.0 * PI;

/// Reads one report object from the start of `bytes`; drho and dtheta are
/// required, the pose keys optional (0 when absent), other keys ignored.
pub fn parse_odometry_report(bytes: &[u8]) -> Result<OdometryReport, ReportError> {
    parse_report(bytes, false)
}

/// As [`parse_odometry_report`], but the pose keys all three or none (a
/// deltas-only report: pose 0). A report with part of its pose is a corrupted
/// one — a flipped bit in a key (`"z"` for `"x"`) — whose missing coordinate
/// would read as 0 mm, a jump of the 32U4's pose by metres.
pub fn parse_whole_odometry_report(bytes: &[u8]) -> Result<OdometryReport, ReportError> {
    parse_report(bytes, true)
}

fn parse_report(bytes: &[u8], whole_pose: bool) -> Result<OdometryReport, ReportError> {
    let keys: [&[u8]; 5] = [b"x", b"y", b"theta", b"drho", b"dtheta"];
    let ([x_mm, y_mm, theta, drho, dtheta], _) = named_numbers(&mut Scanner::new(bytes), keys)
        .map_err(|_: JsonError| ReportError::Malformed)?;
    let (Some(drho), Some(dtheta)) = (drho, dtheta) else {
        return Err(ReportError::MissingKey);
    };
    let pose_keys = [x_mm, y_mm, theta].iter().filter(|k| k.is_some()).count();
    if whole_pose && pose_keys != 0 && pose_keys != 3 {
        return Err(ReportError::MissingKey);
    }
    if math::abs(drho) > MAX_STEP_M || math::abs(dtheta) > MAX_STEP_RAD {
        return Err(ReportError::Implausible);
    }
    Ok(OdometryReport {
        x_mm: x_mm.unwrap_or(0.0),
        y_mm: y_mm.unwrap_or(0.0),
        theta: theta.unwrap_or(0.0),
        drho,
        dtheta,
    })
}

/// Longest odometry line kept (the field reports are ≤ 90 bytes).
pub const LINE_CAPACITY: usize = 256;

/// Splits the serial byte stream into lines and reads the report at the first
/// `{` of each. A line that overflows the buffer is dropped whole, up to its
/// newline; blank lines are skipped silently.
#[derive(Debug, Clone)]
pub struct OdometryReader {
    line: [u8; LINE_CAPACITY],
    len: usize,
    overflowed: bool,
    /// Lines read with [`parse_whole_odometry_report`] rather than [`parse_odometry_report`].
    whole_pose: bool,
}

impl Default for OdometryReader {
    fn default() -> OdometryReader {
        OdometryReader {
            line: [0; LINE_CAPACITY],
            len: 0,
            overflowed: false,
            whole_pose: false,
        }
    }
}

impl OdometryReader {
    /// Feeds received bytes; `on_line` gets the outcome of each complete line
    /// and the line's length in bytes with its newline.
    pub fn feed(
        &mut self,
        bytes: &[u8],
        mut on_line: impl FnMut(Result<OdometryReport, ReportError>, usize),
    ) {
        for &byte in bytes {
            if byte == b'\n' {
                if self.overflowed {
                    on_line(Err(ReportError::TooLong), LINE_CAPACITY + 1);
                } else if let Some(outcome) = self.parse_line() {
                    on_line(outcome, self.len + 1);
                }
                self.len = 0;
                self.overflowed = false;
            } else if self.len < LINE_CAPACITY {
                self.line[self.len] = byte;
                self.len += 1;
            } else {
                self.overflowed = true;
            }
        }
    }

    /// The same reader, its lines read with [`parse_whole_odometry_report`] when `on`.
    pub fn requiring_whole_pose(mut self, on: bool) -> OdometryReader {
        self.whole_pose = on;
        self
    }

    /// Forgets a partial line (after a serial error).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflowed = false;
    }

    fn parse_line(&self) -> Option<Result<OdometryReport, ReportError>> {
        let line = &self.line[..self.len];
        if line.iter().all(|b| b.is_ascii_whitespace()) {
            return None;
        }
        Some(match line.iter().position(|&b| b == b'{') {
            Some(start) => parse_report(&line[start..], self.whole_pose),
            None => Err(ReportError::Malformed),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_is_compact_and_fixed() {
        let report = OdometryReport {
            x_mm: 12.345,
            y_mm: -0.04,
            theta: -3.0,
            drho: 0.0123456,
            dtheta: -0.000001,
        };
        assert_eq!(
            report.encode().as_str(),
            "{\"x\":12.3,\"y\":0.0,\"theta\":-3.0000,\"drho\":0.01235,\"dtheta\":0.00000}\n"
        );
    }

    #[test]
    fn longest_line_fits_in_90_bytes() {
        let report = OdometryReport {
            x_mm: -1e12,
            y_mm: -1e12,
            theta: -PI + 1e-9,
            drho: -1e9,
            dtheta: f64::NAN,
        };
        let line = report.encode();
        assert!(line.len() <= MAX_REPORT_BYTES, "{}", line.as_str());
        let worst = OdometryReport {
            dtheta: -1e9,
            ..report
        }
        .encode();
        assert_eq!(worst.len(), 86, "{}", worst.as_str());
        assert_eq!(worst.as_bytes().last(), Some(&b'\n'));
    }
}
