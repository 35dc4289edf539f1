//! Tasks and scene building for shared grasping (Hou, Jia & Mason, RSS 2020).
//!
//! A **task** (`config/tasks/<task>.toml`, [`Task`], [`load_task`]) is what the planner and the
//! pose estimator believe about the world — object polygon, environment segments, hand shape,
//! friction per contact pair, the scaling L and K — and a list of **stages**, each a readable
//! velocity goal ([`Goal`], e.g. `{ object_angular_velocity_rad_s = 0.1 }`), a replanning
//! period, an end condition ([`EndCondition`], e.g. `{ object_rotated_rad = 0.35 }`) and a
//! timeout.
//!
//! [`build_scene`] turns an object pose, a hand pose and a stage into the mechanics
//! [`Scene`](sg_mechanics::Scene) of that instant: the active contacts found from the geometry
//! the way the simulator finds them (vertex on segment, segment end on edge, finger on edge,
//! vertex on palm, palm end on edge; normals into the object; friction per pair), ordered as
//! the paper numbers them, and the stage's goal rows `G V = b` in the hand frame. Each contact
//! is named by its feature pair ([`SceneContact`]) so that it can be compared with the
//! simulator's truth. [`StageTracker`] says, estimate by estimate, when a stage's end
//! condition is met or its timeout has passed.
//!
//! [`check_world_matches_task`] checks that a setup's task and simulator world describe the same
//! bodies.
//!
//! Pure: no IPC, no clocks; the only I/O is [`load_task`] reading its file.
//!
//! ```
//! use sg_geometry::{Pose2, Vector2};
//! use sg_task::{SceneContact, Task, build_scene};
//!
//! let task = Task::from_toml_str(r#"
//!     kind = "task"
//!     [object]
//!     vertices_m = [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]
//!     initial_world_from_object = { x_m = 0.0, y_m = 0.05, theta_rad = 0.0 }
//!     [[environment]]
//!     start_in_world_m = [-0.5, 0.0]
//!     end_in_world_m = [0.5, 0.0]
//!     [friction]
//!     mu_object_environment = 0.8
//!     mu_object_hand = 1.0
//!     [hand.shape]
//!     type = "point_finger"
//!     [[stages]]
//!     name = "pivot"
//!     goal = { object_angular_velocity_rad_s = 0.1 }
//!     end = { object_rotated_rad = 0.3 }
//!     timeout_s = 10.0
//! "#)?;
//! let object = task.initial_world_from_object();
//! let hand = Pose2::new(0.0, Vector2::new(0.0, 0.1)); // the finger on the top face
//! let built = build_scene(&task, &object, &hand, 0)?;
//! assert_eq!(built.contacts, vec![
//!     SceneContact::VertexOnSegment { vertex: 1, segment: 0 }, // e1, right corner
//!     SceneContact::VertexOnSegment { vertex: 0, segment: 0 }, // e2, left corner
//!     SceneContact::FingerOnEdge { edge: 2 },                  // h1, the top face
//! ]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod build;
mod contacts;
mod end_condition;
mod error;
mod goal;
mod task;
mod tracker;
mod world_match;

pub use build::{BuiltScene, SceneBuildError, build_scene};
pub use contacts::{
    FoundContact, SceneContact, environment_contacts, hand_contacts, vertices_in_world,
};
pub use end_condition::EndCondition;
pub use error::{IN_MEMORY_PATH, TaskError};
pub use goal::Goal;
pub use task::{Stage, Task, TaskHand, TaskKind, load_task, to_pose};
pub use tracker::{Observation, StageEvent, StageTracker, TaskProgress};
pub use world_match::check_world_matches_task;
