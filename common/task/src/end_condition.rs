//! When a stage is over: [`EndCondition`], judged on the object and hand poses of the
//! estimates (never on wall-clock time: `elapsed_s` is measured on the estimates' stamps, so it
//! works with the lockstep simulator's simulated clock).

use serde::{Deserialize, Serialize};
use sg_config::check;
use sg_geometry::compact;

use crate::error::Invalid;

/// A stage's end condition, one key of an inline table, e.g. `end = { object_rotated_rad =
/// 0.35 }`.
///
/// *Relative* conditions count from the pose at the stage's start; *absolute* ones compare
/// with a world angle and are met once the angle has reached the target coming from the side
/// the stage started on (so a planner restarted in the middle of a stage still stops at the
/// right place). Angles are unwrapped: they accumulate the change between estimates, so
/// rotations beyond ±π are measured correctly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum EndCondition {
    /// The object has turned by this much since the stage started, counter-clockwise positive
    /// (rad, relative, ≠ 0): met once the turn reaches it in its sign's direction.
    ObjectRotatedRad(f64),
    /// The object's world angle has reached this value (rad, absolute).
    ObjectAngleRad(f64),
    /// The object frame's origin has moved this far (straight-line distance) since the stage
    /// started (m, relative, > 0).
    ObjectMovedM(f64),
    /// The hand has turned by this much since the stage started (rad, relative, ≠ 0).
    HandRotatedRad(f64),
    /// The hand's world angle has reached this value (rad, absolute).
    HandAngleRad(f64),
    /// This much estimate time has passed since the stage started (s, > 0).
    ElapsedS(f64),
}

impl EndCondition {
    /// The key as written in the file.
    pub fn key(&self) -> &'static str {
        match self {
            Self::ObjectRotatedRad(_) => "object_rotated_rad",
            Self::ObjectAngleRad(_) => "object_angle_rad",
            Self::ObjectMovedM(_) => "object_moved_m",
            Self::HandRotatedRad(_) => "hand_rotated_rad",
            Self::HandAngleRad(_) => "hand_angle_rad",
            Self::ElapsedS(_) => "elapsed_s",
        }
    }

    /// The target value.
    pub fn value(&self) -> f64 {
        match *self {
            Self::ObjectRotatedRad(v)
            | Self::ObjectAngleRad(v)
            | Self::ObjectMovedM(v)
            | Self::HandRotatedRad(v)
            | Self::HandAngleRad(v)
            | Self::ElapsedS(v) => v,
        }
    }

    pub(crate) fn validate(&self, prefix: &str) -> Result<(), Invalid> {
        let field = format!("{prefix}.{}", self.key());
        let v = self.value();
        match self {
            Self::ObjectRotatedRad(_) | Self::HandRotatedRad(_) => {
                check::finite(&field, v)?;
                if v == 0.0 {
                    return Err(Invalid::new(
                        field,
                        compact(v),
                        "a rotation to reach must not be zero (its sign gives the direction)",
                    ));
                }
            }
            Self::ObjectMovedM(_) | Self::ElapsedS(_) => check::positive(&field, v)?,
            Self::ObjectAngleRad(_) | Self::HandAngleRad(_) => check::finite(&field, v)?,
        }
        Ok(())
    }
}

/// Whether `progress` has reached `target` when moving away from zero in `target`'s direction.
pub(crate) fn reached_signed(progress: f64, target: f64) -> bool {
    if target >= 0.0 {
        progress >= target
    } else {
        progress <= target
    }
}

/// Whether `angle` has reached `target` coming from `start`'s side (met at once when they are
/// equal).
pub(crate) fn reached_from(start: f64, angle: f64, target: f64) -> bool {
    if start <= target {
        angle >= target
    } else {
        angle <= target
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_and_absolute_targets() {
        assert!(!reached_signed(0.2, 0.3));
        assert!(reached_signed(0.3, 0.3));
        assert!(!reached_signed(-0.2, -0.3));
        assert!(reached_signed(-0.31, -0.3));
        assert!(!reached_signed(0.5, -0.3));
        assert!(reached_from(0.0, 0.31, 0.3));
        assert!(!reached_from(0.0, 0.29, 0.3));
        assert!(reached_from(0.0, -0.8, -0.785));
        assert!(!reached_from(0.0, -0.7, -0.785));
        assert!(reached_from(0.3, 0.3, 0.3));
    }

    #[test]
    fn zero_and_negative_targets_are_rejected_by_name() {
        let bad = [
            EndCondition::ObjectRotatedRad(0.0),
            EndCondition::HandRotatedRad(0.0),
            EndCondition::ObjectMovedM(-0.01),
            EndCondition::ElapsedS(0.0),
            EndCondition::ObjectAngleRad(f64::NAN),
        ];
        for c in bad {
            let err = c.validate("stages[2].end").expect_err("invalid");
            assert_eq!(err.field, format!("stages[2].end.{}", c.key()));
        }
        assert!(EndCondition::ObjectAngleRad(0.0).validate("e").is_ok());
        assert!(EndCondition::ObjectRotatedRad(-0.3).validate("e").is_ok());
    }
}
