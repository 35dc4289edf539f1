//! The one place that talks to the LP solver (clarabel), so the dependency can be swapped.
//!
//! The closed-form geometry of this crate does not need an LP; these are the LP formulations
//! of the same questions (`ALGORITHMS.md` §3.1 and §13.2) that tests use as an independent
//! second computation, and that later stages (V-feasibility, §7.2) build on.

#![allow(non_snake_case)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Vector3};
use thiserror::Error;

use crate::linalg::{RankTolerance, Svd};
use crate::tolerances::Tolerances;

/// The solver did not give a usable answer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LpError {
    /// The problem data were rejected (dimensions, settings).
    #[error("LP setup failed: {0}")]
    Setup(String),
    /// The solver stopped without a solution or an infeasibility certificate.
    #[error("LP solver stopped with status {0:?}")]
    Status(SolverStatus),
}

/// Outcome of a feasibility-type LP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LpOutcome {
    /// Solved, with the optimal objective value (of the maximization, sign as posed).
    Optimal(f64),
    /// The constraints have no solution.
    Infeasible,
}

fn settings(tolerances: &Tolerances) -> Result<DefaultSettings<f64>, LpError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tolerances.lp_convergence)
        .tol_gap_rel(tolerances.lp_convergence)
        .tol_feas(tolerances.lp_convergence)
        .build()
        .map_err(|e| LpError::Setup(e.to_string()))
}

/// Solves `min qᵀx` s.t. `A_eq x = b_eq`, `A_le x ≤ b_le` (dense rows).
fn solve_lp(
    q: &[f64],
    a_eq: &[Vec<f64>],
    b_eq: &[f64],
    a_le: &[Vec<f64>],
    b_le: &[f64],
    tolerances: &Tolerances,
) -> Result<(LpOutcome, Vec<f64>), LpError> {
    let n = q.len();
    let rows: Vec<Vec<f64>> = a_eq.iter().chain(a_le).cloned().collect();
    let b: Vec<f64> = b_eq.iter().chain(b_le).copied().collect();
    let A = if rows.is_empty() {
        CscMatrix::zeros((0, n))
    } else {
        CscMatrix::from(&rows)
    };
    let P = CscMatrix::zeros((n, n));
    let mut cones = Vec::new();
    if !a_eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(a_eq.len()));
    }
    if !a_le.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(a_le.len()));
    }
    let mut solver = DefaultSolver::new(&P, q, &A, &b, &cones, settings(tolerances)?)
        .map_err(|e| LpError::Setup(e.to_string()))?;
    solver.solve();
    let solution = &solver.solution;
    match solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok((LpOutcome::Optimal(solution.obj_val), solution.x.clone()))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok((LpOutcome::Infeasible, Vec::new()))
        }
        status => Err(LpError::Status(status)),
    }
}

/// The largest common slack of a system of linear inequalities over an affine set:
///
/// ```text
/// max t  s.t.  E x = e,  A x + c ≥ t·1,  |x_k| ≤ bound,  t ≤ 1
/// ```
///
/// `{x : E x = e, A x + c ≥ 0}` is non-empty (within the box) iff the optimum is ≥ 0, and has a
/// point strictly inside every inequality iff it is > 0. Used for mode realizability (§3.1) and
/// V-feasibility (§7.2, §13.2).
#[derive(Debug, Clone, Copy)]
pub struct SlackProblem<'a> {
    /// Equality rows `E` (each of the variables' length).
    pub equality: &'a [Vec<f64>],
    /// Right-hand side `e`.
    pub equality_rhs: &'a [f64],
    /// Inequality rows `A`.
    pub inequality: &'a [Vec<f64>],
    /// Offsets `c`.
    pub offset: &'a [f64],
    /// Box half-width on every variable.
    pub bound: f64,
}

