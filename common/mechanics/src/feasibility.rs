//! The crashing check and V-feasibility of a mode under an HFVC (`ALGORITHMS.md` §7; paper
//! eqs. (7)–(12)).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, Vector3};
use thiserror::Error;

use crate::cone::{Cone3, ConeError};
use crate::hfvc::{Hfvc, ModeConstraints};
use crate::linalg::{
    NoConvergence, RankTolerance, Svd, basic_solution, is_consistent, rref, vstack,
};
use crate::solver::{LpError, LpOutcome, SlackProblem, max_common_slack};
use crate::tolerances::Tolerances;

/// Which definition of V-feasibility (§7.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VTest {
    /// The paper's: some V with `N_n V = 0`, `N_u,n V ≥ 0`, `C_v V = w_av` (eqs. (7), (9)).
    #[default]
    Lp,
    /// The authors': one particular (basic QR) solution of the equalities is tested against
    /// the inequalities. It can reject LP-feasible modes.
    Authors,
}

/// A feasibility question the numerics could not answer.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum FeasibilityError {
    /// The LP solver failed.
    #[error(transparent)]
    Lp(#[from] LpError),
    /// A decomposition did not converge.
    #[error(transparent)]
    Numerical(#[from] NoConvergence),
}

/// The box `|V_k| ≤ B` of the V-feasibility LP (§13.2; scaled units, m/s). It is part of the
/// definition: a competitor that needs the object or hand to move faster than 1 km/s under a
/// command of a few cm/s is not a motion the controller can meet, and without a bound,
/// near-degenerate rows (coefficients of 1e-6) make such motions "feasible".
pub(crate) const VELOCITY_BOX: f64 = 1e3;

/// The velocity cone `C_v = cone(−R_a⁻¹(:, n_af..3))` (eqs. (10)–(11)): the actions produced by
/// pushing along the velocity-controlled directions. A row whose command is zero has no sign,
/// so both of its directions are used (conservative, §12 item 12).
///
/// # Errors
/// [`ConeError`] only for a non-finite `R_a⁻¹`.
pub fn velocity_cone(hfvc: &Hfvc, tolerances: &Tolerances) -> Result<Cone3, ConeError> {
    let mut generators: Vec<Vector3<f64>> = Vec::with_capacity(2 * hfvc.n_av);
    for (i, &w) in hfvc.w_av.iter().enumerate() {
        let g: Vector3<f64> = -hfvc.r_a_inv.column(hfvc.n_af + i).into_owned();
        generators.push(g);
        if w.abs() <= tolerances.mode_enumeration {
            generators.push(-g);
        }
    }
    Cone3::from_generators(&generators, tolerances)
}

/// Whether the velocity-controlled directions can push into the all-fixed cone (eq. (12)):
/// `C_v ∩ C_AF ≠ {0}`.
pub fn is_crashing(hfvc: &Hfvc, all_fixed_cone: &Cone3, tolerances: &Tolerances) -> bool {
    meets_away_from_zero(
        velocity_cone(hfvc, tolerances)
            .and_then(|c_v| all_fixed_cone.intersection(&c_v, tolerances)),
    )
}

/// [`is_crashing`] with `C_AF = C_e,all ∩ C_h,all` given by its two cones, so that it also
/// works when `C_AF` contains a line (and so has no extreme rays): `(C_v ∩ C_e,all) ∩ C_h,all`.
pub fn is_crashing_into(
    hfvc: &Hfvc,
    all_env: &Cone3,
    all_hand: &Cone3,
    tolerances: &Tolerances,
) -> bool {
    meets_away_from_zero(
        velocity_cone(hfvc, tolerances)
            .and_then(|c_v| c_v.intersection(all_env, tolerances))
            .and_then(|c| c.intersection(all_hand, tolerances)),
    )
}

/// Whether an intersection has a non-zero vector. An intersection that contains a line has
/// one; any other error (an unusable `R_a⁻¹`) counts as crashing too: conservative.
fn meets_away_from_zero(intersection: Result<Cone3, ConeError>) -> bool {
    !matches!(intersection, Ok(c) if c.is_zero())
}

/// Whether mode n (equality rows `N_n`, inequality rows `N_u`, both n × 6 scaled) is
/// V-feasible under `hfvc`. See [`is_v_feasible_for`].
///
/// # Errors
/// [`FeasibilityError`] if the numerics fail.
pub fn is_v_feasible(
    N_n: &DMatrix<f64>,
    N_u: &DMatrix<f64>,
    hfvc: &Hfvc,
    test: VTest,
    tolerances: &Tolerances,
) -> Result<bool, FeasibilityError> {
    let constraints = ModeConstraints::new(N_n)?;
    let on_free = N_u * &constraints.free_motions;
    is_v_feasible_for(&constraints, N_u, &on_free, hfvc, test, tolerances)
}

/// V-feasibility on already decomposed constraints; `inequality_on_free` is `N_u U` for the
/// free-motion basis `U` of `constraints`.
///
/// The LP test works on the free motions `V = U z` of mode n and decides most cases in closed
/// form, calling the LP solver only when it has to:
///
/// ```text
/// C_v U z = w_av inconsistent        → infeasible
/// no inequality rows                 → feasible
/// N_u U z₀ ≥ −TOL (z₀ minimum norm)   → feasible
/// unique z₀                          → infeasible
/// one-dimensional solution set       → an interval
/// otherwise                          → max t s.t. N_u U (z₀ + Z y) ≥ t   (clarabel)
/// ```
///
/// # Errors
/// [`FeasibilityError`] if the numerics fail.
pub fn is_v_feasible_for(
    constraints: &ModeConstraints,
    N_u: &DMatrix<f64>,
    inequality_on_free: &DMatrix<f64>,
    hfvc: &Hfvc,
    test: VTest,
    tolerances: &Tolerances,
) -> Result<bool, FeasibilityError> {
    let tol = tolerances.positive_margin; // the authors' TOL = 1e-7
    match test {
        VTest::Lp => lp_test(
            &constraints.free_motions,
            inequality_on_free,
            hfvc,
            tolerances,
        ),
        VTest::Authors => Ok(authors_test(&constraints.rows, N_u, hfvc, tol)?),
    }
}

fn lp_test(
    U: &DMatrix<f64>,
    A_free: &DMatrix<f64>,
    hfvc: &Hfvc,
    tolerances: &Tolerances,
) -> Result<bool, FeasibilityError> {
    let tol = tolerances.positive_margin;
    if let Some(verdict) = lp_test_one_command(U, A_free, hfvc, tol) {
        return Ok(verdict);
    }
    lp_test_general(U, A_free, hfvc, tolerances)
}

/// [`lp_test`] for any number of commands and free motions.
fn lp_test_general(
    U: &DMatrix<f64>,
    A_free: &DMatrix<f64>,
    hfvc: &Hfvc,
    tolerances: &Tolerances,
) -> Result<bool, FeasibilityError> {
    let tol = tolerances.positive_margin;
    let w = DVector::from_column_slice(&hfvc.w_av);
    let k = U.ncols();
    if k == 0 {
        // V = 0 is the only motion: consistent only with a zero command, and then feasible.
        return Ok(w.amax() <= tol);
    }
    // C_v U = C_h · (hand rows of U).
    let C_h = DMatrix::from_fn(hfvc.n_av, 3, |i, j| hfvc.r_a[(hfvc.n_af + i, j)]);
    let M = C_h * U.rows(3, 3);
    let svd = Svd::new(&M)?;
    let z0 = svd.solve(&w, RankTolerance::Absolute(tol))?;
    if (&M * &z0 - &w).amax() > tol {
        return Ok(false);
    }
    let v0 = U * &z0;
    let c = A_free * &z0;
    let v0_in_box = v0.amax() <= VELOCITY_BOX;
    if v0_in_box && (A_free.nrows() == 0 || c.min() >= -tol) {
        return Ok(true);
    }
    let Z = svd.null_space(RankTolerance::Absolute(tol))?;
    let d = Z.ncols();
    if d == 0 {
        return Ok(false);
    }
    // Every constraint as `a·y + offset ≥ t` on the free coordinates y (V = v₀ + U Z y): the
    // inequalities N_u V ≥ t, then the box B ∓ V_k ≥ t.
    let A = A_free * &Z;
    let UZ = U * &Z;
    if d == 1 {
        let (a_column, uz_column) = (A.column(0), UZ.column(0));
        let inequalities = a_column.iter().copied().zip(c.iter().copied());
        let box_rows = uz_column
            .iter()
            .zip(v0.iter())
            .flat_map(|(&a, &v)| [(-a, VELOCITY_BOX - v), (a, VELOCITY_BOX + v)]);
        return Ok(interval_is_nonempty(inequalities.chain(box_rows), tol));
    }
    let mut rows: Vec<Vec<f64>> = A.row_iter().map(|r| r.iter().copied().collect()).collect();
    let mut offsets: Vec<f64> = c.iter().copied().collect();
    for (i, &v) in v0.iter().enumerate() {
        for sign in [1.0, -1.0] {
            rows.push(UZ.row(i).iter().map(|x| -sign * x).collect());
            offsets.push(VELOCITY_BOX - sign * v);
        }
    }
    let problem = SlackProblem {
        equality: &[],
        equality_rhs: &[],
        inequality: &rows,
        offset: &offsets,
        // |y| ≤ ‖V − v₀‖₂ ≤ 2√6·B inside the box: this bound never binds.
        bound: 6.0 * VELOCITY_BOX,
    };
    Ok(match max_common_slack(&problem, d, tolerances)? {
        LpOutcome::Optimal(t) => t >= -tol,
        LpOutcome::Infeasible => false,
    })
}

/// [`lp_test`] in closed form and without allocating for its most common case (Algorithm 1
/// runs it dozens of times per plan): one velocity command (`n_av = 1`) and at most two free
/// motions. `C_v U z = w` is then one equation `m·z = w`, with minimum-norm solution
/// `z₀ = m w/‖m‖²` and, for two free motions, the free direction `m⊥/‖m‖`. `None` when the case
/// does not apply (or `m ≈ 0`, left to the general path).
fn lp_test_one_command(
    U: &DMatrix<f64>,
    A_free: &DMatrix<f64>,
    hfvc: &Hfvc,
    tol: f64,
) -> Option<bool> {
    let k = U.ncols();
    if hfvc.n_av != 1 || !(1..=2).contains(&k) {
        return None;
    }
    let c_h = hfvc.r_a.row(hfvc.n_af);
    let m: [f64; 2] = std::array::from_fn(|j| {
        if j < k {
            (0..3).map(|r| c_h[r] * U[(3 + r, j)]).sum()
        } else {
            0.0
        }
    });
    let norm2 = m[0] * m[0] + m[1] * m[1];
    if norm2.sqrt() <= tol {
        return None;
    }
    let w = hfvc.w_av[0];
    let z0 = [m[0] * w / norm2, m[1] * w / norm2];
    let at = |i: usize, z: &[f64; 2]| (0..k).map(|j| A_free[(i, j)] * z[j]).sum::<f64>();
    let motion = |r: usize, z: &[f64; 2]| (0..k).map(|j| U[(r, j)] * z[j]).sum::<f64>();
    let slack_ok = (0..A_free.nrows()).all(|i| at(i, &z0) >= -tol);
    let in_box = (0..6).all(|r| motion(r, &z0).abs() <= VELOCITY_BOX);
    if slack_ok && in_box {
        return Some(true);
    }
    if k == 1 {
        return Some(false);
    }
    let norm = norm2.sqrt();
    let free = [-m[1] / norm, m[0] / norm];
    let inequalities = (0..A_free.nrows()).map(|i| (at(i, &free), at(i, &z0)));
    let box_rows = (0..6).flat_map(|r| {
        let (a, v) = (motion(r, &free), motion(r, &z0));
        [(-a, VELOCITY_BOX - v), (a, VELOCITY_BOX + v)]
    });
    Some(interval_is_nonempty(inequalities.chain(box_rows), tol))
}

/// Whether some scalar y has `a_i y + c_i ≥ −tol` for every `(a_i, c_i)`: the
/// one-dimensional case of the LP.
fn interval_is_nonempty(rows: impl Iterator<Item = (f64, f64)>, tol: f64) -> bool {
    let (mut low, mut high) = (f64::NEG_INFINITY, f64::INFINITY);
    for (a, ci) in rows {
        let need = -tol - ci; // a·y ≥ need
        if a == 0.0 {
            if need > 0.0 {
                return false;
            }
        } else if a > 0.0 {
            low = low.max(need / a);
        } else {
            high = high.min(need / a);
        }
    }
    low <= high
}

/// The authors' V-test (§7.2, R-2020 definition).
fn authors_test(
    N_n: &DMatrix<f64>,
    N_u: &DMatrix<f64>,
    hfvc: &Hfvc,
    tol: f64,
) -> Result<bool, NoConvergence> {
    // 1. Reduced row echelon form of N_n, first rank(N_n) rows.
    let rank_n = if N_n.nrows() == 0 {
        0
    } else {
        Svd::values(N_n)?.rank(RankTolerance::Matlab)
    };
    let reduced = rref(N_n).rows(0, rank_n).into_owned();
    // 2. Λ = [C_v; N'], β = [w_av; 0].
    let lambda = vstack(&[&hfvc.velocity_constraint(), &reduced]);
    let mut beta = DVector::zeros(lambda.nrows());
    for (i, &w) in hfvc.w_av.iter().enumerate() {
        beta[i] = w;
    }
    // 3. Inconsistent equalities.
    if !is_consistent(&lambda, &beta, tol)? {
        return Ok(false);
    }
    // 4. One particular solution.
    let v = if lambda.is_square() {
        match lambda.clone().lu().solve(&beta) {
            Some(v) if v.iter().all(|x| x.is_finite()) => v,
            // MATLAB returns non-finite values for a singular square system; the outcome is
            // ill-defined and counted as feasible (§7.2 step 4).
            _ => return Ok(true),
        }
    } else {
        basic_solution(&lambda, &beta)
    };
    // 5. Test it.
    Ok(N_u.nrows() == 0 || (N_u * v).min() >= -tol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use proptest::prelude::*;

    proptest! {
        /// The closed-form one-command path decides exactly as the general path.
        #[test]
        fn one_command_shortcut_agrees_with_the_general_test(
            basis in prop::collection::vec(-1.0f64..1.0, 12),
            k in 1usize..=2,
            rows in prop::collection::vec(-1.0f64..1.0, 0..8),
            angle in 0.0f64..6.3,
            tilt in -1.5f64..1.5,
            w in 0.0f64..0.2,
            offset in -0.05f64..0.05,
        ) {
            let U = DMatrix::from_column_slice(6, 2, &basis).qr().q().columns(0, k).into_owned();
            let m = rows.len() / k;
            // Inequality rows on the free motions, shifted so that both outcomes occur.
            let A_free = DMatrix::from_fn(m, k, |i, j| rows[i * k + j] + if j == 0 { offset } else { 0.0 });
            let (c, s) = (angle.cos(), angle.sin());
            let (ct, st) = (tilt.cos(), tilt.sin());
            // An orthogonal R_a whose last row is the velocity direction.
            let r_a = Matrix3::new(c, -s, 0.0, s * ct, c * ct, -st, s * st, c * st, ct);
            let hfvc = Hfvc { n_af: 2, n_av: 1, r_a, r_a_inv: r_a.transpose(), w_av: vec![w] };
            let tolerances = Tolerances::DEFAULT;
            if let Some(fast) = lp_test_one_command(&U, &A_free, &hfvc, tolerances.positive_margin) {
                let general = lp_test_general(&U, &A_free, &hfvc, &tolerances).expect("decided");
                prop_assert_eq!(fast, general);
            }
        }
    }
}
