//! Action intake (ARCHITECTURE §3 "The executor uses the newest action that is still valid"):
//! the newest sample wins, a sample that fails `validate()` is rejected and counted (and the
//! previous one is not used, `HoldReason::ActionRejected`), a valid one is used while
//! `now < stamp_ns + valid_for_ns`, never extrapolated past its horizon.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use sg_msgs::{HfvcAction, MAX_MODE_LEN};

use crate::admittance::AxisFrame;

/// What the intake holds for the current tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActionStatus<'a> {
    /// No sample has arrived yet.
    NoAction,
    /// The newest sample failed `validate()`.
    Rejected,
    /// The newest sample is valid and within its horizon.
    Valid(&'a HfvcAction),
    /// The newest sample is valid but its horizon has passed.
    Expired(&'a HfvcAction),
}

/// What [`ActionIntake::offer`] did with a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Offered {
    /// The same sample as last time (same `seq` and `stamp_ns`): nothing changes.
    AlreadySeen,
    /// A new valid sample: it is now the action.
    Accepted,
    /// A new sample that failed `validate()`: counted, and no action is used until a valid one
    /// arrives.
    Rejected,
}

/// Newest-wins intake of `HfvcAction` samples.
#[derive(Debug, Clone, Default)]
pub struct ActionIntake {
    newest_seen: Option<(u64, u64)>,
    newest_valid: Option<HfvcAction>,
    newest_rejected: bool,
    rejected_count: u64,
}

impl ActionIntake {
    /// An intake that has seen nothing.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes `action` as the newest sample unless it is the one seen last (a sample is
    /// identified by `seq` and `stamp_ns`, so a restarted planner counting from 1 again is
    /// still new).
    pub fn offer(&mut self, action: &HfvcAction) -> Offered {
        let id = (action.seq, action.stamp_ns);
        if self.newest_seen == Some(id) {
            return Offered::AlreadySeen;
        }
        self.newest_seen = Some(id);
        if action.validate().is_ok() {
            self.newest_valid = Some(*action);
            self.newest_rejected = false;
            Offered::Accepted
        } else {
            self.newest_rejected = true;
            self.rejected_count = self.rejected_count.saturating_add(1);
            Offered::Rejected
        }
    }

    /// The action to use at `now_ns`.
    #[must_use]
    pub fn status(&self, now_ns: u64) -> ActionStatus<'_> {
        if self.newest_rejected {
            return ActionStatus::Rejected;
        }
        match &self.newest_valid {
            None => ActionStatus::NoAction,
            Some(a) if now_ns < a.stamp_ns.saturating_add(a.valid_for_ns) => ActionStatus::Valid(a),
            Some(a) => ActionStatus::Expired(a),
        }
    }

    /// Samples rejected by `validate()` since start.
    #[must_use]
    pub fn rejected_count(&self) -> u64 {
        self.rejected_count
    }

    /// Whether a valid sample has ever arrived.
    #[must_use]
    pub fn has_valid(&self) -> bool {
        self.newest_valid.is_some()
    }
}

/// The part of an action that defines the admittance's axes: a change resets the axis state to
/// continuity; equal content with a new `seq`, stamp or set-point keeps it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionContent {
    /// `R_a`, the split and `L`.
    pub frame: AxisFrame,
    mode: [u8; MAX_MODE_LEN],
    mode_len: u8,
}

impl ActionContent {
    /// The content of a validated action (`None` for an action whose frame is malformed).
    #[must_use]
    pub fn of(action: &HfvcAction) -> Option<Self> {
        Some(Self {
            frame: AxisFrame::from_action(action)?,
            mode: action.mode,
            mode_len: action.mode_len,
        })
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;
    use crate::testutil::velocity_action;

    #[test]
    fn newest_wins_and_a_rejection_blocks_the_previous_action() {
        let mut intake = ActionIntake::new();
        assert_eq!(intake.status(0), ActionStatus::NoAction);
        let mut a = velocity_action();
        a.stamp_ns = 1_000;
        a.valid_for_ns = 500;
        assert_eq!(intake.offer(&a), Offered::Accepted);
        assert_eq!(intake.offer(&a), Offered::AlreadySeen);
        assert!(matches!(intake.status(1_499), ActionStatus::Valid(_)));
        assert!(matches!(intake.status(1_500), ActionStatus::Expired(_)));

        let mut bad = a;
        bad.seq += 1;
        bad.w_av[0] = f64::NAN;
        assert_eq!(intake.offer(&bad), Offered::Rejected);
        assert_eq!(intake.offer(&bad), Offered::AlreadySeen);
        assert_eq!(intake.status(1_100), ActionStatus::Rejected);
        assert_eq!(intake.rejected_count(), 1);

        let mut good = a;
        good.seq += 2;
        assert_eq!(intake.offer(&good), Offered::Accepted);
        assert!(matches!(intake.status(1_100), ActionStatus::Valid(x) if x.seq == good.seq));
    }

    #[test]
    fn content_ignores_set_points_and_stamps() {
        let a = velocity_action();
        let mut b = a;
        b.seq += 7;
        b.stamp_ns += 99;
        b.w_av[0] *= 2.0;
        assert_eq!(ActionContent::of(&a), ActionContent::of(&b));
        b.characteristic_length_m = 0.2;
        assert_ne!(ActionContent::of(&a), ActionContent::of(&b));
    }
}
