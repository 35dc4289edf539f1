//! SE(2) poses and their twist adjoints (`ALGORITHMS.md` §1.1).

use nalgebra::{Matrix3, Rotation2, Vector2};

/// A rigid transform in the plane, `a_from_b`: maps coordinates in frame B to coordinates in
/// frame A. `rotation` is the angle of B's x-axis in A (radians, counter-clockwise) and
/// `translation` the position of B's origin in A (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// Angle of the child frame's x-axis in the parent frame (rad, counter-clockwise).
    pub theta: f64,
    /// Position of the child frame's origin in the parent frame (m).
    pub translation: Vector2<f64>,
}

impl Pose2 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self::new(0.0, Vector2::zeros())
    }

    /// `a_from_b` with B's x-axis at `theta` (rad) and B's origin at `translation` (m), both in A.
    pub fn new(theta: f64, translation: Vector2<f64>) -> Self {
        Self { theta, translation }
    }

    /// The rotation part as a 2×2 rotation.
    pub fn rotation(&self) -> Rotation2<f64> {
        Rotation2::new(self.theta)
    }

    /// `b_from_a`, the inverse transform.
    pub fn inverse(&self) -> Self {
        let r_inv = self.rotation().inverse();
        Self::new(-self.theta, -(r_inv * self.translation))
    }

    /// `a_from_c = self ∘ b_from_c`.
    pub fn compose(&self, b_from_c: &Pose2) -> Self {
        Self::new(
            self.theta + b_from_c.theta,
            self.rotation() * b_from_c.translation + self.translation,
        )
    }

    /// Maps a point given in the child frame into the parent frame.
    pub fn transform_point(&self, p_child: &Vector2<f64>) -> Vector2<f64> {
        self.rotation() * p_child + self.translation
    }

    /// Rotates a direction given in the child frame into the parent frame.
    pub fn transform_vector(&self, v_child: &Vector2<f64>) -> Vector2<f64> {
        self.rotation() * v_child
    }

    /// The SE(2) twist adjoint `Ad(R, p)` of `ALGORITHMS.md` §1.1:
    ///
    /// ```text
    /// Ad(R, p) = [[R11, R12,  p_y],
    ///             [R21, R22, -p_x],
    ///             [ 0 ,  0 ,   1 ]]
    /// ```
    ///
    /// For `world_from_hand` this is `Ad_WH`: a wrench row expressed in W acts on a twist
    /// expressed in H as `row · Ad_WH`.
    pub fn twist_adjoint(&self) -> Matrix3<f64> {
        let r = self.rotation();
        let m = r.matrix();
        let p = self.translation;
        Matrix3::new(
            m[(0, 0)],
            m[(0, 1)],
            p.y,
            m[(1, 0)],
            m[(1, 1)],
            -p.x,
            0.0,
            0.0,
            1.0,
        )
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.theta.is_finite() && self.translation.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>) -> bool {
        (a - b).amax() < 1e-12
    }

    #[test]
    fn adjoint_of_a_pure_translation_matches_the_spec() {
        let world_from_hand = Pose2::new(0.0, Vector2::new(0.0, 0.0435));
        let expected = Matrix3::new(1.0, 0.0, 0.0435, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert!(close(&world_from_hand.twist_adjoint(), &expected));
    }

    proptest! {
        #[test]
        fn inverse_adjoint_is_the_inverse_matrix(
            theta in -4.0f64..4.0, x in -1.0f64..1.0, y in -1.0f64..1.0
        ) {
            let a_from_b = Pose2::new(theta, Vector2::new(x, y));
            let product = a_from_b.twist_adjoint() * a_from_b.inverse().twist_adjoint();
            prop_assert!(close(&product, &Matrix3::identity()));
        }

        #[test]
        fn compose_then_inverse_round_trips(
            t1 in -4.0f64..4.0, x1 in -1.0f64..1.0, y1 in -1.0f64..1.0,
            t2 in -4.0f64..4.0, x2 in -1.0f64..1.0, y2 in -1.0f64..1.0,
            px in -1.0f64..1.0, py in -1.0f64..1.0,
        ) {
            let a_from_b = Pose2::new(t1, Vector2::new(x1, y1));
            let b_from_c = Pose2::new(t2, Vector2::new(x2, y2));
            let a_from_c = a_from_b.compose(&b_from_c);
            let p_c = Vector2::new(px, py);
            let direct = a_from_c.transform_point(&p_c);
            let stepwise = a_from_b.transform_point(&b_from_c.transform_point(&p_c));
            prop_assert!((direct - stepwise).amax() < 1e-12);
            let back = a_from_c.inverse().transform_point(&direct);
            prop_assert!((back - p_c).amax() < 1e-12);
            // Adjoints compose like the transforms.
            let lhs = a_from_c.twist_adjoint();
            let rhs = a_from_b.twist_adjoint() * b_from_c.twist_adjoint();
            prop_assert!(close(&lhs, &rhs));
        }
    }
}
