//! The shutdown schedule of one process (ros2 launch's `sigterm_timeout` / `sigkill_timeout`,
//! RUNTIME.md §C.5, §E "Ctrl-C"): SIGINT, then SIGTERM if it is still running after the grace
//! period, then SIGKILL after another. Processes are stopped one after the other, in reverse
//! start order (planner, executor, estimator, driver), so the executor holds and sends its Stop
//! while the driver still runs. Pure: the caller keeps time.

use std::time::Duration;

/// A signal of the schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT: what Ctrl-C would send; every service shuts down cleanly on it.
    Int,
    /// SIGTERM: the same flag in our services; for processes that ignore SIGINT.
    Term,
    /// SIGKILL.
    Kill,
}

impl Signal {
    /// The name `kill(1)` takes (`kill -INT`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Signal::Int => "INT",
            Signal::Term => "TERM",
            Signal::Kill => "KILL",
        }
    }
}

/// The grace periods of the schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Escalation {
    /// Wait after SIGINT before SIGTERM.
    pub sigterm_after: Duration,
    /// Wait after SIGTERM before SIGKILL.
    pub sigkill_after: Duration,
}

impl Default for Escalation {
    /// 5 s and 5 s.
    fn default() -> Self {
        Self::uniform(Duration::from_secs(5))
    }
}

impl Escalation {
    /// The same grace period for both steps.
    #[must_use]
    pub fn uniform(grace: Duration) -> Self {
        Self {
            sigterm_after: grace,
            sigkill_after: grace,
        }
    }

    /// The signals due at `elapsed` since the stop began, given how many were already sent
    /// (0 at the start): `Some` exactly once per step, in order INT, TERM, KILL.
    #[must_use]
    pub fn due(&self, elapsed: Duration, sent: usize) -> Option<Signal> {
        let term_at = self.sigterm_after;
        let kill_at = self.sigterm_after.saturating_add(self.sigkill_after);
        match sent {
            0 => Some(Signal::Int),
            1 if elapsed >= term_at => Some(Signal::Term),
            2 if elapsed >= kill_at => Some(Signal::Kill),
            _ => None,
        }
    }

    /// Longest a stop can take before SIGKILL is sent.
    #[must_use]
    pub fn worst_case(&self) -> Duration {
        self.sigterm_after.saturating_add(self.sigkill_after)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn int_then_term_after_five_seconds_then_kill_after_five_more() {
        let e = Escalation::default();
        let s = Duration::from_secs;
        assert_eq!(e.due(s(0), 0), Some(Signal::Int));
        assert_eq!(e.due(s(1), 1), None);
        assert_eq!(e.due(Duration::from_millis(4999), 1), None);
        assert_eq!(e.due(s(5), 1), Some(Signal::Term));
        assert_eq!(e.due(s(9), 2), None);
        assert_eq!(e.due(s(10), 2), Some(Signal::Kill));
        assert_eq!(e.due(s(100), 3), None);
        assert_eq!(e.worst_case(), s(10));
        assert_eq!(Signal::Term.name(), "TERM");
    }
}
