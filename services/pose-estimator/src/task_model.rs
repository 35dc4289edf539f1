//! [`TaskModel`]: the [`SceneModel`] of a task file (`config/tasks/*.toml`), rebuilding the
//! scene with `sg_task::build_scene`, the same function the planner plans on, so the
//! estimator's contacts and their order are the planner's.

use sg_geometry::Pose2;
use sg_task::{SceneBuildError, Task, build_scene};

use crate::model::{ContactScene, SceneModel, SceneModelError};

/// A task as a scene model.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskModel {
    task: Task,
}

impl TaskModel {
    /// The model of `task`.
    pub fn new(task: Task) -> Self {
        Self { task }
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }
}

impl SceneModel for TaskModel {
    fn initial_world_from_object(&self) -> Pose2 {
        self.task.initial_world_from_object()
    }

    /// The contacts do not depend on the stage (only the goal does): a stage past the last one
    /// (a planner that is done) builds with the last stage.
    fn build(
        &self,
        world_from_object: &Pose2,
        world_from_hand: &Pose2,
        stage: u32,
    ) -> Result<ContactScene, SceneModelError> {
        let last = self.task.stages.len().saturating_sub(1);
        let stage = usize::try_from(stage).map_or(last, |s| s.min(last));
        match build_scene(&self.task, world_from_object, world_from_hand, stage) {
            Ok(built) => Ok(ContactScene {
                scene: built.scene,
                contacts: built.contacts,
            }),
            Err(e) => {
                let (environment_contacts, hand_contacts) = match e {
                    SceneBuildError::NoEnvironmentContact => (
                        0,
                        sg_task::hand_contacts(&self.task, world_from_object, world_from_hand)
                            .len(),
                    ),
                    SceneBuildError::NoHandContact => (
                        sg_task::environment_contacts(&self.task, world_from_object).len(),
                        0,
                    ),
                    _ => (0, 0),
                };
                Err(SceneModelError {
                    message: e.to_string(),
                    environment_contacts,
                    hand_contacts,
                })
            }
        }
    }
}
