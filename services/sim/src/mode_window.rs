//! The mode that actually happened, per contact, classified over a short window of ticks.
//!
//! One tick is too short (ARCHITECTURE.md §5): the convex relaxation lifts a sliding contact off
//! by `μ·slip` per step and interior-point forces are never exactly zero, so letters taken from
//! a single step flicker. Each contact keeps the samples of its last [`WINDOW_TICKS`] ticks,
//! keyed by its [`ContactFeature`] so the window survives contacts appearing, disappearing and
//! being reordered.
//!
//! Rules, in order, for a contact whose gap after the step is `gap`:
//! 1. `s` if `gap > SEPARATION_GAP_M`, or if the window-mean normal force is below
//!    [`ZERO_NORMAL_FORCE_N`] while the window-mean normal velocity opens faster than
//!    [`SLIP_VELOCITY_TOL_M_S`] and `gap > 0`;
//! 2. `l` / `r` if the window-mean slip velocity along the left tangent `ẑ × n` of the object
//!    relative to the other body is above `+SLIP_VELOCITY_TOL_M_S` / below its negative
//!    (sg-mechanics' convention, `common/mechanics/src/mode.rs`);
//! 3. `f` otherwise.

use std::collections::{BTreeMap, VecDeque};

use sg_msgs::ModeLetter;

use crate::contact::ContactFeature;

/// Ticks in the classification window (20 ms at 500 Hz).
pub const WINDOW_TICKS: usize = 10;

/// A gap above this is separation (m). The relaxation's lift-off of a sliding contact is
/// `μ·|slip per step|`: 2e-5 m for μ = 1 at 10 mm/s and 2 ms steps, well below; a pivot
/// lifting a corner at 10 mm/s passes it in 5 ticks.
pub const SEPARATION_GAP_M: f64 = 1e-4;

/// Slip (and opening) speeds below this count as zero (m/s): 0.2 mm/s, far above the drift
/// of a sticking contact (interior-point rounding, ~1e-9 m per step) and below the slowest
/// slides the tasks command (~10 mm/s).
pub const SLIP_VELOCITY_TOL_M_S: f64 = 2e-4;

/// A normal force below this is no force (N): a millinewton, above the solver's
/// complementarity rounding and far below any load in the tasks.
pub const ZERO_NORMAL_FORCE_N: f64 = 1e-3;

/// What one contact did on one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickSample {
    /// Velocity of the object point relative to the other body along `ẑ × n` (m/s).
    pub slip_velocity_m_s: f64,
    /// The same along `n` (m/s): negative closes, positive opens.
    pub normal_velocity_m_s: f64,
    /// Normal force on the object (N).
    pub normal_force_n: f64,
}

/// The windowed verdict on one contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The mode letter.
    pub letter: ModeLetter,
    /// The window-mean slip velocity (m/s).
    pub mean_slip_velocity_m_s: f64,
}

/// Per-contact samples of the last [`WINDOW_TICKS`] ticks.
#[derive(Debug, Clone, Default)]
pub struct ModeWindow {
    history: BTreeMap<ContactFeature, VecDeque<(u64, TickSample)>>,
}

impl ModeWindow {
    /// An empty window.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records the samples of tick `tick` and forgets those that left the window.
    pub fn record(&mut self, tick: u64, samples: &[(ContactFeature, TickSample)]) {
        for (feature, sample) in samples {
            self.history
                .entry(*feature)
                .or_default()
                .push_back((tick, *sample));
        }
        let oldest_kept = tick.saturating_sub(WINDOW_TICKS as u64 - 1);
        self.history.retain(|_, samples| {
            while samples.front().is_some_and(|(t, _)| *t < oldest_kept) {
                samples.pop_front();
            }
            !samples.is_empty()
        });
    }

