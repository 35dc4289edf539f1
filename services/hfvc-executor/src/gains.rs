//! Admittance gains in the action's scaled coordinates (ARCHITECTURE §4, RUNTIME §B.2 "for
//! rotation, scale stiffness by L, damping by L and inertia by L²").
//!
//! The planner's `R_a` mixes translation and rotation in the scaled space `ṽ = [vx, vy, L·ω]`,
//! `w̃ = [fx, fy, τ/L]` (`HfvcAction::characteristic_length_m`). For the mass-damper law to be
//! consistent there, the rotation gains are mapped into the same space:
//!
//! ```text
//! M_s = diag(M_t, M_t, I_r/L²)     D_s = diag(D_t, D_t, D_r/L²)     K_s = diag(K_t, K_t, K_r/L²)
//! k_i = (k_i,t, k_i,t, k_i,r)      limit = (lim_t, lim_t, lim_r/L)
//! ```
//!
//! so that a steady torque error `τ_e` still turns the hand at `τ_e / D_r` whatever `L` is.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::Vector3;
use sg_config::Executor;

/// Diagonal admittance gains in scaled coordinates, one entry per hand-frame axis
/// `[x, y, L·θ]`. Built per action content (cheap, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaledGains {
    /// Virtual mass `M_s` (kg; the rotation entry is `I_r / L²`).
    pub inertia: Vector3<f64>,
    /// Virtual damping `D_s` (N·s/m; the rotation entry is `D_r / L²`).
    pub damping: Vector3<f64>,
    /// Virtual stiffness `K_s` (N/m; the rotation entry is `K_r / L²`).
    pub stiffness: Vector3<f64>,
    /// Integral gain on the force error (1/s).
    pub integral_gain_per_s: Vector3<f64>,
    /// Clamp on each hand-frame integral component (N; the rotation entry is `lim_r / L`).
    pub integral_limit: Vector3<f64>,
}

impl ScaledGains {
    /// The executor gains of the setup in the scaled coordinates of lever arm `lever_arm_m`
    /// (the action's characteristic length, m, > 0).
    #[must_use]
    pub fn new(gains: &Executor, lever_arm_m: f64) -> Self {
        let t = &gains.force.translation;
        let r = gains.force.rotation.scaled_by_lever_arm(lever_arm_m);
        Self {
            inertia: Vector3::new(t.inertia_kg, t.inertia_kg, r.inertia_kg),
            damping: Vector3::new(
                t.damping_n_s_per_m,
                t.damping_n_s_per_m,
                r.damping_n_s_per_m,
            ),
            stiffness: Vector3::new(
                t.stiffness_n_per_m,
                t.stiffness_n_per_m,
                r.stiffness_n_per_m,
            ),
            integral_gain_per_s: Vector3::new(
                t.integral_gain_per_s,
                t.integral_gain_per_s,
                r.integral_gain_per_s,
            ),
            integral_limit: Vector3::new(
                t.integral_limit_n,
                t.integral_limit_n,
                r.integral_limit_n,
            ),
        }
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;

    #[test]
    fn rotation_entries_are_scaled_by_the_lever_arm() {
        let gains = Executor::default();
        let l = 0.15;
        let s = ScaledGains::new(&gains, l);
        let rot = &gains.force.rotation;
        assert_eq!(s.inertia.x, gains.force.translation.inertia_kg);
        assert!((s.inertia.z - rot.inertia_kg_m2 / (l * l)).abs() < 1e-15);
        assert!((s.damping.z - rot.damping_n_m_s_per_rad / (l * l)).abs() < 1e-12);
        assert!((s.integral_limit.z - rot.integral_limit_n_m / l).abs() < 1e-15);
    }
}
