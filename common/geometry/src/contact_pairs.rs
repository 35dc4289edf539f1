//! Candidate contacts between a convex polygon object, fixed environment segments and a hand
//! (a disk finger or a palm segment): which feature pairs, their contact points, inward normals
//! and signed gaps. The one implementation of this geometry, shared by the simulator and the
//! planner's scene builder; each keeps its own policy (gap window, ordering, friction lookup).
//!
//! Pairs (ARCHITECTURE.md §5), with vertex `i` of the counter-clockwise polygon and edge `i`
//! from vertex `i` to `i + 1`, endpoint 0 a segment's start and 1 its end:
//! * object vertex on environment segment, environment segment endpoint on object edge;
//! * finger (disk) on object edge;
//! * object vertex on palm, palm endpoint on object edge.
//!
//! A segment's (and the palm's) free side is to the left of `start → end`. Every normal points
//! **into the object**; the left tangent is `t = ẑ × n`. Everything is in the world frame.

use nalgebra::Vector2;
use serde::Serialize;

use crate::{Pose2, left_of};

/// Slack on the projection parameter `s ∈ [0, 1]` (dimensionless): a point exactly at an end
/// of an edge counts as inside despite rounding.
pub const PROJECTION_SLACK: f64 = 1e-9;

/// Two segment endpoints closer than this are one corner (m).
pub const SHARED_ENDPOINT_TOLERANCE_M: f64 = 1e-9;

/// One feature pair: which object feature touches which feature of which body. The identity
/// of a contact across ticks and between the planner and the simulator. Serialized (the
/// simulator's trace) as `{"pair": "vertex_on_segment", "segment": 0, "vertex": 1}` etc.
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

/// The feature of the object a pair involves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectPart {
    /// Vertex `i`.
    Vertex(usize),
    /// Edge `i`, from vertex `i` to `i + 1`.
    Edge(usize),
}

impl ContactFeature {
    /// Whether the object touches the environment (else the hand).
    pub fn is_environment(&self) -> bool {
        matches!(
            self,
            Self::VertexOnSegment { .. } | Self::SegmentEndOnEdge { .. }
        )
    }

    /// The object's feature in the pair.
    pub fn object_part(&self) -> ObjectPart {
        match *self {
            Self::VertexOnSegment { vertex, .. } | Self::VertexOnPalm { vertex } => {
                ObjectPart::Vertex(vertex)
            }
            Self::SegmentEndOnEdge { edge, .. }
            | Self::FingerOnEdge { edge }
            | Self::PalmEndOnEdge { edge, .. } => ObjectPart::Edge(edge),
        }
    }
}

/// A fixed environment segment in the world; its free side is to the left of `start → end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First endpoint (m).
    pub start_in_world_m: Vector2<f64>,
    /// Second endpoint (m).
    pub end_in_world_m: Vector2<f64>,
    /// Whether the endpoint (0 start, 1 end) takes part in endpoint-on-edge pairs (see
    /// [`unshared_endpoints`]).
    pub endpoint_active: [bool; 2],
    /// Friction coefficient of the pairs with this segment.
    pub mu: f64,
}

impl Segment {
    fn endpoints(&self) -> [Vector2<f64>; 2] {
        [self.start_in_world_m, self.end_in_world_m]
    }
}

/// For each segment given by its endpoints, which endpoints take part in endpoint-on-edge
/// pairs: not one within [`SHARED_ENDPOINT_TOLERANCE_M`] of an endpoint of an earlier segment
/// (a corner is one contact, not two).
pub fn unshared_endpoints(segments: &[[Vector2<f64>; 2]]) -> Vec<[bool; 2]> {
    segments
        .iter()
        .enumerate()
        .map(|(i, ends)| {
            ends.map(|e| {
                !segments[..i]
                    .iter()
                    .flatten()
                    .any(|p| (p - e).norm() <= SHARED_ENDPOINT_TOLERANCE_M)
            })
        })
        .collect()
}

