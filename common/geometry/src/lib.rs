//! Planar rigid-body geometry for shared grasping: SE(2) poses, their twist adjoints, the
//! planar contact screw, the task plane that embeds the planar task in a 6-DoF arm's base
//! frame ([`TaskPlane`]), and the candidate contacts between a polygon object, environment
//! segments and a finger or palm ([`contact_pairs`]). Shared by every input check: the sane
//! physical ranges ([`bounds`], [`scaling`]) and how errors echo numbers ([`number`]).
//!
//! Conventions (the paper's, `ALGORITHMS.md` §0.3 and §1.1):
//! * a planar twist is `[v_x, v_y, ω]` and a planar wrench is `[f_x, f_y, τ]`;
//! * wrench rows act on twist columns, so a wrench row expressed in frame W acts on a twist
//!   expressed in frame H as `row · Ad_WH`;
//! * angles are in radians, lengths in metres, rotations counter-clockwise.
//!
//! Names carry frames: [`Pose2`] values are named `world_from_hand`, points `p_world_contact`.
//!
//! ```
//! use sg_geometry::{Pose2, contact_screw, Vector2};
//! // The hand frame sits 4.35 cm above the world origin (the Fig. 1 cube's top face).
//! let world_from_hand = Pose2::new(0.0, Vector2::new(0.0, 0.0435));
//! // Unit normal force pushing up at the cube's right bottom corner, as a wrench in W ...
//! let wrench_in_world = contact_screw(&Vector2::new(0.02175, 0.0), &Vector2::new(0.0, 1.0));
//! // ... and as a row acting on twists expressed in H.
//! let row_in_hand = wrench_in_world * world_from_hand.twist_adjoint();
//! assert!((row_in_hand[2] - 0.02175).abs() < 1e-12);
//! ```

pub mod bounds;
pub mod contact_pairs;
pub mod number;
mod plane;
mod pose;
pub mod scaling;
mod screw;

pub use nalgebra::{Isometry3, UnitQuaternion};
pub use nalgebra::{Matrix3, RowVector3, Vector2, Vector3};
pub use number::{compact, compact_list, compact_quoted_numbers};
pub use plane::{PlaneError, TaskPlane, ToolPose};
pub use pose::Pose2;
pub use scaling::{
    MAX_CHARACTERISTIC_LENGTH_M, MIN_CHARACTERISTIC_LENGTH_M, is_sane_characteristic_length,
};
pub use screw::{contact_screw, cross2, left_of, right_of, rotate};
