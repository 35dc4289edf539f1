//! [`SimWorld`]: one simulator world file, `config/worlds/<world>.toml`.
//!
//! Everything is planar, in the task plane: the `world` frame of the simulator is the task
//! plane, with gravity along −y. The object frame is fixed to the object, the hand frame to the
//! hand (a point finger sits at the hand frame's origin).

use serde::{Deserialize, Serialize};

use sg_geometry::bounds::{MAX_GRAVITY_M_PER_S2, MAX_HAND_SIZE_M, MAX_MASS_KG};

use crate::check;
use crate::{ConfigError, ConfigKind};

/// A simulator world: object, environment, hand, friction, sensor noise and stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimWorld {
    /// File kind tag, `"sim_world"` (optional; default: absent, then the file's directory decides,
    /// see the crate docs). Any other value is rejected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<ConfigKind>,
    /// Free text for humans and logs (default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Simulation time step, one quasi-static QP per step (s, default: 0.002, > 0). A setup that
    /// uses this world must have `1 / rates.servo_hz` equal to it.
    #[serde(default = "defaults::time_step_s")]
    pub time_step_s: f64,
    /// Pacing, `"realtime"` or `"lockstep"` (default: `"realtime"`).
    #[serde(default)]
    pub mode: SimMode,
    /// Gravitational acceleration along world −y (m/s², default: 9.81, ≥ 0, at most 100). Only
    /// acts on an object with `object.mass_kg`.
    #[serde(default = "defaults::gravity_m_per_s2")]
    pub gravity_m_per_s2: f64,
    /// The manipulated object (required).
    pub object: Object,
    /// Fixed environment segments, `[[environment]]` tables (at least one: a shared grasp is
    /// formed with the environment, and without one the object falls forever).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environment: Vec<EnvironmentSegment>,
    /// Friction coefficients per contact pair (required).
    pub friction: Friction,
    /// The hand and its impedance (required).
    pub hand: Hand,
    /// Simulated FT sensor noise and bias (default: noiseless, unbiased).
    #[serde(default)]
    pub ft_sensor: FtSensor,
}

/// How the simulator paces its steps (ARCHITECTURE §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SimMode {
    /// One step per `time_step_s` of wall-clock time, like a robot.
    #[default]
    Realtime,
    /// Step k+1 only after the command answering step k arrived: deterministic system tests.
    Lockstep,
}

/// A planar pose `world_from_x`: position and heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    /// x of the frame's origin (m, within ±10, the workspace bound).
    pub x_m: f64,
    /// y of the frame's origin (m, within ±10).
    pub y_m: f64,
    /// Rotation of the frame, counter-clockwise (rad).
    pub theta_rad: f64,
}

impl Pose2 {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check::coordinate(&format!("{prefix}.x_m"), self.x_m)?;
        check::coordinate(&format!("{prefix}.y_m"), self.y_m)?;
        check::finite(&format!("{prefix}.theta_rad"), self.theta_rad)
    }
}

/// The object: a rigid convex polygon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// Polygon vertices `[x, y]` in the object frame, counter-clockwise, convex, at least 3, no
    /// repeated or collinear vertices, each coordinate within ±10 (m, required).
    pub vertices_m: Vec<[f64; 2]>,
    /// Mass; absent means weightless, gravity ignored (kg, default: absent, > 0, at most 1000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Center of mass in the object frame, inside the polygon (m, default: absent = the
    /// polygon's area centroid, see [`Object::center_of_mass_m`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass_m: Option<[f64; 2]>,
    /// Initial pose `world_from_object` (m, m, rad, required).
    pub initial_world_from_object: Pose2,
}

impl Object {
    /// The effective center of mass in the object frame: `center_of_mass_m`, or the polygon's
    /// area centroid (m). Meaningful on a validated object.
    #[must_use]
    pub fn center_of_mass_m(&self) -> [f64; 2] {
        self.center_of_mass_m
            .unwrap_or_else(|| polygon_centroid(&self.vertices_m))
    }