/// The hand's contact geometry in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandInWorld {
    /// A disk finger (radius 0: a point).
    Finger {
        /// Centre (m).
        center_in_world_m: Vector2<f64>,
        /// Radius (m).
        radius_m: f64,
    },
    /// A flat palm segment; the object is to the left of `start → end`.
    Palm {
        /// First endpoint (m).
        start_in_world_m: Vector2<f64>,
        /// Second endpoint (m).
        end_in_world_m: Vector2<f64>,
    },
}

/// The hand: its shape in the world and its friction with the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hand {
    /// The shape.
    pub shape: HandInWorld,
    /// Object–hand friction coefficient.
    pub mu: f64,
}

impl Hand {
    /// A disk finger of radius `radius_m` centred at the origin of the hand frame.
    pub fn finger(world_from_hand: &Pose2, radius_m: f64, mu: f64) -> Self {
        Self {
            shape: HandInWorld::Finger {
                center_in_world_m: world_from_hand.translation,
                radius_m,
            },
            mu,
        }
    }

    /// A palm from `start_in_hand_m` to `end_in_hand_m` (hand frame).
    pub fn palm(
        world_from_hand: &Pose2,
        start_in_hand_m: &Vector2<f64>,
        end_in_hand_m: &Vector2<f64>,
        mu: f64,
    ) -> Self {
        Self {
            shape: HandInWorld::Palm {
                start_in_world_m: world_from_hand.transform_point(start_in_hand_m),
                end_in_world_m: world_from_hand.transform_point(end_in_hand_m),
            },
            mu,
        }
    }

    fn palm_endpoints(&self) -> Option<[Vector2<f64>; 2]> {
        match self.shape {
            HandInWorld::Palm {
                start_in_world_m,
                end_in_world_m,
            } => Some([start_in_world_m, end_in_world_m]),
            HandInWorld::Finger { .. } => None,
        }
    }
}

/// The geometry of one feature pair at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactGeometry {
    /// The pair.
    pub feature: ContactFeature,
    /// The object's contact point in the world (m): the vertex, or the foot on the edge.
    pub p_world_object: Vector2<f64>,
    /// The other body's contact point in the world (m): the foot on the segment or palm, the
    /// endpoint, or the finger's rim point.
    pub p_world_other: Vector2<f64>,
    /// Unit normal into the object, in the world.
    pub normal_into_object: Vector2<f64>,
    /// Signed gap along the normal (m; negative is penetration).
    pub gap_m: f64,
    /// Where the point projects on the segment or edge (0 at its start, 1 at its end).
    pub projection: f64,
    /// Friction coefficient of the pair (the segment's or the hand's).
    pub mu: f64,
}

impl ContactGeometry {
    /// The left tangent `ẑ × n`.
    pub fn tangent(&self) -> Vector2<f64> {
        left_of(&self.normal_into_object)
    }

    /// The contact point of the pair's pointed feature (m): the object vertex of a vertex
    /// pair, else the segment or palm endpoint or the finger's rim point.
    pub fn p_world_pointed(&self) -> Vector2<f64> {
        match self.feature.object_part() {
            ObjectPart::Vertex(_) => self.p_world_object,
            ObjectPart::Edge(_) => self.p_world_other,
        }
    }
}

/// Which pairs are contacts: those projecting inside the segment or edge (within
/// [`PROJECTION_SLACK`]) with a gap in `[-max_penetration_m, max_gap_m]` (a gap far below zero
/// is the far side of the polygon, not a contact).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapWindow {
    /// Largest gap (m).
    pub max_gap_m: f64,
    /// Largest penetration (m, ≥ 0).
    pub max_penetration_m: f64,
}

impl GapWindow {
    /// Whether `contact` is inside the window.
    pub fn accepts(&self, contact: &ContactGeometry) -> bool {
        (-PROJECTION_SLACK..=1.0 + PROJECTION_SLACK).contains(&contact.projection)
            && contact.gap_m <= self.max_gap_m
            && contact.gap_m >= -self.max_penetration_m
    }
}

