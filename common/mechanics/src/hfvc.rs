//! Hybrid servoing, first half: which hand directions are force- and which velocity-controlled,
//! and the velocity command (`ALGORITHMS.md` §6; the paper's §IV-B, after Hou & Mason 2019).
//!
//! All quantities are in the scaled space of §1.4. The directions come from the exact eigen
//! solution of §6.3, not the authors' randomly seeded gradient method, so the result is
//! deterministic and converged.

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, Matrix3, RowVector3};
use thiserror::Error;

use crate::linalg::{NoConvergence, RankTolerance, Svd, is_consistent, null_space, vstack};
use crate::tolerances::Tolerances;

/// A hybrid force-velocity control in the scaled space.
#[derive(Debug, Clone, PartialEq)]
pub struct Hfvc {
    /// Number of force-controlled hand directions.
    pub n_af: usize,
    /// Number of velocity-controlled hand directions (`n_af + n_av = 3`).
    pub n_av: usize,
    /// `R_a = [F; C_h]`: rows 0..n_af are the force directions, the rest the velocity
    /// directions, acting on the scaled hand twist (and, being orthogonal, on the scaled hand
    /// wrench).
    pub r_a: Matrix3<f64>,
    /// `R_a⁻¹`.
    pub r_a_inv: Matrix3<f64>,
    /// Velocity command `C_h ξ_H = w_av` (scaled, each entry ≥ 0 after sign normalization).
    pub w_av: Vec<f64>,
}

impl Hfvc {
    /// The velocity rows `C_h` (n_av × 3).
    pub fn velocity_rows(&self) -> impl Iterator<Item = RowVector3<f64>> + '_ {
        (self.n_af..3).map(|i| self.r_a.row(i).into_owned())
    }

    /// The velocity constraint on the whole `V`: `C_v = [0, C_h]` (n_av × 6), `C_v V = w_av`.
    pub fn velocity_constraint(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_av, 6, |i, j| {
            if j < 3 {
                0.0
            } else {
                self.r_a[(self.n_af + i, j - 3)]
            }
        })
    }
}

/// Why a mode gets no HFVC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum HfvcRejection {
    /// `N_m V = 0, G V = b_G` has no solution: the mode's contacts contradict the goal (§6.5).
    #[error("the goal contradicts the mode's velocity constraints")]
    GoalInconsistent,
    /// The goal adds no direction to the mode's constraints (`n_av = 0`): it is implied by, or
    /// contradicts, the contacts, and nothing is left to command.
    #[error("the goal adds no velocity-controlled direction to the contacts")]
    NothingToCommand,
    /// The goal would velocity-control every hand direction (`n_av = 3`), leaving no force
    /// control to keep the contacts.
    #[error("the goal leaves no force-controlled direction")]
    NoForceDirection,
    /// The contacts leave the object more than two free directions (`rank N_m < 4`); the
    /// authors' method requires at least four independent constraints.
    #[error("the mode constrains fewer than four directions of V")]
    UnderConstrained,
    /// The hand-only directions of the goal's row space are too few for the velocity control.
    #[error("the goal has too few hand-only directions for a velocity control")]
    Degenerate,
    /// A decomposition failed.
    #[error("a decomposition did not converge")]
    Numerical,
}

impl From<NoConvergence> for HfvcRejection {
    fn from(_: NoConvergence) -> Self {
        HfvcRejection::Numerical
    }
}

/// Whether `N V = 0, G_s V = b` is solvable: `rank([N 0; G_s b]) = rank([N; G_s])` with an
/// absolute tolerance of [`Tolerances::goal_consistency`] on the singular values (§6.5).
///
/// # Errors
/// [`NoConvergence`] on non-finite input.
pub fn goal_is_consistent(
    N: &DMatrix<f64>,
    G_s: &DMatrix<f64>,
    b: &DVector<f64>,
    tolerances: &Tolerances,
) -> Result<bool, NoConvergence> {
    let free = Svd::right(N)?.null_space(RankTolerance::Matlab)?;
    reduced_goal_consistent(&(G_s * &free), b, tolerances)
}

