//! How a firmware failed, as its producers know it: the process supervisor (it crashed or
//! exited), the hang rule and the ESP-IDF app's link (it hung, never started, spins), the
//! bench. The [`FailureKind`] is what the verdict is drawn from
//! ([`crate::model::verdict::decide`]); the text is what a person reads (`summary.json`'s
//! `firmware_failure`, the console, the report), and never decides anything.

/// How a firmware's run ended badly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// Killed by a signal (SIGSEGV, SIGABRT, …), or its link to the rig broke.
    Crashed,
    /// Alive but silent, spinning, or talking garbage.
    Hung,
    /// Ended by itself with a status (any status: a firmware runs until the rig stops it).
    Exited,
    /// No sign of life within the start-up grace.
    NeverStarted,
}

/// A firmware's failure: its kind and its words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FirmwareFailure {
    pub kind: FailureKind,
    /// What happened, first line first; the firmware's last output may follow.
    pub text: String,
}

impl FirmwareFailure {
    pub fn new(kind: FailureKind, text: impl Into<String>) -> FirmwareFailure {
        FirmwareFailure {
            kind,
            text: text.into(),
        }
    }

    /// The same failure with `more` (its last output) added to the text.
    pub fn with_output(mut self, more: &str) -> FirmwareFailure {
        self.text.push_str(more);
        self
    }
}