    fn validate(&self) -> Result<(), ConfigError> {
        validate_convex_ccw("object.vertices_m", &self.vertices_m)?;
        if let Some(m) = self.mass_kg {
            check::positive("object.mass_kg", m)?;
            check::at_most("object.mass_kg", m, MAX_MASS_KG, "the largest sane mass")?;
        }
        if let Some(c) = self.center_of_mass_m {
            check::point("object.center_of_mass_m", &c)?;
            let n = self.vertices_m.len();
            for i in 0..n {
                let (a, b) = (self.vertices_m[i], self.vertices_m[(i + 1) % n]);
                if check::cross2(check::sub2(b, a), check::sub2(c, a))
                    < -check::POLYGON_CROSS_TOLERANCE_M2
                {
                    return Err(ConfigError::invalid(
                        "object.center_of_mass_m",
                        c,
                        format!("must lie inside the polygon (it is outside edge {i})"),
                    ));
                }
            }
        }
        self.initial_world_from_object
            .validate("object.initial_world_from_object")
    }
}

/// Checks that `vertices` form a simple, convex, counter-clockwise polygon with at least 3
/// vertices and no repeated or collinear vertex.
fn validate_convex_ccw(field: &str, vertices: &[[f64; 2]]) -> Result<(), ConfigError> {
    let n = vertices.len();
    if n < 3 {
        return Err(ConfigError::invalid(
            field,
            vertices,
            format!("a polygon needs at least 3 vertices, got {n}"),
        ));
    }
    for (i, v) in vertices.iter().enumerate() {
        check::point(&format!("{field}[{i}]"), v)?;
    }
    let twice_area: f64 = (0..n)
        .map(|i| check::cross2(vertices[i], vertices[(i + 1) % n]))
        .sum();
    if twice_area < -check::POLYGON_CROSS_TOLERANCE_M2 {
        return Err(ConfigError::invalid(
            field,
            vertices,
            "vertices are clockwise; list them counter-clockwise",
        ));
    }
    let mut turning_rad = 0.0;
    for i in 0..n {
        let (a, b, c) = (vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]);
        let (ab, bc) = (check::sub2(b, a), check::sub2(c, b));
        let cross = check::cross2(ab, bc);
        let k = (i + 1) % n;
        if cross.abs() <= check::POLYGON_CROSS_TOLERANCE_M2 {
            return Err(ConfigError::invalid(
                format!("{field}[{k}]"),
                b,
                "repeated or collinear vertex (the turn there is zero)",
            ));
        }
        if cross < 0.0 {
            return Err(ConfigError::invalid(
                format!("{field}[{k}]"),
                b,
                "polygon is not convex: it turns clockwise at this vertex",
            ));
        }
        turning_rad += cross.atan2(ab[0] * bc[0] + ab[1] * bc[1]);
    }
    // A simple convex polygon turns once; a star polygon with only left turns turns more.
    if (turning_rad - std::f64::consts::TAU).abs() > 1e-6 {
        return Err(ConfigError::invalid(
            field,
            vertices,
            format!(
                "polygon is self-intersecting (it winds {:.3} times)",
                turning_rad / std::f64::consts::TAU
            ),
        ));
    }
    Ok(())
}

/// Area centroid of a (validated, counter-clockwise) polygon (m).
fn polygon_centroid(vertices: &[[f64; 2]]) -> [f64; 2] {
    let n = vertices.len();
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (vertices[i], vertices[(i + 1) % n]);
        let c = check::cross2(p, q);
        a2 += c;
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    [cx / (3.0 * a2), cy / (3.0 * a2)]
}

