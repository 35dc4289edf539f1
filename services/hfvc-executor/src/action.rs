//! Action intake (ARCHITECTURE §3 "The executor uses the newest action that is still valid"):
//! the newest sample wins; a sample that fails a check is rejected, counted with its reason
//! (and the previous one is not used, `HoldReason::ActionRejected`); a valid one is used while
//! `now < stamp_ns + valid_for_ns`, never extrapolated past its horizon.
//!
//! The checks, in order: `validate()` (finite numbers, a sane `L`, an orthonormal `R_a`, …);
//! the stamp not in the future by more than [`MAX_FUTURE_STAMP_NS`] (an action stamped an hour
//! ahead would otherwise never expire); the force set-points within the wrench limits (an
//! action asking for 100 N with a 40 N limit can only end in a wrench-limit fault).

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::Vector3;
use sg_msgs::{HfvcAction, MAX_MODE_LEN, MsgError};

use crate::admittance::AxisFrame;

/// How far in the future (by the executor's clock) an action's stamp may lie (ns): 5 ms.
///
/// Actions are stamped with the estimate they were planned from, which carries an arm state's
/// stamp, so on one clock they are never in the future; the tolerance covers a driver and an
/// executor reading `CLOCK_MONOTONIC` a few ticks apart, nothing more.
pub const MAX_FUTURE_STAMP_NS: u64 = 5_000_000;

/// What the intake holds for the current tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActionStatus<'a> {
    /// No sample has arrived yet.
    NoAction,
    /// The newest sample was rejected.
    Rejected,
    /// The newest sample is valid and within its horizon.
    Valid(&'a HfvcAction),
    /// The newest sample is valid but its horizon has passed.
    Expired(&'a HfvcAction),
}

/// Why an action was rejected.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Rejection {
    /// It fails `HfvcAction::validate`.
    #[error("invalid: {0}")]
    Invalid(MsgError),
    /// Its stamp lies further in the future than [`MAX_FUTURE_STAMP_NS`].
    #[error(
        "stamped {:.3} s in the future (stamp_ns {stamp_ns}, now {now_ns}); at most {:.3} s is accepted",
        ahead_s(*stamp_ns, *now_ns),
        MAX_FUTURE_STAMP_NS as f64 * 1e-9
    )]
    StampedInFuture {
        /// The action's stamp.
        stamp_ns: u64,
        /// The executor's clock when it arrived.
        now_ns: u64,
    },
    /// A force set-point, mapped to the hand frame, exceeds the wrench limit of its axis.
    #[error(
        "its force set-points ask for {axis} = {set_point:.3}, beyond the limit {limit:.3}          (limits.max_force_in_tool_n / max_torque_in_tool_n_m)"
    )]
    ForceBeyondLimit {
        /// `f_x`, `f_y` (N) or `τ` (N·m), in the hand frame.
        axis: &'static str,
        /// The set-point's component on that axis.
        set_point: f64,
        /// The axis' limit.
        limit: f64,
    },
}

fn ahead_s(stamp_ns: u64, now_ns: u64) -> f64 {
    stamp_ns.saturating_sub(now_ns) as f64 * 1e-9
}

/// What [`ActionIntake::offer`] did with a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Offered {
    /// The same sample as last time (same `seq` and `stamp_ns`): nothing changes.
    AlreadySeen,
    /// A new valid sample: it is now the action.
    Accepted,
    /// A new sample that failed a check: counted, and no action is used until a valid one
    /// arrives.
    Rejected(Rejection),
}

/// The wrench limits a force set-point must respect, in the hand frame (the tool frame's in-plane
/// axes: x, y and the torque about the plane normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetPointLimits {
    /// `|f_x|`, `|f_y|` limits (N).
    pub max_force_n: [f64; 2],
    /// `|τ|` limit (N·m).
    pub max_torque_n_m: f64,
}

/// Newest-wins intake of `HfvcAction` samples.
#[derive(Debug, Clone)]
pub struct ActionIntake {
    limits: SetPointLimits,
    newest_seen: Option<(u64, u64)>,
    newest_valid: Option<HfvcAction>,
    newest_rejected: bool,
    rejected_count: u64,
}

impl ActionIntake {
    /// An intake that has seen nothing, checking set-points against `limits`.
    #[must_use]
    pub fn new(limits: SetPointLimits) -> Self {
        Self {
            limits,
            newest_seen: None,
            newest_valid: None,
            newest_rejected: false,
            rejected_count: 0,
        }
    }

    /// Takes `action`, arrived at `now_ns`, as the newest sample unless it is the one seen last
    /// (a sample is identified by `seq` and `stamp_ns`, so a restarted planner counting from 1
    /// again is still new).
    pub fn offer(&mut self, action: &HfvcAction, now_ns: u64) -> Offered {
        let id = (action.seq, action.stamp_ns);
        if self.newest_seen == Some(id) {
            return Offered::AlreadySeen;
        }
        self.newest_seen = Some(id);
        match self.check(action, now_ns) {
            Ok(()) => {
                self.newest_valid = Some(*action);
                self.newest_rejected = false;
                Offered::Accepted
            }
            Err(why) => {
                self.newest_rejected = true;
                self.rejected_count = self.rejected_count.saturating_add(1);
                Offered::Rejected(why)
            }
        }
    }