/// The bodies of one configuration, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactBodies<'a> {
    /// The object's vertices, counter-clockwise (m).
    pub object_vertices_in_world_m: &'a [Vector2<f64>],
    /// The environment segments.
    pub environment: &'a [Segment],
    /// The hand, if its pairs are wanted.
    pub hand: Option<Hand>,
}

/// The point `p` against the segment `a → b`: projection parameter, foot point, unit left
/// normal of `a → b` and the signed distance of `p` along it. `None` for a degenerate segment.
fn against_segment(
    p: &Vector2<f64>,
    a: &Vector2<f64>,
    b: &Vector2<f64>,
) -> Option<(f64, Vector2<f64>, Vector2<f64>, f64)> {
    let d = b - a;
    let length_sq = d.norm_squared();
    if length_sq <= 0.0 || !length_sq.is_finite() {
        return None;
    }
    let s = (p - a).dot(&d) / length_sq;
    let foot = a + d * s;
    let left = left_of(&d) / length_sq.sqrt();
    Some((s, foot, left, (p - a).dot(&left)))
}

/// An object vertex against segment `a → b` whose free (object) side is its left.
fn vertex_on_segment(
    feature: ContactFeature,
    vertex: &Vector2<f64>,
    [a, b]: [Vector2<f64>; 2],
    mu: f64,
) -> Option<ContactGeometry> {
    let (s, foot, left, distance) = against_segment(vertex, &a, &b)?;
    Some(ContactGeometry {
        feature,
        p_world_object: *vertex,
        p_world_other: foot,
        normal_into_object: left,
        gap_m: distance,
        projection: s,
        mu,
    })
}

/// A point of another body against object edge `(a, b)`: the edge's left normal points into
/// the (counter-clockwise) polygon, so the gap is minus the distance along it; `offset_m` is a
/// finger radius.
fn point_on_edge(
    feature: ContactFeature,
    point: &Vector2<f64>,
    (a, b): (Vector2<f64>, Vector2<f64>),
    offset_m: f64,
    mu: f64,
) -> Option<ContactGeometry> {
    let (s, foot, inward, distance_in) = against_segment(point, &a, &b)?;
    Some(ContactGeometry {
        feature,
        p_world_object: foot,
        p_world_other: point + inward * offset_m,
        normal_into_object: inward,
        gap_m: -distance_in - offset_m,
        projection: s,
        mu,
    })
}

