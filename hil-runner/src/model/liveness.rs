//! The hang rule, on run time, the same on both clocks: a firmware that neither commands its
//! wheels nor asks for its pose for [`HANG_AFTER`] has hung; one that shows no sign of life
//! within [`STARTUP_GRACE`] never started.

use std::time::Duration;

use crate::model::failure::{FailureKind, FirmwareFailure};

/// Silence (no wheel command, no pose request) that counts as a hang, on either clock.
pub const HANG_AFTER: Duration = Duration::from_secs(2);
/// Time a firmware has to show first signs of life (WiFi, 2 s pause, connect).
pub const STARTUP_GRACE: Duration = Duration::from_secs(10);

/// The hang rule, on run time: no wheel command or pose request for [`HANG_AFTER`] after the
/// last one (`last_activity`), or none at all by `first_activity_by`. The failure, if hung.
pub fn silence(
    last_activity: Option<Duration>,
    first_activity_by: Duration,
    now: Duration,
) -> Option<FirmwareFailure> {
    match last_activity {
        Some(t) if now > t + HANG_AFTER => Some(FirmwareFailure::new(
            FailureKind::Hung,
            format!(
                "firmware hung: no wheel command or pose request for {} s (since t = {:.3} s)",
                HANG_AFTER.as_secs(),
                t.as_secs_f64()
            ),
        )),
        None if now > first_activity_by => Some(FirmwareFailure::new(
            FailureKind::NeverStarted,
            format!(
                "firmware never started: no wheel command or pose request within {:.0} s",
                first_activity_by.as_secs_f64()
            ),
        )),
        _ => None,
    }
}
