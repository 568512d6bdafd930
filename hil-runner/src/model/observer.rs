//! The upper layers' window on a run as it goes: a [`StepObserver`] is shown every step the
//! recorder keeps, with the run's events in words that came with it (the timeline's), so the
//! live view can draw without the model importing it.

use crate::model::timeline::RunEvent;
use crate::model::trace::TraceStep;

/// Sees every step of a run as it ends (kept in the trace or not) and every event added:
/// the live view's feed. Called on the run loop's thread; it must be quick, or pace on
/// purpose (the view paces virtual-clock runs to the wall clock).
#[derive(Clone)]
pub struct StepObserver(std::sync::Arc<std::sync::Mutex<SeeStep>>);

/// What a [`StepObserver`] calls: a step and the run's events in words that came with it
/// (the timeline's, [`crate::model::timeline`]).
type SeeStep = dyn FnMut(&TraceStep, &[RunEvent]) + Send;

impl StepObserver {
    pub fn new(f: impl FnMut(&TraceStep, &[RunEvent]) + Send + 'static) -> StepObserver {
        StepObserver(std::sync::Arc::new(std::sync::Mutex::new(f)))
    }

    /// Shows `step` and its `events` to the observer.
    pub fn see(&self, step: &TraceStep, events: &[RunEvent]) {
        if let Ok(mut f) = self.0.lock() {
            f(step, events);
        }
    }
}

impl std::fmt::Debug for StepObserver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("StepObserver")
    }
}