impl ContactBodies<'_> {
    /// Edge `edge` of the object: (start, end) vertex.
    fn edge(&self, edge: usize) -> Option<(Vector2<f64>, Vector2<f64>)> {
        let vertices = self.object_vertices_in_world_m;
        let n = vertices.len();
        Some((*vertices.get(edge)?, *vertices.get((edge + 1) % n)?))
    }

    fn vertex(&self, vertex: usize) -> Option<&Vector2<f64>> {
        self.object_vertices_in_world_m.get(vertex)
    }

    /// Every feature pair of the bodies, in discovery order: per segment its vertex pairs,
    /// then its active endpoints' edge pairs (endpoint 0 first); then the hand's (finger edges,
    /// or palm vertices, then palm endpoint 0 and 1 edges).
    pub fn features(&self) -> Vec<ContactFeature> {
        let n = self.object_vertices_in_world_m.len();
        let mut features = Vec::new();
        for (segment, seg) in self.environment.iter().enumerate() {
            features
                .extend((0..n).map(|vertex| ContactFeature::VertexOnSegment { segment, vertex }));
            for endpoint in (0..2).filter(|&e| seg.endpoint_active[e]) {
                features.extend((0..n).map(|edge| ContactFeature::SegmentEndOnEdge {
                    segment,
                    endpoint,
                    edge,
                }));
            }
        }
        match self.hand.map(|h| h.shape) {
            Some(HandInWorld::Finger { .. }) => {
                features.extend((0..n).map(|edge| ContactFeature::FingerOnEdge { edge }));
            }
            Some(HandInWorld::Palm { .. }) => {
                features.extend((0..n).map(|vertex| ContactFeature::VertexOnPalm { vertex }));
                for endpoint in 0..2 {
                    features.extend(
                        (0..n).map(|edge| ContactFeature::PalmEndOnEdge { endpoint, edge }),
                    );
                }
            }
            None => {}
        }
        features
    }

    /// The geometry of `feature`, whatever its gap; `None` when the feature does not exist in
    /// these bodies (an index out of range, a palm pair on a finger, no hand) or its segment
    /// or edge is degenerate. Endpoint activity is not checked.
    pub fn evaluate(&self, feature: ContactFeature) -> Option<ContactGeometry> {
        match feature {
            ContactFeature::VertexOnSegment { segment, vertex } => {
                let seg = self.environment.get(segment)?;
                vertex_on_segment(feature, self.vertex(vertex)?, seg.endpoints(), seg.mu)
            }
            ContactFeature::SegmentEndOnEdge {
                segment,
                endpoint,
                edge,
            } => {
                let seg = self.environment.get(segment)?;
                let point = *seg.endpoints().get(endpoint)?;
                point_on_edge(feature, &point, self.edge(edge)?, 0.0, seg.mu)
            }
            ContactFeature::FingerOnEdge { edge } => {
                let hand = self.hand?;
                let HandInWorld::Finger {
                    center_in_world_m,
                    radius_m,
                } = hand.shape
                else {
                    return None;
                };
                point_on_edge(
                    feature,
                    &center_in_world_m,
                    self.edge(edge)?,
                    radius_m,
                    hand.mu,
                )
            }
            ContactFeature::VertexOnPalm { vertex } => {
                let hand = self.hand?;
                vertex_on_segment(
                    feature,
                    self.vertex(vertex)?,
                    hand.palm_endpoints()?,
                    hand.mu,
                )
            }
            ContactFeature::PalmEndOnEdge { endpoint, edge } => {
                let hand = self.hand?;
                let point = *hand.palm_endpoints()?.get(endpoint)?;
                point_on_edge(feature, &point, self.edge(edge)?, 0.0, hand.mu)
            }
        }
    }

    /// The pairs inside `window`, in discovery order ([`ContactBodies::features`]), without
    /// the phantom pairs of a pointed feature (a segment or palm end, the finger) that is not
    /// inside the object (`PointedFeature`).
    pub fn detect(&self, window: &GapWindow) -> Vec<ContactGeometry> {
        let all: Vec<ContactGeometry> = self
            .features()
            .into_iter()
            .filter_map(|f| self.evaluate(f))
            .collect();
        // The largest gap of each pointed feature over every edge of the polygon.
        let mut largest: Vec<(PointedFeature, f64)> = Vec::new();
        for c in &all {
            if let Some(key) = PointedFeature::of(&c.feature) {
                match largest.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, gap)) => *gap = gap.max(c.gap_m),
                    None => largest.push((key, c.gap_m)),
                }
            }
        }
        all.into_iter()
            .filter(|c| window.accepts(c))
            .filter(|c| {
                let Some(key) = PointedFeature::of(&c.feature) else {
                    return true;
                };
                let max_gap = largest
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map_or(c.gap_m, |(_, g)| *g);
                if max_gap > 0.0 {
                    // Outside some edge's half-plane: it does not penetrate the object.
                    c.gap_m >= 0.0
                } else {
                    // Inside: only its nearest edge pushes it out.
                    c.gap_m >= max_gap - NEAREST_EDGE_TOLERANCE_M
                }
            })
            .collect()
    }
}

/// Two edges whose gaps to an inside point differ by less than this are equally near (m): the
/// point sits on the bisector of a corner.
pub const NEAREST_EDGE_TOLERANCE_M: f64 = 1e-9;

