//! The physics check of every step's QP solution ("a simulator that cannot
//! teleport"). A solution clarabel calls solved is applied only if it is also what the model
//! allows:
//!
//! 1. **KKT** of the step QP (`minimize ½xᵀPx + cᵀx s.t. aᵢᵀx + φᵢ ≥ 0`): every row feasible,
//!    every dual non-negative (the contact forces lie in their friction cones, which the cone
//!    edges span), complementarity `λᵢ·(aᵢᵀx + φᵢ) ≈ 0` (no force across a gap), stationarity
//!    `Px + c = Σ λᵢ aᵢ` (the forces balance spring, gravity and damping).
//! 2. **No new penetration**: after the step no contact candidate is deeper than before by more
//!    than [`PENETRATION_TOLERANCE_M`] (the linearized rows allow second-order overlap, tens
//!    of µm at the largest legitimate steps).
//! 3. **Bounded motion**: in one quasi-static step a body can move no further than the flange
//!    moved, plus the spring's deflection (which the tip may give back at once), plus a free
//!    fall's `m g / k`, plus [`MOTION_MARGIN_M`]; rotations likewise over the object's radius.
//! 4. **Bounded forces**: no contact's normal force exceeds [`FORCE_FACTOR`] times what the
//!    step has to carry (the spring force, the weight and the damping drag), plus 1 N: forces
//!    on one object can wedge (friction cones facing each other), but not by orders of
//!    magnitude.
//!
//! A step that fails is a failed solve: not applied, counted and reported with its reason.

use sg_geometry::Vector2;

use crate::qp::{StepProblem, StepSolution, VARIABLES};

/// Deepest extra penetration a step may leave (m): 0.5 mm.
pub const PENETRATION_TOLERANCE_M: f64 = 5e-4;
/// Slack in the motion bound (m): 1 mm.
pub const MOTION_MARGIN_M: f64 = 1e-3;
/// Slack in the rotation bound (rad).
pub const ROTATION_MARGIN_RAD: f64 = 0.02;
/// How far a contact's normal force may exceed the load the step carries (dimensionless).
pub const FORCE_FACTOR: f64 = 20.0;
/// A row this far on the wrong side of its constraint (m) breaks feasibility.
const FEASIBILITY_TOLERANCE_M: f64 = 1e-7;
/// A dual this far below zero (N) breaks dual feasibility.
const DUAL_TOLERANCE_N: f64 = 1e-6;
/// A force across a gap of this much work (N·m) breaks complementarity.
const COMPLEMENTARITY_TOLERANCE_J: f64 = 1e-7;
/// Relative stationarity residual (to the largest term) that breaks stationarity.
const STATIONARITY_TOLERANCE: f64 = 1e-6;

/// Why a step's solution was not applied.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Implausible {
    /// A contact row is violated.
    #[error("contact row {row} violated by {violation_m:.3e} m")]
    Infeasible {
        /// The row.
        row: usize,
        /// By how much (m).
        violation_m: f64,
    },
    /// A dual is negative (a contact pulls).
    #[error("contact row {row} pulls with {dual_n:.3e} N")]
    NegativeDual {
        /// The row.
        row: usize,
        /// The dual (N).
        dual_n: f64,
    },
    /// A force acts across a gap.
    #[error("contact row {row} carries {dual_n:.3e} N across a gap of {slack_m:.3e} m")]
    Complementarity {
        /// The row.
        row: usize,
        /// The dual (N).
        dual_n: f64,
        /// The row's slack (m).
        slack_m: f64,
    },
    /// The forces do not balance.
    #[error("forces do not balance: stationarity residual {residual:.3e} of {scale:.3e}")]
    Stationarity {
        /// `‖Px + c − Σλa‖∞`.
        residual: f64,
        /// The largest term it is relative to.
        scale: f64,
    },
    /// A contact penetrates deeper than before.
    #[error("contact {index} would penetrate {depth_m:.3e} m (before the step: {before_m:.3e} m)")]
    Penetration {
        /// The contact's index in the step's candidates after the step.
        index: usize,
        /// Penetration depth after the step (m, > 0).
        depth_m: f64,
        /// Before the step (m, ≥ 0).
        before_m: f64,
    },
    /// A body would move further than the physics allows in one step.
    #[error(
        "the {body} would move {translation_m:.3e} m / {rotation_rad:.3e} rad in one step \
         (bound {max_translation_m:.3e} m / {max_rotation_rad:.3e} rad)"
    )]
    Jump {
        /// `"object"` or `"tip"`.
        body: &'static str,
        /// Translation (m).
        translation_m: f64,
        /// Rotation (rad).
        rotation_rad: f64,
        /// Its bound (m).
        max_translation_m: f64,
        /// Its bound (rad).
        max_rotation_rad: f64,
    },
    /// A contact force far beyond the step's load.
    #[error("contact {index} carries {normal_n:.1} N, beyond {bound_n:.1} N")]
    Force {
        /// The contact's index.
        index: usize,
        /// Its normal force (N).
        normal_n: f64,
        /// The bound (N).
        bound_n: f64,
    },
}

