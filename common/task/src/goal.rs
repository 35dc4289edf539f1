//! Readable velocity goals and their rows `G V = b` (paper eq. (5)).
//!
//! `V = [ξ_O; ξ_H]` is the object twist and the hand twist, both in the **hand frame**
//! (`ALGORITHMS.md` §1.3): `(v_x, v_y)` of ξ_O is the velocity of the object point that
//! coincides with the hand frame's origin, along the hand's axes, and ω its angular velocity.
//! A [`Goal`] names what should happen in world terms; [`Goal::rows`] turns it into the rows
//! the planner takes, for a given hand pose:
//!
//! | entry | rows of G (over `[ξ_O; ξ_H]`) | b |
//! |---|---|---|
//! | `object_static = true` | `[Ad_WH, 0]` (3 rows) | `0` |
//! | `object_velocity_x_m_s = v` | `[R_WH[0,:], -(q_y - p_y), 0 0 0]` | `v` |
//! | `object_velocity_y_m_s = v` | `[R_WH[1,:], q_x - p_x, 0 0 0]` | `v` |
//! | `object_angular_velocity_rad_s = ω` | `[0 0 1 0 0 0]` | `ω` |
//! | `hand_velocity_x_m_s = v` | `[0 0 0, R_WH[0,:], 0]` | `v` |
//! | `hand_velocity_y_m_s = v` | `[0 0 0, R_WH[1,:], 0]` | `v` |
//! | `hand_angular_velocity_rad_s = ω` | `[0 0 0 0 0 1]` | `ω` |
//!
//! in that order (`object_velocity_m_s = [vx, vy]` is both x and y rows, likewise for the
//! hand). `p` is the hand frame's origin and `q` the object point whose velocity is meant,
//! `object_velocity_point_in_world_m` (default `p`: the shipped scenes' convention, then the
//! third entry is 0): `v(q) = R_WH v + ω ẑ × (q − p)`. Velocities are in **world axes**; with the hand frame aligned to the world they are
//! the shipped scenes' rows exactly: `finger_block_sff` (`G = [0 0 1 0 0 0]`, `b = 0.1`) is
//! `{ object_angular_velocity_rad_s = 0.1 }`, `finger_block_llf` (`[1 0 0 0 0 0]`, `-0.1`) is
//! `{ object_velocity_x_m_s = -0.1 }`, and the cube's "pivot and slide" goal P3
//! (`[1 0 h 0 0 0; 0 0 1 0 0 0]`, `(-0.1, 0.5)`: the object point on the table line slides) is
//! `{ object_velocity_point_in_world_m = [0.0, 0.0], object_velocity_x_m_s = -0.1,
//! object_angular_velocity_rad_s = 0.5 }`.
//!
//! `object_static` is eq. (22)'s first three rows **as corrected** in `ALGORITHMS.md` §11.4:
//! the paper prints `[Ad_WH, I₃]` (that is `Ad_WH ξ_O + ξ_H = 0`, not "object static"); the
//! object is static when its world twist `Ad_WH ξ_O` is zero. Eq. (22) itself reads
//! `{ object_static = true, hand_angular_velocity_rad_s = -0.1 }`.

use serde::{Deserialize, Serialize};
use sg_config::check;
use sg_geometry::bounds::{MAX_ANGULAR_SPEED_RAD_PER_S, MAX_SPEED_M_PER_S};
use sg_geometry::{Pose2, compact_list};
use sg_mechanics::VelocityGoal;

use crate::error::Invalid;