/// The pointed feature of another body in an edge pair: a segment endpoint, the finger, a palm
/// endpoint. Its pairs with the object's edges are contacts only where it can touch the
/// object:
///
/// * outside one edge's half-plane (a positive gap to that edge's line) it is separated from
///   the (convex) object, so a negative gap to another edge is no penetration: it lies beyond a
///   corner. A palm end resting on a square's side a few millimetres from a corner projects
///   onto the adjacent perpendicular edge exactly at its end, with a "gap" of minus those
///   millimetres: taken as a contact, that phantom penetration made the step QP push the cube
///   by ~35 mm and turn it by exactly μ = 1.2 rad in one tick (the friction-cone edges
///   `n ± μ t` of the phantom row), the simulator's teleport the fault-injection runs found;
/// * inside every edge's half-plane it penetrates, and only its nearest edge (the largest gap)
///   is the way out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PointedFeature {
    SegmentEnd { segment: usize, endpoint: usize },
    Finger,
    PalmEnd { endpoint: usize },
}

impl PointedFeature {
    fn of(feature: &ContactFeature) -> Option<Self> {
        match *feature {
            ContactFeature::SegmentEndOnEdge {
                segment, endpoint, ..
            } => Some(Self::SegmentEnd { segment, endpoint }),
            ContactFeature::FingerOnEdge { .. } => Some(Self::Finger),
            ContactFeature::PalmEndOnEdge { endpoint, .. } => Some(Self::PalmEnd { endpoint }),
            ContactFeature::VertexOnSegment { .. } | ContactFeature::VertexOnPalm { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotate;

    const H: f64 = 0.05;
    const WINDOW: GapWindow = GapWindow {
        max_gap_m: 5e-3,
        max_penetration_m: 5e-3,
    };

    fn square(half: f64, world_from_object: &Pose2) -> Vec<Vector2<f64>> {
        [[-half, -half], [half, -half], [half, half], [-half, half]]
            .iter()
            .map(|p| world_from_object.transform_point(&Vector2::new(p[0], p[1])))
            .collect()
    }

    fn table() -> Segment {
        Segment {
            start_in_world_m: Vector2::new(-0.5, 0.0),
            end_in_world_m: Vector2::new(0.5, 0.0),
            endpoint_active: [true, true],
            mu: 0.8,
        }
    }

    fn find(found: &[ContactGeometry], feature: ContactFeature) -> ContactGeometry {
        *found
            .iter()
            .find(|c| c.feature == feature)
            .unwrap_or_else(|| panic!("{feature:?} not in {found:?}"))
    }

    #[test]
    fn a_tilted_block_on_a_table_rests_on_one_corner_with_the_other_lifted() {
        // Turned by θ < 0 about its right bottom corner, which sits at (0.01, 0): the left
        // corner is 2h·sin|θ| above the table, the top corners far above.
        let theta: f64 = -0.02;
        let corner = Vector2::new(0.01, 0.0);
        let object = Pose2::new(theta, corner - rotate(&Vector2::new(H, -H), theta));
        let vertices = square(H, &object);
        let environment = [table()];
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &environment,
            hand: None,
        };
        let found = bodies.detect(&WINDOW);
        let features: Vec<ContactFeature> = found.iter().map(|c| c.feature).collect();
        assert_eq!(
            features,
            [0, 1].map(|vertex| ContactFeature::VertexOnSegment { segment: 0, vertex })
        );
        let (left, right) = (found[0], found[1]);
        assert!(
            (left.gap_m - 2.0 * H * theta.abs().sin()).abs() < 1e-15,
            "{left:?}"
        );
        assert!(right.gap_m.abs() < 1e-15, "{right:?}");
        for c in &found {
            assert_eq!(c.normal_into_object, Vector2::new(0.0, 1.0));
            assert_eq!(c.tangent(), Vector2::new(-1.0, 0.0));
            assert_eq!(c.p_world_pointed(), c.p_world_object);
            assert!((c.p_world_other - Vector2::new(c.p_world_object.x, 0.0)).norm() < 1e-15);
            assert!((c.projection - (c.p_world_object.x + 0.5)).abs() < 1e-15);
            assert_eq!(c.mu, 0.8);
        }
        // The window: 1 mm of gap allowed, the lifted corner (2 mm) drops out.
        let tight = GapWindow {
            max_gap_m: 1e-3,
            ..WINDOW
        };
        assert_eq!(bodies.detect(&tight).len(), 1);
    }

    #[test]
    fn a_disk_finger_on_a_tilted_top_edge_has_its_distance_minus_the_radius() {
        let theta: f64 = 0.1;
        let object = Pose2::new(theta, Vector2::new(0.0, H));
        let vertices = square(H, &object);
        let (radius, d) = (0.004, 0.001);
        // The finger's centre above the top edge's midpoint, offset along the edge by 1 cm.
        let normal_out = rotate(&Vector2::new(0.0, 1.0), theta);
        let along = rotate(&Vector2::new(1.0, 0.0), theta);
        let center = object.translation + normal_out * (H + radius + d) + along * 0.01;
        let tip = Pose2::new(0.3, center);
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &[],
            hand: Some(Hand::finger(&tip, radius, 1.2)),
        };
        let found = bodies.detect(&WINDOW);
        assert_eq!(found.len(), 1, "{found:?}");
        let c = find(&found, ContactFeature::FingerOnEdge { edge: 2 });
        // Closed form: (centre − c)·n − h − r.
        let expected = (center - object.translation).dot(&normal_out) - H - radius;
        assert!((c.gap_m - expected).abs() < 1e-15 && (c.gap_m - d).abs() < 1e-15);
        assert!((c.normal_into_object + normal_out).norm() < 1e-15);
        assert!((c.p_world_other - (center - normal_out * radius)).norm() < 1e-15);
        assert!((c.p_world_object - (center - normal_out * (radius + d))).norm() < 1e-15);
        assert_eq!(c.p_world_pointed(), c.p_world_other);
        // Edge 2 runs from vertex 2 (right) to 3 (left): 1 cm right of the middle is s = 0.4.
        assert!((c.projection - 0.4).abs() < 1e-12);
        assert_eq!(c.mu, 1.2);
    }

    #[test]
    fn a_turned_palm_on_a_cube_touches_its_top_vertices() {
        // The 4.35 cm cube on the table, a palm from (0.03, 0) to (−0.03, 0) in the hand frame
        // (the object below it), the hand d above the top face and turned by φ.
        let h = 0.02175;
        let (phi, d): (f64, f64) = (0.01, 2e-4);
        let object = Pose2::new(0.0, Vector2::new(0.0, h));
        let vertices = square(h, &object);
        let hand_pose = Pose2::new(phi, Vector2::new(0.0, 2.0 * h + d));
        let palm = Hand::palm(
            &hand_pose,
            &Vector2::new(0.03, 0.0),
            &Vector2::new(-0.03, 0.0),
            1.0,
        );
        let environment = [table()];
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &environment,
            hand: Some(palm),
        };
        let found = bodies.detect(&WINDOW);
        let hand: Vec<ContactFeature> = found
            .iter()
            .map(|c| c.feature)
            .filter(|f| !f.is_environment())
            .collect();
        assert_eq!(
            hand,
            [2, 3].map(|vertex| ContactFeature::VertexOnPalm { vertex })
        );
        // Closed form: gap (p − tip)·n with n = (sin φ, −cos φ): h sin φ + d cos φ at vertex 2,
        // −h sin φ + d cos φ at vertex 3.
        let n = Vector2::new(phi.sin(), -phi.cos());
        for (vertex, sign) in [(2, 1.0), (3, -1.0)] {
            let c = find(&found, ContactFeature::VertexOnPalm { vertex });
            let expected = sign * h * phi.sin() + d * phi.cos();
            assert!((c.gap_m - expected).abs() < 1e-15, "{c:?}");
            assert!((c.normal_into_object - n).norm() < 1e-15);
            assert!((c.p_world_other - (c.p_world_object - n * c.gap_m)).norm() < 1e-15);
        }
        // Palm ends beyond the side edges' ends: no endpoint pair; the table touches vertices 0, 1.
        assert_eq!(found.len(), 4, "{found:?}");
        assert!(found[..2].iter().all(|c| c.feature.is_environment()));
    }

