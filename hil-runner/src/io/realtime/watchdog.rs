//! The hang watchdog of a real-time run, sans-IO: fed what fake-3pi and the Robotat
//! server counted at each tick, it says when the firmware hung. Liveness is the
//! protocol: wheel commands count only when they came without garbage around them
//! (random bytes decode as a command now and then), pose requests always. Silence is
//! judged by the one hang rule ([`crate::model::liveness::silence`]); a serial stream that
//! decodes as garbage for [`GARBAGE_AFTER`] is a hang too.

use std::time::Duration;

use crate::model::failure::{FailureKind, FirmwareFailure};

/// A serial stream that decodes as garbage (no well-formed wheel command
/// between undecodable bytes) this long counts as a hang too.
pub const GARBAGE_AFTER: Duration = Duration::from_secs(2);

/// What the watchdog looks for.
#[derive(Clone, Copy, Debug)]
pub struct Watch {
    /// Whether silence counts as a hang (off under a debugger).
    pub hang: bool,
    /// The firmware must show life by then.
    pub first_activity_by: Duration,
}

/// A hang: the failure for the summary and the event for the trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Hung {
    pub failure: FirmwareFailure,
    pub event: &'static str,
}

/// The watchdog's memory between ticks.
pub struct Watchdog {
    watch: Watch,
    /// The last time the activity count changed, and the count.
    last_activity: Option<(Duration, u64)>,
    serial_seen: fake_3pi::Counters,
    clean_commands: u64,
    garbage_since: Option<Duration>,
}

impl Watchdog {
    pub fn new(watch: Watch) -> Watchdog {
        Watchdog {
            watch,
            last_activity: None,
            serial_seen: fake_3pi::Counters::default(),
            clean_commands: 0,
            garbage_since: None,
        }
    }

    /// Looks at fake-3pi's counters and the pose requests the Robotat counted by `now`.
    pub fn look(
        &mut self,
        now: Duration,
        serial: &fake_3pi::Counters,
        pose_requests: u64,
    ) -> Option<Hung> {
        let seen = &self.serial_seen;
        let new_commands = serial.commands - seen.commands.min(serial.commands);
        let garbage =
            serial.garbage_bytes > seen.garbage_bytes || serial.decode_errors > seen.decode_errors;
        if garbage {
            self.garbage_since.get_or_insert(now);
        } else if new_commands > 0 {
            self.clean_commands += new_commands;
            self.garbage_since = None;
        }
        self.serial_seen = *serial;
        let activity = self.clean_commands + pose_requests;
        match self.last_activity {
            Some((_, seen)) if seen == activity => {}
            _ if activity > 0 => self.last_activity = Some((now, activity)),
            _ => {}
        }
        if !self.watch.hang {
            return None;
        }
        if let Some(since) = self.garbage_since.filter(|t| now > *t + GARBAGE_AFTER) {
            return Some(Hung {
                failure: FirmwareFailure::new(
                    FailureKind::Hung,
                    format!(
                        "firmware hung: garbage on the serial line for {:.1} s ({} undecodable bytes, no well-formed wheel command)",
                        (now - since).as_secs_f64(),
                        serial.garbage_bytes
                    ),
                ),
                event: "firmware: hung (garbage on the serial line)",
            });
        }
        let failure = crate::model::liveness::silence(
            self.last_activity.map(|(t, _)| t),
            self.watch.first_activity_by,
            now,
        )?;
        Some(Hung {
            failure,
            event: "firmware: hung",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    const WATCH: Watch = Watch {
        hang: true,
        first_activity_by: Duration::from_secs(5),
    };

    fn counters(commands: u64, garbage_bytes: u64) -> fake_3pi::Counters {
        fake_3pi::Counters {
            commands,
            garbage_bytes,
            ..Default::default()
        }
    }

    #[test]
    fn garbage_for_two_seconds_is_a_hang_and_clean_commands_reset_it() {
        let mut dog = Watchdog::new(WATCH);
        assert_eq!(dog.look(ms(0), &counters(1, 0), 0), None);
        assert_eq!(dog.look(ms(100), &counters(2, 10), 0), None);
        // a clean command clears the garbage
        assert_eq!(dog.look(ms(1500), &counters(3, 10), 0), None);
        assert_eq!(dog.look(ms(1600), &counters(4, 20), 0), None);
        assert_eq!(dog.look(ms(3000), &counters(5, 30), 5), None);
        let hung = dog.look(ms(3700), &counters(6, 40), 6).expect("hung");
        assert_eq!(hung.event, "firmware: hung (garbage on the serial line)");
        assert!(
            hung.failure.text.contains("2.1 s (40 undecodable bytes"),
            "{}",
            hung.failure.text
        );
    }

    #[test]
    fn silence_after_activity_is_a_hang_unless_watching_is_off() {
        let mut dog = Watchdog::new(WATCH);
        assert_eq!(dog.look(ms(0), &counters(0, 0), 1), None);
        let silent = ms(0) + crate::model::liveness::HANG_AFTER + ms(10);
        let hung = dog.look(silent, &counters(0, 0), 1).expect("hung");
        assert_eq!(hung.event, "firmware: hung");
        let mut off = Watchdog::new(Watch {
            hang: false,
            ..WATCH
        });
        off.look(ms(0), &counters(0, 0), 1);
        assert_eq!(off.look(silent, &counters(0, 0), 1), None);
    }
}
