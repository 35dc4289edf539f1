//! Between the arm's 6-D world and the planar law (ARCHITECTURE §3 "Planar tasks on a 6-DoF
//! arm"): the measured hand pose and wrench in the task plane, the target integrated from the
//! *measured* pose (RUNTIME §B.2 step 6), and the command increment the limits bound.
//!
//! The tool frame is the hand frame lifted into 3-D (tool z = plane normal); what is left over
//! (an out-of-plane offset or tilt) is the residual `hand_from_tool`. The executor captures it
//! when armed and lifts every target with it, so the out-of-plane axes are held.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::{Isometry3, Vector3};
use sg_geometry::{Pose2, TaskPlane, ToolPose, Vector2};
use sg_msgs::{ArmState, FtSample};

/// The measured tool pose of an arm state (`base_from_tool`).
#[must_use]
pub fn tool_pose_of(arm: &ArmState) -> ToolPose {
    ToolPose {
        position_m_in_base: arm.position_m_in_base,
        orientation_wxyz_in_base: arm.orientation_wxyz_in_base,
    }
}

/// The measured planar state of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarMeasurement {
    /// `base_from_tool`, measured.
    pub base_from_tool: Isometry3<f64>,
    /// `plane_from_hand = (x, y, θ)`: the tool pose projected into the task plane.
    pub plane_from_hand: Pose2,
    /// The out-of-plane residual `hand_from_tool` of this measurement.
    pub hand_from_tool: Isometry3<f64>,
    /// Measured wrench `[fx, fy, τz]` in the hand frame (N, N·m): the force the robot applies
    /// on the environment, the sign of `η_af`.
    pub wrench_in_hand: Vector3<f64>,
}

impl PlanarMeasurement {
    /// Projects a validated arm state and FT sample into the plane.
    ///
    /// The FT wrench is in the *current* tool frame, so it is moved into the hand frame through
    /// this measurement's own residual: `f_h = R f_t`, `τ_h = R τ_t + p × f_h` with
    /// `(R, p) = hand_from_tool` (identity in the simulator).
    #[must_use]
    pub fn new(plane: &TaskPlane, arm: &ArmState, ft: &FtSample) -> Self {
        let base_from_tool = tool_pose_of(arm).to_isometry();
        let (plane_from_hand, hand_from_tool) = plane.project(&base_from_tool);
        let rotation = hand_from_tool.rotation;
        let force_in_hand = rotation * Vector3::from(ft.force_n_in_tool);
        let torque_in_hand = rotation * Vector3::from(ft.torque_n_m_in_tool)
            + hand_from_tool.translation.vector.cross(&force_in_hand);
        Self {
            base_from_tool,
            plane_from_hand,
            hand_from_tool,
            wrench_in_hand: Vector3::new(force_in_hand.x, force_in_hand.y, torque_in_hand.z),
        }
    }
}

/// The hand pose advanced by body twist `[vx, vy, ω]` (hand frame) over `dt_s`, from `from`:
/// `p += R(θ)·[vx, vy]·dt`, `θ += ω·dt` (the authors' first-order update, RUNTIME §B.2 step 6).
#[must_use]
pub fn advance(from: &Pose2, body_twist: &Vector3<f64>, dt_s: f64) -> Pose2 {
    let step_in_plane = from.transform_vector(&Vector2::new(body_twist.x, body_twist.y)) * dt_s;
    Pose2::new(
        from.theta + body_twist.z * dt_s,
        from.translation + step_in_plane,
    )
}

/// How far a command moves the tool from the measured pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Increment {
    /// Distance between the target and the measured tool origin (m).
    pub translation_m: f64,
    /// Rotation angle between the target and the measured tool orientation (rad).
    pub rotation_rad: f64,
}

impl Increment {
    /// The increment from `measured` to `target` (both `base_from_tool`).
    #[must_use]
    pub fn between(measured: &Isometry3<f64>, target: &Isometry3<f64>) -> Self {
        Self {
            translation_m: (target.translation.vector - measured.translation.vector).norm(),
            rotation_rad: measured.rotation.angle_to(&target.rotation),
        }
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn advancing_moves_along_the_hand_axes() {
        let from = Pose2::new(std::f64::consts::FRAC_PI_2, Vector2::new(1.0, 2.0));
        let to = advance(&from, &Vector3::new(0.5, 0.0, 2.0), 0.01);
        // Hand x points along plane y at θ = 90°.
        assert!((to.translation - Vector2::new(1.0, 2.005)).norm() < 1e-15);
        assert!((to.theta - (std::f64::consts::FRAC_PI_2 + 0.02)).abs() < 1e-15);
    }

    #[test]
    fn the_wrench_turns_with_an_in_plane_residual_free_tool() {
        // Upright plane: plane x = base x, plane y = base z; tool at θ = 0.
        let plane =
            TaskPlane::from_axes([0.5, 0.0, 0.02], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]).expect("ok");
        let tool = plane.lift(
            &Pose2::new(0.0, Vector2::new(0.0, 0.1)),
            &Isometry3::identity(),
        );
        let pose = ToolPose::from_isometry(&tool);
        let arm = crate::testutil::arm_state_at(&pose, 1, 0);
        let mut ft = crate::testutil::ft_sample(1, 0);
        ft.force_n_in_tool = [1.0, 2.0, 3.0];
        ft.torque_n_m_in_tool = [0.1, 0.2, 0.3];
        let m = PlanarMeasurement::new(&plane, &arm, &ft);
        assert!((m.wrench_in_hand - Vector3::new(1.0, 2.0, 0.3)).norm() < 1e-12);
        assert!(m.plane_from_hand.theta.abs() < 1e-12);
        assert!((m.plane_from_hand.translation.y - 0.1).abs() < 1e-12);
    }

    #[test]
    fn increments_measure_distance_and_angle() {
        let a = Isometry3::identity();
        let b = Isometry3::from_parts(
            Translation3::new(0.003, 0.004, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.02),
        );
        let inc = Increment::between(&a, &b);
        assert!((inc.translation_m - 0.005).abs() < 1e-15);
        assert!((inc.rotation_rad - 0.02).abs() < 1e-12);
    }
}
