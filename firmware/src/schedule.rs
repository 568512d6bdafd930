//! When the fixed-period tasks fall due: a task that falls more than a period
//! behind skips the missed ticks instead of running them back to back.

use std::time::Duration;

/// Milliseconds from the configuration as a [`Duration`].
pub(crate) fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

/// The deadline of one fixed-period task.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Periodic {
    next: Duration,
    period: Duration,
}

impl Periodic {
    /// A task first due at time zero.
    pub(crate) fn new(period: Duration) -> Periodic {
        Periodic {
            next: Duration::ZERO,
            period,
        }
    }

    /// When the task is next due.
    pub(crate) fn next(&self) -> Duration {
        self.next
    }

    /// Whether the task is due at `now`; if so the deadline moves one period
    /// on, or one period from now when it fell more than a period behind.
    pub(crate) fn take(&mut self, now: Duration) -> bool {
        if now < self.next {
            return false;
        }
        let next = self.next + self.period;
        self.next = if next <= now { now + self.period } else { next };
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_task_skips_missed_ticks() {
        let mut task = Periodic::new(ms(100));
        assert!(task.take(ms(0)));
        assert!(!task.take(ms(99)));
        assert!(task.take(ms(130)));
        assert_eq!(task.next(), ms(200), "on the period grid");
        assert!(task.take(ms(450)));
        assert_eq!(
            task.next(),
            ms(550),
            "a period from now after falling behind"
        );
    }
}
