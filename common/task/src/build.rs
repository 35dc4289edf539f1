//! [`build_scene`]: the mechanics [`Scene`] of one configuration and stage — the active contacts
//! found from the geometry, the stage's goal in the hand frame, the task's L and K.
//!
//! Contact order is the paper's (Figs. 1, 7): environment contacts first, then hand contacts,
//! each group **right to left** — by decreasing x of the contact point, in the world for the
//! environment and in the hand frame for the hand (x compared on a grid of the contact
//! tolerance, so rounding cannot swap two contacts on a vertical wall; ties by decreasing y).
//! The block on the table thus gives e1 = right corner, e2 = left corner, and the palm on the
//! cube h1 = right, h2 = left, as `config/scenes/*.json` number them.

use sg_geometry::{Pose2, Vector2};
use sg_mechanics::scene::{ContactFile, GoalFile, PoseFile, SceneFile};
use sg_mechanics::{Scene, SceneError};
use thiserror::Error;

use crate::contacts::{FoundContact, SceneContact, environment_contacts, hand_contacts};
use crate::task::Task;

/// A scene built from geometry, with the feature pair of each of its contacts.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltScene {
    /// The scene: environment contacts in the world, hand contacts in the hand frame, the
    /// stage's goal.
    pub scene: Scene,
    /// The feature pair of each scene contact: `contacts[i]` for `i <
    /// scene.env_contacts_in_world.len()` is environment contact `i`, the rest the hand
    /// contacts in order. Mode letters follow the same order.
    pub contacts: Vec<SceneContact>,
    /// Signed gap of each contact, in the same order (m; negative is penetration).
    pub gaps_m: Vec<f64>,
}

impl BuiltScene {
    /// Number of environment contacts (the first entries of [`BuiltScene::contacts`]).
    pub fn environment_count(&self) -> usize {
        self.scene.env_contacts_in_world.len()
    }
}

/// Why no scene could be built.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SceneBuildError {
    /// The stage index is past the task's stages.
    #[error("stage {stage} does not exist (the task has {count} stages)")]
    NoSuchStage {
        /// The requested stage.
        stage: usize,
        /// Stages of the task.
        count: usize,
    },
    /// A pose has a NaN or infinite number.
    #[error("{which} pose {pose:?} is not finite")]
    NonFinitePose {
        /// `world_from_object` or `world_from_hand`.
        which: &'static str,
        /// The pose.
        pose: Pose2,
    },
    /// The object touches nothing of the environment at this configuration.
    #[error("no environment contact within the tolerance (the object is in the air)")]
    NoEnvironmentContact,
    /// The hand does not touch the object at this configuration.
    #[error("no hand contact within the tolerance (the hand has lost the object)")]
    NoHandContact,
    /// The mechanics rejected the assembled scene (too many contacts, a degenerate goal).
    #[error("the scene is invalid: {0}")]
    Scene(#[from] SceneError),
}

/// The right-to-left sort key of a point: x on a grid of `tolerance`, then y, both decreasing.
fn right_to_left(point: &Vector2<f64>, tolerance_m: f64) -> (f64, f64) {
    (-(point.x / tolerance_m).round(), -point.y)
}