/// A velocity goal in readable form (all entries optional, at least one row needed). See the
/// module docs for the rows each entry gives.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// The object does not move: its world twist is zero (3 rows, default: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub object_static: bool,
    /// World-axes velocity `[vx, vy]` of the object point under the hand frame's origin (or at
    /// `object_velocity_point_in_world_m`) (m/s, default: absent). Shorthand for both
    /// `object_velocity_x_m_s` and `_y_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_velocity_m_s: Option<[f64; 2]>,
    /// World-x velocity of that object point (m/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_velocity_x_m_s: Option<f64>,
    /// World-y velocity of that object point (m/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_velocity_y_m_s: Option<f64>,
    /// The world point `q` whose object velocity the `object_velocity_*` entries give, instead
    /// of the hand frame's origin (m, default: absent = the hand frame's origin). Only with an
    /// object velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_velocity_point_in_world_m: Option<[f64; 2]>,
    /// Object angular velocity, counter-clockwise positive (rad/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_angular_velocity_rad_s: Option<f64>,
    /// World-axes velocity `[vx, vy]` of the hand frame's origin (m/s, default: absent).
    /// Shorthand for both `hand_velocity_x_m_s` and `_y_m_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_velocity_m_s: Option<[f64; 2]>,
    /// World-x velocity of the hand frame's origin (m/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_velocity_x_m_s: Option<f64>,
    /// World-y velocity of the hand frame's origin (m/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_velocity_y_m_s: Option<f64>,
    /// Hand angular velocity, counter-clockwise positive (rad/s, default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_angular_velocity_rad_s: Option<f64>,
}

/// One body's velocity components `[x, y]`: the vector if given, else the scalars.
fn components(vector: Option<[f64; 2]>, x: Option<f64>, y: Option<f64>) -> [Option<f64>; 2] {
    vector.map_or([x, y], |v| [Some(v[0]), Some(v[1])])
}

/// Rejects a vector given together with its scalar components.
fn exclusive(
    prefix: &str,
    body: &str,
    vector: Option<[f64; 2]>,
    x: Option<f64>,
    y: Option<f64>,
) -> Result<(), Invalid> {
    match vector {
        Some(v) if x.is_some() || y.is_some() => Err(Invalid::new(
            format!("{prefix}.{body}_velocity_m_s"),
            compact_list(&v),
            format!(
                "give either {body}_velocity_m_s or its {body}_velocity_x_m_s / \
                 {body}_velocity_y_m_s components, not both"
            ),
        )),
        _ => Ok(()),
    }
}

impl Goal {
    fn object_components(&self) -> [Option<f64>; 2] {
        components(
            self.object_velocity_m_s,
            self.object_velocity_x_m_s,
            self.object_velocity_y_m_s,
        )
    }

    fn hand_components(&self) -> [Option<f64>; 2] {
        components(
            self.hand_velocity_m_s,
            self.hand_velocity_x_m_s,
            self.hand_velocity_y_m_s,
        )
    }

    /// Checks the goal; `prefix` is its dotted path (e.g. `stages[0].goal`) for messages.
    pub(crate) fn validate(&self, prefix: &str) -> Result<(), Invalid> {
        exclusive(
            prefix,
            "object",
            self.object_velocity_m_s,
            self.object_velocity_x_m_s,
            self.object_velocity_y_m_s,
        )?;
        exclusive(
            prefix,
            "hand",
            self.hand_velocity_m_s,
            self.hand_velocity_x_m_s,
            self.hand_velocity_y_m_s,
        )?;
        let object = self.object_components();
        let hand = self.hand_components();
        let named = [
            ("object_velocity_x_m_s", object[0]),
            ("object_velocity_y_m_s", object[1]),
            (
                "object_angular_velocity_rad_s",
                self.object_angular_velocity_rad_s,
            ),
            ("hand_velocity_x_m_s", hand[0]),
            ("hand_velocity_y_m_s", hand[1]),
            (
                "hand_angular_velocity_rad_s",
                self.hand_angular_velocity_rad_s,
            ),
        ];
        for (name, value) in named {
            if let Some(v) = value {
                let (max, what) = if name.ends_with("_rad_s") {
                    (
                        MAX_ANGULAR_SPEED_RAD_PER_S,
                        "the largest sane angular speed",
                    )
                } else {
                    (MAX_SPEED_M_PER_S, "the largest sane speed")
                };
                check::magnitude_at_most(&format!("{prefix}.{name}"), v, max, what)?;
            }
        }
        let object_motion =
            object.iter().any(Option::is_some) || self.object_angular_velocity_rad_s.is_some();
        if let Some(q) = self.object_velocity_point_in_world_m {
            let field = format!("{prefix}.object_velocity_point_in_world_m");
            check::point(&field, &q)?;
            if object.iter().all(Option::is_none) {
                return Err(Invalid::new(
                    field,
                    compact_list(&q),
                    "a velocity point needs an object velocity (object_velocity_m_s or a component)",
                ));
            }
        }
        if self.object_static && object_motion {
            return Err(Invalid::new(
                format!("{prefix}.object_static"),
                "true",
                "a static object cannot also have an object velocity",
            ));
        }
        if !self.object_static && named.iter().all(|(_, v)| v.is_none()) {
            return Err(Invalid::new(
                prefix,
                "{}",
                "a goal needs at least one entry (object_static, object_velocity_m_s, \
                 object_angular_velocity_rad_s, hand_velocity_m_s, hand_angular_velocity_rad_s, \
                 or their _x_m_s / _y_m_s components)",
            ));
        }
        Ok(())
    }

