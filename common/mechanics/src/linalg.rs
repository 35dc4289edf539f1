//! Small dense linear algebra with explicit rank tolerances (ranks, null spaces, least squares),
//! the MATLAB conventions that the authors' numbers depend on (`ALGORITHMS.md` §13.3–§13.4).

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// A decomposition did not converge (only possible for non-finite input).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("singular value decomposition did not converge")]
pub struct NoConvergence;

/// How small a singular value must be to count as zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RankTolerance {
    /// MATLAB's default, `max(rows, cols) · eps · σ_max`.
    Matlab,
    /// A fixed threshold.
    Absolute(f64),
}

/// A column pair is orthogonal for the Jacobi iteration when `|uₚ·u_q| ≤ JACOBI_EPS ‖uₚ‖ ‖u_q‖`.
const JACOBI_EPS: f64 = 4.0 * f64::EPSILON;

/// Sweeps after which the Jacobi iteration gives up (it converges quadratically; small
/// matrices need fewer than ten).
const JACOBI_MAX_SWEEPS: usize = 60;

/// Which factors a decomposition computes: singular values always, and the singular vectors
/// only where they are used (computing U costs about as much as the rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Factors {
    Values,
    Right,
    Both,
}

/// Singular values (descending) and, as requested, the full right-singular basis and the
/// left factor of a matrix.
#[derive(Debug, Clone)]
pub struct Svd {
    rows: usize,
    cols: usize,
    singular_values: Vec<f64>,
    /// Left singular vectors as columns (padded rows × min dimension), when computed.
    u: Option<DMatrix<f64>>,
    /// Right singular vectors as rows (`cols × cols`), when computed.
    v_t: Option<DMatrix<f64>>,
}

impl Svd {
    /// Decomposes `m` with both factors (for [`Svd::solve`] and [`Svd::null_space`]).
    ///
    /// # Errors
    /// [`NoConvergence`] on non-finite input.
    pub fn new(m: &DMatrix<f64>) -> Result<Self, NoConvergence> {
        Self::with(m, Factors::Both)
    }

    /// Decomposes `m` for [`Svd::rank`] and [`Svd::null_space`] only.
    ///
    /// # Errors
    /// [`NoConvergence`] on non-finite input.
    pub fn right(m: &DMatrix<f64>) -> Result<Self, NoConvergence> {
        Self::with(m, Factors::Right)
    }

    /// Decomposes `m` for [`Svd::rank`] only.
    ///
    /// # Errors
    /// [`NoConvergence`] on non-finite input.
    pub fn values(m: &DMatrix<f64>) -> Result<Self, NoConvergence> {
        Self::with(m, Factors::Values)
    }

    /// A single row is decomposed in closed form (σ = ‖m‖, V from a Householder reflection):
    /// Algorithm 1 meets hundreds of them. Everything else by one-sided Jacobi.
    fn with(m: &DMatrix<f64>, factors: Factors) -> Result<Self, NoConvergence> {
        if m.nrows() == 1 {
            return Self::single_row(m, factors);
        }
        Self::jacobi(m, factors)
    }