/// Solves a [`SlackProblem`].
///
/// Redundant equality rows are fine (they are reduced to an independent set first, since the
/// interior-point solver stalls on them); inconsistent ones give [`LpOutcome::Infeasible`].
///
/// # Errors
/// [`LpError`] if the solver fails.
pub fn max_common_slack(
    problem: &SlackProblem<'_>,
    variables: usize,
    tolerances: &Tolerances,
) -> Result<LpOutcome, LpError> {
    // x' = (x, t); minimize −t.
    let n = variables + 1;
    let mut q = vec![0.0; n];
    q[variables] = -1.0;
    let Some((reduced, reduced_rhs)) = independent_equalities(problem, variables, tolerances)?
    else {
        return Ok(LpOutcome::Infeasible);
    };
    let a_eq: Vec<Vec<f64>> = reduced
        .iter()
        .map(|row| row.iter().copied().chain([0.0]).collect())
        .collect();
    // A x + c ≥ t  ⇔  −A x + t ≤ c.
    let mut a_le: Vec<Vec<f64>> = problem
        .inequality
        .iter()
        .map(|row| row.iter().map(|v| -v).chain([1.0]).collect())
        .collect();
    let mut b_le: Vec<f64> = problem.offset.to_vec();
    for k in 0..variables {
        for sign in [1.0, -1.0] {
            let mut row = vec![0.0; n];
            row[k] = sign;
            a_le.push(row);
            b_le.push(problem.bound);
        }
    }
    let mut t_row = vec![0.0; n];
    t_row[variables] = 1.0;
    a_le.push(t_row);
    b_le.push(1.0);
    match solve_lp(&q, &a_eq, &reduced_rhs, &a_le, &b_le, tolerances)? {
        (LpOutcome::Optimal(value), _) => Ok(LpOutcome::Optimal(-value)),
        (LpOutcome::Infeasible, _) => Ok(LpOutcome::Infeasible),
    }
}

/// `E x = e` as independent rows `Vᵣᵀ x = Vᵣᵀ x₀` (the row-space basis of its decomposition and
/// the minimum-norm solution `x₀`), or `None` when the rows are inconsistent (the residual of
/// `x₀` is larger than the tolerance, relative to the data).
#[allow(clippy::type_complexity)]
fn independent_equalities(
    problem: &SlackProblem<'_>,
    variables: usize,
    tolerances: &Tolerances,
) -> Result<Option<(Vec<Vec<f64>>, Vec<f64>)>, LpError> {
    if problem.equality.is_empty() {
        return Ok(Some((Vec::new(), Vec::new())));
    }
    let e = DMatrix::from_fn(problem.equality.len(), variables, |i, j| {
        problem.equality[i][j]
    });
    let rhs = DVector::from_column_slice(problem.equality_rhs);
    let decomposition_failed = |_| LpError::Setup("equality rows do not decompose".into());
    let svd = Svd::new(&e).map_err(decomposition_failed)?;
    let tolerance = RankTolerance::Matlab;
    let x0 = svd.solve(&rhs, tolerance).map_err(decomposition_failed)?;
    if (&e * &x0 - &rhs).amax() > tolerances.lp_equality_residual * (1.0 + rhs.amax()) {
        return Ok(None);
    }
    let basis = svd.row_space(tolerance).map_err(decomposition_failed)?;
    let rows: Vec<Vec<f64>> = basis
        .row_iter()
        .map(|r| r.iter().copied().collect())
        .collect();
    let reduced_rhs = (&basis * &x0).iter().copied().collect();
    Ok(Some((rows, reduced_rhs)))
}

/// Largest common slack `t` of the strict rows for a twist in the box `|ξ_k| ≤ 1` that
/// satisfies the equality rows (§3.1). A sign pattern with strict rows is realizable by a
/// non-zero twist iff this is positive.
///
/// # Errors
/// [`LpError`] if the solver fails.
pub fn max_strict_slack(
    equality: &[Vector3<f64>],
    strict: &[Vector3<f64>],
    tolerances: &Tolerances,
) -> Result<f64, LpError> {
    let rows = |v: &[Vector3<f64>]| -> Vec<Vec<f64>> {
        v.iter().map(|r| r.iter().copied().collect()).collect()
    };
    let (e, a) = (rows(equality), rows(strict));
    let problem = SlackProblem {
        equality: &e,
        equality_rhs: &vec![0.0; e.len()],
        inequality: &a,
        offset: &vec![0.0; a.len()],
        bound: 1.0,
    };
    match max_common_slack(&problem, 3, tolerances)? {
        LpOutcome::Optimal(t) => Ok(t),
        // ξ = 0, t = 0 is always feasible; an infeasibility claim is a solver failure.
        LpOutcome::Infeasible => Err(LpError::Status(SolverStatus::PrimalInfeasible)),
    }
}

