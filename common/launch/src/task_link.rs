//! What the summary needs from the task file (`process.task_file`, read with
//! [`sg_task::load_task`]): the expected final object pose, and the contacts of the scene the
//! planner builds ([`sg_task::build_scene`]), for comparing its modes with the truth's.

use std::path::Path;

use sg_msgs::{ContactBody, ObjectFeature};
use sg_task::{SceneContact, Task};

use super::mode_match::{ContactId, SceneContacts};
use super::summary::FinalPoseGoal;

/// The task's contribution to the summary.
pub struct TaskInfo {
    /// The task's expected final `world_from_object` and its tolerances.
    pub final_pose_goal: Option<FinalPoseGoal>,
    /// The planner's scene contacts at a configuration (`None`: modes compared by position).
    pub scene: Option<Box<dyn SceneContacts>>,
    /// Why something is missing (for the log), empty when nothing is.
    pub note: String,
}

impl std::fmt::Debug for TaskInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TaskInfo")
            .field("final_pose_goal", &self.final_pose_goal)
            .field("scene", &self.scene.is_some())
            .field("note", &self.note)
            .finish()
    }
}

/// The truth's name of a scene contact (`SimTruth` does not carry a segment endpoint: two ends
/// of one segment on the same edge share a name).
#[must_use]
pub fn contact_id(contact: &SceneContact) -> ContactId {
    let byte = |i: usize| u8::try_from(i).unwrap_or(u8::MAX);
    let (body, object_feature, object_index, other_index) = match *contact {
        SceneContact::VertexOnSegment { vertex, segment } => (
            ContactBody::Environment,
            ObjectFeature::Vertex,
            vertex,
            segment,
        ),
        SceneContact::SegmentEndOnEdge { segment, edge, .. } => {
            (ContactBody::Environment, ObjectFeature::Edge, edge, segment)
        }
        SceneContact::FingerOnEdge { edge } => (ContactBody::Hand, ObjectFeature::Edge, edge, 0),
        SceneContact::VertexOnPalm { vertex } => {
            (ContactBody::Hand, ObjectFeature::Vertex, vertex, 0)
        }
        SceneContact::PalmEndOnEdge { endpoint, edge } => {
            (ContactBody::Hand, ObjectFeature::Edge, edge, endpoint + 1)
        }
    };
    ContactId {
        body,
        object_feature,
        object_index: byte(object_index),
        other_index: byte(other_index),
    }
}

/// The planner's scene builder on a task.
struct TaskScene {
    task: Task,
}

fn pose(p: [f64; 3]) -> sg_geometry::Pose2 {
    sg_task::to_pose(&sg_config::Pose2 {
        x_m: p[0],
        y_m: p[1],
        theta_rad: p[2],
    })
}

impl SceneContacts for TaskScene {
    fn contacts(
        &self,
        stage: u32,
        world_from_object: [f64; 3],
        world_from_hand: [f64; 3],
    ) -> Option<Vec<ContactId>> {
        let stage = usize::try_from(stage).ok()?;
        let built = sg_task::build_scene(
            &self.task,
            &pose(world_from_object),
            &pose(world_from_hand),
            stage,
        )
        .ok()?;
        Some(built.contacts.iter().map(contact_id).collect())
    }
}

/// Reads what the summary needs from the task file at `path`; a file that is not a task
/// (say, a mechanics scene) leaves both out and says why in `note`.
#[must_use]
pub fn load(path: &Path) -> TaskInfo {
    match sg_task::load_task(path) {
        Ok(task) => {
            let expected = task
                .expected_final_world_from_object
                .as_ref()
                .map(|p| FinalPoseGoal {
                    pose: [p.x_m, p.y_m, p.theta_rad],
                    position_tolerance_m: task.final_position_tolerance_m,
                    angle_tolerance_rad: task.final_angle_tolerance_rad,
                });
            let note = if expected.is_none() {
                format!(
                    "{}: no expected_final_world_from_object, so no final pose error",
                    path.display()
                )
            } else {
                String::new()
            };
            TaskInfo {
                final_pose_goal: expected,
                scene: Some(Box::new(TaskScene { task })),
                note,
            }
        }
        Err(e) => TaskInfo {
            final_pose_goal: None,
            scene: None,
            note: format!(
                "not a task file ({e}): no final pose error, modes compared letter by letter"
            ),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::super::mode_match::{agree_by_feature, agree_by_position, tests::truth};
    use super::*;

    #[test]
    fn the_planners_contacts_are_matched_with_the_truths_by_feature() {
        let scene = TaskScene {
            task: Task::from_toml_str(sg_test_kit::FIG7_TASK_TOML).expect("task"),
        };
        // Finger on the top face: e1 right corner, e2 left corner, h1 the top edge.
        let ids = scene
            .contacts(0, [0.0, 0.05, 0.0], [0.0, 0.1, 0.0])
            .expect("a scene");
        let v = |vertex| ContactId {
            body: ContactBody::Environment,
            object_feature: ObjectFeature::Vertex,
            object_index: vertex,
            other_index: 0,
        };
        let finger = ContactId {
            body: ContactBody::Hand,
            object_feature: ObjectFeature::Edge,
            object_index: 2,
            other_index: 0,
        };
        assert_eq!(ids, [v(1), v(0), finger]);
        // The simulator lists the corners by vertex index: "sff" (right corner lifting)
        // reads "fsf" there. By feature they agree; letter by letter they do not.
        let t = truth(&[(v(0), b'f'), (v(1), b's'), (finger, b'f')]);
        assert!(agree_by_feature("sff", &ids, &t));
        assert!(!agree_by_position("sff", &t));
        // No stage 5, no scene.
        assert!(
            scene
                .contacts(5, [0.0, 0.05, 0.0], [0.0, 0.1, 0.0])
                .is_none()
        );
    }

    #[test]
    fn palm_and_segment_end_contacts_get_the_truths_indices() {
        let id = contact_id(&SceneContact::PalmEndOnEdge {
            endpoint: 1,
            edge: 3,
        });
        assert_eq!(
            (id.body, id.object_feature, id.object_index, id.other_index),
            (ContactBody::Hand, ObjectFeature::Edge, 3, 2)
        );
        let id = contact_id(&SceneContact::SegmentEndOnEdge {
            segment: 1,
            endpoint: 0,
            edge: 0,
        });
        assert_eq!(
            (id.body, id.object_feature, id.object_index, id.other_index),
            (ContactBody::Environment, ObjectFeature::Edge, 0, 1)
        );
    }

    #[test]
    fn a_scene_file_is_not_a_task() {
        let info = load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../config/scenes/finger_block_sff.json"
        )));
        assert!(info.scene.is_none() && info.final_pose_goal.is_none());
        assert!(info.note.contains("not a task file"), "{}", info.note);
    }
}