    /// One-sided (Hestenes) Jacobi SVD: rotate pairs of columns of `A` until all are mutually
    /// orthogonal; then `A V = U Σ` with the column norms as singular values.
    ///
    /// Why not nalgebra's SVD: on rank-deficient matrices (our contact Jacobians always are)
    /// nalgebra 0.35's bidiagonal iteration sometimes converges to a wrong decomposition (its
    /// issue #1172; reproduced by `nalgebra_fails_here_jacobi_does_not` below, where its
    /// reconstruction error is 1.6e-2). Jacobi is simple, accurate to the last digits on such
    /// small matrices, gives the full right-singular basis of a wide matrix without padding,
    /// and allocates only its two work matrices.
    fn jacobi(m: &DMatrix<f64>, factors: Factors) -> Result<Self, NoConvergence> {
        let (rows, cols) = m.shape();
        if !m.iter().all(|v| v.is_finite()) {
            return Err(NoConvergence);
        }
        let mut a = m.clone();
        // Columns shorter than this are zero to working precision: rotating them only stirs
        // rounding noise and would never settle.
        let negligible = (f64::EPSILON * m.norm()).powi(2);
        let want_v = factors != Factors::Values;
        let mut v = DMatrix::identity(cols, cols);
        let mut converged = false;
        // Column-major storage: column j is the slice [j·rows, (j+1)·rows).
        let column = |j: usize| j * rows..(j + 1) * rows;
        for _ in 0..JACOBI_MAX_SWEEPS {
            let mut rotated = false;
            for p in 0..cols {
                for q in p + 1..cols {
                    let data = a.as_slice();
                    let (cp, cq) = (&data[column(p)], &data[column(q)]);
                    let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                    for (x, y) in cp.iter().zip(cq) {
                        alpha += x * x;
                        beta += y * y;
                        gamma += x * y;
                    }
                    if alpha <= negligible
                        || beta <= negligible
                        || gamma.abs() <= JACOBI_EPS * (alpha * beta).sqrt()
                    {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    rotate_columns(a.as_mut_slice(), rows, p, q, c, s);
                    if want_v {
                        rotate_columns(v.as_mut_slice(), cols, p, q, c, s);
                    }
                }
            }
            if !rotated {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(NoConvergence);
        }
        let norms: Vec<f64> = (0..cols).map(|j| a.column(j).norm()).collect();
        let mut order: Vec<usize> = (0..cols).collect();
        order.sort_by(|&i, &j| norms[j].total_cmp(&norms[i]));
        let singular_values: Vec<f64> = order.iter().map(|&j| norms[j]).collect();
        let v_t = want_v.then(|| DMatrix::from_fn(cols, cols, |i, k| v[(k, order[i])]));
        let u = (factors == Factors::Both).then(|| {
            DMatrix::from_fn(rows, cols, |r, i| {
                let j = order[i];
                if norms[j] > 0.0 {
                    a[(r, j)] / norms[j]
                } else {
                    0.0
                }
            })
        });
        Ok(Self {
            rows,
            cols,
            singular_values,
            u,
            v_t,
        })
    }

    fn single_row(m: &DMatrix<f64>, factors: Factors) -> Result<Self, NoConvergence> {
        let cols = m.ncols();
        if !m.iter().all(|v| v.is_finite()) {
            return Err(NoConvergence);
        }
        let sigma = m.norm();
        let mut singular_values = vec![0.0; cols];
        if let Some(first) = singular_values.first_mut() {
            *first = sigma;
        }
        let v_t = (factors != Factors::Values).then(|| {
            if sigma == 0.0 {
                return DMatrix::identity(cols, cols);
            }
            // Householder reflection H with H e₁ = m̂: its rows are an orthonormal basis whose
            // first row is m̂ (H is symmetric).
            let unit = m.row(0).transpose() / sigma;
            let mut v = unit.clone();
            let s = if unit[0] >= 0.0 { 1.0 } else { -1.0 };
            v[0] += s;
            let h = DMatrix::identity(cols, cols) - (&v * v.transpose()) * (2.0 / v.norm_squared());
            // H e₁ = −s m̂, so −s·H has m̂ as its first row and an orthonormal basis of m̂⊥ as
            // the others.
            -s * h
        });
        let u = (factors == Factors::Both).then(|| {
            let mut u = DMatrix::zeros(cols.max(1), cols);
            u[(0, 0)] = 1.0;
            u
        });
        Ok(Self {
            rows: 1,
            cols,
            singular_values,
            u,
            v_t,
        })
    }

    /// The zero threshold for `tolerance`.
    fn threshold(&self, tolerance: RankTolerance) -> f64 {
        match tolerance {
            RankTolerance::Matlab => {
                let sigma_max = self.singular_values.first().copied().unwrap_or(0.0);
                self.rows.max(self.cols) as f64 * f64::EPSILON * sigma_max
            }
            RankTolerance::Absolute(t) => t,
        }
    }

    /// Numerical rank.
    pub fn rank(&self, tolerance: RankTolerance) -> usize {
        let threshold = self.threshold(tolerance);
        self.singular_values
            .iter()
            .filter(|s| **s > threshold)
            .count()
    }

    /// Orthonormal basis of the null space, as columns (`cols × (cols − rank)`).
    ///
    /// # Errors
    /// [`NoConvergence`] if the decomposition was made without its right factor.
    pub fn null_space(&self, tolerance: RankTolerance) -> Result<DMatrix<f64>, NoConvergence> {
        let r = self.rank(tolerance);
        let v_t = self.v_t.as_ref().ok_or(NoConvergence)?;
        Ok(v_t.rows(r, self.cols - r).transpose())
    }

    /// All right singular vectors as rows, in descending order of their singular values.
    ///
    /// # Errors
    /// [`NoConvergence`] if the decomposition was made without its right factor.
    pub fn right_singular_vectors(&self) -> Result<DMatrix<f64>, NoConvergence> {
        self.v_t.clone().ok_or(NoConvergence)
    }

    /// Orthonormal basis of the row space, as rows (`rank × cols`).
    ///
    /// # Errors
    /// [`NoConvergence`] if the decomposition was made without its right factor.
    pub fn row_space(&self, tolerance: RankTolerance) -> Result<DMatrix<f64>, NoConvergence> {
        let r = self.rank(tolerance);
        let v_t = self.v_t.as_ref().ok_or(NoConvergence)?;
        Ok(v_t.rows(0, r).into_owned())
    }

    /// Minimum-norm least-squares solution of `m x = rhs`: `Σ (uᵢᵀ rhs / σᵢ) vᵢ` over the
    /// singular values above the threshold.
    ///
    /// # Errors
    /// [`NoConvergence`] if the decomposition was made without both factors.
    pub fn solve(
        &self,
        rhs: &DVector<f64>,
        tolerance: RankTolerance,
    ) -> Result<DVector<f64>, NoConvergence> {
        let (u, v_t) = (
            self.u.as_ref().ok_or(NoConvergence)?,
            self.v_t.as_ref().ok_or(NoConvergence)?,
        );
        let threshold = self.threshold(tolerance).max(0.0);
        let mut x = DVector::zeros(self.cols);
        for (i, &sigma) in self.singular_values.iter().enumerate() {
            if sigma > threshold {
                let coefficient: f64 =
                    (0..self.rows).map(|r| u[(r, i)] * rhs[r]).sum::<f64>() / sigma;
                x += v_t.row(i).transpose() * coefficient;
            }
        }
        Ok(x)
    }
}

/// Columns `p < q` of a column-major matrix with `rows` rows ← `(c·p − s·q, s·p + c·q)`.
fn rotate_columns(data: &mut [f64], rows: usize, p: usize, q: usize, c: f64, s: f64) {
    let (head, tail) = data.split_at_mut(q * rows);
    let cp = &mut head[p * rows..(p + 1) * rows];
    let cq = &mut tail[..rows];
    for (x, y) in cp.iter_mut().zip(cq.iter_mut()) {
        let (xp, yq) = (*x, *y);
        *x = c * xp - s * yq;
        *y = s * xp + c * yq;
    }
}

/// Rank of `m`.
///
/// # Errors
/// [`NoConvergence`] on non-finite input.
pub fn rank(m: &DMatrix<f64>, tolerance: RankTolerance) -> Result<usize, NoConvergence> {
    if m.nrows() == 0 {
        return Ok(0);
    }
    Ok(Svd::values(m)?.rank(tolerance))
}

/// Orthonormal null-space basis of `m` (columns).
///
/// # Errors
/// [`NoConvergence`] on non-finite input.
pub fn null_space(
    m: &DMatrix<f64>,
    tolerance: RankTolerance,
) -> Result<DMatrix<f64>, NoConvergence> {
    if m.nrows() == 0 {
        return Ok(DMatrix::identity(m.ncols(), m.ncols()));
    }
    Svd::right(m)?.null_space(tolerance)
}

/// Whether `a x = b` is solvable: `rank([a b]) = rank(a)` with an absolute singular-value
/// tolerance (adding a column never lowers the rank, so `≤` is the test). A single row is
/// decided in closed form (its singular values are `‖a‖` and `‖[a b]‖`); Algorithm 1 asks this
/// for every candidate.
///
/// # Errors
/// [`NoConvergence`] on non-finite input.
pub fn is_consistent(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    tolerance: f64,
) -> Result<bool, NoConvergence> {
    if a.ncols() == 0 {
        return Ok(b.amax() <= tolerance);
    }
    if a.nrows() == 1 {
        let row = a.norm();
        let augmented = (row * row + b[0] * b[0]).sqrt();
        return Ok(augmented <= tolerance || row > tolerance);
    }
    let mut augmented = a.clone().insert_column(a.ncols(), 0.0);
    augmented.set_column(a.ncols(), b);
    let t = RankTolerance::Absolute(tolerance);
    Ok(Svd::values(&augmented)?.rank(t) <= Svd::values(a)?.rank(t))
}

/// Stacks matrices with the same number of columns vertically.
pub fn vstack(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let cols = blocks.first().map_or(0, |b| b.ncols());
    let rows = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = DMatrix::zeros(rows, cols);
    let mut at = 0;
    for b in blocks {
        out.view_mut((at, 0), (b.nrows(), cols)).copy_from(*b);
        at += b.nrows();
    }
    out
}

/// Reduced row echelon form as MATLAB's `rref`: Gauss–Jordan with partial pivoting on the
/// largest |entry| of each column, tolerance `max(m, n) · eps · ‖A‖_∞`, columns below it zeroed.
pub fn rref(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut a = a.clone();
    let (m, n) = a.shape();
    let norm_inf = a
        .row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let tol = m.max(n) as f64 * f64::EPSILON * norm_inf;
    let mut row = 0;
    for col in 0..n {
        if row >= m {
            break;
        }
        let (pivot, value) = (row..m)
            .map(|i| (i, a[(i, col)].abs()))
            .fold((row, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if value <= tol {
            for i in row..m {
                a[(i, col)] = 0.0;
            }
            continue;
        }
        a.swap_rows(row, pivot);
        let p = a[(row, col)];
        for j in col..n {
            a[(row, j)] /= p;
        }
        for i in 0..m {
            if i != row {
                let factor = a[(i, col)];
                if factor != 0.0 {
                    for j in col..n {
                        a[(i, j)] -= factor * a[(row, j)];
                    }
                }
            }
        }
        row += 1;
    }
    a
}

/// The *basic* least-squares solution of `a x = b` that MATLAB's `linsolve` gives for a
/// non-square matrix: Householder QR with column pivoting (largest remaining column norm),
/// numerical rank `r` with tolerance `max(m, n) · eps · |R₁₁|`, the pivot variables from
/// `R₁:ᵣ,₁:ᵣ⁻¹ (Qᵀb)₁:ᵣ` and all other variables zero.
pub fn basic_solution(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let (m, n) = a.shape();
    let mut r = a.clone();
    let mut qtb = b.clone();
    let mut perm: Vec<usize> = (0..n).collect();
    let steps = m.min(n);
    for k in 0..steps {
        let (best, _) = (k..n)
            .map(|j| (j, r.view((k, j), (m - k, 1)).norm_squared()))
            .fold((k, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        r.swap_columns(k, best);
        perm.swap(k, best);
        let x = r.view((k, k), (m - k, 1)).into_owned();
        let alpha = -x[0].signum() * x.norm();
        if alpha == 0.0 {
            continue;
        }
        let mut v = x;
        v[0] -= alpha;
        let v_norm2 = v.norm_squared();
        if v_norm2 == 0.0 {
            continue;
        }
        for j in k..n {
            let dot: f64 = (0..m - k).map(|i| v[i] * r[(k + i, j)]).sum();
            let f = 2.0 * dot / v_norm2;
            for i in 0..m - k {
                r[(k + i, j)] -= f * v[i];
            }
        }
        let dot: f64 = (0..m - k).map(|i| v[i] * qtb[k + i]).sum();
        let f = 2.0 * dot / v_norm2;
        for i in 0..m - k {
            qtb[k + i] -= f * v[i];
        }
    }
    let tol = m.max(n) as f64 * f64::EPSILON * r.get((0, 0)).map_or(0.0, |v| v.abs());
    let rank = (0..steps).take_while(|&i| r[(i, i)].abs() > tol).count();
    let mut xp = DVector::zeros(rank);
    for i in (0..rank).rev() {
        let s: f64 = (i + 1..rank).map(|j| r[(i, j)] * xp[j]).sum();
        xp[i] = (qtb[i] - s) / r[(i, i)];
    }
    let mut x = DVector::zeros(n);
    for i in 0..rank {
        x[perm[i]] = xp[i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Random matrices whose later rows repeat or negate earlier ones (rank-deficient, like
    /// the stacked contact rows of Algorithm 1), of every shape up to 8 × 6.
    fn rank_deficient() -> impl Strategy<Value = DMatrix<f64>> {
        (1usize..=8, 1usize..=6).prop_flat_map(|(rows, cols)| {
            (
                prop::collection::vec(-1.0f64..1.0, rows * cols),
                prop::collection::vec(0usize..4, rows),
            )
                .prop_map(move |(values, copy)| {
                    let mut m = DMatrix::from_row_slice(rows, cols, &values);
                    for (i, how) in copy.iter().enumerate().skip(1) {
                        // 0: keep; 1: repeat the previous row; 2: negate it; 3: scale it.
                        let previous = m.row(i - 1).into_owned();
                        match how {
                            1 => m.set_row(i, &previous),
                            2 => m.set_row(i, &(-previous)),
                            3 => m.set_row(i, &(previous * 0.3)),
                            _ => {}
                        }
                    }
                    m
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        #[test]
        fn every_decomposition_path_is_consistent(m in rank_deficient()) {
            let full = Svd::new(&m).expect("finite");
            let right = Svd::right(&m).expect("finite");
            let tol = RankTolerance::Absolute(1e-9);
            let rank = full.rank(tol);
            prop_assert_eq!(right.rank(tol), rank);
            prop_assert_eq!(Svd::values(&m).expect("finite").rank(tol), rank);
            for svd in [&full, &right] {
                let z = svd.null_space(tol).expect("right factor");
                prop_assert_eq!(z.ncols(), m.ncols() - rank);
                prop_assert!((&m * &z).amax() < 1e-9, "M Z = {}", &m * &z);
                let r = svd.row_space(tol).expect("right factor");
                prop_assert_eq!(r.nrows(), rank);
                // Rows of M lie in the row space: M = (M Rᵀ) R.
                prop_assert!((&m * r.transpose() * &r - &m).amax() < 1e-9);
            }
            // A consistent right-hand side is solved exactly, with no null-space component.
            let x_true = DVector::from_fn(m.ncols(), |i, _| (i as f64 * 0.7).sin());
            let rhs = &m * &x_true;
            let x = full.solve(&rhs, tol).expect("both factors");
            prop_assert!((&m * &x - &rhs).amax() < 1e-9, "shape {:?} sv {:?} residual {:e} m {}", m.shape(), full.singular_values, (&m * &x - &rhs).amax(), m);
            let z = full.null_space(tol).expect("right factor");
            prop_assert!((z.transpose() * &x).amax() < 1e-9);
        }
    }

    #[test]
    fn null_space_of_a_wide_matrix_is_complete() {
        let m = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
        let z = null_space(&m, RankTolerance::Matlab).expect("finite");
        assert_eq!(z.shape(), (4, 2));
        assert!((&m * &z).amax() < 1e-14);
        assert!((z.transpose() * &z - DMatrix::identity(2, 2)).amax() < 1e-14);
    }

    #[test]
    fn rref_matches_hand_elimination() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 1.0, 0.0, 1.0]);
        let expected =
            DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
        assert!((rref(&a) - expected).amax() < 1e-14);
    }

    #[test]
    fn basic_solution_zeroes_the_non_pivot_variables() {
        // x + 2y = 4: the pivot is the larger column (y), so x = 0, y = 2.
        let a = DMatrix::from_row_slice(1, 2, &[1.0, 2.0]);
        let x = basic_solution(&a, &DVector::from_vec(vec![4.0]));
        assert!((x - DVector::from_vec(vec![0.0, 2.0])).amax() < 1e-14);
        // An over-determined consistent system is solved exactly.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]);
        let x = basic_solution(&a, &DVector::from_vec(vec![1.0, 2.0, 3.0]));
        assert!((x - DVector::from_vec(vec![1.0, 2.0])).amax() < 1e-14);
    }

    #[test]
    fn a_single_row_decomposes_like_the_general_case() {
        let m = DMatrix::from_row_slice(1, 3, &[0.3, -1.2, 0.4]);
        let svd = Svd::new(&m).expect("finite");
        assert_eq!(svd.rank(RankTolerance::Matlab), 1);
        let z = svd.null_space(RankTolerance::Matlab).expect("right factor");
        assert_eq!(z.shape(), (3, 2));
        assert!((&m * &z).amax() < 1e-15);
        assert!((z.transpose() * &z - DMatrix::identity(2, 2)).amax() < 1e-15);
        let x = svd
            .solve(&DVector::from_vec(vec![2.6]), RankTolerance::Matlab)
            .expect("both");
        // The minimum-norm solution is along m.
        let expected = m.transpose() * (2.6 / m.norm_squared());
        assert!((x - expected).amax() < 1e-15);
        let zero = Svd::new(&DMatrix::zeros(1, 2)).expect("finite");
        assert_eq!(zero.rank(RankTolerance::Absolute(1e-7)), 0);
        assert_eq!(
            zero.null_space(RankTolerance::Absolute(1e-7))
                .expect("right")
                .ncols(),
            2
        );
    }

    #[test]
    fn six_column_matrices_of_any_height_keep_their_singular_values() {
        // 8 × 6 of rank 4, and 3 × 6 of rank 3: the stack path against the general one.
        let tall = DMatrix::from_fn(8, 6, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 2.0 + (i % 4) as f64 * 0.1 * j as f64
        });
        let wide = DMatrix::from_fn(3, 6, |i, j| (i as f64 + 1.0) * (j as f64 - 2.5));
        for m in [tall, wide] {
            let fast = Svd::right(&m).expect("finite");
            let general = Svd::new(&m).expect("finite");
            for (a, b) in fast.singular_values.iter().zip(&general.singular_values) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
            let rank = general.rank(RankTolerance::Matlab);
            assert_eq!(fast.rank(RankTolerance::Matlab), rank);
            let z = fast
                .null_space(RankTolerance::Matlab)
                .expect("right factor");
            assert_eq!(z.ncols(), 6 - rank);
            assert!((&m * &z).amax() < 1e-12);
        }
    }

    /// Regression: nalgebra 0.35 (`SVD::try_new` with a threshold of `f64::EPSILON`)
    /// decomposed these two almost exactly opposite rows with a reconstruction error of 0.9.
    #[test]
    #[allow(clippy::approx_constant)] // the exact bits of the failing case, not 1/√2
    fn nearly_dependent_rows_decompose_correctly() {
        let m = DMatrix::from_row_slice(
            2,
            3,
            &[
                -0.7071067811865475,
                0.7071067811865476,
                0.09428090415820642,
                0.7071067811865474,
                -0.7071067811865477,
                -0.0942809041582062,
            ],
        );
        let svd = Svd::new(&m).expect("finite");
        assert_eq!(svd.rank(RankTolerance::Matlab), 1);
        let rows = svd.row_space(RankTolerance::Matlab).expect("right factor");
        // The row space is the first row's direction.
        let first = m.row(0).transpose() / m.row(0).norm();
        assert!((rows.row(0).transpose().dot(&first).abs() - 1.0).abs() < 1e-12);
        let z = svd.null_space(RankTolerance::Matlab).expect("right factor");
        assert!((&m * &z).amax() < 1e-12);
    }

    /// nalgebra 0.35's `SVD::new` reconstructs this matrix (a repeated row, zero-padded) with
    /// an error of 1.6e-2 and a wrong second singular value (1.152551 instead of 1.152096).
    #[test]
    fn nalgebra_fails_here_jacobi_does_not() {
        let m = DMatrix::from_row_slice(
            3,
            4,
            &[
                0.04144022979682918,
                -0.6840694479576409,
                0.6748574627818258,
                0.019620872308742977,
                0.04144022979682918,
                -0.6840694479576409,
                0.6748574627818258,
                0.019620872308742977,
                0.5943356784312928,
                0.4659151184715824,
                0.3410557869471447,
                -0.8155331163406214,
            ],
        );
        let svd = Svd::new(&m).expect("finite");
        assert!((svd.singular_values[1] - 1.1520963955652472).abs() < 1e-12);
        let (u, v_t) = (svd.u.as_ref().expect("u"), svd.v_t.as_ref().expect("v"));
        let sigma = DMatrix::from_diagonal(&DVector::from_vec(svd.singular_values.clone()));
        assert!((u * sigma * v_t - &m).amax() < 1e-14);
    }

    #[test]
    fn rank_uses_the_tolerance() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1e-9]);
        assert_eq!(rank(&m, RankTolerance::Matlab).expect("finite"), 2);
        assert_eq!(rank(&m, RankTolerance::Absolute(1e-7)).expect("finite"), 1);
    }

    #[test]
    fn solve_gives_the_minimum_norm_solution() {
        let m = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
        let x = Svd::new(&m)
            .expect("finite")
            .solve(&DVector::from_vec(vec![2.0]), RankTolerance::Matlab)
            .expect("solvable");
        assert!((x - DVector::from_vec(vec![1.0, 1.0])).amax() < 1e-14);
    }
}
