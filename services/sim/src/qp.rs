//! The one convex QP of a tick, and the one place that talks to clarabel.
//!
//! ```text
//! minimize   ½ xᵀ diag(p) x + cᵀ x
//! subject to aᵢᵀ x + φᵢ ≥ 0           (one row per friction-cone edge of every contact)
//! ```
//!
//! clarabel is an interior-point method: it stops with every slack and dual strictly positive,
//! their products at its tolerance. For a stiff spring that leaves visible residue (a tip
//! hovering nanometres above a face it presses with millinewtons, a weightless object creeping
//! off a table). Each solution is therefore *polished*: the rows whose dual dominates their
//! slack are taken as the active set, the equality-constrained QP on it is solved exactly
//! (closed form with a pseudo-inverse, redundant rows allowed), and the result is kept if it is
//! feasible with non-negative duals; otherwise clarabel's own solution stands.
//!
//! `P` is diagonal here (spring and regularizer act per coordinate), which keeps the matrix
//! assembly trivial and makes the unconstrained case a closed form. The duals `λᵢ ≥ 0` of the
//! rows are the edge forces (N) the contact constraints carry: at the optimum
//! `diag(p) x + c = Σ λᵢ aᵢ`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus as ClarabelStatus, SupportedConeT,
};

/// Number of decision variables: δq of the object (3) and of the tip (3).
pub const VARIABLES: usize = 6;

/// One inequality `coefficients · x + offset ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintRow {
    /// `aᵢ`.
    pub coefficients: [f64; VARIABLES],
    /// `φᵢ` (m).
    pub offset: f64,
}

/// The step QP.
#[derive(Debug, Clone, PartialEq)]
pub struct StepProblem {
    /// Diagonal of `P` (every entry > 0).
    pub p_diagonal: [f64; VARIABLES],
    /// Linear term `c`.
    pub c: [f64; VARIABLES],
    /// The contact rows.
    pub rows: Vec<ConstraintRow>,
}

/// How well a solve went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpQuality {
    /// To full tolerance.
    Solved,
    /// To clarabel's reduced tolerance (accepted).
    AlmostSolved,
}

/// A usable solution.
#[derive(Debug, Clone, PartialEq)]
pub struct StepSolution {
    /// The minimizer.
    pub x: [f64; VARIABLES],
    /// `λᵢ ≥ 0`, one per row (N).
    pub duals: Vec<f64>,
    /// Full or reduced accuracy.
    pub quality: QpQuality,
}

/// Why a tick's QP gave no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// clarabel rejected the data (dimensions, non-finite numbers, settings).
    #[error("QP setup rejected: {0}")]
    Setup(String),
    /// clarabel stopped without a solution.
    #[error("QP solver stopped with status {0}")]
    Status(String),
}

