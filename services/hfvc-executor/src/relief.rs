//! The reaction to a wrench over its limit (ARCHITECTURE §4: "a wrench over the limit is
//! relieved … before the position is held — never frozen while pressing"), pure and
//! allocation-free.
//!
//! Holding position while pressing keeps pressing: a position-controlled arm that stops where
//! it is keeps the fingertip's compliance (and the contact) loaded, so a 42 N push stays 42 N.
//! Relief moves the hand the way the force it applies would push it back — every planar axis
//! compliant toward zero wrench, a pure damper `v = −w / D` with the setup's translation and
//! rotation damping — capped at `executor.relief` speeds, until every measured component is
//! below `release_fraction` of its limit; then it holds position.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::Vector3;
use sg_config::RobotSetup;
use sg_msgs::FtSample;

use crate::safety::SafetyLimits;

/// The relief settings of a setup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relief {
    /// Translation damping `D_t` (N·s/m): `v = −f / D_t`.
    damping_n_s_per_m: f64,
    /// Rotation damping `D_r` (N·m·s/rad): `ω = −τ / D_r`.
    damping_n_m_s_per_rad: f64,
    /// Speed caps (m/s, rad/s).
    max_speed_m_per_s: f64,
    max_angular_speed_rad_per_s: f64,
    /// "Well below the limit": relief ends below this fraction of every limit.
    release_fraction: f64,
}

/// How a measured wrench stands against the limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WrenchLevel {
    /// Some component exceeds its limit.
    Over,
    /// Within the limits, but some component is above the release fraction.
    Loaded,
    /// Every component is below the release fraction of its limit.
    Released,
}

impl Relief {
    /// The relief of `setup`: `executor.relief` and the force gains' damping.
    #[must_use]
    pub fn of_setup(setup: &RobotSetup) -> Self {
        let e = &setup.executor;
        Self {
            damping_n_s_per_m: e.force.translation.damping_n_s_per_m,
            damping_n_m_s_per_rad: e.force.rotation.damping_n_m_s_per_rad,
            max_speed_m_per_s: e.relief.max_speed_m_per_s,
            max_angular_speed_rad_per_s: e.relief.max_angular_speed_rad_per_s,
            release_fraction: e.relief.release_fraction,
        }
    }

    /// Where the measured tool-frame wrench of `ft` stands against `limits`.
    #[must_use]
    pub fn level(&self, ft: &FtSample, limits: &SafetyLimits) -> WrenchLevel {
        let pairs = ft
            .force_n_in_tool
            .iter()
            .zip(limits.max_force_in_tool_n.iter())
            .chain(
                ft.torque_n_m_in_tool
                    .iter()
                    .zip(limits.max_torque_in_tool_n_m.iter()),
            );
        let mut level = WrenchLevel::Released;
        for (value, limit) in pairs {
            // A NaN is never "within": it counts as over.
            if value.abs().partial_cmp(limit).is_none_or(|o| o.is_gt()) {
                return WrenchLevel::Over;
            }
            if value.abs() > self.release_fraction * limit {
                level = WrenchLevel::Loaded;
            }
        }
        level
    }

    /// The relieving body twist `[vx, vy, ω]` (hand frame; m/s, rad/s) for the measured wrench
    /// `[fx, fy, τ]` the robot applies (hand frame; N, N·m): against it, damped, capped.
    #[must_use]
    pub fn twist(&self, wrench_in_hand: &Vector3<f64>) -> Vector3<f64> {
        let mut v = Vector3::new(
            -wrench_in_hand.x / self.damping_n_s_per_m,
            -wrench_in_hand.y / self.damping_n_s_per_m,
            -wrench_in_hand.z / self.damping_n_m_s_per_rad,
        );
        let speed = v.x.hypot(v.y);
        if speed > self.max_speed_m_per_s {
            let k = self.max_speed_m_per_s / speed;
            v.x *= k;
            v.y *= k;
        }
        v.z =
            v.z.max(-self.max_angular_speed_rad_per_s)
                .min(self.max_angular_speed_rad_per_s);
        if v.iter().all(|c| c.is_finite()) {
            v
        } else {
            Vector3::zeros()
        }
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;
    use crate::testutil::{ft_sample, setup};

    #[test]
    fn the_twist_points_against_the_force_damped_and_capped() {
        let setup = setup(); // D_t 200 N·s/m, D_r 0.5 N·m·s/rad, caps 0.05 m/s, 0.5 rad/s
        let relief = Relief::of_setup(&setup);
        // 4 N down (the robot presses on -y): up at 4/200 = 0.02 m/s, under the cap.
        let v = relief.twist(&Vector3::new(0.0, -4.0, 0.0));
        assert!((v - Vector3::new(0.0, 0.02, 0.0)).norm() < 1e-15, "{v}");
        // 42 N at 45°: 0.21 m/s capped to 0.05 m/s along the same direction.
        let f = 42.0 * std::f64::consts::FRAC_1_SQRT_2;
        let v = relief.twist(&Vector3::new(f, f, 0.0));
        assert!((v.x.hypot(v.y) - 0.05).abs() < 1e-15);
        assert!((v.x - v.y).abs() < 1e-15 && v.x < 0.0);
        // A torque turns against itself: 0.1 N·m / 0.5 = 0.2 rad/s; 1 N·m capped at 0.5.
        assert!((relief.twist(&Vector3::new(0.0, 0.0, 0.1)).z + 0.2).abs() < 1e-15);
        assert_eq!(relief.twist(&Vector3::new(0.0, 0.0, 1.0)).z, -0.5);
        assert_eq!(
            relief.twist(&Vector3::new(f64::NAN, 0.0, 0.0)),
            Vector3::zeros()
        );
    }

    #[test]
    fn the_level_compares_every_component_with_its_limit() {
        let setup = setup(); // 40 N, 2 N·m; release below 50 %
        let limits = SafetyLimits::of_setup(&setup);
        let relief = Relief::of_setup(&setup);
        let mut ft = ft_sample(1, 0);
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Released);
        ft.force_n_in_tool = [0.0, -20.0, 0.0];
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Released, "at 50 %");
        ft.force_n_in_tool = [0.0, -20.001, 0.0];
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Loaded);
        ft.force_n_in_tool = [0.0, -40.0, 0.0];
        assert_eq!(
            relief.level(&ft, &limits),
            WrenchLevel::Loaded,
            "at the limit"
        );
        ft.force_n_in_tool = [0.0, -40.001, 0.0];
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Over);
        ft.force_n_in_tool = [0.0; 3];
        ft.torque_n_m_in_tool = [0.0, 0.0, 2.5];
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Over);
        ft.torque_n_m_in_tool = [0.0, 0.0, f64::NAN];
        assert_eq!(relief.level(&ft, &limits), WrenchLevel::Over);
    }
}
