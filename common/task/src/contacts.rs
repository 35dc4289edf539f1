//! Finding the active contacts of a configuration: which feature pairs touch, where, with which
//! normal and friction, in the scene builder's policy.
//!
//! The pairs and their geometry are [`sg_geometry::contact_pairs`], the simulator's own
//! (ARCHITECTURE §5): object vertex on environment segment, environment segment endpoint on
//! object edge, finger (disk) on object edge, object vertex on palm, palm endpoint on object
//! edge, with the same indices and the same rule for corners (an endpoint shared with an
//! earlier segment takes no part). Here: a pair is active when its point projects onto the
//! segment or edge and its gap lies in `[-max_penetration_m, contact_tolerance_m]`; friction is
//! the segment's own μ or the task's object–environment μ, and the task's object–hand μ. Every
//! normal points **into the object**. The contact point of a scene contact is the pointed
//! feature's ([`FoundContact::p_world_pointed`]): the vertex, the segment or palm endpoint, or
//! the finger's rim point.

use sg_config::HandShape;
use sg_geometry::contact_pairs::{ContactBodies, GapWindow, Hand, Segment, unshared_endpoints};
use sg_geometry::{Pose2, Vector2};

use crate::task::Task;

/// Which feature of the object touches which feature of the environment or the hand: the
/// simulator's `ContactFeature` itself, so a planned contact can be compared with the
/// simulator's truth contact by contact.
pub use sg_geometry::contact_pairs::ContactFeature as SceneContact;

/// One active contact in the world frame, with its feature pair and friction.
pub use sg_geometry::contact_pairs::ContactGeometry as FoundContact;

fn v(p: [f64; 2]) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

/// The task's gap window.
fn window(task: &Task) -> GapWindow {
    GapWindow {
        max_gap_m: task.contact_tolerance_m,
        max_penetration_m: task.max_penetration_m,
    }
}

/// The environment segments with their friction and endpoint activity.
fn segments(task: &Task) -> Vec<Segment> {
    let ends: Vec<[Vector2<f64>; 2]> = task
        .environment
        .iter()
        .map(|seg| [v(seg.start_in_world_m), v(seg.end_in_world_m)])
        .collect();
    let active = unshared_endpoints(&ends);
    ends.iter()
        .zip(active)
        .enumerate()
        .map(|(segment, (&[start, end], endpoint_active))| Segment {
            start_in_world_m: start,
            end_in_world_m: end,
            endpoint_active,
            mu: task
                .mu_environment(segment)
                .unwrap_or(task.friction.mu_object_environment),
        })
        .collect()
}

/// The active environment contacts at `world_from_object`, in discovery order (by segment,
/// vertex pairs before endpoint pairs).
pub fn environment_contacts(task: &Task, world_from_object: &Pose2) -> Vec<FoundContact> {
    let vertices = vertices_in_world(task, world_from_object);
    let environment = segments(task);
    ContactBodies {
        object_vertices_in_world_m: &vertices,
        environment: &environment,
        hand: None,
    }
    .detect(&window(task))
}

/// The active hand contacts at the given poses (in the world), in discovery order.
pub fn hand_contacts(
    task: &Task,
    world_from_object: &Pose2,
    world_from_hand: &Pose2,
) -> Vec<FoundContact> {
    let vertices = vertices_in_world(task, world_from_object);
    let mu = task.friction.mu_object_hand;
    let hand = match task.hand.shape {
        HandShape::PointFinger { radius_m } => Hand::finger(world_from_hand, radius_m, mu),
        HandShape::Palm {
            start_in_hand_m,
            end_in_hand_m,
        } => Hand::palm(world_from_hand, &v(start_in_hand_m), &v(end_in_hand_m), mu),
    };
    ContactBodies {
        object_vertices_in_world_m: &vertices,
        environment: &[],
        hand: Some(hand),
    }
    .detect(&window(task))
}

/// The object's vertices in the world.
pub fn vertices_in_world(task: &Task, world_from_object: &Pose2) -> Vec<Vector2<f64>> {
    task.object
        .vertices_m
        .iter()
        .map(|p| world_from_object.transform_point(&v(*p)))
        .collect()
}