/// A fixed environment segment (a table top, a wall, a step face).
///
/// The free side, where the object may be, is to the left of `start → end` (a table from
/// `[-0.5, 0]` to `[0.5, 0]` holds objects above it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSegment {
    /// Name for logs and ground truth, e.g. `"table"` (default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// First endpoint in the world frame (m, required, each coordinate within ±10).
    pub start_in_world_m: [f64; 2],
    /// Second endpoint in the world frame, at least 1e-6 m from the first (m, required, each
    /// coordinate within ±10).
    pub end_in_world_m: [f64; 2],
    /// Object–segment friction coefficient overriding `friction.mu_object_environment`
    /// (dimensionless, default: absent, 0 to 10).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
}

/// Coulomb friction coefficients per contact pair (dimensionless).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Object–environment μ, for segments without their own `mu` (dimensionless, required,
    /// 0 to 10).
    pub mu_object_environment: f64,
    /// Object–hand μ (dimensionless, required, 0 to 10).
    pub mu_object_hand: f64,
}

/// The hand: its shape, initial pose and the impedance between commanded and actual pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hand {
    /// Initial pose `world_from_hand`; the first command is this pose (m, m, rad, required).
    pub initial_world_from_hand: Pose2,
    /// Translational spring from the commanded to the actual hand pose, per axis (N/m, default:
    /// 10000, > 0). The simulated FT sensor reports this spring's force.
    #[serde(default = "defaults::hand_stiffness_n_per_m")]
    pub stiffness_n_per_m: f64,
    /// Rotational spring from the commanded to the actual hand pose (N·m/rad, default: 25, > 0).
    #[serde(default = "defaults::hand_stiffness_n_m_per_rad")]
    pub stiffness_n_m_per_rad: f64,
    /// Fastest the simulated arm's flange moves toward a commanded pose: a command farther than
    /// `max_speed_m_per_s · time_step_s` is approached over several ticks, like a real arm's
    /// tool-speed limit, so one jump never shoves the object (m/s, default: 0.25, > 0).
    #[serde(default = "defaults::hand_max_speed_m_per_s")]
    pub max_speed_m_per_s: f64,
    /// The same limit for rotation (rad/s, default: 2.0, > 0).
    #[serde(default = "defaults::hand_max_angular_speed_rad_per_s")]
    pub max_angular_speed_rad_per_s: f64,
    /// The hand's geometry in the hand frame (required), a `[hand.shape]` table with
    /// `type = "point_finger"` or `type = "palm"`.
    pub shape: HandShape,
}

/// Hand geometry, in the hand frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum HandShape {
    /// A point finger, or a disk finger of radius `radius_m`, centered at the hand origin.
    PointFinger {
        /// Finger radius (m, default: 0 = a point, 0 to 1).
        #[serde(default)]
        radius_m: f64,
    },
    /// A flat palm segment; the object is to the left of `start → end` (a palm from `[0.03, 0]`
    /// to `[-0.03, 0]` presses down on what is below it).
    Palm {
        /// First endpoint in the hand frame (m, required, each coordinate within ±10).
        start_in_hand_m: [f64; 2],
        /// Second endpoint in the hand frame, 1e-6 m to 1 m from the first (m, required).
        end_in_hand_m: [f64; 2],
    },
}

impl HandShape {
    /// The shape's rules, with the dotted paths of a `[hand.shape]` table: a radius of 0 to
    /// [`MAX_HAND_SIZE_M`], a palm not degenerate and at most that long.
    fn validate(&self) -> Result<(), ConfigError> {
        let what = "the largest sane hand size";
        match *self {
            Self::PointFinger { radius_m } => {
                check::non_negative("hand.shape.radius_m", radius_m)?;
                check::at_most("hand.shape.radius_m", radius_m, MAX_HAND_SIZE_M, what)
            }
            Self::Palm {
                start_in_hand_m,
                end_in_hand_m,
            } => {
                check::segment(
                    "hand.shape.start_in_hand_m",
                    start_in_hand_m,
                    "hand.shape.end_in_hand_m",
                    end_in_hand_m,
                )?;
                let d = check::sub2(end_in_hand_m, start_in_hand_m);
                let length = d[0].hypot(d[1]);
                if length <= MAX_HAND_SIZE_M {
                    Ok(())
                } else {
                    Err(ConfigError::invalid(
                        "hand.shape.end_in_hand_m",
                        end_in_hand_m,
                        format!(
                            "the palm is {} m long, more than {what} ({MAX_HAND_SIZE_M})",
                            sg_geometry::compact(length)
                        ),
                    ))
                }
            }
        }
    }
}

