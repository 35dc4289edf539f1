//! Contact candidates between the object and the other bodies, in the simulator's policy: the
//! geometry of the feature pairs is [`sg_geometry::contact_pairs`] (ARCHITECTURE.md §5), shared
//! with the planner's scene builder; here are the candidate window, the reporting order and the
//! names `SimTruth` gives the pairs.
//!
//! A pair is a candidate when its point projects onto the segment or edge and its gap is within
//! [`CONTACT_MARGIN_M`] either way (a gap far below zero is the far side of the polygon, not a
//! contact). Friction is the segment's (precomputed in [`Bodies`]) or the hand's.

use sg_geometry::contact_pairs::{ContactBodies, GapWindow, Hand, ObjectPart, Segment};
use sg_geometry::{Pose2, Vector2};
use sg_msgs::{ContactBody, ObjectFeature};

use crate::bodies::{Bodies, HandGeometry};

pub use sg_geometry::contact_pairs::{ContactFeature, ContactGeometry};

/// A pair is a candidate while its gap is at most this (m): 5 mm, a few ticks of the fastest
/// approach (`max_speed_m_per_s · time_step_s` = 0.5 mm at the defaults), so no contact is
/// missed between two ticks.
pub const CONTACT_MARGIN_M: f64 = 5e-3;

/// The candidate window: [`CONTACT_MARGIN_M`] of gap or of penetration.
const CANDIDATE_WINDOW: GapWindow = GapWindow {
    max_gap_m: CONTACT_MARGIN_M,
    max_penetration_m: CONTACT_MARGIN_M,
};

/// How the simulator's truth names and orders a [`ContactFeature`].
pub trait TruthNaming {
    /// The body the object touches.
    fn body(&self) -> ContactBody;
    /// The object feature and its index.
    fn object_feature(&self) -> (ObjectFeature, usize);
    /// The other body's feature as `SimTruth` names it: the environment segment, or for the
    /// hand 0 (finger or palm segment), 1 / 2 (the palm's start / end point).
    fn other_feature_index(&self) -> usize;
    /// The reporting order: environment contacts first, then hand contacts, each by (other
    /// feature, object feature), the segment endpoint last (it only tells apart two ends of
    /// one segment on the same edge).
    fn order_key(&self) -> (u8, usize, u8, usize, usize);
}

impl TruthNaming for ContactFeature {
    fn body(&self) -> ContactBody {
        if self.is_environment() {
            ContactBody::Environment
        } else {
            ContactBody::Hand
        }
    }

    fn object_feature(&self) -> (ObjectFeature, usize) {
        match self.object_part() {
            ObjectPart::Vertex(vertex) => (ObjectFeature::Vertex, vertex),
            ObjectPart::Edge(edge) => (ObjectFeature::Edge, edge),
        }
    }

    fn other_feature_index(&self) -> usize {
        match *self {
            Self::VertexOnSegment { segment, .. } | Self::SegmentEndOnEdge { segment, .. } => {
                segment
            }
            Self::FingerOnEdge { .. } | Self::VertexOnPalm { .. } => 0,
            Self::PalmEndOnEdge { endpoint, .. } => endpoint + 1,
        }
    }

    fn order_key(&self) -> (u8, usize, u8, usize, usize) {
        let (feature, index) = self.object_feature();
        let endpoint = match *self {
            Self::SegmentEndOnEdge { endpoint, .. } => endpoint,
            _ => 0,
        };
        (
            self.body().as_u8(),
            self.other_feature_index(),
            feature.as_u8(),
            index,
            endpoint,
        )
    }
}

/// The world positions of the object's vertices.
pub fn object_vertices_in_world(bodies: &Bodies, world_from_object: &Pose2) -> Vec<Vector2<f64>> {
    bodies
        .object
        .vertices_in_object_m
        .iter()
        .map(|p| world_from_object.transform_point(p))
        .collect()
}

/// The environment segments as the shared geometry takes them.
fn segments(bodies: &Bodies) -> Vec<Segment> {
    bodies
        .environment
        .iter()
        .map(|seg| Segment {
            start_in_world_m: seg.start_in_world_m,
            end_in_world_m: seg.end_in_world_m,
            endpoint_active: seg.endpoint_active,
            mu: seg.mu,
        })
        .collect()
}

/// The hand in the world at `world_from_tip`.
fn hand(bodies: &Bodies, world_from_tip: &Pose2) -> Hand {
    match bodies.hand {
        HandGeometry::Finger { radius_m } => Hand::finger(world_from_tip, radius_m, bodies.mu_hand),
        HandGeometry::Palm {
            start_in_tip_m,
            end_in_tip_m,
        } => Hand::palm(
            world_from_tip,
            &start_in_tip_m,
            &end_in_tip_m,
            bodies.mu_hand,
        ),
    }
}