/// `value ≤ bound`, false for a NaN on either side (a NaN never passes a check).
fn at_most(value: f64, bound: f64) -> bool {
    value <= bound
}

/// The row slack `aᵢᵀx + φᵢ`.
fn slack(coefficients: &[f64; VARIABLES], offset: f64, x: &[f64; VARIABLES]) -> f64 {
    coefficients.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() + offset
}

/// Check 1: the KKT conditions of the step QP at `solution`.
///
/// # Errors
///
/// The first condition that fails.
pub fn kkt(problem: &StepProblem, solution: &StepSolution) -> Result<(), Implausible> {
    let x = &solution.x;
    let mut balance = [0.0; VARIABLES];
    let mut scale: f64 = 0.0;
    for k in 0..VARIABLES {
        balance[k] = problem.p_diagonal[k] * x[k] + problem.c[k];
        scale = scale
            .max((problem.p_diagonal[k] * x[k]).abs())
            .max(problem.c[k].abs());
    }
    for (row, (r, &dual_n)) in problem.rows.iter().zip(&solution.duals).enumerate() {
        let s = slack(&r.coefficients, r.offset, x);
        if !at_most(-FEASIBILITY_TOLERANCE_M, s) {
            return Err(Implausible::Infeasible {
                row,
                violation_m: -s,
            });
        }
        if !at_most(-DUAL_TOLERANCE_N, dual_n) {
            return Err(Implausible::NegativeDual { row, dual_n });
        }
        if dual_n * s > COMPLEMENTARITY_TOLERANCE_J {
            return Err(Implausible::Complementarity {
                row,
                dual_n,
                slack_m: s,
            });
        }
        for (b, a) in balance.iter_mut().zip(&r.coefficients) {
            *b -= dual_n * a;
            scale = scale.max((dual_n * a).abs());
        }
    }
    let residual = balance.iter().fold(0.0_f64, |m, b| m.max(b.abs()));
    if !at_most(residual, STATIONARITY_TOLERANCE * scale.max(1e-9)) {
        return Err(Implausible::Stationarity { residual, scale });
    }
    Ok(())
}

/// What bounds one step's motion and forces (check 3 and 4), from the state before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepBounds {
    /// Largest translation of either body (m).
    pub max_translation_m: f64,
    /// Largest rotation of either body (rad).
    pub max_rotation_rad: f64,
    /// Largest normal force of one contact (N).
    pub max_normal_force_n: f64,
}

/// The inputs of [`StepBounds::new`], all measured before the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLoad {
    /// How far the flange moved into this step (m, rad).
    pub flange_step_m: f64,
    /// The same, rotation (rad).
    pub flange_step_rad: f64,
    /// The spring's deflection (m, rad) and its force and torque magnitude (N, N·m).
    pub deflection_m: f64,
    /// Angular deflection (rad).
    pub deflection_rad: f64,
    /// Spring force magnitude after the step (N).
    pub spring_force_n: f64,
    /// The object's weight (N).
    pub weight_n: f64,
    /// The weight's free-fall step `m g / k` (m).
    pub free_fall_m: f64,
    /// The object's radius about its frame origin (m).
    pub object_radius_m: f64,
}

impl StepBounds {
    /// The bounds of a step under `load` (module docs).
    #[must_use]
    pub fn new(load: &StepLoad) -> Self {
        let max_translation_m =
            load.flange_step_m + load.deflection_m + load.free_fall_m + MOTION_MARGIN_M;
        let radius = load.object_radius_m.max(1e-3);
        Self {
            max_translation_m,
            max_rotation_rad: max_translation_m / radius
                + load.flange_step_rad
                + load.deflection_rad
                + ROTATION_MARGIN_RAD,
            max_normal_force_n: FORCE_FACTOR * (load.spring_force_n + load.weight_n) + 1.0,
        }
    }

    /// Check 3 for one body's displacement `[δx, δy, δθ]`.
    ///
    /// # Errors
    ///
    /// [`Implausible::Jump`].
    pub fn check_motion(&self, body: &'static str, dq: &[f64]) -> Result<(), Implausible> {
        let (translation_m, rotation_rad) = match dq {
            [dx, dy, dtheta] => (dx.hypot(*dy), dtheta.abs()),
            _ => (f64::NAN, f64::NAN),
        };
        if translation_m <= self.max_translation_m && rotation_rad <= self.max_rotation_rad {
            Ok(())
        } else {
            Err(Implausible::Jump {
                body,
                translation_m,
                rotation_rad,
                max_translation_m: self.max_translation_m,
                max_rotation_rad: self.max_rotation_rad,
            })
        }
    }

