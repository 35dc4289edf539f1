//! Contact candidates between the object and the other bodies: which feature pairs, their
//! contact points, normals and signed gaps.
//!
//! Pairs (ARCHITECTURE.md §5): object vertex vs environment segment, environment segment
//! endpoint vs object edge, finger (disk) vs object edge, object vertex vs palm, palm endpoint
//! vs object edge. The normal always points **into the object**; the left tangent is
//! `t = ẑ × n`. A pair is a candidate when its point projects onto the segment or edge and its
//! gap is within [`CONTACT_MARGIN_M`] either way (a gap far below zero is the far side of the
//! polygon, not a contact).

use serde::Serialize;
use sg_geometry::{Pose2, Vector2, left_of};
use sg_msgs::{ContactBody, ObjectFeature};

use crate::bodies::{Bodies, HandGeometry};

/// A pair is a candidate while its gap is at most this (m): 5 mm, a few ticks of the fastest
/// approach (`max_speed_m_per_s · time_step_s` = 0.5 mm at the defaults), so no contact is
/// missed between two ticks.
pub const CONTACT_MARGIN_M: f64 = 5e-3;

/// Slack on the projection parameter `s ∈ [0, 1]` (dimensionless): a point exactly at an end
/// of an edge counts as inside despite rounding.
const PROJECTION_SLACK: f64 = 1e-9;

/// One feature pair: which object feature touches which feature of which body. The identity
/// of a contact across ticks (the classification window keys on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(tag = "pair", rename_all = "snake_case")]
pub enum ContactFeature {
    /// Object vertex `vertex` on environment segment `segment`.
    VertexOnSegment {
        /// Environment segment index.
        segment: usize,
        /// Object vertex index.
        vertex: usize,
    },
    /// Endpoint `endpoint` (0 start, 1 end) of environment segment `segment` on object edge
    /// `edge` (from vertex `edge` to `edge + 1`).
    SegmentEndOnEdge {
        /// Environment segment index.
        segment: usize,
        /// 0 for the segment's start, 1 for its end.
        endpoint: usize,
        /// Object edge index.
        edge: usize,
    },
    /// The finger on object edge `edge`.
    FingerOnEdge {
        /// Object edge index.
        edge: usize,
    },
    /// Object vertex `vertex` on the palm.
    VertexOnPalm {
        /// Object vertex index.
        vertex: usize,
    },
    /// Palm endpoint `endpoint` (0 start, 1 end) on object edge `edge`.
    PalmEndOnEdge {
        /// 0 for the palm's start, 1 for its end.
        endpoint: usize,
        /// Object edge index.
        edge: usize,
    },
}

impl ContactFeature {
    /// The body the object touches.
    pub fn body(&self) -> ContactBody {
        match self {
            Self::VertexOnSegment { .. } | Self::SegmentEndOnEdge { .. } => {
                ContactBody::Environment
            }
            _ => ContactBody::Hand,
        }
    }

    /// The object feature and its index.
    pub fn object_feature(&self) -> (ObjectFeature, usize) {
        match *self {
            Self::VertexOnSegment { vertex, .. } | Self::VertexOnPalm { vertex } => {
                (ObjectFeature::Vertex, vertex)
            }
            Self::SegmentEndOnEdge { edge, .. }
            | Self::FingerOnEdge { edge }
            | Self::PalmEndOnEdge { edge, .. } => (ObjectFeature::Edge, edge),
        }
    }

    /// The other body's feature as `SimTruth` names it: the environment segment, or for the
    /// hand 0 (finger or palm segment), 1 / 2 (the palm's start / end point).
    pub fn other_feature_index(&self) -> usize {
        match *self {
            Self::VertexOnSegment { segment, .. } | Self::SegmentEndOnEdge { segment, .. } => {
                segment
            }
            Self::FingerOnEdge { .. } | Self::VertexOnPalm { .. } => 0,
            Self::PalmEndOnEdge { endpoint, .. } => endpoint + 1,
        }
    }

