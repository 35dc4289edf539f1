//! The simulated bodies, taken from a [`SimWorld`] once: the object polygon, the fixed
//! environment segments and the hand geometry, with the numbers the step needs precomputed.
//!
//! Frames: `world` is the task plane (x right, y up, gravity −y); the object frame is fixed to
//! the object, the hand (tip) frame to the hand geometry.

use sg_config::{HandShape, SimWorld};
use sg_geometry::Vector2;

/// The manipulated object: a rigid convex polygon.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectBody {
    /// Vertices in the object frame, counter-clockwise (m).
    pub vertices_in_object_m: Vec<Vector2<f64>>,
    /// Mass (kg); `None` is weightless (gravity ignored).
    pub mass_kg: Option<f64>,
    /// Center of mass in the object frame (m).
    pub com_in_object_m: Vector2<f64>,
    /// Largest vertex distance from the object frame's origin (m): the lever arm that makes the
    /// rotational part of the quasi-dynamic regularizer comparable to the translational one.
    pub radius_m: f64,
}

impl ObjectBody {
    /// Number of vertices (and of edges: edge `i` runs from vertex `i` to vertex `i + 1`).
    pub fn vertex_count(&self) -> usize {
        self.vertices_in_object_m.len()
    }
}

/// A fixed environment segment; the free side is to the left of `start → end`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentBody {
    /// First endpoint in the world (m).
    pub start_in_world_m: Vector2<f64>,
    /// Second endpoint in the world (m).
    pub end_in_world_m: Vector2<f64>,
    /// Object–segment friction coefficient.
    pub mu: f64,
    /// Whether the endpoint (0 start, 1 end) takes part in endpoint-vs-edge contacts: `false`
    /// for an endpoint shared with an earlier segment, so a corner is one contact, not two.
    pub endpoint_active: [bool; 2],
}

/// The hand geometry in the hand (tip) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandGeometry {
    /// A disk finger of radius `radius_m` (0: a point) centered at the tip origin.
    Finger {
        /// Radius (m).
        radius_m: f64,
    },
    /// A flat palm segment; the object is to the left of `start → end`.
    Palm {
        /// First endpoint in the tip frame (m).
        start_in_tip_m: Vector2<f64>,
        /// Second endpoint in the tip frame (m).
        end_in_tip_m: Vector2<f64>,
    },
}

/// Everything geometric and frictional about the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Bodies {
    /// The object.
    pub object: ObjectBody,
    /// The fixed environment segments.
    pub environment: Vec<EnvironmentBody>,
    /// The hand geometry.
    pub hand: HandGeometry,
    /// Object–hand friction coefficient.
    pub mu_hand: f64,
    /// Gravitational acceleration along −y (m/s²).
    pub gravity_m_per_s2: f64,
}

// Two segment endpoints closer than this are one corner (m): the contact geometry's.
use sg_geometry::contact_pairs::SHARED_ENDPOINT_TOLERANCE_M;

fn v(p: [f64; 2]) -> Vector2<f64> {
    Vector2::new(p[0], p[1])
}

impl Bodies {
    /// The bodies of a (validated) world.
    pub fn from_world(world: &SimWorld) -> Self {
        let o = &world.object;
        let vertices: Vec<Vector2<f64>> = o.vertices_m.iter().map(|p| v(*p)).collect();
        let radius_m = vertices.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let object = ObjectBody {
            vertices_in_object_m: vertices,
            mass_kg: o.mass_kg,
            com_in_object_m: v(o.center_of_mass_m()),
            radius_m,
        };
        let mut environment: Vec<EnvironmentBody> = Vec::with_capacity(world.environment.len());
        for (i, seg) in world.environment.iter().enumerate() {
            let ends = [v(seg.start_in_world_m), v(seg.end_in_world_m)];
            let endpoint_active = ends.map(|e| {
                !environment.iter().any(|prev| {
                    [prev.start_in_world_m, prev.end_in_world_m]
                        .iter()
                        .any(|p| (p - e).norm() <= SHARED_ENDPOINT_TOLERANCE_M)
                })
            });
            environment.push(EnvironmentBody {
                start_in_world_m: ends[0],
                end_in_world_m: ends[1],
                mu: world
                    .mu_environment(i)
                    .unwrap_or(world.friction.mu_object_environment),
                endpoint_active,
            });
        }
        let hand = match world.hand.shape {
            HandShape::PointFinger { radius_m } => HandGeometry::Finger { radius_m },
            HandShape::Palm {
                start_in_hand_m,
                end_in_hand_m,
            } => HandGeometry::Palm {
                start_in_tip_m: v(start_in_hand_m),
                end_in_tip_m: v(end_in_hand_m),
            },
        };
        Self {
            object,
            environment,
            hand,
            mu_hand: world.friction.mu_object_hand,
            gravity_m_per_s2: world.gravity_m_per_s2,
        }
    }
}
