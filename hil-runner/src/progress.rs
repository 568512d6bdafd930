//! The progress bar: simulated (or elapsed) time against the scenario's
//! duration, on stderr, only when stderr is a terminal (none in CI logs).

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar, or nothing.
pub struct Progress(Option<ProgressBar>);

impl Progress {
    pub fn new(wanted: bool, duration: Duration) -> Progress {
        if !wanted || !std::io::stderr().is_terminal() {
            return Progress(None);
        }
        let bar = ProgressBar::with_draw_target(
            Some(duration.as_millis() as u64),
            ProgressDrawTarget::stderr_with_hz(10),
        );
        bar.set_style(
            ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:40} {msg}")
                .expect("valid template"),
        );
        Progress(Some(bar))
    }

    /// Run time reached `t`.
    pub fn set(&self, t: Duration) {
        if let Some(bar) = &self.0 {
            bar.set_position(t.as_millis() as u64);
            bar.set_message(format!("t = {:.1} s", t.as_secs_f64()));
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}
