//! The pose estimator (ARCHITECTURE.md §3; Hou, Jia, Mason, "Manipulation with Shared
//! Grasping", RSS 2020): the object pose integrated from the measured hand motion through the
//! active contact mode's kinematics, with no vision. It subscribes `sg/arm/state` and
//! `sg/plan/action` and publishes one `sg/object/estimate` per new arm state.
//!
//! The paper's §III writes the contact constraints of a mode `m` as `N_m V = 0` on
//! `V = [ξ_O; ξ_H]`; with the hand's motion measured (successive tool poses projected into the
//! task plane), the object's motion is the one those constraints allow: least squares, minimum
//! norm ([`kinematics`]), the environment's rows first by default (the environment is rigid,
//! the hand compliant). The scene is rebuilt from the task's geometry at every sub-step
//! (`sg_task::build_scene`, the planner's own function) and the mode's letters follow their
//! contacts by feature pair ([`active`]). Before any action there is no mode and the object
//! stays at the task's initial pose; a mode that does not describe the rebuilt scene falls back
//! to "static while the environment touches, else rigid with the hand" ([`MotionRule`]).
//!
//! Layers, pure first:
//!
//! - [`se2`]: SE(2) `exp` / `log`, displacements in a frame and in the world.
//! - [`kinematics`]: the object motion of one mode for one hand motion (`N_O ξ_O = −N_H ξ_H`).
//! - [`model`]: [`SceneModel`], the task's geometry rebuilding the scene at given poses, each
//!   contact named by its feature pair; [`task_model`] implements it for an `sg_task::Task`.
//! - [`active`]: the active mode bound to its contacts, and the [`MotionRule`] of a step.
//! - [`fusion`]: the optional complementary blend of an external pose measurement.
//! - [`estimator`]: [`Estimator`], arm states and actions in, estimates out.
//! - [`service`]: [`EstimatorService`], the iceoryx2 ports, polling, counters.
//! - [`cli`]: the binary's flags.
//!
//! # Example
//!
//! ```
//! use sg_geometry::{Isometry3, Pose2, TaskPlane, ToolPose, Vector2};
//! use sg_msgs::{ArmState, DriverStatus};
//! use sg_pose_estimator::task_model::TaskModel;
//! use sg_pose_estimator::{Estimator, EstimatorSettings, MotionRule};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // The shipped Fig. 7 task (`config/tasks/finger-block-pivot.toml`): a 10 cm block resting
//! // on a table, a point finger on its top face.
//! let task = sg_task::Task::from_toml_str(sg_test_kit::FIG7_TASK_TOML)?;
//! let plane = TaskPlane::identity();
//! let mut estimator =
//!     Estimator::new(TaskModel::new(task), plane, EstimatorSettings::default(), false)?;
//! let hand = Pose2::new(0.0, Vector2::new(0.0, 0.1));
//! let tool = ToolPose::from_isometry(&plane.lift(&hand, &Isometry3::identity()));
//! let arm = ArmState {
//!     seq: 1, stamp_ns: 2_000_000, position_m_in_base: tool.position_m_in_base,
//!     orientation_wxyz_in_base: tool.orientation_wxyz_in_base,
//!     linear_velocity_m_s_in_base: [0.0; 3], angular_velocity_rad_s_in_base: [0.0; 3],
//!     status: DriverStatus::Running.as_u8(),
//!     safety_mode: 0,
//! };
//! // No action yet: no mode, the object at the task's initial pose.
//! let update = estimator.update(&arm)?;
//! assert_eq!(update.rule, MotionRule::NoMode);
//! assert_eq!(update.estimate.object_pose_in_plane, [0.0, 0.05, 0.0]);
//! assert_eq!(update.estimate.stamp_ns, arm.stamp_ns);
//! # Ok(())
//! # }
//! ```

pub mod active;
pub mod cli;
pub mod estimator;
pub mod fusion;
pub mod kinematics;
pub mod model;
pub mod se2;
pub mod service;
pub mod task_model;

pub use active::MotionRule;
pub use estimator::{
    ActionOutcome, Counters, Estimator, EstimatorSettings, NotResumed, Refused, Resumed,
    SettingsError, Skip, Update,
};
pub use model::{ContactScene, SceneContact, SceneModel, SceneModelError};
pub use service::{CreateError, EstimatorService, ServiceOptions, StepError};