fn sort_right_to_left(contacts: &mut [(FoundContact, Vector2<f64>)], tolerance_m: f64) {
    contacts.sort_by(|(_, a), (_, b)| {
        let (ka, kb) = (right_to_left(a, tolerance_m), right_to_left(b, tolerance_m));
        ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
}

fn contact_file(point: &Vector2<f64>, normal: &Vector2<f64>, mu: f64) -> ContactFile {
    ContactFile {
        p: [point.x, point.y],
        n: [normal.x, normal.y],
        mu,
    }
}

/// The scene of `task` at the given poses for stage `stage` (see the module docs).
///
/// # Errors
///
/// [`SceneBuildError`] for a stage that does not exist, a non-finite pose, no contact on one
/// side, or a scene the mechanics reject. Never panics.
pub fn build_scene(
    task: &Task,
    world_from_object: &Pose2,
    world_from_hand: &Pose2,
    stage: usize,
) -> Result<BuiltScene, SceneBuildError> {
    let Some(stage_spec) = task.stages.get(stage) else {
        return Err(SceneBuildError::NoSuchStage {
            stage,
            count: task.stages.len(),
        });
    };
    for (which, pose) in [
        ("world_from_object", world_from_object),
        ("world_from_hand", world_from_hand),
    ] {
        if !pose.is_finite() {
            return Err(SceneBuildError::NonFinitePose { which, pose: *pose });
        }
    }
    let tolerance = task.contact_tolerance_m;
    let mut env: Vec<(FoundContact, Vector2<f64>)> = environment_contacts(task, world_from_object)
        .into_iter()
        .map(|c| (c, c.p_world_pointed()))
        .collect();
    let hand_from_world = world_from_hand.inverse();
    let mut hand: Vec<(FoundContact, Vector2<f64>)> =
        hand_contacts(task, world_from_object, world_from_hand)
            .into_iter()
            .map(|c| (c, hand_from_world.transform_point(&c.p_world_pointed())))
            .collect();
    if env.is_empty() {
        return Err(SceneBuildError::NoEnvironmentContact);
    }
    if hand.is_empty() {
        return Err(SceneBuildError::NoHandContact);
    }
    sort_right_to_left(&mut env, tolerance);
    sort_right_to_left(&mut hand, tolerance);

    let goal = stage_spec.goal.rows(world_from_hand);
    let file = SceneFile {
        name: stage_spec.name.clone(),
        description: task.description.clone(),
        env_contacts: env
            .iter()
            .map(|(c, p)| contact_file(p, &c.normal_into_object, c.mu))
            .collect(),
        hand_contacts: hand
            .iter()
            .map(|(c, p)| {
                let n = hand_from_world.transform_vector(&c.normal_into_object);
                contact_file(p, &n, c.mu)
            })
            .collect(),
        hand_pose: PoseFile {
            p: [world_from_hand.translation.x, world_from_hand.translation.y],
            theta: world_from_hand.theta,
        },
        goal: Some(GoalFile {
            g: goal.rows.iter().map(|r| r.to_vec()).collect(),
            b: goal.b,
        }),
        goal_mode: None,
        force_magnitude: task.force_magnitude_n,
        characteristic_length: task.characteristic_length_m,
    };
    let scene = file.validate()?;
    let ordered = env.iter().chain(hand.iter()).map(|(c, _)| c);
    let (contacts, gaps_m) = ordered.map(|c| (c.feature, c.gap_m)).unzip();
    Ok(BuiltScene {
        scene,
        contacts,
        gaps_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::tests::block;
    use sg_config::{EnvironmentSegment, HandShape};
    use sg_geometry::rotate;

    fn pose(theta: f64, x: f64, y: f64) -> Pose2 {
        Pose2::new(theta, Vector2::new(x, y))
    }

    fn segment(a: [f64; 2], b: [f64; 2]) -> EnvironmentSegment {
        EnvironmentSegment {
            name: None,
            start_in_world_m: a,
            end_in_world_m: b,
            mu: None,
        }
    }

    fn close(a: &Vector2<f64>, b: &Vector2<f64>) -> bool {
        (a - b).norm() < 1e-12
    }

    #[test]
    fn a_pivoted_block_keeps_its_left_corner_and_the_finger() {
        // Rotated 0.2 rad about the left corner, the finger still at the top centre.
        let task = block();
        let theta: f64 = 0.2;
        let corner = Vector2::new(-0.05, 0.0);
        let object = Pose2::new(theta, corner + rotate(&Vector2::new(0.05, 0.05), theta));
        let hand = Pose2::new(0.0, object.transform_point(&Vector2::new(0.0, 0.05)));
        let built = build_scene(&task, &object, &hand, 0).expect("scene");
        assert_eq!(
            built.contacts,
            vec![
                SceneContact::VertexOnSegment {
                    vertex: 0,
                    segment: 0
                },
                SceneContact::FingerOnEdge { edge: 2 },
            ]
        );
        let s = &built.scene;
        assert!(close(&s.env_contacts_in_world[0].point, &corner));
        assert!(close(
            &s.env_contacts_in_world[0].normal,
            &Vector2::new(0.0, 1.0)
        ));
        // The finger at the hand origin; the top face's inward normal turned by θ.
        assert!(close(&s.hand_contacts_in_hand[0].point, &Vector2::zeros()));
        let n = Vector2::new(theta.sin(), -theta.cos());
        assert!(close(&s.hand_contacts_in_hand[0].normal, &n));
        assert!(built.gaps_m.iter().all(|g| g.abs() < 1e-12));
    }

    #[test]
    fn hand_contacts_are_in_the_hand_frame_right_to_left() {
        // The cube at 30° on its left corner under a palm lying on its top face: the hand frame
        // turned with the face, so the contacts are at ±h on its x-axis.
        let mut task = block();
        let h = 0.02175;
        task.object.vertices_m = vec![[-h, -h], [h, -h], [h, h], [-h, h]];
        task.hand.shape = HandShape::Palm {
            start_in_hand_m: [0.03, 0.0],
            end_in_hand_m: [-0.03, 0.0],
        };
        let phi: f64 = 0.5;
        let e2 = Vector2::new(-h, 0.0);
        let object = Pose2::new(phi, e2 + rotate(&Vector2::new(h, h), phi));
        let hand = Pose2::new(phi, e2 + rotate(&Vector2::new(h, 2.0 * h), phi));
        let built = build_scene(&task, &object, &hand, 0).expect("scene");
        assert_eq!(
            built.contacts,
            vec![
                SceneContact::VertexOnSegment {
                    vertex: 0,
                    segment: 0
                },
                SceneContact::VertexOnPalm { vertex: 2 },
                SceneContact::VertexOnPalm { vertex: 3 },
            ]
        );
        let hand_contacts = &built.scene.hand_contacts_in_hand;
        assert!(close(&hand_contacts[0].point, &Vector2::new(h, 0.0)));
        assert!(close(&hand_contacts[1].point, &Vector2::new(-h, 0.0)));
        for c in hand_contacts {
            assert!(close(&c.normal, &Vector2::new(0.0, -1.0)));
            assert_eq!(c.mu, 1.0);
        }
        assert_eq!(built.environment_count(), 1);
        assert_eq!(built.scene.world_from_hand, hand);
    }

    #[test]
    fn a_step_corner_is_one_endpoint_contact_with_the_edge_normal() {
        // Upper floor [-0.5, 0.02] → [0, 0.02], riser down to [0, 0], lower floor on: the
        // block tilted on the step corner touches it with its bottom edge (edge 0).
        let mut task = block();
        task.environment = vec![
            segment([-0.5, 0.02], [0.0, 0.02]),
            segment([0.0, 0.02], [0.0, 0.0]),
            segment([0.0, 0.0], [0.5, 0.0]),
        ];
        let theta: f64 = -0.3;
        let centre = Vector2::new(0.0, 0.02) - rotate(&Vector2::new(0.0, -0.05), theta);
        let object = Pose2::new(theta, centre);
        let top = object.transform_point(&Vector2::new(0.0, 0.05));
        let built = build_scene(&task, &object, &Pose2::new(0.0, top), 0).expect("scene");
        let corner: Vec<usize> = built
            .contacts
            .iter()
            .enumerate()
            .filter(|(_, c)| matches!(c, SceneContact::SegmentEndOnEdge { .. }))
            .map(|(i, _)| i)
            .collect();
        assert_eq!(corner.len(), 1, "{:?}", built.contacts);
        assert_eq!(
            built.contacts[corner[0]],
            SceneContact::SegmentEndOnEdge {
                segment: 0,
                endpoint: 1,
                edge: 0
            }
        );
        let c = &built.scene.env_contacts_in_world[corner[0]];
        assert!(close(&c.point, &Vector2::new(0.0, 0.02)));
        assert!(close(&c.normal, &Vector2::new(-theta.sin(), theta.cos())));
    }

    #[test]
    fn the_gap_window_takes_penetration_but_not_the_far_side() {
        let task = block();
        let block_on_table = pose(0.0, 0.0, 0.05);
        // The finger 0.5 mm above the top: in; 2 mm above: out; 3 mm pressed in: in.
        for (dy, expected) in [
            (0.0005, true),
            (0.002, false),
            (-0.003, true),
            (-0.006, false),
        ] {
            let r = build_scene(&task, &block_on_table, &pose(0.0, 0.0, 0.1 + dy), 0);
            assert_eq!(r.is_ok(), expected, "dy {dy}: {r:?}");
            if let Ok(b) = r {
                assert!((b.gaps_m[2] - dy).abs() < 1e-12);
            }
        }
        // The block lifted 2 mm: no table contact.
        let lifted = build_scene(&task, &pose(0.0, 0.0, 0.052), &pose(0.0, 0.0, 0.102), 0);
        assert_eq!(lifted, Err(SceneBuildError::NoEnvironmentContact));
        // The hand far away: no hand contact.
        let away = build_scene(&task, &block_on_table, &pose(0.0, 0.3, 0.3), 0);
        assert_eq!(away, Err(SceneBuildError::NoHandContact));
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let task = block();
        let ok = pose(0.0, 0.0, 0.05);
        let nan = pose(f64::NAN, 0.0, 0.05);
        assert!(matches!(
            build_scene(&task, &nan, &ok, 0),
            Err(SceneBuildError::NonFinitePose {
                which: "world_from_object",
                ..
            })
        ));
        assert!(matches!(
            build_scene(&task, &ok, &pose(0.0, f64::INFINITY, 0.1), 0),
            Err(SceneBuildError::NonFinitePose {
                which: "world_from_hand",
                ..
            })
        ));
        assert_eq!(
            build_scene(&task, &ok, &pose(0.0, 0.0, 0.1), 3),
            Err(SceneBuildError::NoSuchStage { stage: 3, count: 1 })
        );
        // An unvalidated task with a degenerate polygon and segment: errors, no panic.
        let mut broken = block();
        broken.object.vertices_m = vec![[0.0, 0.0]; 3];
        broken.environment = vec![segment([0.0, 0.0], [0.0, 0.0])];
        assert!(build_scene(&broken, &ok, &pose(0.0, 0.0, 0.1), 0).is_err());
        broken.object.vertices_m.clear();
        assert!(build_scene(&broken, &ok, &pose(0.0, 0.0, 0.1), 0).is_err());
    }

    #[test]
    fn a_vertical_wall_orders_contacts_top_down_despite_rounding() {
        let mut task = block();
        // A wall on the right (free side to its left: the −x side), the block against it and
        // turned by 1e-14 rad, so its right corners' x differ in the last digits.
        task.environment.push(segment([0.05, -0.1], [0.05, 0.5]));
        let object = pose(1e-14, 0.0, 0.05);
        let built = build_scene(&task, &object, &pose(0.0, 0.0, 0.1), 0).expect("scene");
        assert_eq!(
            built.contacts[..4],
            [
                SceneContact::VertexOnSegment {
                    vertex: 2,
                    segment: 1
                },
                SceneContact::VertexOnSegment {
                    vertex: 1,
                    segment: 0
                },
                SceneContact::VertexOnSegment {
                    vertex: 1,
                    segment: 1
                },
                SceneContact::VertexOnSegment {
                    vertex: 0,
                    segment: 0
                },
            ]
        );
        let wall = &built.scene.env_contacts_in_world[0];
        assert!(close(&wall.normal, &Vector2::new(-1.0, 0.0)));
    }
}
