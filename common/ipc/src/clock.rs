//! Clocks. Every `stamp_ns` on the wire is `CLOCK_MONOTONIC` in nanoseconds, so stamps from
//! different processes on one machine compare directly.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use iceoryx2_bb_posix::clock::{ClockType, Time};

/// A source of "now" in nanoseconds. Services take a `Clock` so tests can drive time.
pub trait Clock {
    /// Now, in nanoseconds on this clock.
    fn now_ns(&self) -> u64;
}

/// `CLOCK_MONOTONIC`, the clock of every `stamp_ns`.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now_ns(&self) -> u64 {
        monotonic_now_ns()
    }
}

/// `CLOCK_MONOTONIC` now, in nanoseconds. Returns 0 if the clock cannot be read (never on
/// Linux): every age computed from it then looks huge, which fails safe (stale).
pub fn monotonic_now_ns() -> u64 {
    match Time::now_with_clock(ClockType::Monotonic) {
        Ok(t) => t
            .seconds()
            .saturating_mul(1_000_000_000)
            .saturating_add(u64::from(t.nanoseconds())),
        Err(_) => 0,
    }
}

/// Sleeps until `CLOCK_MONOTONIC` reaches `deadline_ns` (absolute time, so a loop built on it
/// does not drift). Sleeps to within `spin_ns` of the deadline, then yields until it passes;
/// returns at once if the deadline has passed.
pub fn sleep_until_ns(deadline_ns: u64, spin_ns: u64) {
    loop {
        let now = monotonic_now_ns();
        if now >= deadline_ns {
            return;
        }
        let left = deadline_ns - now;
        if left > spin_ns {
            std::thread::sleep(Duration::from_nanos(left - spin_ns));
        } else {
            std::thread::yield_now();
        }
    }
}

/// A clock that only moves when told to: for tests.
#[derive(Debug, Default)]
pub struct ManualClock {
    now_ns: AtomicU64,
}

impl ManualClock {
    /// A clock reading `start_ns`.
    pub fn new(start_ns: u64) -> Self {
        Self {
            now_ns: AtomicU64::new(start_ns),
        }
    }

    /// Sets the reading.
    pub fn set_ns(&self, now_ns: u64) {
        self.now_ns.store(now_ns, Ordering::Relaxed);
    }

    /// Moves the reading forward by `dt_ns`.
    pub fn advance_ns(&self, dt_ns: u64) {
        self.now_ns.fetch_add(dt_ns, Ordering::Relaxed);
    }
}

impl Clock for ManualClock {
    fn now_ns(&self) -> u64 {
        self.now_ns.load(Ordering::Relaxed)
    }
}

impl<C: Clock + ?Sized> Clock for &C {
    fn now_ns(&self) -> u64 {
        (**self).now_ns()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_agrees_with_std_elapsed() {
        let start = std::time::Instant::now();
        let a = monotonic_now_ns();
        std::thread::sleep(Duration::from_millis(5));
        let b = monotonic_now_ns();
        let std_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        assert!(a > 0 && b > a);
        // Both read CLOCK_MONOTONIC: b - a can only be shorter than the std interval around it.
        assert!(
            b - a >= 5_000_000 && b - a <= std_ns,
            "{} vs {std_ns}",
            b - a
        );
    }

    #[test]
    fn sleep_until_reaches_its_deadline() {
        let deadline = monotonic_now_ns() + 3_000_000;
        sleep_until_ns(deadline, 100_000);
        assert!(monotonic_now_ns() >= deadline);
    }

    #[test]
    fn manual_clock_moves_only_when_told() {
        let clock = ManualClock::new(10);
        assert_eq!(clock.now_ns(), 10);
        clock.advance_ns(5);
        let by_ref: &dyn Clock = &&clock;
        assert_eq!(by_ref.now_ns(), 15);
        clock.set_ns(100);
        assert_eq!(clock.now_ns(), 100);
    }
}