    #[test]
    fn a_step_corner_is_one_endpoint_pair_with_the_edge_normal() {
        let ends = [
            [Vector2::new(-0.5, 0.02), Vector2::new(0.0, 0.02)],
            [Vector2::new(0.0, 0.02), Vector2::new(0.0, 0.0)],
            [Vector2::new(0.0, 0.0), Vector2::new(0.5, 0.0)],
        ];
        let active = unshared_endpoints(&ends);
        assert_eq!(active, [[true, true], [false, true], [false, true]]);
        let environment: Vec<Segment> = ends
            .iter()
            .zip(&active)
            .map(|([a, b], e)| Segment {
                start_in_world_m: *a,
                end_in_world_m: *b,
                endpoint_active: *e,
                mu: 0.5,
            })
            .collect();
        // Tilted by θ with the middle of its bottom edge on the upper corner (0, 0.02).
        let theta: f64 = -0.3;
        let object = Pose2::new(
            theta,
            Vector2::new(0.0, 0.02) - rotate(&Vector2::new(0.0, -H), theta),
        );
        let vertices = square(H, &object);
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &environment,
            hand: None,
        };
        let corner: Vec<ContactGeometry> = bodies
            .detect(&WINDOW)
            .into_iter()
            .filter(|c| matches!(c.feature, ContactFeature::SegmentEndOnEdge { .. }))
            .collect();
        assert_eq!(corner.len(), 1, "{corner:?}");
        let c = corner[0];
        assert_eq!(
            c.feature,
            ContactFeature::SegmentEndOnEdge {
                segment: 0,
                endpoint: 1,
                edge: 0
            }
        );
        assert!(c.gap_m.abs() < 1e-15);
        assert!((c.projection - 0.5).abs() < 1e-12);
        assert_eq!(c.p_world_pointed(), Vector2::new(0.0, 0.02));
        let n = Vector2::new(-theta.sin(), theta.cos());
        assert!((c.normal_into_object - n).norm() < 1e-12);
    }

    #[test]
    fn features_come_in_discovery_order_and_missing_ones_evaluate_to_none() {
        let vertices = square(H, &Pose2::new(0.0, Vector2::new(0.0, H)));
        let mut seg = table();
        seg.endpoint_active = [false, true];
        let environment = [seg];
        let palm = Hand::palm(
            &Pose2::identity(),
            &Vector2::new(0.1, 0.2),
            &Vector2::new(-0.1, 0.2),
            1.0,
        );
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &environment,
            hand: Some(palm),
        };
        let features = bodies.features();
        assert_eq!(features.len(), 4 + 4 + 4 + 2 * 4);
        assert_eq!(
            features[4],
            ContactFeature::SegmentEndOnEdge {
                segment: 0,
                endpoint: 1,
                edge: 0
            }
        );
        assert_eq!(features[8], ContactFeature::VertexOnPalm { vertex: 0 });
        assert_eq!(
            features[12],
            ContactFeature::PalmEndOnEdge {
                endpoint: 0,
                edge: 0
            }
        );
        assert!(
            bodies
                .evaluate(ContactFeature::FingerOnEdge { edge: 0 })
                .is_none()
        );
        assert!(
            bodies
                .evaluate(ContactFeature::VertexOnSegment {
                    segment: 1,
                    vertex: 0
                })
                .is_none()
        );
        assert!(
            bodies
                .evaluate(ContactFeature::VertexOnPalm { vertex: 4 })
                .is_none()
        );
        // Inactive endpoints still evaluate; the far side of the polygon is outside the window.
        let far = bodies
            .evaluate(ContactFeature::PalmEndOnEdge {
                endpoint: 0,
                edge: 0,
            })
            .expect("exists");
        assert!(!WINDOW.accepts(&far));
        // Degenerate segment and polygon: no pairs, no panic.
        let point = [Vector2::new(0.0, 0.0); 3];
        let degenerate = [Segment {
            start_in_world_m: Vector2::zeros(),
            end_in_world_m: Vector2::zeros(),
            endpoint_active: [true, true],
            mu: 0.5,
        }];
        let broken = ContactBodies {
            object_vertices_in_world_m: &point,
            environment: &degenerate,
            hand: None,
        };
        assert!(broken.detect(&WINDOW).is_empty());
        let empty = ContactBodies {
            object_vertices_in_world_m: &[],
            ..broken
        };
        assert!(empty.features().is_empty());
    }

    #[test]
    fn a_palm_end_on_a_side_near_a_corner_touches_that_side_only() {
        // The cube of the simulator's teleport: a 43.5 mm square turned a quarter (vertex 1 at
        // the top right, edge 0 its right side, edge 1 its top), a flat palm whose start end
        // rests on the right side 3 mm below the corner. Against the top edge's line the end is
        // "3 mm inside" and projects exactly on its start (the edges are perpendicular): a
        // phantom pair.
        let half = 0.02175;
        let object = Pose2::new(std::f64::consts::FRAC_PI_2, Vector2::new(0.0, half));
        let vertices = square(half, &object);
        // Vertex 1 (object (+h, -h)) is at the world's (h, 2h) after the quarter turn.
        let corner = vertices[1];
        let end_on_side = corner + Vector2::new(0.0, -0.003);
        let palm = Hand::palm(
            &Pose2::new(0.0, end_on_side - Vector2::new(0.03, 0.0)),
            &Vector2::new(0.03, 0.0),
            &Vector2::new(-0.03, 0.0),
            1.2,
        );
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &[],
            hand: Some(palm),
        };
        let ends: Vec<ContactGeometry> = bodies
            .detect(&WINDOW)
            .into_iter()
            .filter(|c| matches!(c.feature, ContactFeature::PalmEndOnEdge { endpoint: 0, .. }))
            .collect();
        assert_eq!(ends.len(), 1, "{ends:?}");
        assert_eq!(
            ends[0].feature,
            ContactFeature::PalmEndOnEdge {
                endpoint: 0,
                edge: 0
            }
        );
        assert!(ends[0].gap_m.abs() < 1e-12, "{:?}", ends[0]);
        // The phantom is still there to evaluate (its gap is what it is), just not a contact.
        let phantom = bodies
            .evaluate(ContactFeature::PalmEndOnEdge {
                endpoint: 0,
                edge: 1,
            })
            .expect("geometry");
        assert!((phantom.gap_m + 0.003).abs() < 1e-12, "{phantom:?}");
        assert!(phantom.projection.abs() < 1e-9, "{phantom:?}");
        assert!(WINDOW.accepts(&phantom), "the window alone would take it");
    }

    #[test]
    fn a_point_inside_the_object_pairs_with_its_nearest_edge_only() {
        let object = Pose2::new(0.0, Vector2::new(0.0, H));
        let vertices = square(H, &object);
        // A table end 2 mm inside the right side and 4 mm inside the bottom.
        let step = Segment {
            start_in_world_m: Vector2::new(-0.5, 0.004),
            end_in_world_m: Vector2::new(H - 0.002, 0.004),
            endpoint_active: [false, true],
            mu: 0.5,
        };
        let environment = [step];
        let bodies = ContactBodies {
            object_vertices_in_world_m: &vertices,
            environment: &environment,
            hand: None,
        };
        let ends: Vec<ContactGeometry> = bodies
            .detect(&WINDOW)
            .into_iter()
            .filter(|c| matches!(c.feature, ContactFeature::SegmentEndOnEdge { .. }))
            .collect();
        assert_eq!(ends.len(), 1, "{ends:?}");
        assert_eq!(
            ends[0].feature,
            ContactFeature::SegmentEndOnEdge {
                segment: 0,
                endpoint: 1,
                edge: 1
            }
        );
        assert!((ends[0].gap_m + 0.002).abs() < 1e-12);
    }
}