    /// The letter of `feature` with gap `gap_m` after the latest step.
    pub fn classify(&self, feature: &ContactFeature, gap_m: f64) -> Verdict {
        let (mut slip, mut normal_velocity, mut force) = (0.0, 0.0, 0.0);
        let samples = self.history.get(feature);
        let count = samples.map_or(0, VecDeque::len);
        if let Some(samples) = samples {
            for (_, s) in samples {
                slip += s.slip_velocity_m_s;
                normal_velocity += s.normal_velocity_m_s;
                force += s.normal_force_n;
            }
        }
        if count > 0 {
            let n = count as f64;
            slip /= n;
            normal_velocity /= n;
            force /= n;
        }
        let opening = count > 0
            && force < ZERO_NORMAL_FORCE_N
            && normal_velocity > SLIP_VELOCITY_TOL_M_S
            && gap_m > 0.0;
        let letter = if gap_m > SEPARATION_GAP_M || opening {
            ModeLetter::Separating
        } else if slip > SLIP_VELOCITY_TOL_M_S {
            ModeLetter::SlidingLeft
        } else if slip < -SLIP_VELOCITY_TOL_M_S {
            ModeLetter::SlidingRight
        } else {
            ModeLetter::Fixed
        };
        Verdict {
            letter,
            mean_slip_velocity_m_s: slip,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: ContactFeature = ContactFeature::FingerOnEdge { edge: 2 };
    const B: ContactFeature = ContactFeature::VertexOnSegment {
        segment: 0,
        vertex: 1,
    };

    fn sample(slip: f64, normal: f64, force: f64) -> TickSample {
        TickSample {
            slip_velocity_m_s: slip,
            normal_velocity_m_s: normal,
            normal_force_n: force,
        }
    }

    #[test]
    fn one_odd_tick_does_not_flip_the_letter() {
        let mut w = ModeWindow::new();
        for tick in 0..9 {
            w.record(tick, &[(A, sample(0.0, 0.0, 5.0))]);
        }
        // One tick slipping at 1 mm/s: the window mean is 0.1 mm/s, below the 0.2 mm/s tolerance.
        w.record(9, &[(A, sample(1e-3, 0.0, 5.0))]);
        let v = w.classify(&A, 0.0);
        assert_eq!(v.letter, ModeLetter::Fixed);
        assert!((v.mean_slip_velocity_m_s - 1e-4).abs() < 1e-15);
        // Sustained: once the window is full of it, the letter is l (positive = left).
        for tick in 10..20 {
            w.record(tick, &[(A, sample(1e-3, 0.0, 5.0))]);
        }
        assert_eq!(w.classify(&A, 0.0).letter, ModeLetter::SlidingLeft);
        for tick in 20..30 {
            w.record(tick, &[(A, sample(-1e-3, 0.0, 5.0))]);
        }
        assert_eq!(w.classify(&A, 0.0).letter, ModeLetter::SlidingRight);
    }

    #[test]
    fn a_gap_or_an_unloaded_opening_contact_separates() {
        let mut w = ModeWindow::new();
        w.record(
            0,
            &[(A, sample(0.0, 0.0, 5.0)), (B, sample(0.0, 0.01, 0.0))],
        );
        assert_eq!(w.classify(&A, 2e-4).letter, ModeLetter::Separating);
        assert_eq!(w.classify(&A, 5e-5).letter, ModeLetter::Fixed);
        // B: no force, opening at 10 mm/s, 2e-5 m open: separating before the gap rule.
        assert_eq!(w.classify(&B, 2e-5).letter, ModeLetter::Separating);
        // An unloaded contact that is not opening is sticking, not separating.
        w.record(1, &[(B, sample(0.0, -0.01, 0.0))]);
        assert_eq!(w.classify(&B, 2e-5).letter, ModeLetter::Fixed);
    }

    #[test]
    fn old_samples_leave_the_window_and_absent_contacts_are_forgotten() {
        let mut w = ModeWindow::new();
        w.record(0, &[(B, sample(1.0, 0.0, 1.0))]);
        for tick in 1..10 {
            w.record(tick, &[(A, sample(0.0, 0.0, 1.0))]);
        }
        // Tick 0 is still in the window of tick 9.
        assert_eq!(w.classify(&B, 0.0).letter, ModeLetter::SlidingLeft);
        w.record(10, &[(A, sample(0.0, 0.0, 1.0))]);
        assert!(!w.history.contains_key(&B));
        assert_eq!(w.history[&A].len(), WINDOW_TICKS);
        assert_eq!(w.classify(&B, 0.0).letter, ModeLetter::Fixed);
    }
}