/// Simulated FT sensor imperfections, applied to the reported wrench in the tool frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FtSensor {
    /// Standard deviation of zero-mean Gaussian noise on each force component (N, default: 0,
    /// ≥ 0).
    #[serde(default)]
    pub force_noise_std_n: f64,
    /// Standard deviation of zero-mean Gaussian noise on each torque component (N·m, default: 0,
    /// ≥ 0).
    #[serde(default)]
    pub torque_noise_std_n_m: f64,
    /// Constant force bias, x y z in the tool frame (N, default: `[0, 0, 0]`).
    #[serde(default)]
    pub force_bias_in_tool_n: [f64; 3],
    /// Constant torque bias, x y z in the tool frame (N·m, default: `[0, 0, 0]`).
    #[serde(default)]
    pub torque_bias_in_tool_n_m: [f64; 3],
    /// Seed of the noise generator; equal seeds give equal runs (integer 0 to 2⁶³−1, default: 0).
    #[serde(default)]
    pub seed: u64,
}

impl Default for FtSensor {
    fn default() -> Self {
        Self {
            force_noise_std_n: 0.0,
            torque_noise_std_n_m: 0.0,
            force_bias_in_tool_n: [0.0; 3],
            torque_bias_in_tool_n_m: [0.0; 3],
            seed: 0,
        }
    }
}

