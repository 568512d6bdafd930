//! The host's side of a real-clock run: what the runner asks of it ([`HostOptions`]) and, as
//! the summary tells it, whether the firmware's process and fake-3pi's serial thread ran under
//! a real-time policy, with the warning when it was asked for and refused. On a chip the firmware's tasks wake at their tick to the
//! microsecond; on a loaded host a normal thread's wake-up can come milliseconds late, enough to
//! move a report from one FreeRTOS tick into the next (hil-runner's README, "Host scheduling").

use serde::{Deserialize, Serialize};

/// The `SCHED_FIFO` priority a real-clock run asks for by default: above every normal process
/// of the host, below the kernel's own real-time threads (threaded interrupts run at 50).
pub const DEFAULT_REALTIME_PRIORITY: u8 = 10;

/// [`DEFAULT_REALTIME_PRIORITY`] as the command line's default value.
pub const DEFAULT_REALTIME_PRIORITY_FLAG: &str = "10";

/// The highest priority `--realtime-priority` takes (`SCHED_FIFO`'s range is 1–99).
pub const MAX_REALTIME_PRIORITY: u8 = 99;

/// What the runner does to the host's side of a real-clock run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HostOptions {
    /// Start the firmware stopped for a debugger, hang detection off.
    pub gdb: bool,
    /// The firmware's process and fake-3pi's serial thread under `SCHED_FIFO` at this
    /// priority (`crate::io::scheduling`); `None`: the host's normal scheduling.
    pub realtime_priority: Option<u8>,
}

/// How the host scheduled one robot's timing-critical parts on the real clock.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HostScheduling {
    /// The `SCHED_FIFO` priority asked for; `None`: not asked (`--realtime-priority off`).
    pub realtime_priority: Option<u8>,
    /// The firmware's process (and every thread it starts) and fake-3pi's serial thread got it.
    pub applied: bool,
    /// Why not, when asked and refused: the OS's words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refused: Option<String>,
}

impl HostScheduling {
    /// Not asked for.
    pub fn normal() -> HostScheduling {
        HostScheduling {
            realtime_priority: None,
            applied: false,
            refused: None,
        }
    }

    /// The warning when the priority was asked for and refused: the run's timing is the
    /// host's normal scheduling, and how to allow it.
    pub fn warning(&self) -> Option<String> {
        let (Some(priority), Some(why)) = (self.realtime_priority, &self.refused) else {
            return None;
        };
        Some(format!(
            "real-time priority {priority} (SCHED_FIFO) refused: {why} — the firmware ran under \
             the host's normal scheduling, whose wake-ups can be milliseconds late on a busy \
             machine (a chip's are not); allow it by running as root, granting CAP_SYS_NICE \
             (setcap cap_sys_nice+ep on hil-runner) or raising `ulimit -r` to {priority}, or \
             pass --realtime-priority off"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flags_default_is_the_default_priority() {
        assert_eq!(
            DEFAULT_REALTIME_PRIORITY_FLAG.parse::<u8>(),
            Ok(DEFAULT_REALTIME_PRIORITY)
        );
    }

    #[test]
    fn only_a_refusal_warns_and_names_the_priority_the_reason_and_the_way_out() {
        assert_eq!(HostScheduling::normal().warning(), None);
        let applied = HostScheduling {
            realtime_priority: Some(10),
            applied: true,
            refused: None,
        };
        assert_eq!(applied.warning(), None);
        let refused = HostScheduling {
            realtime_priority: Some(12),
            applied: false,
            refused: Some("Operation not permitted (os error 1)".into()),
        };
        let w = refused.warning().unwrap();
        assert!(
            w.starts_with("real-time priority 12 (SCHED_FIFO) refused: Operation not permitted"),
            "{w}"
        );
        assert!(
            w.contains("CAP_SYS_NICE")
                && w.contains("ulimit -r` to 12")
                && w.contains("--realtime-priority off"),
            "{w}"
        );
    }
}
