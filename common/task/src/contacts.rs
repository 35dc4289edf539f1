//! Finding the active contacts of a configuration: which feature pairs touch, where, with which
//! normal and friction.
//!
//! The pairs and their geometry are the simulator's (`services/sim/src/contact.rs`, ARCHITECTURE
//! §5): object vertex on environment segment, environment segment endpoint on object edge,
//! finger (disk) on object edge, object vertex on palm, palm endpoint on object edge, with the
//! same indices (vertex `i` of the polygon, edge `i` from vertex `i` to `i + 1`, endpoint 0 the
//! start and 1 the end) and the same rule for corners (an endpoint shared with an earlier
//! segment takes no part). A pair is active when its point projects onto the segment or edge
//! and its gap lies in `[-max_penetration_m, contact_tolerance_m]`. Every normal points **into
//! the object**. The contact point is the pointed feature's: the vertex, the segment or palm
//! endpoint, or the finger's rim point.

use sg_config::HandShape;
use sg_geometry::{Pose2, Vector2, left_of};

use crate::task::Task;

/// Slack on the projection parameter `s ∈ [0, 1]` (dimensionless), as in the simulator: a
/// point exactly at an end of an edge counts as inside despite rounding.
const PROJECTION_SLACK: f64 = 1e-9;

/// Two segment endpoints closer than this are one corner (m), as in the simulator.
const SHARED_ENDPOINT_TOLERANCE_M: f64 = 1e-9;

/// Which feature of the object touches which feature of the environment or the hand: the same
/// pairs, fields and meaning as the simulator's `ContactFeature`, so a planned contact can be
/// compared with the simulator's truth contact by contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SceneContact {
    /// Object vertex `vertex` on environment segment `segment`.
    VertexOnSegment {
        /// Object vertex index.
        vertex: usize,
        /// Environment segment index.
        segment: usize,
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

impl SceneContact {
    /// Whether the object touches the environment (else the hand).
    pub fn is_environment(&self) -> bool {
        matches!(
            self,
            Self::VertexOnSegment { .. } | Self::SegmentEndOnEdge { .. }
        )
    }
}

/// One active contact in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoundContact {
    /// The feature pair.
    pub feature: SceneContact,
    /// Contact point in the world (m): the vertex, endpoint or finger rim point.
    pub point_in_world: Vector2<f64>,
    /// Unit normal into the object, in the world.
    pub normal_in_world: Vector2<f64>,
    /// Signed gap along the normal (m; negative is penetration).
    pub gap_m: f64,
    /// Friction coefficient of the pair.
    pub mu: f64,
}

/// The point `p` against the segment `a → b`: projection parameter, unit left normal of
/// `a → b` and the signed distance of `p` along it. `None` for a degenerate segment.
fn against_segment(
    p: &Vector2<f64>,
    a: &Vector2<f64>,
    b: &Vector2<f64>,
) -> Option<(f64, Vector2<f64>, f64)> {
    let d = b - a;
    let length_sq = d.norm_squared();
    if length_sq <= 0.0 || !length_sq.is_finite() {
        return None;
    }
    let s = (p - a).dot(&d) / length_sq;
    let left = left_of(&d) / length_sq.sqrt();
    Some((s, left, (p - a).dot(&left)))
}

fn v(p: [f64; 2]) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

/// The bounds a gap must lie in, and the projection rule.
#[derive(Debug, Clone, Copy)]
struct Window {
    tolerance_m: f64,
    max_penetration_m: f64,
}

impl Window {
    fn accepts(&self, s: f64, gap_m: f64) -> bool {
        (-PROJECTION_SLACK..=1.0 + PROJECTION_SLACK).contains(&s)
            && gap_m <= self.tolerance_m
            && gap_m >= -self.max_penetration_m
    }
}

/// A vertex on a segment whose free (object) side is its left.
fn vertex_on_segment(
    feature: SceneContact,
    vertex: &Vector2<f64>,
    (a, b): (Vector2<f64>, Vector2<f64>),
    mu: f64,
    window: Window,
) -> Option<FoundContact> {
    let (s, left, distance) = against_segment(vertex, &a, &b)?;
    window.accepts(s, distance).then_some(FoundContact {
        feature,
        point_in_world: *vertex,
        normal_in_world: left,
        gap_m: distance,
        mu,
    })
}

