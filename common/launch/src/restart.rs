//! Restart policy of the non-motion processes (planner, estimator): restart after a failure
//! with an exponential backoff, give up after too many failures in a sliding window (dora's
//! restart policy with backoff and window; RUNTIME.md §E "Process crash"). Motion processes
//! (driver, executor) are never restarted: re-arming motion is the operator's decision.
//!
//! Pure: times are durations since the launch started, passed in by the caller.

use std::time::Duration;

/// When a process that exited on its own is started again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RestartPolicy {
    /// Never: its exit ends the run.
    Never,
    /// After a failure (non-zero exit status, a signal, or not ready in time).
    OnFailure {
        /// Delay before the first restart; doubled after each failure, up to `max_backoff`.
        initial_backoff: Duration,
        /// Longest delay.
        max_backoff: Duration,
        /// Failures allowed within `window`; one more ends the run.
        max_failures: usize,
        /// The sliding window of `max_failures`.
        window: Duration,
    },
}

impl RestartPolicy {
    /// The planner's and the estimator's policy: first restart after 0.2 s, doubling to 5 s,
    /// at most 5 failures in 60 s.
    #[must_use]
    pub fn restartable() -> Self {
        RestartPolicy::OnFailure {
            initial_backoff: Duration::from_millis(200),
            max_backoff: Duration::from_secs(5),
            max_failures: 5,
            window: Duration::from_secs(60),
        }
    }
}

/// What to do after a process exited.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Start it again after this delay.
    RestartAfter(Duration),
    /// A clean exit (status 0) of a restartable process: leave it stopped, the run goes on.
    LeaveStopped,
    /// End the run: a motion process exited, or the restart budget is spent.
    EndRun(EndCause),
}

/// Why an exit ends the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndCause {
    /// The process is never restarted.
    NotRestartable,
    /// More than `max_failures` failures within the window.
    TooManyFailures {
        /// Failures counted in the window, this one included.
        failures: usize,
    },
}

/// One process's failure history under its policy.
#[derive(Debug, Clone)]
pub struct RestartTracker {
    policy: RestartPolicy,
    /// Times of the failures still inside the window (since launch start).
    failures: Vec<Duration>,
    /// Consecutive failures since the last start that became ready (drives the backoff).
    consecutive: u32,
    restarts: usize,
}

impl RestartTracker {
    /// A tracker with no failures.
    #[must_use]
    pub fn new(policy: RestartPolicy) -> Self {
        Self {
            policy,
            failures: Vec::new(),
            consecutive: 0,
            restarts: 0,
        }
    }

    /// Restarts decided so far.
    #[must_use]
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    /// The process became ready: the backoff starts from the beginning again.
    pub fn on_ready(&mut self) {
        self.consecutive = 0;
    }

    /// The process exited (`failed`: not a clean status 0) at `now`.
    pub fn on_exit(&mut self, now: Duration, failed: bool) -> Decision {
        let RestartPolicy::OnFailure {
            initial_backoff,
            max_backoff,
            max_failures,
            window,
        } = self.policy
        else {
            return Decision::EndRun(EndCause::NotRestartable);
        };
        if !failed {
            return Decision::LeaveStopped;
        }
        self.failures.retain(|t| now.saturating_sub(*t) < window);
        self.failures.push(now);
        if self.failures.len() > max_failures {
            return Decision::EndRun(EndCause::TooManyFailures {
                failures: self.failures.len(),
            });
        }
        let factor = 1u32 << self.consecutive.min(16);
        self.consecutive = self.consecutive.saturating_add(1);
        self.restarts += 1;
        Decision::RestartAfter(initial_backoff.saturating_mul(factor).min(max_backoff))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const fn s(secs: u64) -> Duration {
        Duration::from_secs(secs)
    }

    #[test]
    fn motion_processes_end_the_run() {
        let mut t = RestartTracker::new(RestartPolicy::Never);
        assert_eq!(
            t.on_exit(s(1), true),
            Decision::EndRun(EndCause::NotRestartable)
        );
        assert_eq!(
            t.on_exit(s(1), false),
            Decision::EndRun(EndCause::NotRestartable)
        );
    }

    #[test]
    fn backoff_doubles_to_its_cap_and_resets_when_ready() {
        let mut t = RestartTracker::new(RestartPolicy::OnFailure {
            initial_backoff: Duration::from_millis(200),
            max_backoff: Duration::from_millis(700),
            max_failures: 10,
            window: s(60),
        });
        let ms = |n| Decision::RestartAfter(Duration::from_millis(n));
        assert_eq!(t.on_exit(s(1), true), ms(200));
        assert_eq!(t.on_exit(s(2), true), ms(400));
        assert_eq!(t.on_exit(s(3), true), ms(700));
        assert_eq!(t.on_exit(s(4), true), ms(700));
        t.on_ready();
        assert_eq!(t.on_exit(s(5), true), ms(200));
        assert_eq!(t.restarts(), 5);
    }

    #[test]
    fn too_many_failures_in_the_window_end_the_run() {
        let mut t = RestartTracker::new(RestartPolicy::OnFailure {
            initial_backoff: Duration::from_millis(10),
            max_backoff: s(1),
            max_failures: 2,
            window: s(10),
        });
        assert!(matches!(t.on_exit(s(0), true), Decision::RestartAfter(_)));
        assert!(matches!(t.on_exit(s(5), true), Decision::RestartAfter(_)));
        assert_eq!(
            t.on_exit(s(9), true),
            Decision::EndRun(EndCause::TooManyFailures { failures: 3 })
        );
        // Failures older than the window are forgotten.
        let mut t = RestartTracker::new(RestartPolicy::OnFailure {
            initial_backoff: Duration::from_millis(10),
            max_backoff: s(1),
            max_failures: 2,
            window: s(10),
        });
        for k in 0..10 {
            assert!(matches!(
                t.on_exit(s(6 * k), true),
                Decision::RestartAfter(_)
            ));
        }
    }

    #[test]
    fn a_clean_exit_is_left_alone() {
        let mut t = RestartTracker::new(RestartPolicy::restartable());
        assert_eq!(t.on_exit(s(1), false), Decision::LeaveStopped);
        assert_eq!(t.restarts(), 0);
    }
}
