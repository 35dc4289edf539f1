//! The planar task on a 6-DoF arm: the task plane as a rigid transform `base_from_plane`, and
//! the maps between a 3-D tool pose in the robot base and a planar hand pose in the plane
//! (ARCHITECTURE.md §3, "Planar tasks on a 6-DoF arm").
//!
//! Convention: at planar pose `(x, y, θ)` the tool frame is the hand frame lifted into 3-D, i.e.
//! `plane_from_tool = Trans(x, y, 0) · Rot_z(θ)`: tool x and y lie in the plane (the hand's x
//! and y), tool z is the plane normal. A tool pose that is off the plane (a z offset or a tilt)
//! keeps that residual as `hand_from_tool`, so a controller can hold it while it moves in the
//! plane.

use nalgebra::{Isometry3, Matrix3 as M3, Rotation3, Translation3, UnitQuaternion, Vector3 as V3};

use crate::{Pose2, Vector2};

/// A tool pose in the robot base frame as the wire types carry it: position (m) and a unit
/// quaternion `[w, x, y, z]` (scalar first), both `base_from_tool`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolPose {
    /// Tool origin in the base frame (m).
    pub position_m_in_base: [f64; 3],
    /// `base_from_tool` rotation, unit quaternion `[w, x, y, z]`.
    pub orientation_wxyz_in_base: [f64; 4],
}

impl ToolPose {
    /// As an isometry `base_from_tool` (the quaternion is normalized).
    #[must_use]
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.orientation_wxyz_in_base;
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let [px, py, pz] = self.position_m_in_base;
        Isometry3::from_parts(Translation3::new(px, py, pz), q)
    }

    /// From an isometry `base_from_tool`; the quaternion is sign-normalized to `w ≥ 0`.
    #[must_use]
    pub fn from_isometry(base_from_tool: &Isometry3<f64>) -> Self {
        let q = base_from_tool.rotation;
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        let t = base_from_tool.translation.vector;
        Self {
            position_m_in_base: [t.x, t.y, t.z],
            orientation_wxyz_in_base: [s * q.w, s * q.i, s * q.j, s * q.k],
        }
    }
}

/// Why a task plane cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlaneError {
    /// An axis or the origin holds a NaN or an infinity.
    #[error("task plane has a non-finite component")]
    NotFinite,
    /// An axis is not a unit vector within 1e-6.
    #[error("task plane axis is not a unit vector (norm {norm})")]
    NotUnit {
        /// The axis' norm.
        norm: f64,
    },
    /// The axes are not orthogonal within 1e-6.
    #[error("task plane axes are not orthogonal (dot product {dot})")]
    NotOrthogonal {
        /// Their dot product.
        dot: f64,
    },
}

/// The task plane, `base_from_plane`: origin and x, y axes in the robot base; z = x × y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskPlane {
    base_from_plane: Isometry3<f64>,
}

/// Tolerance on unit length and orthogonality of the plane axes.
const AXIS_TOLERANCE: f64 = 1e-6;