    /// The goal's rows `G V = b` for the hand pose `world_from_hand` (see the module docs).
    ///
    /// On a goal that did not pass validation the rows are still well-formed (a vector given
    /// with its components: the vector wins), possibly empty.
    pub fn rows(&self, world_from_hand: &Pose2) -> VelocityGoal {
        let r = world_from_hand.rotation();
        let r = r.matrix();
        let mut rows: Vec<[f64; 6]> = Vec::new();
        let mut b = Vec::new();
        if self.object_static {
            let ad = world_from_hand.twist_adjoint();
            for i in 0..3 {
                rows.push([ad[(i, 0)], ad[(i, 1)], ad[(i, 2)], 0.0, 0.0, 0.0]);
                b.push(0.0);
            }
        }
        // v(q) = R_WH v + ω ẑ × (q − p): the lever arm's entry per world axis.
        let lever = self
            .object_velocity_point_in_world_m
            .map_or([0.0, 0.0], |q| {
                let p = world_from_hand.translation;
                [-(q[1] - p.y), q[0] - p.x]
            });
        for (axis, value) in self.object_components().iter().enumerate() {
            if let Some(v) = value {
                rows.push([r[(axis, 0)], r[(axis, 1)], lever[axis], 0.0, 0.0, 0.0]);
                b.push(*v);
            }
        }
        if let Some(w) = self.object_angular_velocity_rad_s {
            rows.push([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
            b.push(w);
        }
        for (axis, value) in self.hand_components().iter().enumerate() {
            if let Some(v) = value {
                rows.push([0.0, 0.0, 0.0, r[(axis, 0)], r[(axis, 1)], 0.0]);
                b.push(*v);
            }
        }
        if let Some(w) = self.hand_angular_velocity_rad_s {
            rows.push([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
            b.push(w);
        }
        VelocityGoal { rows, b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_geometry::Vector2;

    fn top_of_block() -> Pose2 {
        Pose2::new(0.0, Vector2::new(0.0, 0.1))
    }

    #[test]
    fn pivot_and_slide_goals_are_the_shipped_rows() {
        let pivot = Goal {
            object_angular_velocity_rad_s: Some(0.1),
            ..Goal::default()
        };
        let g = pivot.rows(&top_of_block());
        assert_eq!(g.rows, vec![[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]]);
        assert_eq!(g.b, vec![0.1]);
        let slide = Goal {
            object_velocity_x_m_s: Some(-0.1),
            ..Goal::default()
        };
        let g = slide.rows(&top_of_block());
        assert_eq!(g.rows, vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]]);
        assert_eq!(g.b, vec![-0.1]);
    }

    #[test]
    fn a_velocity_point_on_the_table_line_is_goal_p3() {
        let goal = Goal {
            object_velocity_point_in_world_m: Some([0.0, 0.0]),
            object_velocity_x_m_s: Some(-0.1),
            object_angular_velocity_rad_s: Some(0.5),
            ..Goal::default()
        };
        let g = goal.rows(&Pose2::new(0.0, Vector2::new(0.0, 0.0435)));
        assert_eq!(
            g.rows,
            vec![
                [1.0, 0.0, 0.0435, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
            ]
        );
        assert_eq!(g.b, vec![-0.1, 0.5]);
        let point_only = Goal {
            object_velocity_point_in_world_m: Some([0.0, 0.0]),
            object_angular_velocity_rad_s: Some(0.5),
            ..Goal::default()
        };
        assert_eq!(
            point_only.validate("g").map_err(|e| e.field),
            Err("g.object_velocity_point_in_world_m".into())
        );
    }

    #[test]
    fn corrected_eq_22_keeps_the_object_static_in_the_world() {
        let goal = Goal {
            object_static: true,
            hand_angular_velocity_rad_s: Some(-0.1),
            ..Goal::default()
        };
        let world_from_hand = Pose2::new(0.7, Vector2::new(0.01, 0.05));
        let g = goal.rows(&world_from_hand);
        assert_eq!(g.rows.len(), 4);
        assert_eq!(g.b, vec![0.0, 0.0, 0.0, -0.1]);
        assert_eq!(g.rows[3], [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        // The first three rows are Ad_WH acting on ξ_O, zero on ξ_H.
        let ad = world_from_hand.twist_adjoint();
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(g.rows[i][j], ad[(i, j)]);
                assert_eq!(g.rows[i][j + 3], 0.0);
            }
        }
        // A hand twist alone (object still) satisfies them, unlike the paper's [Ad_WH, I].
        let xi_o = [0.0; 3];
        for row in &g.rows[..3] {
            let lhs: f64 = row[..3].iter().zip(xi_o).map(|(a, b)| a * b).sum();
            assert_eq!(lhs, 0.0);
        }
    }

    #[test]
    fn world_axes_follow_the_hand_rotation() {
        // Hand turned by 90°: world x is hand −y.
        let world_from_hand = Pose2::new(std::f64::consts::FRAC_PI_2, Vector2::zeros());
        let goal = Goal {
            object_velocity_m_s: Some([0.02, 0.0]),
            ..Goal::default()
        };
        let g = goal.rows(&world_from_hand);
        assert_eq!(g.rows.len(), 2);
        // Row x: R_WH[0,:] = [cos, −sin] = [0, −1].
        assert!((g.rows[0][0]).abs() < 1e-15 && (g.rows[0][1] + 1.0).abs() < 1e-15);
        assert_eq!(g.b, vec![0.02, 0.0]);
    }

    #[test]
    fn bad_goals_name_their_field() {
        let empty = Goal::default();
        assert_eq!(
            empty.validate("stages[0].goal").map_err(|e| e.field),
            Err("stages[0].goal".into())
        );
        let both = Goal {
            object_velocity_m_s: Some([0.0, 0.0]),
            object_velocity_x_m_s: Some(0.1),
            ..Goal::default()
        };
        assert_eq!(
            both.validate("g").map_err(|e| e.field),
            Err("g.object_velocity_m_s".into())
        );
        let contradictory = Goal {
            object_static: true,
            object_angular_velocity_rad_s: Some(0.1),
            ..Goal::default()
        };
        assert_eq!(
            contradictory.validate("g").map_err(|e| e.field),
            Err("g.object_static".into())
        );
        let nan = Goal {
            hand_angular_velocity_rad_s: Some(f64::NAN),
            ..Goal::default()
        };
        assert_eq!(
            nan.validate("g").map_err(|e| e.field),
            Err("g.hand_angular_velocity_rad_s".into())
        );
    }
}
