//! The object motion a contact mode allows for a given hand motion (paper §III, eq. (4):
//! `N_m V = 0`; `ALGORITHMS.md` §2.2 and §2.4).
//!
//! `V = [ξ_O; ξ_H]` holds the object's twist relative to the world and the hand's body twist,
//! both expressed in the hand frame (§1.3). The mode's equality rows `N_m = [N_O | N_H]` (the
//! normal rows of every `f`, `l`, `r` contact and the tangent rows of every `f` contact) act on
//! the **scaled** `V_s = diag(1, 1, L, 1, 1, L) V` (§1.4). With the hand's part measured, the
//! object's part solves
//!
//! ```text
//! N_O ξ_O,s = −N_H ξ_H,s
//! ```
//!
//! in the least-squares sense, minimum norm: unique when `N_O` has rank 3 (e.g. "sff" and "llf"
//! on the Fig. 7 block); a rank-deficient `N_O` leaves the object still along the directions
//! no row constrains. The constraints are homogeneous, so the same holds for displacements
//! (twist × time), which is what the estimator passes in.
//!
//! When the measured hand motion is one the mode allows, every row holds and the solution is
//! exact. When it is not (the hand's compliance: the arm presses the fingertip spring a
//! millimetre into the contact, and the flange the driver reports moves while the tip does
//! not), [`Priority`] says which rows give way:
//!
//! - [`Priority::Equal`]: plain least squares over all of `N_m` (the rows of
//!   `ContactJacobians::mode_rows`), as the paper writes it; the object absorbs part of the
//!   inconsistency, e.g. a pressing finger sinks a corner into the table.
//! - [`Priority::EnvironmentFirst`] (default): the environment is rigid, the hand is not. The
//!   environment rows of `N_m` hold exactly (least squares among themselves), the hand rows
//!   are fitted in what they leave free, and the environment's unilateral rows `N_u V ≥ 0` (an
//!   `s` contact does not penetrate; an `l` / `r` contact does not slide backwards) are
//!   enforced by adding the most violated one as an equality until none is violated.

use nalgebra::{DMatrix, DVector, RowVector3, RowVector6};
use sg_geometry::Vector3;
use sg_mechanics::jacobian::{ContactRows, ModeLengthError};
use sg_mechanics::linalg::{NoConvergence, RankTolerance, Svd};
use sg_mechanics::{ContactJacobians, ContactMode, Mode, Scene};
use thiserror::Error;

/// Violations of a unilateral row below this (scaled displacement, m) are rounding.
const VIOLATION_TOLERANCE: f64 = 1e-12;

/// Which rows give way when the hand motion is not one the mode allows (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Priority {
    /// One least-squares problem over all of `N_m`.
    Equal,
    /// Environment rows exactly, hand rows in what is left, environment `N_u ≥ 0` enforced.
    #[default]
    EnvironmentFirst,
}

/// Why no object motion could be computed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The mode does not have one letter per contact of the scene.
    #[error(transparent)]
    ModeLength(#[from] ModeLengthError),
    /// A decomposition did not converge (non-finite input).
    #[error(transparent)]
    NoConvergence(#[from] NoConvergence),
}

/// The object's motion for one hand motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectMotion {
    /// The object's displacement (or twist) relative to the world, expressed in the hand frame:
    /// `[m, m, rad]` (unscaled).
    pub object_in_hand: Vector3<f64>,
    /// `‖N_m V_s‖` at the solution: 0 when the hand motion is one the mode allows, otherwise
    /// how far it is from one (scaled, `[m]` for a displacement).
    pub residual: f64,
    /// Rank of `N_O`: 3 means the object motion is fully determined by the equalities.
    pub rank: usize,
    /// Number of equality rows of the mode.
    pub rows: usize,
    /// Unilateral environment rows that had to be enforced as equalities.
    pub enforced: usize,
}

/// One row acting on the scaled object displacement: `object · x` against `rhs`.
#[derive(Debug, Clone, Copy)]
struct Row {
    object: RowVector3<f64>,
    rhs: f64,
}

impl Row {
    /// The row `r V_s` with the hand part moved to the right-hand side.
    fn new(r: &RowVector6<f64>, hand_scaled: &[f64; 3]) -> Self {
        Self {
            object: RowVector3::new(r[0], r[1], r[2]),
            rhs: -(r[3] * hand_scaled[0] + r[4] * hand_scaled[1] + r[5] * hand_scaled[2]),
        }
    }

    fn value(&self, x: &DVector<f64>) -> f64 {
        self.object[0] * x[0] + self.object[1] * x[1] + self.object[2] * x[2]
    }
}