/// `f` on the bodies at the given poses.
fn with_bodies<T>(
    bodies: &Bodies,
    world_from_object: &Pose2,
    world_from_tip: &Pose2,
    f: impl FnOnce(&ContactBodies<'_>) -> T,
) -> T {
    let vertices = object_vertices_in_world(bodies, world_from_object);
    let environment = segments(bodies);
    f(&ContactBodies {
        object_vertices_in_world_m: &vertices,
        environment: &environment,
        hand: Some(hand(bodies, world_from_tip)),
    })
}

/// The geometry of `feature` at the given poses, whatever its gap; `None` when the feature
/// does not exist in these bodies (an index out of range, a palm pair on a finger).
pub fn evaluate(
    bodies: &Bodies,
    feature: ContactFeature,
    world_from_object: &Pose2,
    world_from_tip: &Pose2,
) -> Option<ContactGeometry> {
    with_bodies(bodies, world_from_object, world_from_tip, |b| {
        b.evaluate(feature)
    })
}

/// The contact candidates at the given poses, in reporting order (environment first, then
/// hand, each by other feature then object feature).
pub fn candidates(
    bodies: &Bodies,
    world_from_object: &Pose2,
    world_from_tip: &Pose2,
) -> Vec<ContactGeometry> {
    let mut found = with_bodies(bodies, world_from_object, world_from_tip, |b| {
        b.detect(&CANDIDATE_WINDOW)
    });
    found.sort_by_key(|c| c.feature.order_key());
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_worlds;

    fn pose(x: f64, y: f64, theta: f64) -> Pose2 {
        Pose2::new(theta, Vector2::new(x, y))
    }

    #[test]
    fn a_feature_serializes_as_the_trace_names_it() {
        let json = |f: ContactFeature| serde_json::to_string(&f).expect("serializes");
        assert_eq!(
            json(ContactFeature::VertexOnSegment {
                segment: 0,
                vertex: 1
            }),
            r#"{"pair":"vertex_on_segment","segment":0,"vertex":1}"#
        );
        assert_eq!(
            json(ContactFeature::SegmentEndOnEdge {
                segment: 2,
                endpoint: 1,
                edge: 3
            }),
            r#"{"pair":"segment_end_on_edge","segment":2,"endpoint":1,"edge":3}"#
        );
        assert_eq!(
            json(ContactFeature::PalmEndOnEdge {
                endpoint: 0,
                edge: 1
            }),
            r#"{"pair":"palm_end_on_edge","endpoint":0,"edge":1}"#
        );
    }

    #[test]
    fn the_fig7_block_touches_the_table_at_both_corners_and_the_finger_on_top() {
        let world = test_worlds::finger_block(Some(0.3), 0.8);
        let bodies = Bodies::from_world(&world);
        let found = candidates(&bodies, &pose(0.0, 0.05, 0.0), &pose(0.0, 0.1, 0.0));
        let features: Vec<ContactFeature> = found.iter().map(|c| c.feature).collect();
        assert_eq!(
            features,
            vec![
                ContactFeature::VertexOnSegment {
                    segment: 0,
                    vertex: 0
                },
                ContactFeature::VertexOnSegment {
                    segment: 0,
                    vertex: 1
                },
                ContactFeature::FingerOnEdge { edge: 2 },
            ]
        );
        for c in &found {
            assert!(c.gap_m.abs() < 1e-15, "{c:?}");
        }
        // Table normals point up into the block, the finger's down into it.
        assert_eq!(found[0].normal_into_object, Vector2::new(0.0, 1.0));
        assert_eq!(found[2].normal_into_object, Vector2::new(0.0, -1.0));
        // Left tangent of the finger's normal −y is +x.
        assert_eq!(found[2].tangent(), Vector2::new(1.0, 0.0));
        assert_eq!(found[0].p_world_object, Vector2::new(-0.05, 0.0));
    }

    #[test]
    fn gaps_are_signed_distances_and_far_pairs_are_dropped() {
        let world = test_worlds::finger_block(None, 0.8);
        let bodies = Bodies::from_world(&world);
        // Block lifted 3 mm and turned 0.01 rad; finger 1 mm above the top.
        let object = pose(0.0, 0.053, 0.01);
        let tip = pose(0.0, 0.101, 0.0);
        let found = candidates(&bodies, &object, &tip);
        let v0 = object.transform_point(&Vector2::new(-0.05, -0.05));
        let left = found
            .iter()
            .find(|c| {
                c.feature
                    == ContactFeature::VertexOnSegment {
                        segment: 0,
                        vertex: 0,
                    }
            })
            .expect("left corner");
        assert!((left.gap_m - v0.y).abs() < 1e-15);
        // The top edge under the finger at x = 0: its height is 0.053 + 0.05 / cos(0.01).
        let finger = found
            .iter()
            .find(|c| c.feature == ContactFeature::FingerOnEdge { edge: 2 })
            .expect("finger");
        let top_y = 0.053 + 0.05 / 0.01_f64.cos();
        let expected = (0.101 - top_y) * 0.01_f64.cos();
        assert!((finger.gap_m - expected).abs() < 1e-12, "{}", finger.gap_m);
        // Lifted 8 mm: beyond the margin, nothing.
        assert!(candidates(&bodies, &pose(0.0, 0.058, 0.0), &pose(0.0, 0.2, 0.0)).is_empty());
    }

    #[test]
    fn a_disk_finger_gap_subtracts_its_radius_and_touches_on_its_rim() {
        let mut world = test_worlds::finger_block(None, 0.8);
        world.hand.shape = sg_config::HandShape::PointFinger { radius_m: 0.004 };
        let bodies = Bodies::from_world(&world);
        let found = candidates(&bodies, &pose(0.0, 0.05, 0.0), &pose(0.01, 0.105, 0.0));
        let finger = found
            .iter()
            .find(|c| c.feature == ContactFeature::FingerOnEdge { edge: 2 })
            .expect("finger");
        assert!((finger.gap_m - 0.001).abs() < 1e-15);
        assert!((finger.p_world_other - Vector2::new(0.01, 0.101)).norm() < 1e-15);
        assert!((finger.p_world_object - Vector2::new(0.01, 0.1)).norm() < 1e-15);
    }

    #[test]
    fn a_palm_touches_the_top_vertices_and_its_ends_miss_the_sides() {
        let world = test_worlds::cube_palm();
        let bodies = Bodies::from_world(&world);
        let found = candidates(&bodies, &pose(0.0, 0.02175, 0.0), &pose(0.0, 0.0435, 0.0));
        let hand: Vec<ContactFeature> = found
            .iter()
            .map(|c| c.feature)
            .filter(|f| f.body() == ContactBody::Hand)
            .collect();
        assert_eq!(
            hand,
            vec![
                ContactFeature::VertexOnPalm { vertex: 2 },
                ContactFeature::VertexOnPalm { vertex: 3 }
            ]
        );
        let top_right = found
            .iter()
            .find(|c| c.feature == ContactFeature::VertexOnPalm { vertex: 2 })
            .expect("vertex 2");
        assert_eq!(top_right.normal_into_object, Vector2::new(0.0, -1.0));
        assert!(top_right.gap_m.abs() < 1e-15);
    }

    #[test]
    fn a_step_corner_is_one_endpoint_contact() {
        // A step: upper floor [-0.5, 0.02] → [0, 0.02], riser [0, 0.02] → [0, 0], floor on.
        let mut world = test_worlds::finger_block(None, 0.8);
        world.environment = vec![
            test_worlds::segment([-0.5, 0.02], [0.0, 0.02]),
            test_worlds::segment([0.0, 0.02], [0.0, 0.0]),
            test_worlds::segment([0.0, 0.0], [0.5, 0.0]),
        ];
        let bodies = Bodies::from_world(&world);
        // The upper corner belongs to segment 0, the lower one to the riser.
        assert_eq!(bodies.environment[1].endpoint_active, [false, true]);
        assert_eq!(bodies.environment[2].endpoint_active, [false, true]);
        // The block tilted on the step corner: its bottom edge rests on [0, 0.02].
        let theta: f64 = -0.3;
        let object_from_corner = Vector2::new(0.0, -0.05);
        let centre = Vector2::new(0.0, 0.02) - sg_geometry::rotate(&object_from_corner, theta);
        let found = candidates(&bodies, &Pose2::new(theta, centre), &pose(0.0, 0.5, 0.0));
        let corner: Vec<&ContactGeometry> = found
            .iter()
            .filter(|c| matches!(c.feature, ContactFeature::SegmentEndOnEdge { .. }))
            .collect();
        assert_eq!(corner.len(), 1, "{found:?}");
        assert_eq!(
            corner[0].feature,
            ContactFeature::SegmentEndOnEdge {
                segment: 0,
                endpoint: 1,
                edge: 0
            }
        );
        assert!(corner[0].gap_m.abs() < 1e-15);
        // Normal into the block: the bottom edge's inward normal, (sin 0.3, cos 0.3).
        let n = corner[0].normal_into_object;
        assert!(
            (n - Vector2::new(-theta.sin(), theta.cos())).norm() < 1e-12,
            "{n:?}"
        );
    }
}