impl TaskPlane {
    /// The plane with the given origin and axes, all in the robot base frame.
    ///
    /// # Errors
    ///
    /// [`PlaneError`] when a number is not finite, an axis is not unit or the axes are not
    /// orthogonal (within 1e-6).
    pub fn from_axes(
        origin_in_base_m: [f64; 3],
        x_axis_in_base: [f64; 3],
        y_axis_in_base: [f64; 3],
    ) -> Result<Self, PlaneError> {
        let all = origin_in_base_m
            .iter()
            .chain(&x_axis_in_base)
            .chain(&y_axis_in_base);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(PlaneError::NotFinite);
        }
        let x = V3::from(x_axis_in_base);
        let y = V3::from(y_axis_in_base);
        for axis in [x, y] {
            if (axis.norm() - 1.0).abs() > AXIS_TOLERANCE {
                return Err(PlaneError::NotUnit { norm: axis.norm() });
            }
        }
        if x.dot(&y).abs() > AXIS_TOLERANCE {
            return Err(PlaneError::NotOrthogonal { dot: x.dot(&y) });
        }
        // Re-orthonormalize so the rotation is exact.
        let x = x.normalize();
        let y = (y - x * x.dot(&y)).normalize();
        let z = x.cross(&y);
        let rotation = Rotation3::from_matrix_unchecked(M3::from_columns(&[x, y, z]));
        let o = origin_in_base_m;
        Ok(Self {
            base_from_plane: Isometry3::from_parts(
                Translation3::new(o[0], o[1], o[2]),
                UnitQuaternion::from_rotation_matrix(&rotation),
            ),
        })
    }

    /// The plane `z = 0` of the base frame itself (the simulator's own 3-D world).
    #[must_use]
    pub fn identity() -> Self {
        Self {
            base_from_plane: Isometry3::identity(),
        }
    }

    /// `base_from_plane`.
    #[must_use]
    pub fn base_from_plane(&self) -> &Isometry3<f64> {
        &self.base_from_plane
    }

    /// The planar hand pose `plane_from_hand` of a tool pose, and the residual `hand_from_tool`
    /// (identity for a tool exactly in the plane). θ is the heading of the tool x axis projected
    /// into the plane.
    #[must_use]
    pub fn project(&self, base_from_tool: &Isometry3<f64>) -> (Pose2, Isometry3<f64>) {
        let plane_from_tool = self.base_from_plane.inverse() * base_from_tool;
        let t = plane_from_tool.translation.vector;
        let x_axis = plane_from_tool.rotation * V3::x();
        let theta = x_axis.y.atan2(x_axis.x);
        let hand = Pose2::new(theta, Vector2::new(t.x, t.y));
        let hand_from_tool = lift_in_plane(&hand).inverse() * plane_from_tool;
        (hand, hand_from_tool)
    }

    /// The tool pose `base_from_tool` of planar hand pose `plane_from_hand`, with the
    /// out-of-plane residual `hand_from_tool` (pass the identity for a tool in the plane).
    #[must_use]
    pub fn lift(&self, plane_from_hand: &Pose2, hand_from_tool: &Isometry3<f64>) -> Isometry3<f64> {
        self.base_from_plane * lift_in_plane(plane_from_hand) * hand_from_tool
    }

    /// A vector given in the base frame, in plane coordinates.
    #[must_use]
    pub fn vector_in_plane(&self, v_in_base: [f64; 3]) -> [f64; 3] {
        let v = self.base_from_plane.rotation.inverse() * V3::from(v_in_base);
        [v.x, v.y, v.z]
    }

    /// A vector given in plane coordinates, in the base frame.
    #[must_use]
    pub fn vector_in_base(&self, v_in_plane: [f64; 3]) -> [f64; 3] {
        let v = self.base_from_plane.rotation * V3::from(v_in_plane);
        [v.x, v.y, v.z]
    }
}

/// `plane_from_tool` of a tool exactly in the plane at `plane_from_hand`.
fn lift_in_plane(plane_from_hand: &Pose2) -> Isometry3<f64> {
    let t = plane_from_hand.translation;
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, 0.0),
        UnitQuaternion::from_axis_angle(&V3::z_axis(), plane_from_hand.theta),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn upright() -> TaskPlane {
        TaskPlane::from_axes([0.5, 0.0, 0.02], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]).expect("plane")
    }

    #[test]
    fn lift_then_project_is_the_identity() {
        let plane = upright();
        let hand = Pose2::new(0.3, Vector2::new(0.01, 0.1));
        let tool = plane.lift(&hand, &Isometry3::identity());
        // Plane y is base z: the hand 0.1 m up the plane sits at base z = 0.02 + 0.1.
        let t = tool.translation.vector;
        assert!((t.x - 0.51).abs() < 1e-12 && t.y.abs() < 1e-12 && (t.z - 0.12).abs() < 1e-12);
        let (back, residual) = plane.project(&tool);
        assert!((back.theta - 0.3).abs() < 1e-12);
        assert!((back.translation - hand.translation).norm() < 1e-12);
        assert!(residual.translation.vector.norm() < 1e-12 && residual.rotation.angle() < 1e-9);
    }

    #[test]
    fn an_off_plane_residual_is_kept() {
        let plane = upright();
        let hand_from_tool = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.003),
            UnitQuaternion::from_axis_angle(&V3::x_axis(), 0.02),
        );
        let hand = Pose2::new(-0.2, Vector2::new(0.0, 0.05));
        let tool = plane.lift(&hand, &hand_from_tool);
        let (back, residual) = plane.project(&tool);
        assert!((back.theta + 0.2).abs() < 1e-9);
        assert!((residual.translation.vector.z - 0.003).abs() < 1e-12);
        assert!((residual.rotation.angle() - 0.02).abs() < 1e-9);
    }

    #[test]
    fn tool_pose_round_trip_keeps_w_non_negative() {
        let iso = Isometry3::from_parts(
            Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_axis_angle(&V3::y_axis(), 3.0),
        );
        let pose = ToolPose::from_isometry(&iso);
        assert!(pose.orientation_wxyz_in_base[0] >= 0.0);
        let back = pose.to_isometry();
        assert!((back.rotation.angle_to(&iso.rotation)).abs() < 1e-12);
    }

    #[test]
    fn bad_axes_are_rejected() {
        assert!(matches!(
            TaskPlane::from_axes([0.0; 3], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            Err(PlaneError::NotOrthogonal { .. })
        ));
        assert!(matches!(
            TaskPlane::from_axes([0.0; 3], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            Err(PlaneError::NotUnit { .. })
        ));
        assert!(matches!(
            TaskPlane::from_axes([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            Err(PlaneError::NotFinite)
        ));
    }
}