/// A contact's rows by the §2.4 table: equalities, and the unilateral row `≥ 0` if any.
fn letter_rows(
    letter: ContactMode,
    rows: &ContactRows,
) -> (Vec<RowVector6<f64>>, Option<RowVector6<f64>>) {
    match letter {
        ContactMode::Separating => (vec![], Some(rows.normal)),
        ContactMode::Fixed => (vec![rows.normal, rows.tangent], None),
        ContactMode::SlidingRight => (vec![rows.normal], Some(-rows.tangent)),
        ContactMode::SlidingLeft => (vec![rows.normal], Some(rows.tangent)),
    }
}

fn matrix(rows: &[Row]) -> (DMatrix<f64>, DVector<f64>) {
    (
        DMatrix::from_fn(rows.len(), 3, |i, j| rows[i].object[j]),
        DVector::from_fn(rows.len(), |i, _| rows[i].rhs),
    )
}

/// Minimum-norm least squares of `hard` exactly (among themselves), then of `soft` in the null
/// space of `hard`.
fn prioritized(
    hard: &[Row],
    soft: &[Row],
    tolerance: RankTolerance,
) -> Result<DVector<f64>, NoConvergence> {
    let (x_hard, free) = if hard.is_empty() {
        (DVector::zeros(3), DMatrix::identity(3, 3))
    } else {
        let (h, b) = matrix(hard);
        let svd = Svd::new(&h)?;
        (svd.solve(&b, tolerance)?, svd.null_space(tolerance)?)
    };
    if soft.is_empty() || free.ncols() == 0 {
        return Ok(x_hard);
    }
    let (s, b) = matrix(soft);
    let reduced = &s * &free;
    let y = Svd::new(&reduced)?.solve(&(b - &s * &x_hard), tolerance)?;
    Ok(x_hard + free * y)
}