/// `rank([GU b]) = rank(GU)` (absolute [`Tolerances::goal_consistency`]): the goal restricted to the free motions `U` of
/// the contacts (`V = U z`) is solvable. Equivalent to the full test of [`goal_is_consistent`]
/// because `N V = 0 ⇔ V = U z`.
fn reduced_goal_consistent(
    GU: &DMatrix<f64>,
    b: &DVector<f64>,
    tolerances: &Tolerances,
) -> Result<bool, NoConvergence> {
    is_consistent(GU, b, tolerances.goal_consistency)
}

/// The contact constraints of a mode, decomposed once and reused for every goal: the rows
/// `N`, an orthonormal basis `U` of the free motions `{V : N V = 0}` and `rank N` (MATLAB's
/// tolerance).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeConstraints {
    /// `N_m` (n × 6, scaled).
    pub rows: DMatrix<f64>,
    /// `U` (6 × (6 − rank)), orthonormal columns spanning `null(N_m)`.
    pub free_motions: DMatrix<f64>,
    /// `rank N_m`.
    pub rank: usize,
}

impl ModeConstraints {
    /// Decomposes `N`.
    ///
    /// Contact rows have a structure that halves the problem: an environment row is
    /// `[a, 0]` (it constrains the object's twist ξ_O) and a hand row is `[a, −a]` (it
    /// constrains the relative twist δ = ξ_O − ξ_H). In the coordinates (ξ_O, δ) the null space
    /// is the product of two 3-D null spaces, mapped back by `ξ_H = ξ_O − δ` and
    /// orthonormalized. Rows of any other form are decomposed as a whole.
    ///
    /// # Errors
    /// [`NoConvergence`] on non-finite input.
    pub fn new(N: &DMatrix<f64>) -> Result<Self, NoConvergence> {
        if N.nrows() == 0 {
            return Ok(Self {
                rows: N.clone(),
                free_motions: DMatrix::identity(6, 6),
                rank: 0,
            });
        }
        if let Some(constraints) = Self::by_body(N)? {
            return Ok(constraints);
        }
        let svd = Svd::right(N)?;
        Ok(Self {
            rows: N.clone(),
            rank: svd.rank(RankTolerance::Matlab),
            free_motions: svd.null_space(RankTolerance::Matlab)?,
        })
    }

    /// The structured decomposition of [`ModeConstraints::new`], or `None` if a row is neither
    /// `[a, 0]` nor `[a, −a]`.
    fn by_body(N: &DMatrix<f64>) -> Result<Option<Self>, NoConvergence> {
        let mut object_rows = Vec::new();
        let mut relative_rows = Vec::new();
        for row in N.row_iter() {
            let (a, h) = (row.columns(0, 3), row.columns(3, 3));
            let a3 = nalgebra::RowVector3::new(a[0], a[1], a[2]);
            if h.iter().all(|v| *v == 0.0) {
                object_rows.push(a3);
            } else if a.iter().zip(h.iter()).all(|(x, y)| *x == -*y) {
                relative_rows.push(a3);
            } else {
                return Ok(None);
            }
        }
        // MATLAB's tolerance for N, with σ_max(N) bounded by its Frobenius norm.
        let tol = RankTolerance::Absolute(N.nrows().max(6) as f64 * f64::EPSILON * N.norm());
        let null3 = |rows: &[nalgebra::RowVector3<f64>]| -> Result<DMatrix<f64>, NoConvergence> {
            if rows.is_empty() {
                return Ok(DMatrix::identity(3, 3));
            }
            let m = DMatrix::from_fn(rows.len(), 3, |i, j| rows[i][j]);
            Svd::right(&m)?.null_space(tol)
        };
        let (u_object, u_relative) = (null3(&object_rows)?, null3(&relative_rows)?);
        let (ko, kr) = (u_object.ncols(), u_relative.ncols());
        // V = [ξ_O; ξ_O − δ] with ξ_O = U_O a, δ = U_δ b.
        let mut basis = DMatrix::zeros(6, ko + kr);
        basis.view_mut((0, 0), (3, ko)).copy_from(&u_object);
        basis.view_mut((3, 0), (3, ko)).copy_from(&u_object);
        basis.view_mut((3, ko), (3, kr)).copy_from(&(-&u_relative));
        let free_motions = if ko + kr == 0 { basis } else { basis.qr().q() };
        Ok(Some(Self {
            rows: N.clone(),
            rank: 6 - (ko + kr),
            free_motions,
        }))
    }
}

