//! Where the contacts come from: a [`SceneModel`] rebuilds the mechanics scene from the object
//! and hand poses (the task's geometry: `sg_task::build_scene`, see `crate::task_model`), and
//! names every contact by its feature pair ([`SceneContact`], the simulator's naming), so that
//! a mode's letters can follow their contacts when the contact set changes (a corner lifting
//! off the table leaves the tolerance band).

use sg_geometry::Pose2;
use sg_mechanics::Scene;
pub use sg_task::SceneContact;
use thiserror::Error;

/// A rebuilt scene and the feature pair of each of its contacts, in scene order (environment
/// contacts first, then hand contacts: the order of a mode's letters).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactScene {
    /// The mechanics scene (its `world_from_hand` is the hand pose it was built at).
    pub scene: Scene,
    /// One feature pair per contact, `scene.contact_count()` of them.
    pub contacts: Vec<SceneContact>,
}

impl ContactScene {
    /// Number of environment contacts.
    pub fn environment_count(&self) -> usize {
        self.scene.env_contacts_in_world.len()
    }

    /// Number of hand contacts.
    pub fn hand_count(&self) -> usize {
        self.scene.hand_contacts_in_hand.len()
    }
}

/// Why a scene could not be rebuilt, with what the model still knows about the contacts (the
/// fallback rule of `crate::active` needs to know whether the object touches the environment,
/// the hand, or nothing).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "cannot build the scene ({environment_contacts} environment, {hand_contacts} hand contacts): {message}"
)]
pub struct SceneModelError {
    /// The model's reason.
    pub message: String,
    /// Environment contacts found at these poses (0 when unknown).
    pub environment_contacts: usize,
    /// Hand contacts found at these poses (0 when unknown).
    pub hand_contacts: usize,
}

/// The task's geometry as the estimator needs it.
pub trait SceneModel {
    /// The object's pose before anything moved it (`world_from_object`, world = task plane).
    fn initial_world_from_object(&self) -> Pose2;

    /// The scene of stage `stage` with the object at `world_from_object` and the hand at
    /// `world_from_hand` (both in the task plane).
    ///
    /// # Errors
    /// [`SceneModelError`] when the geometry gives no usable scene (no contact on one side).
    fn build(
        &self,
        world_from_object: &Pose2,
        world_from_hand: &Pose2,
        stage: u32,
    ) -> Result<ContactScene, SceneModelError>;
}