/// Whether two **pointed** cones (given by generators) share a non-zero vector: the smallest
/// L1 residual of `Σλ_i a_i − Σμ_j b_j` over `λ, μ ≥ 0, Σλ_i = 1` (unit generators) is below
/// [`Tolerances::cones_intersect_residual`] (for a pointed cone Σλ_i a_i ≠ 0 when λ ≠ 0).
///
/// Posed as residual minimization rather than the plain feasibility LP
/// `∃ λ, μ ≥ 0: Σλ_i a_i = Σμ_j b_j, Σλ_i = 1`: the problem is always feasible and bounded, so
/// the interior-point method never needs an infeasibility certificate, which it failed to find
/// (`MaxIterations`) for cones 1.6e-5 apart.
///
/// # Errors
/// [`LpError`] if the solver fails.
pub fn pointed_cones_intersect(
    a: &[Vector3<f64>],
    b: &[Vector3<f64>],
    tolerances: &Tolerances,
) -> Result<bool, LpError> {
    let (na, nb) = (a.len(), b.len());
    if na == 0 || nb == 0 {
        return Ok(false);
    }
    // Unit generators span the same cones and keep the interior-point method well scaled
    // (generators of very different lengths made it stall).
    let unit = |g: &[Vector3<f64>]| -> Result<Vec<Vector3<f64>>, LpError> {
        g.iter()
            .map(|v| {
                let n = v.norm();
                if n > 0.0 && n.is_finite() {
                    Ok(v / n)
                } else {
                    Err(LpError::Setup("a generator is zero or not finite".into()))
                }
            })
            .collect()
    };
    let (a, b) = (&unit(a)?, &unit(b)?);
    // Variables: λ (na), μ (nb), s⁺ (3), s⁻ (3); minimize Σ s⁺ + Σ s⁻.
    let n = na + nb + 6;
    let q: Vec<f64> = (0..n)
        .map(|i| if i >= na + nb { 1.0 } else { 0.0 })
        .collect();
    let mut a_eq: Vec<Vec<f64>> = (0..3)
        .map(|k| {
            let mut row: Vec<f64> = a
                .iter()
                .map(|g| g[k])
                .chain(b.iter().map(|g| -g[k]))
                .collect();
            row.extend((0..3).map(|j| if j == k { 1.0 } else { 0.0 }));
            row.extend((0..3).map(|j| if j == k { -1.0 } else { 0.0 }));
            row
        })
        .collect();
    a_eq.push((0..n).map(|i| if i < na { 1.0 } else { 0.0 }).collect());
    let b_eq = [0.0, 0.0, 0.0, 1.0];
    let a_le: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { -1.0 } else { 0.0 }).collect())
        .collect();
    let b_le = vec![0.0; n];
    match solve_lp(&q, &a_eq, &b_eq, &a_le, &b_le, tolerances)?.0 {
        LpOutcome::Optimal(residual) => Ok(residual <= tolerances.cones_intersect_residual),
        // λ = e₁, μ = 0 with the residual in the slacks is always feasible.
        LpOutcome::Infeasible => Err(LpError::Status(SolverStatus::PrimalInfeasible)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn redundant_equalities_are_reduced_not_fatal() {
        // x + y = 1 written three times (once scaled), maximize min(x, y): t = 0.5.
        let equality = vec![vec![1.0, 1.0], vec![1.0, 1.0], vec![2.0, 2.0]];
        let inequality = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let problem = SlackProblem {
            equality: &equality,
            equality_rhs: &[1.0, 1.0, 2.0],
            inequality: &inequality,
            offset: &[0.0, 0.0],
            bound: 10.0,
        };
        match max_common_slack(&problem, 2, &Tolerances::DEFAULT).expect("solves") {
            LpOutcome::Optimal(t) => assert!((t - 0.5).abs() < 1e-7, "t = {t}"),
            LpOutcome::Infeasible => panic!("feasible"),
        }
        // Contradictory copies: infeasible, not a solver failure.
        let inconsistent = SlackProblem {
            equality_rhs: &[1.0, 1.0, 3.0],
            ..problem
        };
        assert_eq!(
            max_common_slack(&inconsistent, 2, &Tolerances::DEFAULT).expect("decided"),
            LpOutcome::Infeasible
        );
    }
}