/// Hybrid servoing for the mode with equality rows `N` (n × 6, scaled) and the goal
/// `G_s V = b` (scaled G), §6.2 steps 1–10 with the eigen solution of §6.3.
///
/// With `check_goal_consistency` (recommended; the authors lack it) a goal that contradicts `N`
/// is rejected instead of given a least-squares compromise.
///
/// When the `n_av`-th and `(n_av+1)`-th eigenvalues of `M = BᵀPB` tie, the velocity subspace
/// is not unique; when the top two tie with `n_av = 2`, the basis inside it is arbitrary (but
/// deterministic), so compare the commanded twist and wrench, not `R_a` entries.
///
/// # Errors
/// [`HfvcRejection`] when the mode has no HFVC for this goal.
pub fn solve_hfvc(
    N: &DMatrix<f64>,
    G_s: &DMatrix<f64>,
    b: &DVector<f64>,
    check_goal_consistency: bool,
    tolerances: &Tolerances,
) -> Result<Hfvc, HfvcRejection> {
    solve_hfvc_for(
        &ModeConstraints::new(N)?,
        G_s,
        b,
        check_goal_consistency,
        tolerances,
    )
}

/// [`solve_hfvc`] on already decomposed constraints. Everything is computed on the free
/// motions `V = U z` of the contacts, so the decompositions are of matrices with at most
/// three columns:
///
/// ```text
/// rank [N; G_s] − rank N = rank(G_s U)            (n_av)
/// null [N; G_s]          = U · null(G_s U)
/// B                      = [0; null(Z_hᵀ)]       (Z_h: hand rows of null [N; G_s])
/// M = BᵀPB               = (UᵀB)ᵀ(UᵀB)           (P = U Uᵀ)
/// v*                     = U · pinv(G_s U) b      (any exact solution; least squares on
///                                                  [N; G_s] when the goal is inconsistent)
/// ```
///
/// # Errors
/// [`HfvcRejection`] when the mode has no HFVC for this goal.
pub fn solve_hfvc_for(
    constraints: &ModeConstraints,
    G_s: &DMatrix<f64>,
    b: &DVector<f64>,
    check_goal_consistency: bool,
    tolerances: &Tolerances,
) -> Result<Hfvc, HfvcRejection> {
    let U = &constraints.free_motions;
    let N = &constraints.rows;
    let GU = G_s * U;
    let consistent = reduced_goal_consistent(&GU, b, tolerances)?;
    if check_goal_consistency && !consistent {
        return Err(HfvcRejection::GoalInconsistent);
    }
    // MATLAB's rank tolerance for [N; G_s], with its largest singular value bounded by the
    // Frobenius norm.
    let stacked_rows = N.nrows() + G_s.nrows();
    let scale = (N.norm_squared() + G_s.norm_squared()).sqrt();
    let rank_tol = RankTolerance::Absolute(stacked_rows.max(6) as f64 * f64::EPSILON * scale);
    let svd_GU = if GU.ncols() == 0 {
        None
    } else {
        Some(Svd::new(&GU)?)
    };
    let n_av = svd_GU.as_ref().map_or(0, |s| s.rank(rank_tol));
    match n_av {
        0 => return Err(HfvcRejection::NothingToCommand),
        3.. => return Err(HfvcRejection::NoForceDirection),
        _ => {}
    }
    if constraints.rank < 4 {
        return Err(HfvcRejection::UnderConstrained);
    }
    let svd_GU = svd_GU.ok_or(HfvcRejection::Degenerate)?;
    let n_af = 3 - n_av;

    // Step 3: B spans the hand-only directions of the row space of [N; G_s].
    let null_NG = U * svd_GU.null_space(rank_tol)?;
    let Z_h_t = null_NG.rows(3, 3).transpose();
    let B_h = null_space(&Z_h_t, RankTolerance::Matlab)?;
    if B_h.ncols() < n_av {
        return Err(HfvcRejection::Degenerate);
    }

    // Step 4: a solution of [N; G_s] v = [0; b].
    let v_star = if consistent {
        U * svd_GU.solve(b, rank_tol)?
    } else {
        let NG = vstack(&[N, G_s]);
        let mut rhs = DVector::zeros(NG.nrows());
        rhs.rows_mut(N.nrows(), b.len()).copy_from(b);
        Svd::new(&NG)?.solve(&rhs, RankTolerance::Matlab)?
    };

    // Steps 5–6: the top eigenvectors of M = BᵀPB = WᵀW are the leading right singular
    // vectors of W (eigenvalues σ², in descending order).
    let W = U.rows(3, 3).transpose() * &B_h;
    let eigenvectors = Svd::right(&W)?.right_singular_vectors()?;

    // Steps 7–10.
    let mut r_a = Matrix3::zeros();
    let mut w_av = Vec::with_capacity(n_av);
    let mut C_h = DMatrix::zeros(n_av, 3);
    for row in 0..n_av {
        let c_h = &B_h * eigenvectors.row(row).transpose();
        let w = c_h.dot(&v_star.rows(3, 3));
        // Rows with a negative command are flipped so that w_av ≥ 0.
        let sign = if w < 0.0 { -1.0 } else { 1.0 };
        for j in 0..3 {
            C_h[(row, j)] = sign * c_h[j];
        }
        w_av.push(sign * w);
    }
    let F = null_space(&C_h, RankTolerance::Matlab)?;
    if F.ncols() != n_af {
        return Err(HfvcRejection::Degenerate);
    }
    for i in 0..n_af {
        for j in 0..3 {
            r_a[(i, j)] = F[(j, i)];
        }
    }
    for i in 0..n_av {
        for j in 0..3 {
            r_a[(n_af + i, j)] = C_h[(i, j)];
        }
    }
    let r_a_inv = r_a.try_inverse().ok_or(HfvcRejection::Degenerate)?;
    Ok(Hfvc {
        n_af,
        n_av,
        r_a,
        r_a_inv,
        w_av,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The structured decomposition gives the free motions of the general one: same rank,
        /// same projector U Uᵀ.
        #[test]
        fn body_structure_matches_the_general_decomposition(
            object in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 0..4),
            relative in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 0..4),
            repeat in any::<bool>(),
        ) {
            let mut rows: Vec<[f64; 6]> = object.iter().map(|a| [a[0], a[1], a[2], 0.0, 0.0, 0.0]).collect();
            rows.extend(relative.iter().map(|a| [a[0], a[1], a[2], -a[0], -a[1], -a[2]]));
            if repeat && !rows.is_empty() {
                rows.push(rows[0]); // a dependent row, as contacts on one line produce
            }
            prop_assume!(!rows.is_empty());
            let N = DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j]);
            let fast = ModeConstraints::new(&N).expect("finite");
            let svd = Svd::right(&N).expect("finite");
            prop_assert_eq!(fast.rank, svd.rank(RankTolerance::Matlab));
            let general = svd.null_space(RankTolerance::Matlab).expect("right factor");
            let (p_fast, p_general) = (
                &fast.free_motions * fast.free_motions.transpose(),
                &general * general.transpose(),
            );
            prop_assert!((p_fast - p_general).amax() < 1e-9);
            prop_assert!((&N * &fast.free_motions).amax() < 1e-12);
        }
    }
}