    /// The reporting order: environment contacts first, then hand contacts, each by (other
    /// feature, object feature), the segment endpoint last (it only tells apart two ends of
    /// one segment on the same edge).
    pub fn order_key(&self) -> (u8, usize, u8, usize, usize) {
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

/// The geometry of one feature pair at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// The pair.
    pub feature: ContactFeature,
    /// The object's contact point in the world (m).
    pub p_world_object: Vector2<f64>,
    /// The other body's contact point in the world (m).
    pub p_world_other: Vector2<f64>,
    /// Unit normal into the object, in the world.
    pub normal_into_object: Vector2<f64>,
    /// Signed gap along the normal (m; negative is penetration).
    pub gap_m: f64,
    /// Where the point projects on the segment or edge (0 at its start, 1 at its end).
    pub projection: f64,
    /// Friction coefficient of the pair.
    pub mu: f64,
}

impl ContactGeometry {
    /// The left tangent `ẑ × n`.
    pub fn tangent(&self) -> Vector2<f64> {
        left_of(&self.normal_into_object)
    }

    /// Whether the pair is close enough and projects inside to be a contact.
    fn is_candidate(&self) -> bool {
        self.gap_m.abs() <= CONTACT_MARGIN_M
            && (-PROJECTION_SLACK..=1.0 + PROJECTION_SLACK).contains(&self.projection)
    }
}

/// The point `p` against the segment `a → b`: projection parameter, foot point, unit left
/// normal of `a → b` and the signed distance of `p` along it.
fn against_segment(
    p: &Vector2<f64>,
    a: &Vector2<f64>,
    b: &Vector2<f64>,
) -> (f64, Vector2<f64>, Vector2<f64>, f64) {
    let d = b - a;
    let length_sq = d.norm_squared();
    let s = (p - a).dot(&d) / length_sq;
    let foot = a + d * s;
    let left = left_of(&d) / length_sq.sqrt();
    (s, foot, left, (p - a).dot(&left))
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

/// Edge `edge` of the object in the world: (start, end) vertex.
fn edge(vertices: &[Vector2<f64>], edge: usize) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let n = vertices.len();
    Some((*vertices.get(edge)?, *vertices.get((edge + 1) % n)?))
}

/// A point of another body against object edge `(a, b)`: the edge's left normal points into
/// the (counter-clockwise) polygon, so the gap is minus the distance along it; `offset` is a
/// finger radius.
fn point_on_edge(
    feature: ContactFeature,
    point: &Vector2<f64>,
    (a, b): (Vector2<f64>, Vector2<f64>),
    offset_m: f64,
    mu: f64,
) -> ContactGeometry {
    let (s, foot, inward, distance_in) = against_segment(point, &a, &b);
    ContactGeometry {
        feature,
        p_world_object: foot,
        p_world_other: point + inward * offset_m,
        normal_into_object: inward,
        gap_m: -distance_in - offset_m,
        projection: s,
        mu,
    }
}

/// An object vertex against segment `a → b` whose free (object) side is its left.
fn vertex_on_segment(
    feature: ContactFeature,
    vertex: &Vector2<f64>,
    a: &Vector2<f64>,
    b: &Vector2<f64>,
    mu: f64,
) -> ContactGeometry {
    let (s, foot, left, distance) = against_segment(vertex, a, b);
    ContactGeometry {
        feature,
        p_world_object: *vertex,
        p_world_other: foot,
        normal_into_object: left,
        gap_m: distance,
        projection: s,
        mu,
    }
}

/// The palm's endpoints in the world, if the hand is a palm.
fn palm_in_world(bodies: &Bodies, world_from_tip: &Pose2) -> Option<[Vector2<f64>; 2]> {
    match bodies.hand {
        HandGeometry::Palm {
            start_in_tip_m,
            end_in_tip_m,
        } => Some([
            world_from_tip.transform_point(&start_in_tip_m),
            world_from_tip.transform_point(&end_in_tip_m),
        ]),
        HandGeometry::Finger { .. } => None,
    }
}

/// The geometry of `feature` at the given poses, whatever its gap; `None` when the feature
/// does not exist in these bodies (an index out of range, a palm pair on a finger).
pub fn evaluate(
    bodies: &Bodies,
    feature: ContactFeature,
    world_from_object: &Pose2,
    world_from_tip: &Pose2,
) -> Option<ContactGeometry> {
    let vertices = object_vertices_in_world(bodies, world_from_object);
    evaluate_with(bodies, feature, &vertices, world_from_tip)
}

fn evaluate_with(
    bodies: &Bodies,
    feature: ContactFeature,
    vertices: &[Vector2<f64>],
    world_from_tip: &Pose2,
) -> Option<ContactGeometry> {
    match feature {
        ContactFeature::VertexOnSegment { segment, vertex } => {
            let seg = bodies.environment.get(segment)?;
            Some(vertex_on_segment(
                feature,
                vertices.get(vertex)?,
                &seg.start_in_world_m,
                &seg.end_in_world_m,
                seg.mu,
            ))
        }
        ContactFeature::SegmentEndOnEdge {
            segment,
            endpoint,
            edge: e,
        } => {
            let seg = bodies.environment.get(segment)?;
            let point = [seg.start_in_world_m, seg.end_in_world_m]
                .get(endpoint)?
                .to_owned();
            Some(point_on_edge(
                feature,
                &point,
                edge(vertices, e)?,
                0.0,
                seg.mu,
            ))
        }
        ContactFeature::FingerOnEdge { edge: e } => match bodies.hand {
            HandGeometry::Finger { radius_m } => Some(point_on_edge(
                feature,
                &world_from_tip.translation,
                edge(vertices, e)?,
                radius_m,
                bodies.mu_hand,
            )),
            HandGeometry::Palm { .. } => None,
        },
        ContactFeature::VertexOnPalm { vertex } => {
            let [a, b] = palm_in_world(bodies, world_from_tip)?;
            Some(vertex_on_segment(
                feature,
                vertices.get(vertex)?,
                &a,
                &b,
                bodies.mu_hand,
            ))
        }
        ContactFeature::PalmEndOnEdge { endpoint, edge: e } => {
            let point = *palm_in_world(bodies, world_from_tip)?.get(endpoint)?;
            Some(point_on_edge(
                feature,
                &point,
                edge(vertices, e)?,
                0.0,
                bodies.mu_hand,
            ))
        }
    }
}

/// Every feature pair the bodies have, in reporting order.
fn all_features(bodies: &Bodies) -> Vec<ContactFeature> {
    let n = bodies.object.vertex_count();
    let mut features = Vec::new();
    for (segment, seg) in bodies.environment.iter().enumerate() {
        features.extend((0..n).map(|vertex| ContactFeature::VertexOnSegment { segment, vertex }));
        for endpoint in 0..2 {
            if seg.endpoint_active[endpoint] {
                features.extend((0..n).map(|edge| ContactFeature::SegmentEndOnEdge {
                    segment,
                    endpoint,
                    edge,
                }));
            }
        }
    }
    match bodies.hand {
        HandGeometry::Finger { .. } => {
            features.extend((0..n).map(|edge| ContactFeature::FingerOnEdge { edge }));
        }
        HandGeometry::Palm { .. } => {
            features.extend((0..n).map(|vertex| ContactFeature::VertexOnPalm { vertex }));
            for endpoint in 0..2 {
                features
                    .extend((0..n).map(|edge| ContactFeature::PalmEndOnEdge { endpoint, edge }));
            }
        }
    }
    features.sort_by_key(ContactFeature::order_key);
    features
}

/// The contact candidates at the given poses, in reporting order (environment first, then
/// hand, each by other feature then object feature).
pub fn candidates(
    bodies: &Bodies,
    world_from_object: &Pose2,
    world_from_tip: &Pose2,
) -> Vec<ContactGeometry> {
    let vertices = object_vertices_in_world(bodies, world_from_object);
    all_features(bodies)
        .into_iter()
        .filter_map(|f| evaluate_with(bodies, f, &vertices, world_from_tip))
        .filter(ContactGeometry::is_candidate)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_worlds;

    fn pose(x: f64, y: f64, theta: f64) -> Pose2 {
        Pose2::new(theta, Vector2::new(x, y))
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
