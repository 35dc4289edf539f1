//! Optional fusion of an external object pose measurement (a camera, a motion-capture system),
//! off unless `--measurement-topic` names a topic.
//!
//! A complementary blend: the contact kinematics carry the high-frequency motion, the
//! measurement removes the slow drift. Each *new* measurement sample (a new `seq` or stamp)
//! pulls the estimate part of the way towards it,
//!
//! ```text
//! x ← x + k (x_m − x),   y ← y + k (y_m − y),   θ ← θ + k wrap(θ_m − θ)
//! ```
//!
//! with the blend gain `k` in `(0, 1]` (`k = 1` replaces the estimate). At a measurement rate
//! `f` this is a first-order low-pass on the drift with time constant about `1 / (k f)`. The
//! measurement is applied when it arrives, without compensating its latency: keep `k f`
//! small against the motion's bandwidth.

use sg_geometry::{Pose2, Vector2};

use crate::se2::wrap_angle;

/// Default blend gain per measurement.
pub const DEFAULT_BLEND_GAIN: f64 = 0.1;

/// Why a blend gain is rejected.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("measurement blend gain must be in (0, 1], got {0}")]
pub struct GainError(pub f64);

/// The complementary blend of one measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blend {
    gain: f64,
}

impl Blend {
    /// A blend with gain `gain` in `(0, 1]`.
    ///
    /// # Errors
    /// [`GainError`] for a gain outside `(0, 1]` or not finite.
    pub fn new(gain: f64) -> Result<Self, GainError> {
        if gain.is_finite() && gain > 0.0 && gain <= 1.0 {
            Ok(Self { gain })
        } else {
            Err(GainError(gain))
        }
    }

    /// The gain.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// `estimate` pulled towards `measured`.
    #[must_use]
    pub fn apply(&self, estimate: &Pose2, measured: &Pose2) -> Pose2 {
        let k = self.gain;
        let dt = measured.translation - estimate.translation;
        Pose2::new(
            estimate.theta + k * wrap_angle(measured.theta - estimate.theta),
            estimate.translation + Vector2::new(k * dt.x, k * dt.y),
        )
    }
}

impl Default for Blend {
    fn default() -> Self {
        Self {
            gain: DEFAULT_BLEND_GAIN,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_blends_converge_geometrically() {
        let blend = Blend::new(0.5).expect("valid");
        let truth = Pose2::new(0.2, Vector2::new(0.01, 0.05));
        let mut estimate = Pose2::new(0.0, Vector2::new(0.0, 0.05));
        for _ in 0..10 {
            estimate = blend.apply(&estimate, &truth);
        }
        // (1 − 0.5)^10 of the initial error is left.
        assert!((estimate.theta - 0.2).abs() < 0.2 / 1000.0);
        assert!((estimate.translation - truth.translation).norm() < 0.01 / 1000.0);
    }

    #[test]
    fn the_angle_takes_the_short_way() {
        let blend = Blend::new(1.0).expect("valid");
        let out = blend.apply(
            &Pose2::new(3.1, Vector2::zeros()),
            &Pose2::new(-3.1, Vector2::zeros()),
        );
        // From 3.1 forward by 2π − 6.2 ≈ 0.083 rad, not back by 6.2.
        assert!((out.theta - (3.1 + std::f64::consts::TAU - 6.2)).abs() < 1e-12);
    }

    #[test]
    fn bad_gains_are_rejected() {
        for gain in [0.0, -0.1, 1.5, f64::NAN] {
            assert!(Blend::new(gain).is_err(), "{gain}");
        }
    }
}