/// The object motion that mode `mode` of `scene` allows for hand displacement
/// `hand_in_hand` (the hand's body displacement `[m, m, rad]`), singular values below
/// `rank_tolerance` (scaled, dimensionless) counting as zero, inconsistencies resolved by
/// `priority`.
///
/// # Errors
/// [`KinematicsError::ModeLength`] when `mode` does not fit the scene,
/// [`KinematicsError::NoConvergence`] for non-finite input.
pub fn object_motion(
    scene: &Scene,
    mode: &Mode,
    hand_in_hand: &Vector3<f64>,
    rank_tolerance: f64,
    priority: Priority,
) -> Result<ObjectMotion, KinematicsError> {
    let length = scene.characteristic_length;
    let jacobians = ContactJacobians::new(scene);
    let contacts = scene.contact_count();
    if mode.len() != contacts {
        return Err(ModeLengthError {
            mode: mode.to_string(),
            len: mode.len(),
            contacts,
        }
        .into());
    }
    let hand_scaled = [hand_in_hand.x, hand_in_hand.y, length * hand_in_hand.z];
    let (env_letters, hand_letters) = mode.0.split_at(jacobians.env_velocity.len());
    let mut env = Vec::new();
    let mut unilateral = Vec::new();
    for (&letter, rows) in env_letters.iter().zip(&jacobians.env_velocity) {
        let (equalities, inequality) = letter_rows(letter, rows);
        env.extend(equalities.iter().map(|r| Row::new(r, &hand_scaled)));
        unilateral.extend(inequality.map(|r| Row::new(&r, &hand_scaled)));
    }
    let mut hand = Vec::new();
    for (&letter, rows) in hand_letters.iter().zip(&jacobians.hand_velocity) {
        let (equalities, _) = letter_rows(letter, rows);
        hand.extend(equalities.iter().map(|r| Row::new(r, &hand_scaled)));
    }
    let tolerance = RankTolerance::Absolute(rank_tolerance);
    let all: Vec<Row> = env.iter().chain(&hand).copied().collect();
    let mut enforced = 0;
    let x = match priority {
        Priority::Equal => prioritized(&[], &all, tolerance)?,
        Priority::EnvironmentFirst => {
            let mut hard = env;
            let mut x = prioritized(&hard, &hand, tolerance)?;
            let mut pending = unilateral;
            loop {
                let worst = pending
                    .iter()
                    .enumerate()
                    .map(|(i, r)| (i, r.value(&x) - r.rhs))
                    .filter(|(_, slack)| *slack < -VIOLATION_TOLERANCE)
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((i, _)) = worst else { break };
                hard.push(pending.swap_remove(i));
                enforced += 1;
                x = prioritized(&hard, &hand, tolerance)?;
            }
            x
        }
    };
    let (n_object, rhs) = matrix(&all);
    let (residual, rank) = if all.is_empty() {
        (0.0, 0)
    } else {
        (
            (&n_object * &x - rhs).norm(),
            Svd::new(&n_object)?.rank(tolerance),
        )
    };
    Ok(ObjectMotion {
        object_in_hand: Vector3::new(x[0], x[1], x[2] / length),
        residual,
        rank,
        rows: all.len(),
        enforced,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_geometry::{Pose2, Vector2};
    use sg_mechanics::Contact;

    const TOL: f64 = 1e-9;

    /// The Fig. 7 block at rest (`config/scenes/finger_block_sff.json`): e1 right corner, e2
    /// left corner, the finger at the hand origin on the top face.
    fn block(mu_e: f64) -> Scene {
        let table = |x: f64| Contact {
            point: Vector2::new(x, 0.0),
            normal: Vector2::new(0.0, 1.0),
            mu: mu_e,
        };
        Scene {
            name: "block".into(),
            description: None,
            env_contacts_in_world: vec![table(0.05), table(-0.05)],
            hand_contacts_in_hand: vec![Contact {
                point: Vector2::zeros(),
                normal: Vector2::new(0.0, -1.0),
                mu: 1.0,
            }],
            world_from_hand: Pose2::new(0.0, Vector2::new(0.0, 0.1)),
            goal: None,
            goal_mode: None,
            force_magnitude: 15.0,
            characteristic_length: 0.15,
        }
    }

    fn mode(s: &str) -> Mode {
        s.parse().unwrap_or_else(|e| panic!("{e}"))
    }

    fn solve(scene: &Scene, letters: &str, hand: Vector3<f64>, p: Priority) -> ObjectMotion {
        object_motion(scene, &mode(letters), &hand, 1e-9, p).expect("solves")
    }

    #[test]
    fn sff_turns_the_block_about_its_left_corner() {
        // Finger at (0, 0.1), corner at (−0.05, 0): a rotation ω about the corner moves the
        // finger point with velocity ω ẑ × (0.05, 0.1) = ω (−0.1, 0.05).
        let omega = 0.1;
        let hand = Vector3::new(-0.1 * omega, 0.05 * omega, 0.0);
        for p in [Priority::Equal, Priority::EnvironmentFirst] {
            let m = solve(&block(0.8), "sff", hand, p);
            assert_eq!((m.rows, m.rank, m.enforced), (4, 3, 0));
            assert!(m.residual < TOL, "{m:?}");
            // In the hand frame (origin at the finger): v at the hand origin = the finger's.
            let expected = Vector3::new(-0.01, 0.005, omega);
            assert!((m.object_in_hand - expected).norm() < TOL, "{m:?}");
        }
    }

    #[test]
    fn llf_carries_the_block_along_the_table() {
        let hand = Vector3::new(-0.02, 0.0, 0.0);
        for p in [Priority::Equal, Priority::EnvironmentFirst] {
            let m = solve(&block(0.3), "llf", hand, p);
            assert!(m.residual < TOL);
            assert!((m.object_in_hand - hand).norm() < TOL, "{m:?}");
        }
    }

    #[test]
    fn a_pressing_finger_moves_the_block_only_under_equal_priority() {
        // The flange presses 1 mm down with "sff": not a motion the mode allows.
        let hand = Vector3::new(0.0, -0.001, 0.0);
        let equal = solve(&block(0.8), "sff", hand, Priority::Equal);
        assert!(equal.residual > 1e-4, "{equal:?}");
        assert!(equal.object_in_hand.norm() > 1e-4, "{equal:?}");
        // Environment first: the left corner holds, and turning clockwise about it would sink
        // the right corner ("s": no penetration), so the block stays.
        let rigid = solve(&block(0.8), "sff", hand, Priority::EnvironmentFirst);
        assert_eq!(rigid.enforced, 1);
        assert!(rigid.object_in_hand.norm() < TOL, "{rigid:?}");
        // Pressing down on "llf": both table rows hold, the block does not sink.
        let slide = solve(&block(0.3), "llf", hand, Priority::EnvironmentFirst);
        assert!(slide.object_in_hand.norm() < TOL, "{slide:?}");
    }

    #[test]
    fn a_slide_does_not_run_backwards() {
        // "llf" with the hand moving right: sliding left cannot move the block right.
        let m = solve(
            &block(0.3),
            "llf",
            Vector3::new(0.001, 0.0, 0.0),
            Priority::EnvironmentFirst,
        );
        assert!(m.enforced >= 1 && m.object_in_hand.norm() < TOL, "{m:?}");
    }

    #[test]
    fn all_separating_moves_nothing_and_a_wrong_length_is_an_error() {
        let hand = Vector3::new(0.01, 0.0, 0.0);
        let m = solve(&block(0.8), "sss", hand, Priority::EnvironmentFirst);
        assert_eq!(m.object_in_hand, Vector3::zeros());
        assert!(matches!(
            object_motion(&block(0.8), &mode("sf"), &hand, 1e-9, Priority::Equal),
            Err(KinematicsError::ModeLength(_))
        ));
    }
}