/// A point of another body (offset by a finger radius) against object edge `(a, b)` of the
/// counter-clockwise polygon, whose left normal points into the object.
fn point_on_edge(
    feature: SceneContact,
    point: &Vector2<f64>,
    (a, b): (Vector2<f64>, Vector2<f64>),
    offset_m: f64,
    mu: f64,
    window: Window,
) -> Option<FoundContact> {
    let (s, inward, distance_in) = against_segment(point, &a, &b)?;
    let gap_m = -distance_in - offset_m;
    window.accepts(s, gap_m).then_some(FoundContact {
        feature,
        point_in_world: point + inward * offset_m,
        normal_in_world: inward,
        gap_m,
        mu,
    })
}

/// The object's edges in the world, edge `i` from vertex `i` to `i + 1`.
fn edges(vertices: &[Vector2<f64>]) -> impl Iterator<Item = (usize, (Vector2<f64>, Vector2<f64>))> {
    let n = vertices.len();
    (0..n).map(move |i| (i, (vertices[i], vertices[(i + 1) % n])))
}

/// Which endpoints of each segment take part in endpoint-on-edge pairs: not one shared with an
/// earlier segment (a corner is one contact, not two).
fn active_endpoints(task: &Task) -> Vec<[bool; 2]> {
    let mut seen: Vec<Vector2<f64>> = Vec::new();
    let mut active = Vec::with_capacity(task.environment.len());
    for seg in &task.environment {
        let ends = [v(seg.start_in_world_m), v(seg.end_in_world_m)];
        active.push(ends.map(|e| {
            !seen
                .iter()
                .any(|p| (p - e).norm() <= SHARED_ENDPOINT_TOLERANCE_M)
        }));
        seen.extend(ends);
    }
    active
}

/// The active environment contacts at `world_from_object`, in discovery order (by segment,
/// vertex pairs before endpoint pairs).
pub fn environment_contacts(task: &Task, world_from_object: &Pose2) -> Vec<FoundContact> {
    let window = window(task);
    let vertices = vertices_in_world(task, world_from_object);
    let active = active_endpoints(task);
    let mut found = Vec::new();
    for (segment, seg) in task.environment.iter().enumerate() {
        let mu = task
            .mu_environment(segment)
            .unwrap_or(task.friction.mu_object_environment);
        let ends = (v(seg.start_in_world_m), v(seg.end_in_world_m));
        for (vertex, p) in vertices.iter().enumerate() {
            let feature = SceneContact::VertexOnSegment { vertex, segment };
            found.extend(vertex_on_segment(feature, p, ends, mu, window));
        }
        for (endpoint, point) in [ends.0, ends.1].iter().enumerate() {
            if !active[segment][endpoint] {
                continue;
            }
            for (edge, e) in edges(&vertices) {
                let feature = SceneContact::SegmentEndOnEdge {
                    segment,
                    endpoint,
                    edge,
                };
                found.extend(point_on_edge(feature, point, e, 0.0, mu, window));
            }
        }
    }
    found
}

/// The active hand contacts at the given poses (in the world), in discovery order.
pub fn hand_contacts(
    task: &Task,
    world_from_object: &Pose2,
    world_from_hand: &Pose2,
) -> Vec<FoundContact> {
    let window = window(task);
    let vertices = vertices_in_world(task, world_from_object);
    let mu = task.friction.mu_object_hand;
    let mut found = Vec::new();
    match task.hand.shape {
        HandShape::PointFinger { radius_m } => {
            let tip = world_from_hand.translation;
            for (edge, e) in edges(&vertices) {
                let feature = SceneContact::FingerOnEdge { edge };
                found.extend(point_on_edge(feature, &tip, e, radius_m, mu, window));
            }
        }
        HandShape::Palm {
            start_in_hand_m,
            end_in_hand_m,
        } => {
            let palm = (
                world_from_hand.transform_point(&v(start_in_hand_m)),
                world_from_hand.transform_point(&v(end_in_hand_m)),
            );
            for (vertex, p) in vertices.iter().enumerate() {
                let feature = SceneContact::VertexOnPalm { vertex };
                found.extend(vertex_on_segment(feature, p, palm, mu, window));
            }
            for (endpoint, point) in [palm.0, palm.1].iter().enumerate() {
                for (edge, e) in edges(&vertices) {
                    let feature = SceneContact::PalmEndOnEdge { endpoint, edge };
                    found.extend(point_on_edge(feature, point, e, 0.0, mu, window));
                }
            }
        }
    }
    found
}

fn window(task: &Task) -> Window {
    Window {
        tolerance_m: task.contact_tolerance_m,
        max_penetration_m: task.max_penetration_m,
    }
}

/// The object's vertices in the world.
pub fn vertices_in_world(task: &Task, world_from_object: &Pose2) -> Vec<Vector2<f64>> {
    task.object
        .vertices_m
        .iter()
        .map(|p| world_from_object.transform_point(&v(*p)))
        .collect()
}
