//! Shared by the estimator's integration tests: the shipped Fig. 7 task (sg-test-kit's text),
//! the setup's task plane, arm states at planar hand poses, actions with given letters.

#![allow(dead_code)] // each test file uses part of it

use sg_geometry::{Pose2, TaskPlane, Vector2};
use sg_msgs::{ActionStamp, ArmState, HfvcAction, ObjectEstimate, PlannedControl};
use sg_pose_estimator::task_model::TaskModel;
use sg_task::Task;

/// Half the block's side (m).
pub const HALF: f64 = 0.05;

/// The Fig. 7 block (`config/tasks/finger-block-pivot.toml`, the geometry of
/// `config/worlds/finger-block.toml`) as a task, its object frame at the block's centre, at
/// height `y_m` (0.05: resting on the table, as shipped).
pub fn block_task(y_m: f64) -> Task {
    let mut task =
        Task::from_toml_str(sg_test_kit::FIG7_TASK_TOML).unwrap_or_else(|e| panic!("task: {e}"));
    task.object.initial_world_from_object.y_m = y_m;
    task
}

/// The resting block's model.
pub fn block() -> TaskModel {
    TaskModel::new(block_task(HALF))
}

/// The finger-block setup's upright task plane (`config/sim-finger-block.toml`).
pub fn plane() -> TaskPlane {
    sg_test_kit::fig7_plane()
}

/// Arm state `seq` (stamp 1 ms + 2 ms · seq) with the tool at planar hand pose `hand`.
pub fn arm(seq: u64, hand: &Pose2) -> ArmState {
    sg_test_kit::arm_state_at(&sg_test_kit::fig7_tool_at(hand), seq, stamp(seq))
}

/// The stamp of arm state `seq`.
pub fn stamp(seq: u64) -> u64 {
    1_000_000 + seq * 2_000_000
}

/// The hand at `(x, y)`, not turned.
pub fn at(x: f64, y: f64) -> Pose2 {
    Pose2::new(0.0, Vector2::new(x, y))
}

/// The stamp of [`action`] `seq`: stamped `seq` ns, valid for 1 s, planned from estimate
/// `based_on` (the resting block, the hand 5 cm right of its top centre), for stage `stage`.
pub fn action_stamp(seq: u64, based_on: u64, stage: u32) -> ActionStamp {
    ActionStamp {
        stamp_ns: seq,
        valid_for_ns: 1_000_000_000,
        stage,
        based_on_estimate_seq: based_on,
        estimate_object_pose_in_plane: [0.0, 0.05, 0.0],
        estimate_hand_pose_in_plane: [0.05, 0.1, 0.0],
    }
}

/// A valid action `seq` with mode `letters` at `stamp`: `R_a = I`, one force axis at 15 N, the
/// velocity axes at 0.1 and 0 m/s, Ψ = 0.1, `L = 0.15 m`.
pub fn action_at(seq: u64, letters: &str, stamp: &ActionStamp) -> HfvcAction {
    let mut action = sg_test_kit::hfvc_action(
        &PlannedControl {
            mode: letters,
            r_a: sg_test_kit::IDENTITY,
            w_av: &[0.1, 0.0],
            eta_af: &[15.0],
            psi: 0.1,
            characteristic_length_m: sg_test_kit::FIG7_L_M,
        },
        stamp,
    );
    action.seq = seq;
    action
}

/// A valid action `seq` with mode `letters`, planned from estimate `based_on`, for stage
/// `stage` ([`action_at`] at [`action_stamp`]).
pub fn action(seq: u64, letters: &str, based_on: u64, stage: u32) -> HfvcAction {
    action_at(seq, letters, &action_stamp(seq, based_on, stage))
}

/// The estimate's object pose.
pub fn object(e: &ObjectEstimate) -> Pose2 {
    let [x, y, theta] = e.object_pose_in_plane;
    Pose2::new(theta, Vector2::new(x, y))
}