    /// The checks of the module docs, in order.
    fn check(&self, action: &HfvcAction, now_ns: u64) -> Result<(), Rejection> {
        action.validate().map_err(Rejection::Invalid)?;
        if action.stamp_ns > now_ns.saturating_add(MAX_FUTURE_STAMP_NS) {
            return Err(Rejection::StampedInFuture {
                stamp_ns: action.stamp_ns,
                now_ns,
            });
        }
        // validate() passed: the frame exists.
        let Some(frame) = AxisFrame::from_action(action) else {
            return Err(Rejection::Invalid(MsgError::AxisCount {
                n_af: action.n_af,
                n_av: action.n_av,
            }));
        };
        let [e0, e1, _] = action.eta_af;
        let scaled: Vector3<f64> = frame.wrench_of_force_set_points(e0, e1);
        let l = frame.lever_arm_m();
        let [fx_max, fy_max] = self.limits.max_force_n;
        for (axis, set_point, limit) in [
            ("f_x", scaled.x, fx_max),
            ("f_y", scaled.y, fy_max),
            ("τ", scaled.z * l, self.limits.max_torque_n_m),
        ] {
            if set_point.abs() > limit {
                return Err(Rejection::ForceBeyondLimit {
                    axis,
                    set_point,
                    limit,
                });
            }
        }
        Ok(())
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

    /// Samples rejected since start.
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

    fn intake() -> ActionIntake {
        ActionIntake::new(SetPointLimits {
            max_force_n: [40.0, 30.0],
            max_torque_n_m: 2.0,
        })
    }

    #[test]
    fn newest_wins_and_a_rejection_blocks_the_previous_action() {
        let mut intake = intake();
        assert_eq!(intake.status(0), ActionStatus::NoAction);
        let mut a = velocity_action();
        a.stamp_ns = 1_000;
        a.valid_for_ns = 500;
        assert_eq!(intake.offer(&a, 1_000), Offered::Accepted);
        assert_eq!(intake.offer(&a, 1_000), Offered::AlreadySeen);
        assert!(matches!(intake.status(1_499), ActionStatus::Valid(_)));
        assert!(matches!(intake.status(1_500), ActionStatus::Expired(_)));

        let mut bad = a;
        bad.seq += 1;
        bad.w_av[0] = f64::NAN;
        assert!(matches!(
            intake.offer(&bad, 1_000),
            Offered::Rejected(Rejection::Invalid(MsgError::NotFinite {
                field: "w_av",
                ..
            }))
        ));
        assert_eq!(intake.offer(&bad, 1_000), Offered::AlreadySeen);
        assert_eq!(intake.status(1_100), ActionStatus::Rejected);
        assert_eq!(intake.rejected_count(), 1);

        let mut good = a;
        good.seq += 2;
        assert_eq!(intake.offer(&good, 1_000), Offered::Accepted);
        assert!(matches!(intake.status(1_100), ActionStatus::Valid(x) if x.seq == good.seq));
    }

    #[test]
    fn an_action_stamped_in_the_future_is_rejected_beyond_the_tolerance() {
        let now = 10_000_000_000;
        let mut intake = intake();
        let mut a = velocity_action();
        a.stamp_ns = now + MAX_FUTURE_STAMP_NS;
        assert_eq!(intake.offer(&a, now), Offered::Accepted, "at the tolerance");
        a.seq += 1;
        a.stamp_ns = now + MAX_FUTURE_STAMP_NS + 1;
        assert_eq!(
            intake.offer(&a, now),
            Offered::Rejected(Rejection::StampedInFuture {
                stamp_ns: now + MAX_FUTURE_STAMP_NS + 1,
                now_ns: now
            })
        );
        // An hour ahead with a 10 ms horizon (what defeated the horizon before).
        a.seq += 1;
        a.stamp_ns = now + 3_600_000_000_000;
        a.valid_for_ns = 10_000_000;
        let Offered::Rejected(why) = intake.offer(&a, now) else {
            panic!("an hour ahead must be rejected");
        };
        assert_eq!(
            why.to_string(),
            "stamped 3600.000 s in the future (stamp_ns 3610000000000, now 10000000000); at \
             most 0.005 s is accepted"
        );
        assert_eq!(intake.rejected_count(), 2);
        assert_eq!(intake.status(now), ActionStatus::Rejected);
    }

    #[test]
    fn force_set_points_beyond_the_wrench_limits_are_rejected() {
        let mut intake = intake();
        // R_a = I, n_af = 1: η is f_x directly.
        let mut a = velocity_action();
        a.eta_af = [-40.0, 0.0, 0.0];
        assert_eq!(intake.offer(&a, 0), Offered::Accepted, "at the limit");
        a.seq += 1;
        a.eta_af = [-100.0, 0.0, 0.0];
        assert_eq!(
            intake.offer(&a, 0),
            Offered::Rejected(Rejection::ForceBeyondLimit {
                axis: "f_x",
                set_point: -100.0,
                limit: 40.0
            })
        );
        // A torque set-point is τ/L in the scaled coordinates: 15 N·(0.15 m) = 2.25 N·m.
        let mut t = velocity_action();
        t.seq = 10;
        t.r_a = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        t.eta_af = [15.0, 0.0, 0.0];
        let Offered::Rejected(Rejection::ForceBeyondLimit {
            axis, set_point, ..
        }) = intake.offer(&t, 0)
        else {
            panic!("2.25 N·m is beyond 2 N·m");
        };
        assert_eq!(axis, "τ");
        assert!((set_point - 2.25).abs() < 1e-12);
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
