//! SE(2) exponential and logarithm on planar twists `[v_x, v_y, ω]` (`ALGORITHMS.md` §1.1
//! conventions: `(v_x, v_y)` is the velocity of the body point at the frame origin, along the
//! frame's axes).
//!
//! The estimator works on *displacements*, twist times time (`[m, m, rad]`): the contact
//! constraints `N_m V = 0` are homogeneous in `V`, so the time step cancels and a displacement
//! obeys them exactly as a twist does.
//!
//! Two facts the estimator relies on, with `Ad` = [`Pose2::twist_adjoint`]:
//! - the body displacement between two poses is `ξ = log(T₀⁻¹ T₁)` and `T₁ = T₀ exp(ξ)`;
//! - a body displacement `ξ_b` of `T₀` is the world displacement `ξ_w = Ad(T₀) ξ_b`, and
//!   `T₁ = exp(ξ_w) T₀` (left action): this is how an object twist expressed in the hand frame
//!   moves the object pose.

use sg_geometry::{Pose2, Vector2, Vector3};

/// Below this angle (rad) the series forms of `sin φ / φ` and `(1 − cos φ) / φ` are used.
const SMALL_ANGLE_RAD: f64 = 1e-6;

/// `(sin φ / φ, (1 − cos φ) / φ)`, accurate near zero.
fn sinc_terms(phi: f64) -> (f64, f64) {
    if phi.abs() < SMALL_ANGLE_RAD {
        let phi2 = phi * phi;
        (1.0 - phi2 / 6.0, phi / 2.0 - phi * phi2 / 24.0)
    } else {
        (phi.sin() / phi, (1.0 - phi.cos()) / phi)
    }
}

/// `exp(ξ)`: the pose reached from the identity by moving with constant twist `ξ` for unit time.
#[must_use]
pub fn exp(xi: &Vector3<f64>) -> Pose2 {
    let (a, b) = sinc_terms(xi.z);
    // V(φ) = [[a, −b], [b, a]]
    let translation = Vector2::new(a * xi.x - b * xi.y, b * xi.x + a * xi.y);
    Pose2::new(xi.z, translation)
}

/// `log(T)`: the constant twist that moves the identity to `T` in unit time. The angle is taken
/// in `(−π, π]`, so displacements must turn by less than half a turn.
#[must_use]
pub fn log(pose: &Pose2) -> Vector3<f64> {
    let phi = wrap_angle(pose.theta);
    let (a, b) = sinc_terms(phi);
    // V(φ)⁻¹ = [[a, b], [−b, a]] / (a² + b²)
    let det = a * a + b * b;
    let t = pose.translation;
    Vector3::new((a * t.x + b * t.y) / det, (-b * t.x + a * t.y) / det, phi)
}

/// The body displacement from `from` to `to`: `log(from⁻¹ ∘ to)`, in `from`'s frame.
#[must_use]
pub fn body_displacement(from: &Pose2, to: &Pose2) -> Vector3<f64> {
    log(&from.inverse().compose(to))
}

/// `T` moved by world displacement `xi_world`: `exp(ξ_w) ∘ T`. The angle stays continuous
/// (it is not wrapped), so a pose that turns several times keeps counting.
#[must_use]
pub fn moved_in_world(pose: &Pose2, xi_world: &Vector3<f64>) -> Pose2 {
    exp(xi_world).compose(pose)
}

/// An angle wrapped into `(−π, π]`.
#[must_use]
pub fn wrap_angle(theta: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut wrapped = theta.rem_euclid(two_pi);
    if wrapped > std::f64::consts::PI {
        wrapped -= two_pi;
    }
    wrapped
}

/// A displacement expressed in the frame of `world_from_frame`, in the world: `Ad ξ`.
#[must_use]
pub fn to_world(world_from_frame: &Pose2, xi_in_frame: &Vector3<f64>) -> Vector3<f64> {
    world_from_frame.twist_adjoint() * xi_in_frame
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: &Pose2, b: &Pose2, tol: f64) -> bool {
        wrap_angle(a.theta - b.theta).abs() < tol && (a.translation - b.translation).norm() < tol
    }

    #[test]
    fn a_quarter_turn_about_a_point_is_exact() {
        // Rotation by π/2 about (1, 0): the origin goes to (1, −1).
        let phi = std::f64::consts::FRAC_PI_2;
        let pivot = Vector2::new(1.0, 0.0);
        // v at the origin of a rotation about p: −ω ẑ × p = (ω p_y, −ω p_x).
        let xi = Vector3::new(phi * pivot.y, -phi * pivot.x, phi);
        let moved = exp(&xi);
        assert!((moved.translation - Vector2::new(1.0, -1.0)).norm() < 1e-12);
        assert!((moved.theta - phi).abs() < 1e-15);
    }

    #[test]
    fn tiny_angles_use_the_series() {
        let xi = Vector3::new(0.01, -0.02, 1e-9);
        let back = log(&exp(&xi));
        assert!((back - xi).norm() < 1e-15);
        let pure = exp(&Vector3::new(0.3, 0.4, 0.0));
        assert!((pure.translation - Vector2::new(0.3, 0.4)).norm() < 1e-15);
    }

    #[test]
    fn wrapping_lands_in_the_half_open_interval() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.1) + 0.1).abs() < 1e-15);
        assert!((wrap_angle(std::f64::consts::TAU + 0.2) - 0.2).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn log_inverts_exp(vx in -1.0f64..1.0, vy in -1.0f64..1.0, w in -3.0f64..3.0) {
            let xi = Vector3::new(vx, vy, w);
            prop_assert!((log(&exp(&xi)) - xi).norm() < 1e-9);
        }

        #[test]
        fn body_and_world_displacements_agree(
            t0 in -3.0f64..3.0, x0 in -1.0f64..1.0, y0 in -1.0f64..1.0,
            t1 in -3.0f64..3.0, x1 in -1.0f64..1.0, y1 in -1.0f64..1.0,
        ) {
            let from = Pose2::new(t0, Vector2::new(x0, y0));
            let to = Pose2::new(t1, Vector2::new(x1, y1));
            let body = body_displacement(&from, &to);
            prop_assert!(close(&from.compose(&exp(&body)), &to, 1e-9));
            let world = to_world(&from, &body);
            prop_assert!(close(&moved_in_world(&from, &world), &to, 1e-9));
        }
    }
}
