//! Every numerical tolerance of the mechanics library in one place (`ALGORITHMS.md` §13.4).
//!
//! All geometric tolerances apply to **unit vectors in the scaled space** (torques divided and
//! angular rates multiplied by the characteristic length, §1.4), so they are dimensionless.
//! The defaults are written once, in [`Tolerances::DEFAULT`]; they reproduce the authors'
//! results, and every computation (Algorithm 1 included) takes its tolerances from the
//! [`Tolerances`] it is given, never from a constant of its own.

/// Numerical tolerances. `Tolerances::default()` ([`Tolerances::DEFAULT`]) reproduces the
/// authors' results.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Two unit vectors whose cross product is shorter than this are parallel when forming a
    /// plane normal from them.
    pub parallel: f64,
    /// Rank decisions on unit generators: a pair spans a plane if `‖a × b‖ >` this, a third
    /// vector leaves that plane if its distance from it is `>` this.
    pub rank: f64,
    /// A candidate plane supports a cone if every unit generator `g` has `n·g ≥ −support`.
    pub support: f64,
    /// A unit vector `x` lies in a cone if `n·x ≥ −membership` for every inward normal `n`, and a
    /// constraint is active at `x` if `|n·x| ≤ membership`.
    pub membership: f64,
    /// Two unit rays closer than this are one ray.
    pub dedup: f64,
    /// Two unit facet normals of a cone closer than this are one half-space.
    pub normal_dedup: f64,
    /// Two cones are "the same" (`ALGORITHMS.md` §5.2) if their unit generators match under a
    /// permutation with a Frobenius-norm difference below this.
    pub same_cone: f64,
    /// A mode is a candidate of Algorithm 1 only if its Φ_g exceeds this (the authors' main
    /// `TOL`).
    pub positive_margin: f64,
    /// Contact-mode enumeration: a twist is on a contact's hyperplane if `|h·ξ| ≤` this, with
    /// unit `h` and unit `ξ` in the scaled space.
    pub mode_enumeration: f64,
    /// The goal-consistency check of hybrid servoing (§6.5): the absolute singular-value
    /// tolerance of `rank([G U  b]) = rank(G U)`.
    pub goal_consistency: f64,
    /// The 2-D cone difference of the force command (§8.3): two unit rays closer than this (in
    /// angle, rad) are one ray, and the in-plane frame avoids an axis this close to parallel.
    pub stamping_angle: f64,
    /// A 2-D cone whose unit generators' mean is shorter than this is not pointed (§8.3).
    pub pointed_mean: f64,
    /// Algorithm 2's back-tracking of the bottleneck ray E* (§10.2 step 4): a unit ray is a
    /// generator if `1 − dot <` this, or on a plane pair if the triple product is below it.
    pub backtrack: f64,
    /// Algorithm 2: a traced bottleneck reproduces the computed Φ_g within this (rad, or the
    /// sine for the authors' variant): the check that picks E* among the rays passing the
    /// back-tracking tests.
    pub bottleneck_trace: f64,
    /// Algorithm 1, line 8: Ψ values closer than this are a tie, won by the mode that comes
    /// first in enumeration order.
    pub psi_tie: f64,
    /// The LP solver's (clarabel's) absolute and relative duality-gap and feasibility
    /// tolerances.
    pub lp_convergence: f64,
    /// An LP's equality rows are inconsistent when the minimum-norm solution's residual exceeds
    /// this times `1 + max |rhs|` (relative to the data).
    pub lp_equality_residual: f64,
    /// Two pointed cones intersect when the LP's smallest L1 residual between a unit-weight
    /// combination of one and a combination of the other is at most this
    /// ([`crate::solver::pointed_cones_intersect`]).
    pub cones_intersect_residual: f64,
}

impl Tolerances {
    /// The defaults (the authors' values where their code has one).
    pub const DEFAULT: Self = Self {
        parallel: 1e-12,
        rank: 1e-9,
        support: 1e-10,
        membership: 1e-9,
        dedup: 1e-6,
        normal_dedup: 1e-9,
        same_cone: 1e-7,
        positive_margin: 1e-7,
        mode_enumeration: 1e-9,
        goal_consistency: 1e-7,
        stamping_angle: 1e-5,
        pointed_mean: 1e-4,
        backtrack: 1e-8,
        bottleneck_trace: 1e-9,
        psi_tie: 1e-9,
        lp_convergence: 1e-10,
        lp_equality_residual: 1e-9,
        cones_intersect_residual: 1e-9,
    };
}

impl Default for Tolerances {
    fn default() -> Self {
        Self::DEFAULT
    }
}
