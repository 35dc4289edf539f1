//! Shared by the estimator's integration tests: the Fig. 7 task built in code, the setup's
//! task plane, arm states at planar hand poses, actions with given letters.

#![allow(dead_code)] // each test file uses part of it

use nalgebra::Isometry3;
use sg_geometry::{Pose2, TaskPlane, ToolPose, Vector2};
use sg_msgs::{ArmState, DriverStatus, HfvcAction, ObjectEstimate, mode};
use sg_pose_estimator::task_model::TaskModel;
use sg_task::Task;

/// Half the block's side (m).
pub const HALF: f64 = 0.05;

/// The Fig. 7 block (`config/worlds/finger-block.toml`'s geometry) as a task, its object frame
/// at the block's centre, at height `y_m` (0.05: resting on the table).
pub fn block_task(y_m: f64) -> Task {
    Task::from_toml_str(&block_task_toml(y_m, 0.8)).unwrap_or_else(|e| panic!("task: {e}"))
}

/// The text of [`block_task`], with table friction `mu_e`.
pub fn block_task_toml(y_m: f64, mu_e: f64) -> String {
    format!(
        r#"
kind = "task"
description = "Fig. 7 block: 10 cm square on a table, point finger on the top face"

[object]
vertices_m = [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]
mass_kg = 0.3
initial_world_from_object = {{ x_m = 0.0, y_m = {y_m}, theta_rad = 0.0 }}

[[environment]]
name = "table"
start_in_world_m = [-0.5, 0.0]
end_in_world_m = [0.5, 0.0]

[friction]
mu_object_environment = {mu_e}
mu_object_hand = 1.0

[hand.shape]
type = "point_finger"

[[stages]]
name = "pivot"
goal = {{ object_angular_velocity_rad_s = 0.1 }}
end = {{ object_rotated_rad = 0.35 }}
timeout_s = 10.0
"#
    )
}

/// The resting block's model.
pub fn block() -> TaskModel {
    TaskModel::new(block_task(HALF))
}

/// The finger-block setup's upright task plane (`config/sim-finger-block.toml`).
pub fn plane() -> TaskPlane {
    TaskPlane::from_axes([0.5, 0.0, 0.02], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]).expect("plane")
}

/// Arm state `seq` (stamp 1 ms + 2 ms · seq) with the tool at planar hand pose `hand`.
pub fn arm(seq: u64, hand: &Pose2) -> ArmState {
    let tool = ToolPose::from_isometry(&plane().lift(hand, &Isometry3::identity()));
    ArmState {
        seq,
        stamp_ns: stamp(seq),
        position_m_in_base: tool.position_m_in_base,
        orientation_wxyz_in_base: tool.orientation_wxyz_in_base,
        linear_velocity_m_s_in_base: [0.0; 3],
        angular_velocity_rad_s_in_base: [0.0; 3],
        status: DriverStatus::Running.as_u8(),
        safety_mode: 0,
    }
}

/// The stamp of arm state `seq`.
pub fn stamp(seq: u64) -> u64 {
    1_000_000 + seq * 2_000_000
}

/// The hand at `(x, y)`, not turned.
pub fn at(x: f64, y: f64) -> Pose2 {
    Pose2::new(0.0, Vector2::new(x, y))
}

/// A valid action `seq` with mode `letters`, planned from estimate `based_on`, for stage
/// `stage`.
pub fn action(seq: u64, letters: &str, based_on: u64, stage: u32) -> HfvcAction {
    let (mode, mode_len) = mode::encode("mode", letters).expect("letters");
    HfvcAction {
        seq,
        stamp_ns: seq,
        based_on_estimate_seq: based_on,
        estimate_object_pose_in_plane: [0.0, 0.05, 0.0],
        estimate_hand_pose_in_plane: [0.05, 0.1, 0.0],
        valid_for_ns: 1_000_000_000,
        psi: 0.1,
        characteristic_length_m: 0.15,
        r_a: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        w_av: [0.1, 0.0, 0.0],
        eta_af: [15.0, 0.0, 0.0],
        stage,
        mode,
        mode_len,
        n_af: 1,
        n_av: 2,
    }
}

/// The estimate's object pose.
pub fn object(e: &ObjectEstimate) -> Pose2 {
    let [x, y, theta] = e.object_pose_in_plane;
    Pose2::new(theta, Vector2::new(x, y))
}