impl SimWorld {
    /// Parses and validates a world from TOML text.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Parse`] (path `<string>`) for bad TOML or schema mismatches,
    /// [`ConfigError::Invalid`] (path `<string>`) for values that break a rule of
    /// [`SimWorld::validate_shared_grasp`].
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        crate::parse_str(std::path::Path::new(crate::IN_MEMORY_PATH), text)
    }

    /// Checks every rule of a world the simulator can step: all numbers finite; `time_step_s`,
    /// mass and stiffnesses positive; gravity, μ, finger radius and noise ≥ 0; the object a
    /// convex counter-clockwise polygon with its center of mass inside; segments and palm not
    /// degenerate; `kind`, if present, is `"sim_world"`; and the sane physical ranges of
    /// [`sg_geometry::bounds`]: every coordinate of a vertex, segment end, palm end and pose
    /// within ±10 m, finger radius and palm length at most 1 m, μ at most 10, mass at most
    /// 1000 kg, gravity at most 100 m/s².
    ///
    /// # Errors
    ///
    /// [`ConfigError::Invalid`] naming the first offending field (dotted path) and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(kind) = self.kind
            && kind != ConfigKind::SimWorld
        {
            return Err(ConfigError::invalid(
                "kind",
                format!("{:?}", kind.as_str()),
                "a simulator world must say kind = \"sim_world\" (or leave kind out)",
            ));
        }
        check::positive("time_step_s", self.time_step_s)?;
        check::non_negative("gravity_m_per_s2", self.gravity_m_per_s2)?;
        check::at_most(
            "gravity_m_per_s2",
            self.gravity_m_per_s2,
            MAX_GRAVITY_M_PER_S2,
            "the largest sane gravity",
        )?;
        self.object.validate()?;
        for (i, seg) in self.environment.iter().enumerate() {
            let p = format!("environment[{i}]");
            check::segment(
                &format!("{p}.start_in_world_m"),
                seg.start_in_world_m,
                &format!("{p}.end_in_world_m"),
                seg.end_in_world_m,
            )?;
            if let Some(mu) = seg.mu {
                check::friction(&format!("{p}.mu"), mu)?;
            }
        }
        check::friction(
            "friction.mu_object_environment",
            self.friction.mu_object_environment,
        )?;
        check::friction("friction.mu_object_hand", self.friction.mu_object_hand)?;
        let hand = &self.hand;
        hand.initial_world_from_hand
            .validate("hand.initial_world_from_hand")?;
        check::positive("hand.stiffness_n_per_m", hand.stiffness_n_per_m)?;
        check::positive("hand.stiffness_n_m_per_rad", hand.stiffness_n_m_per_rad)?;
        check::positive("hand.max_speed_m_per_s", hand.max_speed_m_per_s)?;
        check::positive(
            "hand.max_angular_speed_rad_per_s",
            hand.max_angular_speed_rad_per_s,
        )?;
        hand.shape.validate()?;
        let ft = &self.ft_sensor;
        check::non_negative("ft_sensor.force_noise_std_n", ft.force_noise_std_n)?;
        check::non_negative("ft_sensor.torque_noise_std_n_m", ft.torque_noise_std_n_m)?;
        check::finite_all("ft_sensor.force_bias_in_tool_n", &ft.force_bias_in_tool_n)?;
        check::finite_all(
            "ft_sensor.torque_bias_in_tool_n_m",
            &ft.torque_bias_in_tool_n_m,
        )
    }

    /// [`SimWorld::validate`] and the rule of a shared-grasp world: at least one environment
    /// segment. Every world *file* is held to it (a file without `[[environment]]` is a
    /// mistake: the object has nothing to rest on and falls for as long as the run lasts), and
    /// so is every task's geometry; a world built in code may leave the environment out, as a
    /// free-fall test of the simulator does.
    ///
    /// # Errors
    ///
    /// Those of [`SimWorld::validate`], or [`ConfigError::Invalid`] naming `environment`.
    pub fn validate_shared_grasp(&self) -> Result<(), ConfigError> {
        self.validate()?;
        if self.environment.is_empty() {
            return Err(ConfigError::invalid(
                "environment",
                "[]",
                "a shared grasp needs at least one [[environment]] segment (without one the \
                 object has nothing to rest on)",
            ));
        }
        Ok(())
    }

    /// The object–environment friction coefficient of environment segment `index`: its own
    /// `mu`, else `friction.mu_object_environment`. `None` when there is no such segment.
    #[must_use]
    pub fn mu_environment(&self, index: usize) -> Option<f64> {
        self.environment
            .get(index)
            .map(|s| s.mu.unwrap_or(self.friction.mu_object_environment))
    }
}

/// Default values, one function per defaulted field (serde needs functions).
mod defaults {
    pub(super) fn time_step_s() -> f64 {
        0.002
    }
    pub(super) fn gravity_m_per_s2() -> f64 {
        9.81
    }
    pub(super) fn hand_stiffness_n_per_m() -> f64 {
        10_000.0
    }
    pub(super) fn hand_stiffness_n_m_per_rad() -> f64 {
        25.0
    }
    pub(super) fn hand_max_speed_m_per_s() -> f64 {
        0.25
    }
    pub(super) fn hand_max_angular_speed_rad_per_s() -> f64 {
        2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_of_an_offset_square() {
        let sq = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]];
        let c = polygon_centroid(&sq);
        assert!((c[0] - 0.05).abs() < 1e-12 && (c[1] - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_pentagram_is_rejected_as_self_intersecting() {
        let star: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = f64::from(k) * 4.0 * std::f64::consts::PI / 5.0;
                [0.1 * a.cos(), 0.1 * a.sin()]
            })
            .collect();
        let err =
            validate_convex_ccw("object.vertices_m", &star).expect_err("a pentagram winds twice");
        assert!(err.to_string().contains("self-intersecting"), "{err}");
    }
}