/// Solves the step QP. Deterministic: clarabel is single-threaded and runs a fixed sequence of
/// operations for fixed data.
///
/// # Errors
///
/// [`QpError`] when the data are not finite or positive, clarabel rejects them, or it stops
/// with any status other than solved / almost solved.
pub fn solve(problem: &StepProblem) -> Result<StepSolution, QpError> {
    let finite = problem.p_diagonal.iter().all(|p| p.is_finite() && *p > 0.0)
        && problem.c.iter().all(|v| v.is_finite())
        && problem
            .rows
            .iter()
            .all(|r| r.offset.is_finite() && r.coefficients.iter().all(|v| v.is_finite()));
    if !finite {
        return Err(QpError::Setup("non-finite or non-positive data".into()));
    }
    if problem.rows.is_empty() {
        return Ok(unconstrained(problem));
    }
    let p = CscMatrix::new(
        VARIABLES,
        VARIABLES,
        (0..=VARIABLES).collect(),
        (0..VARIABLES).collect(),
        problem.p_diagonal.to_vec(),
    );
    // clarabel's form is A x + s = b, s ≥ 0: a·x + φ ≥ 0 is (−a)·x + s = φ.
    let m = problem.rows.len();
    let mut colptr = Vec::with_capacity(VARIABLES + 1);
    let mut rowval = Vec::with_capacity(m * VARIABLES);
    let mut nzval = Vec::with_capacity(m * VARIABLES);
    colptr.push(0);
    for j in 0..VARIABLES {
        for (i, row) in problem.rows.iter().enumerate() {
            let a = row.coefficients[j];
            if a != 0.0 {
                rowval.push(i);
                nzval.push(-a);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, VARIABLES, colptr, rowval, nzval);
    let b: Vec<f64> = problem.rows.iter().map(|r| r.offset).collect();
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .max_threads(1)
        .build()
        .map_err(|e| QpError::Setup(e.to_string()))?;
    let mut solver = DefaultSolver::new(&p, &problem.c, &a, &b, &cones, settings)
        .map_err(|e| QpError::Setup(e.to_string()))?;
    solver.solve();
    let solution = &solver.solution;
    let quality = match solution.status {
        ClarabelStatus::Solved => QpQuality::Solved,
        ClarabelStatus::AlmostSolved => QpQuality::AlmostSolved,
        status => return Err(QpError::Status(format!("{status:?}"))),
    };
    let mut x = [0.0; VARIABLES];
    if solution.x.len() != VARIABLES || solution.z.len() != m {
        return Err(QpError::Status("solution of the wrong size".into()));
    }
    x.copy_from_slice(&solution.x);
    if !x.iter().all(|v| v.is_finite()) || !solution.z.iter().all(|v| v.is_finite()) {
        return Err(QpError::Status("non-finite solution".into()));
    }
    if let Some((x, duals)) = polish(problem, &x, &solution.z) {
        return Ok(StepSolution { x, duals, quality });
    }
    // Interior-point duals are positive; clamp the last rounding so forces are never < 0.
    let duals = solution.z.iter().map(|z| z.max(0.0)).collect();
    Ok(StepSolution { x, duals, quality })
}

/// A polished row may end up this far on the wrong side of its constraint (m).
const POLISH_FEASIBILITY_TOL: f64 = 1e-12;
/// A polished dual this far below zero is rounding and clamped (N); below it the row leaves
/// the active set.
const POLISH_DUAL_TOL: f64 = 1e-9;
/// Singular values of the active rows' Gram matrix below this fraction of the largest count as
/// zero (redundant rows).
const POLISH_RANK_TOL: f64 = 1e-12;

/// The exact solution on the active set of an interior-point solution `(x, z)`, or `None`
/// when it is not feasible or not optimal (see the module docs).
fn polish(
    problem: &StepProblem,
    x: &[f64; VARIABLES],
    z: &[f64],
) -> Option<([f64; VARIABLES], Vec<f64>)> {
    let p_max = problem.p_diagonal.iter().copied().fold(0.0, f64::max);
    let slack = |row: &ConstraintRow, x: &[f64; VARIABLES]| {
        row.coefficients
            .iter()
            .zip(x)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            + row.offset
    };
    // Active: the dual (N) dominates the slack (m) times the stiffest spring (N/m).
    let mut active: Vec<usize> = problem
        .rows
        .iter()
        .zip(z)
        .enumerate()
        .filter(|(_, (row, z))| **z > p_max * slack(row, x).max(0.0))
        .map(|(i, _)| i)
        .collect();
    for _ in 0..=problem.rows.len() {
        let (x, lambda) = solve_on_active_set(problem, &active, z)?;
        let dropped: Vec<usize> = active
            .iter()
            .zip(&lambda)
            .filter(|(_, l)| **l < -POLISH_DUAL_TOL)
            .map(|(i, _)| *i)
            .collect();
        if dropped.is_empty() {
            if problem
                .rows
                .iter()
                .any(|row| slack(row, &x) < -POLISH_FEASIBILITY_TOL)
            {
                return None;
            }
            let mut duals = vec![0.0; problem.rows.len()];
            for (i, l) in active.iter().zip(lambda) {
                *duals.get_mut(*i)? = l.max(0.0);
            }
            return Some((x, duals));
        }
        active.retain(|i| !dropped.contains(i));
    }
    None
}

/// `min ½xᵀPx + cᵀx  s.t.  aᵢᵀx + φᵢ = 0 (i ∈ active)`: `x = x_u + P⁻¹Aᵀλ` with
/// `x_u = −P⁻¹c` and `(A P⁻¹ Aᵀ) λ = −(A x_u + φ)`. With redundant rows (a block resting on
/// two corners has four cone edges for three coordinates) `x` is still unique but `λ` is not:
/// the minimum-norm `λ` (the least internal squeeze) is taken when it is non-negative, else the
/// one nearest the interior-point duals `z`, which are.
fn solve_on_active_set(
    problem: &StepProblem,
    active: &[usize],
    z: &[f64],
) -> Option<([f64; VARIABLES], Vec<f64>)> {
    use nalgebra::{DMatrix, DVector, SVD};

    let w: Vec<f64> = problem.p_diagonal.iter().map(|p| 1.0 / p).collect();
    let mut x = [0.0; VARIABLES];
    for (k, xk) in x.iter_mut().enumerate() {
        *xk = -problem.c[k] * w[k];
    }
    if active.is_empty() {
        return Some((x, Vec::new()));
    }
    let rows: Vec<&ConstraintRow> = active
        .iter()
        .map(|i| problem.rows.get(*i))
        .collect::<Option<_>>()?;
    let m = rows.len();
    let gram = DMatrix::from_fn(m, m, |i, j| {
        (0..VARIABLES)
            .map(|k| rows[i].coefficients[k] * w[k] * rows[j].coefficients[k])
            .sum()
    });
    let rhs = DVector::from_fn(m, |i, _| {
        -(rows[i]
            .coefficients
            .iter()
            .zip(&x)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            + rows[i].offset)
    });
    let z_active = DVector::from_fn(m, |i, _| z.get(active[i]).copied().unwrap_or(0.0));
    let svd = SVD::try_new(gram.clone(), true, true, f64::EPSILON, 200)?;
    let largest = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let eps = POLISH_RANK_TOL * largest;
    let minimum_norm = svd.solve(&rhs, eps).ok()?;
    let lambda = if minimum_norm.iter().all(|l| *l >= -POLISH_DUAL_TOL) {
        minimum_norm
    } else {
        &z_active + svd.solve(&(&rhs - &gram * &z_active), eps).ok()?
    };
    for (row, l) in rows.iter().zip(lambda.iter()) {
        for k in 0..VARIABLES {
            x[k] += w[k] * row.coefficients[k] * l;
        }
    }
    // Inconsistent active rows (no x meets them all) show as a row left unmet.
    let unmet = rows.iter().any(|row| {
        let slack = row
            .coefficients
            .iter()
            .zip(&x)
            .map(|(a, x)| a * x)
            .sum::<f64>()
            + row.offset;
        slack.is_nan() || slack.abs() > POLISH_FEASIBILITY_TOL
    });
    if unmet {
        return None;
    }
    if !x.iter().chain(lambda.iter()).all(|v| v.is_finite()) {
        return None;
    }
    Some((x, lambda.iter().copied().collect()))
}

/// Without rows the minimizer is `x = −c / p` per coordinate.
fn unconstrained(problem: &StepProblem) -> StepSolution {
    let mut x = [0.0; VARIABLES];
    for (k, xk) in x.iter_mut().enumerate() {
        *xk = -problem.c[k] / problem.p_diagonal[k];
    }
    StepSolution {
        x,
        duals: Vec::new(),
        quality: QpQuality::Solved,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(coefficients: [f64; VARIABLES], offset: f64) -> ConstraintRow {
        ConstraintRow {
            coefficients,
            offset,
        }
    }

    #[test]
    fn a_spring_pressed_on_a_wall_stops_there_and_the_dual_is_its_force() {
        // x0 wants to go to −0.001 (p = 1e4, c = 10), the wall allows x0 ≥ −0.0004.
        let problem = StepProblem {
            p_diagonal: [1e4, 1.0, 1.0, 1.0, 1.0, 1.0],
            c: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            rows: vec![row([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0004)],
        };
        let s = solve(&problem).expect("solves");
        assert!((s.x[0] + 0.0004).abs() < 1e-15, "{:?}", s.x);
        // Force = spring 1e4 · (0.001 − 0.0004) = 6 N.
        assert!((s.duals[0] - 6.0).abs() < 1e-9, "{:?}", s.duals);
        assert_eq!(s.quality, QpQuality::Solved);
    }

    #[test]
    fn without_rows_the_closed_form_is_used() {
        let problem = StepProblem {
            p_diagonal: [2.0; VARIABLES],
            c: [1.0, -2.0, 0.0, 4.0, 0.0, 0.0],
            rows: Vec::new(),
        };
        let s = solve(&problem).expect("solves");
        assert_eq!(s.x, [-0.5, 1.0, 0.0, -2.0, 0.0, 0.0]);
    }

    #[test]
    fn infeasible_rows_are_an_error_not_a_panic() {
        let problem = StepProblem {
            p_diagonal: [1.0; VARIABLES],
            c: [0.0; VARIABLES],
            rows: vec![
                row([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], -1.0),
                row([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0], -1.0),
            ],
        };
        assert!(matches!(solve(&problem), Err(QpError::Status(_))));
        let nan = StepProblem {
            c: [f64::NAN; VARIABLES],
            ..problem
        };
        assert!(matches!(solve(&nan), Err(QpError::Setup(_))));
    }
}
