//! Sane physical ranges of the inputs that describe a planar shared-grasp problem: positions,
//! hand sizes, friction coefficients, masses, gravity, forces and speeds.
//!
//! None of these is a law of physics. They are the envelope of anything a table-top arm can
//! meet, wide enough never to refuse a real setup and narrow enough that a typo (mm written as
//! m, a stray exponent: `y_m = 1e308`, `radius_m = 9.2e18`) is refused where it is written,
//! naming its field, instead of becoming an object that falls for metres in the simulator or an
//! overflow deep in the mechanics. Every input that carries one of these quantities (a scene
//! file, a simulator world, a task) is checked against the same constant here, next to the
//! characteristic length's range ([`crate::scaling`]).

/// Largest accepted |coordinate| of any point or pose (m): contact points, polygon vertices,
/// environment segment ends, palm ends, initial and expected poses, in whatever frame the
/// file writes them. A UR5e reaches 0.85 m; 10 m holds any table-top workspace with room to
/// spare, and keeps products of coordinates (moments, cross products) far from overflow.
pub const MAX_COORDINATE_M: f64 = 10.0;

/// Largest accepted hand dimension (m): a finger's radius, a palm's length. A hand is smaller
/// than the arm that carries it; a metre-wide "finger" is a unit error.
pub const MAX_HAND_SIZE_M: f64 = 1.0;

/// Largest accepted Coulomb friction coefficient (dimensionless). Rubber on rough surfaces
/// measures below about 2; 10 is generous, and beyond it a friction cone's edges are within
/// 6° of the contact plane, so every mode but sliding looks alike.
pub const MAX_FRICTION_COEFFICIENT: f64 = 10.0;

/// Largest accepted object mass (kg): beyond any manipulator's payload (a UR5e carries 5 kg).
pub const MAX_MASS_KG: f64 = 1000.0;

/// Largest accepted gravitational acceleration (m/s²): ten times the Earth's, enough for a
/// deliberately heavy simulation; more is a typo.
pub const MAX_GRAVITY_M_PER_S2: f64 = 100.0;

/// Largest accepted nominal force magnitude `K` of a force-controlled action (N): the arm's
/// force limits are tens of newtons; 10 kN is far past any of them.
pub const MAX_FORCE_MAGNITUDE_N: f64 = 1e4;

/// Largest accepted goal speed of a body in a task (m/s): faster than any arm moves a grasped
/// object (a UR5e's tool tops out near 1 m/s).
pub const MAX_SPEED_M_PER_S: f64 = 10.0;

/// Largest accepted goal angular speed of a body in a task (rad/s): 16 turns a second. It is
/// also the speed up to which a goal row stays inside the planner's velocity box (1000 scaled
/// m/s) for every accepted characteristic length (≤ 10 m).
pub const MAX_ANGULAR_SPEED_RAD_PER_S: f64 = 100.0;

/// Whether every component of `point` is finite and within ±[`MAX_COORDINATE_M`].
#[must_use]
pub fn is_within_workspace(point: &[f64]) -> bool {
    point.iter().all(|x| x.abs() <= MAX_COORDINATE_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_workspace_is_a_closed_box_without_non_finite_points() {
        assert!(is_within_workspace(&[10.0, -10.0]));
        assert!(is_within_workspace(&[]));
        assert!(!is_within_workspace(&[0.0, 10.000001]));
        assert!(!is_within_workspace(&[0.0, 1e308]));
        assert!(!is_within_workspace(&[f64::NAN, 0.0]));
        assert!(!is_within_workspace(&[f64::NEG_INFINITY]));
    }

    #[test]
    fn the_angular_bound_fits_the_planner_box_at_the_longest_length() {
        let box_scaled_m_per_s = 1e3;
        assert!(
            MAX_ANGULAR_SPEED_RAD_PER_S * crate::MAX_CHARACTERISTIC_LENGTH_M <= box_scaled_m_per_s
        );
        assert!(MAX_SPEED_M_PER_S <= box_scaled_m_per_s);
    }
}
