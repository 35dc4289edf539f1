//! Every numerical tolerance of the mechanics library in one place (`ALGORITHMS.md` §13.4).
//!
//! All geometric tolerances apply to **unit vectors in the scaled space** (torques divided and
//! angular rates multiplied by the characteristic length, §1.4), so they are dimensionless.

/// Numerical tolerances. `Tolerances::default()` reproduces the authors' results.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Two unit vectors whose cross product is shorter than this are parallel when forming a
    /// plane normal from them (default: `1e-12`).
    pub parallel: f64,
    /// Rank decisions on unit generators: a pair spans a plane if `‖a × b‖ >` this, a third
    /// vector leaves that plane if its distance from it is `>` this (default: `1e-9`).
    pub rank: f64,
    /// A candidate plane supports a cone if every unit generator `g` has `n·g ≥ −support`
    /// (default: `1e-10`).
    pub support: f64,
    /// A unit vector `x` lies in a cone if `n·x ≥ −membership` for every inward normal `n`, and a
    /// constraint is active at `x` if `|n·x| ≤ membership` (default: `1e-9`).
    pub membership: f64,
    /// Two unit rays closer than this are one ray (default: `1e-6`).
    pub dedup: f64,
    /// Two cones are "the same" (`ALGORITHMS.md` §5.2) if their unit generators match under a
    /// permutation with a Frobenius-norm difference below this (default: `1e-7`).
    pub same_cone: f64,
    /// A mode is a candidate of Algorithm 1 only if its Φ_g exceeds this (default: `1e-7`,
    /// the authors' main `TOL`).
    pub positive_margin: f64,
    /// Contact-mode enumeration: a twist is on a contact's hyperplane if `|h·ξ| ≤` this, with
    /// unit `h` and unit `ξ` in the scaled space (default: `1e-9`).
    pub mode_enumeration: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            parallel: 1e-12,
            rank: 1e-9,
            support: 1e-10,
            membership: 1e-9,
            dedup: 1e-6,
            same_cone: 1e-7,
            positive_margin: 1e-7,
            mode_enumeration: 1e-9,
        }
    }
}