    /// Check 4 for the contact forces on the object.
    ///
    /// # Errors
    ///
    /// [`Implausible::Force`] for the first contact over the bound.
    pub fn check_forces(
        &self,
        forces_on_object: impl Iterator<Item = (Vector2<f64>, Vector2<f64>)>,
    ) -> Result<(), Implausible> {
        for (index, (normal, force)) in forces_on_object.enumerate() {
            let normal_n = normal.dot(&force);
            if !at_most(normal_n, self.max_normal_force_n) {
                return Err(Implausible::Force {
                    index,
                    normal_n,
                    bound_n: self.max_normal_force_n,
                });
            }
        }
        Ok(())
    }
}

/// Check 2: penetration depths after the step against those before, by contact.
///
/// # Errors
///
/// [`Implausible::Penetration`] for the first contact deeper than before by more than
/// [`PENETRATION_TOLERANCE_M`].
pub fn check_penetration(
    after: impl Iterator<Item = (usize, f64, Option<f64>)>,
) -> Result<(), Implausible> {
    for (index, gap_after, gap_before) in after {
        let depth_m = -gap_after;
        let before_m = gap_before.map_or(0.0, |g| (-g).max(0.0));
        if depth_m > before_m + PENETRATION_TOLERANCE_M {
            return Err(Implausible::Penetration {
                index,
                depth_m,
                before_m,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qp::{self, ConstraintRow};

    fn wall_problem() -> StepProblem {
        // x0 wants −0.001 (p = 1e4, c = 10); the wall allows x0 ≥ −0.0004.
        StepProblem {
            p_diagonal: [1e4, 1.0, 1.0, 1.0, 1.0, 1.0],
            c: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            rows: vec![ConstraintRow {
                coefficients: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                offset: 0.0004,
            }],
        }
    }

    #[test]
    fn a_true_solution_passes_and_a_tampered_one_fails_each_condition() {
        let problem = wall_problem();
        let good = qp::solve(&problem).expect("solves");
        assert_eq!(kkt(&problem, &good), Ok(()));

        let mut beyond = good.clone();
        beyond.x[0] = -0.0005;
        assert!(matches!(
            kkt(&problem, &beyond),
            Err(Implausible::Infeasible { row: 0, .. })
        ));
        let mut pulling = good.clone();
        pulling.duals[0] = -1.0;
        assert!(matches!(
            kkt(&problem, &pulling),
            Err(Implausible::NegativeDual { row: 0, .. })
        ));
        let mut across = good.clone();
        across.x[0] = 0.0; // 0.4 mm off the wall, still pushing 6 N
        assert!(matches!(
            kkt(&problem, &across),
            Err(Implausible::Complementarity { row: 0, .. })
        ));
        let mut unbalanced = good.clone();
        unbalanced.duals[0] = 3.0;
        assert!(matches!(
            kkt(&problem, &unbalanced),
            Err(Implausible::Stationarity { .. })
        ));
    }

    #[test]
    fn the_bounds_follow_the_load() {
        let bounds = StepBounds::new(&StepLoad {
            flange_step_m: 5e-4,
            flange_step_rad: 0.004,
            deflection_m: 1.5e-3,
            deflection_rad: 0.01,
            spring_force_n: 15.0,
            weight_n: 0.49,
            free_fall_m: 2e-4,
            object_radius_m: 0.03,
        });
        assert!((bounds.max_translation_m - 3.2e-3).abs() < 1e-15);
        assert!((bounds.max_rotation_rad - (3.2e-3 / 0.03 + 0.014 + 0.02)).abs() < 1e-12);
        assert!((bounds.max_normal_force_n - (20.0 * 15.49 + 1.0)).abs() < 1e-9);
        assert_eq!(bounds.check_motion("object", &[2e-3, 2e-3, 0.1]), Ok(()));
        // The teleport seen in the cube runs: 30 mm and 1.2 rad in one step.
        assert!(matches!(
            bounds.check_motion("object", &[0.029, 0.008, 1.2]),
            Err(Implausible::Jump { body: "object", .. })
        ));
        assert!(bounds.check_motion("tip", &[f64::NAN, 0.0, 0.0]).is_err());
        let down = Vector2::new(0.0, 1.0);
        assert_eq!(
            bounds.check_forces([(down, Vector2::new(3.0, 300.0))].into_iter()),
            Ok(())
        );
        assert!(matches!(
            bounds.check_forces(
                [
                    (down, Vector2::new(0.0, 1.0)),
                    (down, Vector2::new(0.0, 6_400.0))
                ]
                .into_iter()
            ),
            Err(Implausible::Force { index: 1, .. })
        ));
    }

    #[test]
    fn only_new_depth_beyond_the_tolerance_fails() {
        assert_eq!(
            check_penetration([(0, -1e-4, Some(0.0)), (1, -1.2e-3, Some(-1e-3))].into_iter()),
            Ok(())
        );
        assert!(matches!(
            check_penetration([(0, -6e-4, None)].into_iter()),
            Err(Implausible::Penetration { index: 0, .. })
        ));
        assert!(matches!(
            check_penetration([(3, -2.0e-3, Some(-1e-3))].into_iter()),
            Err(Implausible::Penetration { index: 3, .. })
        ));
    }
}
