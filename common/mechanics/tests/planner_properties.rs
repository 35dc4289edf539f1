//! Property tests of Algorithm 1 ([`sg_mechanics::plan`], `ALGORITHMS.md` §6–§9) on randomly
//! perturbed paper scenes: the Fig. 1 cube held by a palm and the Fig. 7 block pushed by a point
//! finger, with perturbed contacts, friction, hand pose and a goal from a small set, planned with
//! both [`PlannerSettings::default`] and [`PlannerSettings::authors_compat`].
//!
//! Every claim of a plan is re-derived independently where it can be: the HFVC must realize the
//! goal (minimum-norm solutions and row-space ranks by nalgebra's SVD), the force command must
//! lie in the projected goal cone (closed form), and every rejection reason and competitor set
//! is re-checked with the full six-variable V-feasibility LP of §13.2 and an LP form of the
//! crashing test of §7.1 (clarabel via [`sg_mechanics::solver::max_common_slack`]).

#![allow(non_snake_case)]

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};

use common::CUBE;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation2, RowVector6, Vector2, Vector3};
use proptest::prelude::*;
use sg_mechanics::Stamped;
use sg_mechanics::feasibility::is_crashing;
use sg_mechanics::hfvc::{Hfvc, solve_hfvc};
use sg_mechanics::scene::{ContactFile, GoalFile, PoseFile};
use sg_mechanics::solver::{LpOutcome, SlackProblem, max_common_slack};
use sg_mechanics::{
    CandidateOutcome, Cone3, ContactJacobians, Plan, PlanStatus, PlannerSettings, Rejection, Scene,
    SceneFile, Solution, Tolerances, plan,
};

/// Scenes per cube property (two: a tilted hand, a tilted world).
const CUBE_CASES: u32 = 300;

/// Scenes of the finger-block property; 1,200 cases in total.
const FINGER_CASES: u32 = 600;

/// Equalities, goal residuals and orthonormality.
const TOL: f64 = 1e-7;

/// Bound on every scaled velocity in the V-feasibility LP (§13.2) and on the cone weights of
/// the crashing LP.
const BOX: f64 = 1e3;

/// Selection tie (`Tolerances::psi_tie`).
const PSI_TIE: f64 = Tolerances::DEFAULT.psi_tie;

/// The velocity goal of a scene, in physical units.
#[derive(Debug, Clone, Copy)]
enum Goal {
    /// Object rotation `ω = b` (`G = [0 0 1 0 0 0]`): a pivot about a corner in the modes that
    /// fix one.
    Rotate(f64),
    /// Object translation `v_x = b` (`G = [1 0 0 0 0 0]`).
    Slide(f64),
    /// `[1 0 y 0 0 0; 0 0 1 0 0 0] V = (slide, spin)` with `y` the hand height above the table:
    /// the object point on the table line slides while the object turns.
    PivotSlide(f64, f64),
}

/// The random part of a scene.
#[derive(Debug, Clone)]
struct Perturbation {
    /// `(dx, dy)` of every contact (m), environment contacts first.
    offsets: Vec<f64>,
    /// Rotation of every contact normal (rad).
    normal_angles: Vec<f64>,
    /// Friction of the environment contacts.
    mu_e: f64,
    /// Friction of the hand contacts.
    mu_h: f64,
    /// Hand pose angle (rad).
    theta: f64,
    /// Rotate the environment contacts with the hand (a tilted world) instead of the hand
    /// alone.
    tilt_world: bool,
    /// The goal.
    goal: Goal,
}

fn sign() -> impl Strategy<Value = f64> {
    any::<bool>().prop_map(|positive| if positive { 0.1 } else { -0.1 })
}

fn goal() -> impl Strategy<Value = Goal> {
    prop_oneof![
        sign().prop_map(Goal::Rotate),
        sign().prop_map(Goal::Slide),
        (-0.2f64..0.2, -1.0f64..1.0).prop_map(|(s, w)| Goal::PivotSlide(s, w)),
    ]
}

/// `tilt_world`: `None` draws it, `Some` fixes it.
fn perturbation(contacts: usize, tilt_world: Option<bool>) -> impl Strategy<Value = Perturbation> {
    let tilt = match tilt_world {
        Some(t) => Just(t).boxed(),
        None => any::<bool>().boxed(),
    };
    (
        prop::collection::vec(-0.005f64..0.005, 2 * contacts),
        prop::collection::vec(-0.2f64..0.2, contacts),
        0.1f64..1.0,
        0.3f64..1.5,
        -0.3f64..0.3,
        tilt,
        goal(),
    )
        .prop_map(
            |(offsets, normal_angles, mu_e, mu_h, theta, tilt_world, goal)| Perturbation {
                offsets,
                normal_angles,
                mu_e,
                mu_h,
                theta,
                tilt_world,
                goal,
            },
        )
}

/// Builds and validates a scene from nominal contacts `(point, normal)` (environment in W, hand
/// in H), the nominal hand position (at θ = 0) and the hand height used by the pivot-slide goal.
fn build(
    name: &str,
    env: &[([f64; 2], [f64; 2])],
    hand: &[([f64; 2], [f64; 2])],
    hand_p: [f64; 2],
    p: &Perturbation,
) -> Scene {
    let rotation = Rotation2::new(p.theta);
    let origin = Vector2::from(hand_p);
    let contact = |k: usize, (point, normal): ([f64; 2], [f64; 2]), mu: f64, world: bool| {
        let mut q = Vector2::from(point) + Vector2::new(p.offsets[2 * k], p.offsets[2 * k + 1]);
        let mut n = Rotation2::new(p.normal_angles[k]) * Vector2::from(normal);
        if world && p.tilt_world {
            q = origin + rotation * (q - origin);
            n = rotation * n;
        }
        ContactFile {
            p: [q.x, q.y],
            n: [n.x, n.y],
            mu,
        }
    };
    let env_contacts = env
        .iter()
        .enumerate()
        .map(|(k, c)| contact(k, *c, p.mu_e, true))
        .collect();
    let hand_contacts = hand
        .iter()
        .enumerate()
        .map(|(k, c)| contact(env.len() + k, *c, p.mu_h, false))
        .collect();
    let (g, b) = match p.goal {
        Goal::Rotate(w) => (vec![vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0]], vec![w]),
        Goal::Slide(v) => (vec![vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], vec![v]),
        Goal::PivotSlide(v, w) => (
            vec![
                vec![1.0, 0.0, hand_p[1], 0.0, 0.0, 0.0],
                vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            ],
            vec![v, w],
        ),
    };
    SceneFile {
        name: name.into(),
        description: None,
        env_contacts,
        hand_contacts,
        hand_pose: PoseFile {
            p: hand_p,
            theta: p.theta,
        },
        goal: Some(GoalFile { g, b }),
        goal_mode: None,
        force_magnitude: 15.0,
        characteristic_length: 0.15,
    }
    .validate()
    .expect("perturbed paper scenes are valid")
}

/// Fig. 1: the cube on the table, held by a palm at its top.
fn cube(p: &Perturbation) -> Scene {
    let (w, h) = (CUBE, CUBE);
    build(
        "cube_palm",
        &[([w / 2.0, 0.0], [0.0, 1.0]), ([-w / 2.0, 0.0], [0.0, 1.0])],
        &[
            ([w / 2.0, 0.0], [0.0, -1.0]),
            ([-w / 2.0, 0.0], [0.0, -1.0]),
        ],
        [0.0, h],
        p,
    )
}

/// Fig. 7: the 10 cm block with a point finger at `x` on its top.
fn finger_block(p: &Perturbation, x: f64) -> Scene {
    build(
        "finger_block",
        &[([0.05, 0.0], [0.0, 1.0]), ([-0.05, 0.0], [0.0, 1.0])],
        &[([x, 0.0], [0.0, -1.0])],
        [0.0, 0.1],
        p,
    )
}

fn describe(scene: &Scene) -> String {
    serde_json::to_string(&scene.to_file()).expect("a scene serializes")
}

fn matrix(rows: &[RowVector6<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j])
}

fn vstack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    m.rows_mut(0, a.nrows()).copy_from(a);
    m.rows_mut(a.nrows(), b.nrows()).copy_from(b);
    m
}

/// `[0; tail]` with `zeros` leading zeros.
fn padded(zeros: usize, tail: &[f64]) -> DVector<f64> {
    let mut v = DVector::zeros(zeros + tail.len());
    v.rows_mut(zeros, tail.len()).copy_from_slice(tail);
    v
}

/// Numerical rank with an absolute singular-value tolerance.
fn rank(m: &DMatrix<f64>, tol: f64) -> usize {
    if m.nrows() == 0 {
        return 0;
    }
    m.clone()
        .svd(false, false)
        .singular_values
        .iter()
        .filter(|s| **s > tol)
        .count()
}

/// Minimum-norm least-squares solution of `a x = rhs`, singular values up to `tol` dropped.
/// Minimum-norm least squares. (The library's Jacobi SVD, not nalgebra's: nalgebra 0.35's SVD
/// is wrong on some rank-deficient matrices, which these stacked contact rows always are.)
fn min_norm(a: &DMatrix<f64>, rhs: &DVector<f64>, tol: f64) -> DVector<f64> {
    sg_mechanics::linalg::Svd::new(a)
        .expect("finite")
        .solve(rhs, sg_mechanics::linalg::RankTolerance::Absolute(tol))
        .expect("both factors were computed")
}

/// The goal in the scaled space: `G_s = G·diag(1, 1, 1/L, 1, 1, 1/L)` and `b`.
fn scaled_goal(scene: &Scene) -> (DMatrix<f64>, DVector<f64>) {
    let goal = scene
        .goal
        .as_ref()
        .expect("every generated scene has a goal");
    let length = scene.characteristic_length;
    let g = DMatrix::from_fn(goal.rows.len(), 6, |i, j| {
        let scale = if j == 2 || j == 5 { 1.0 / length } else { 1.0 };
        goal.rows[i][j] * scale
    });
    (g, DVector::from_column_slice(&goal.b))
}

fn rows_of(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// The full V-feasibility LP of §13.2: `max t` s.t. `N V = 0`, `C_v V = w_av`, `N_u V ≥ t`,
/// `t ≤ 1`, `|V_k| ≤ 10³`. `None`: the
/// equalities are inconsistent (checked first, by the least-squares residual, since the LP
/// wrapper does not promise to classify them).
fn full_v_lp(
    N: &DMatrix<f64>,
    N_u: &DMatrix<f64>,
    hfvc: &Hfvc,
) -> Result<Option<LpOutcome>, String> {
    let E = vstack(N, &hfvc.velocity_constraint());
    let e = padded(N.nrows(), &hfvc.w_av);
    let v0 = min_norm(&E, &e, 1e-10);
    if (&E * &v0 - &e).norm() > TOL {
        return Ok(None);
    }
    let equality = rows_of(&E);
    let inequality = rows_of(N_u);
    let offset = vec![0.0; N_u.nrows()];
    let problem = SlackProblem {
        equality: &equality,
        equality_rhs: e.as_slice(),
        inequality: &inequality,
        offset: &offset,
        // §13.2's box, part of the definition of V-feasibility.
        bound: BOX,
    };
    max_common_slack(&problem, 6, &Tolerances::DEFAULT)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// The generators of the velocity cone `C_v = cone(−R_a⁻¹(:, n_af..3))`, both signs for a zero
/// command (§7.1, §12 item 12).
fn velocity_cone(hfvc: &Hfvc) -> Vec<Vector3<f64>> {
    let mut generators = Vec::new();
    for (i, &w) in hfvc.w_av.iter().enumerate() {
        let g: Vector3<f64> = -hfvc.r_a_inv.column(hfvc.n_af + i).into_owned();
        generators.push(g);
        if w.abs() <= 1e-9 {
            generators.push(-g);
        }
    }
    generators
}

/// The crashing test of §7.1 as one LP, without building any cone: the largest `t` with
/// `Σλ_i e_i = Σμ_j h_j = Σν_k c_k`, `Σμ_j = 1` and every weight `≥ t` (`e`: all environment
/// friction edges, `h`: all hand edges, `c`: the velocity cone). The hand cone is pointed in these
/// scenes, so `Σμ = 1` makes the common wrench non-zero: `C_AF ∩ C_v ≠ {0}` iff `t ≥ 0`.
fn crash_slack(jac: &ContactJacobians, hfvc: &Hfvc) -> Result<f64, String> {
    let env: Vec<Vector3<f64>> = jac
        .env_edges
        .iter()
        .flat_map(|e| [e.left, e.right])
        .collect();
    let hand: Vec<Vector3<f64>> = jac
        .hand_edges
        .iter()
        .flat_map(|e| [e.left, e.right])
        .collect();
    let vel = velocity_cone(hfvc);
    let (ne, nh, nv) = (env.len(), hand.len(), vel.len());
    let n = ne + nh + nv;
    let mut equality = Vec::new();
    for k in 0..3 {
        let mut first = vec![0.0; n];
        let mut second = vec![0.0; n];
        for (i, g) in env.iter().enumerate() {
            first[i] = g[k];
        }
        for (j, g) in hand.iter().enumerate() {
            first[ne + j] = -g[k];
            second[ne + j] = g[k];
        }
        for (l, g) in vel.iter().enumerate() {
            second[ne + nh + l] = -g[k];
        }
        equality.push(first);
        equality.push(second);
    }
    equality.push(
        (0..n)
            .map(|i| f64::from(u8::from(i >= ne && i < ne + nh)))
            .collect(),
    );
    let rhs = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let identity: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let offset = vec![0.0; n];
    let problem = SlackProblem {
        equality: &equality,
        equality_rhs: &rhs,
        inequality: &identity,
        offset: &offset,
        bound: BOX,
    };
    match max_common_slack(&problem, n, &Tolerances::DEFAULT) {
        Ok(LpOutcome::Optimal(t)) => Ok(t),
        // Not even with negative weights (the velocity cone spans too little): no crash.
        Ok(LpOutcome::Infeasible) => Ok(f64::NEG_INFINITY),
        Err(e) => Err(e.to_string()),
    }
}

/// Whether the 2-D vector `a` is a non-negative combination of `generators` (closed form: a
/// generator's ray, or inside the cone of some pair).
fn in_cone_2d(a: &Vector2<f64>, generators: &[Vector2<f64>]) -> bool {
    let norm = a.norm();
    if norm == 0.0 {
        return true;
    }
    let u = a / norm;
    let units: Vec<Vector2<f64>> = generators
        .iter()
        .filter(|g| g.norm() > 0.0)
        .map(|g| g / g.norm())
        .collect();
    let cross = |p: &Vector2<f64>, q: &Vector2<f64>| p.x * q.y - p.y * q.x;
    if units.iter().any(|g| (g - u).norm() <= 1e-9) {
        return true;
    }
    units.iter().enumerate().any(|(i, gi)| {
        units[i + 1..].iter().any(|gj| {
            let d = cross(gi, gj);
            d.abs() > 1e-12 && cross(&u, gj) / d >= -1e-9 && cross(gi, &u) / d >= -1e-9
        })
    })
}

/// What one setting is allowed to skip.
#[derive(Clone, Copy)]
struct Setting {
    name: &'static str,
    settings: PlannerSettings,
    /// Goal consistency and the LP V-test are on: the goal must be realized and V-feasibility
    /// can be checked by the LP.
    paper: bool,
}

/// Everything one scene is checked with.
struct Case<'a> {
    scene: &'a Scene,
    shown: String,
    jac: ContactJacobians,
    G_s: DMatrix<f64>,
    b: DVector<f64>,
}

impl Case<'_> {
    fn rows(&self, outcome: &CandidateOutcome) -> (DMatrix<f64>, DMatrix<f64>) {
        let rows = self
            .jac
            .mode_rows(&outcome.mode)
            .expect("enumerated modes have one letter per contact");
        (matrix(&rows.equality), matrix(&rows.inequality))
    }
}

/// Property 1 and 6: `plan` returns `Ok` without panicking, deterministically.
fn plan_checked(case: &Case<'_>, s: &Setting) -> Result<Plan, TestCaseError> {
    let run = || catch_unwind(AssertUnwindSafe(|| plan(case.scene, &s.settings)));
    let first = run();
    prop_assert!(
        first.is_ok(),
        "[{}] plan panicked on {}",
        s.name,
        case.shown
    );
    let first = first.expect("checked");
    prop_assert!(
        first.is_ok(),
        "[{}] plan failed: {:?} on {}",
        s.name,
        first.as_ref().err(),
        case.shown
    );
    let first = first.expect("checked");
    let second = run();
    prop_assert!(
        matches!(&second, Ok(Ok(p)) if *p == first),
        "[{}] planning twice differs on {}",
        s.name,
        case.shown
    );
    Ok(first)
}

/// Property 2: the shape of a solution.
fn check_solution_shape(
    case: &Case<'_>,
    s: &Setting,
    plan: &Plan,
    outcome: &CandidateOutcome,
    sol: &Solution,
) -> Result<(), TestCaseError> {
    let ctx = || format!("[{}] mode {} of {}", s.name, outcome.mode, case.shown);
    let h = &sol.hfvc;
    prop_assert!(
        h.n_af + h.n_av == 3 && (1..=2).contains(&h.n_av),
        "n_af/n_av {} {}: {}",
        h.n_af,
        h.n_av,
        ctx()
    );
    prop_assert_eq!(h.w_av.len(), h.n_av, "w_av length: {}", ctx());
    prop_assert_eq!(sol.eta_af.len(), h.n_af, "eta_af length: {}", ctx());
    prop_assert!(
        h.w_av.iter().all(|w| *w >= 0.0),
        "w_av {:?} < 0: {}",
        h.w_av,
        ctx()
    );
    let orthogonality = (h.r_a * h.r_a.transpose() - Matrix3::identity()).amax();
    prop_assert!(
        orthogonality <= 1e-9,
        "R_a not orthonormal ({orthogonality:e}): {}",
        ctx()
    );
    let inverse = (h.r_a * h.r_a_inv - Matrix3::identity()).amax();
    prop_assert!(
        inverse <= 1e-9,
        "R_a⁻¹ is not the inverse ({inverse:e}): {}",
        ctx()
    );
    let analysis = &plan.modes.modes[outcome.mode_index.expect("planned modes are enumerated")];
    prop_assert_eq!(&analysis.mode, &outcome.mode, "mode_index: {}", ctx());
    prop_assert_eq!(
        analysis.phi_g(),
        Some(sol.phi_g),
        "phi_g of the analysis: {}",
        ctx()
    );
    prop_assert_eq!(
        outcome.phi_g,
        Some(sol.phi_g),
        "phi_g of the outcome: {}",
        ctx()
    );
    prop_assert_eq!(sol.psi, sol.phi_c.min(sol.phi_g), "psi: {}", ctx());
    prop_assert!(
        sol.phi_c >= 0.0 && (sol.phi_g > 0.0 || !s.paper),
        "margins {} {}: {}",
        sol.phi_c,
        sol.phi_g,
        ctx()
    );
    // §9.3: the physical commands and bases.
    let L = case.scene.characteristic_length;
    let s_v = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, L));
    let s_v_inv = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / L));
    let velocity =
        Vector3::from_iterator((0..3).map(|i| if i < h.n_af { 0.0 } else { h.w_av[i - h.n_af] }));
    let force =
        Vector3::from_iterator((0..3).map(|i| if i < h.n_af { sol.eta_af[i] } else { 0.0 }));
    let twist_error = (sol.hand_twist - s_v_inv * h.r_a_inv * velocity).amax();
    prop_assert!(
        twist_error <= 1e-9,
        "hand_twist ({twist_error:e}): {}",
        ctx()
    );
    let wrench_error = (sol.hand_wrench - s_v * h.r_a_inv * force).amax();
    prop_assert!(
        wrench_error <= 1e-9,
        "hand_wrench ({wrench_error:e}): {}",
        ctx()
    );
    let twist_coords = sol.twist_basis * sol.hand_twist;
    prop_assert!(
        (twist_coords - velocity).amax() <= 1e-9,
        "twist_basis·hand_twist = {:?}: {}",
        twist_coords,
        ctx()
    );
    let wrench_coords = sol.wrench_basis * sol.hand_wrench;
    prop_assert!(
        (wrench_coords - force).amax() <= 1e-8,
        "wrench_basis·hand_wrench = {:?}: {}",
        wrench_coords,
        ctx()
    );
    let dual = sol
        .twist_basis
        .try_inverse()
        .map(|m| (m.transpose() - sol.wrench_basis).amax());
    prop_assert!(
        dual.is_some_and(|d| d <= 1e-9),
        "wrench_basis is not twist_basis⁻ᵀ: {}",
        ctx()
    );
    Ok(())
}

/// Property 3: the velocity command realizes the goal, for every solution of the constraints.
fn check_goal_realized(
    case: &Case<'_>,
    s: &Setting,
    outcome: &CandidateOutcome,
    sol: &Solution,
) -> Result<(), TestCaseError> {
    let ctx = || format!("[{}] mode {} of {}", s.name, outcome.mode, case.shown);
    let (N, _) = case.rows(outcome);
    let h = &sol.hfvc;
    let C_v = h.velocity_constraint();
    let A = vstack(&N, &C_v);
    let rhs = padded(N.nrows(), &h.w_av);
    let v0 = min_norm(&A, &rhs, 1e-10);
    let contact = (&N * &v0).norm();
    let command = (&C_v * &v0 - DVector::from_column_slice(&h.w_av)).norm();
    let goal = (&case.G_s * &v0 - &case.b).norm();
    prop_assert!(
        contact <= TOL && command <= TOL,
        "‖N V₀‖ = {contact:e}, ‖C_v V₀ − w_av‖ = {command:e}: {}",
        ctx()
    );
    prop_assert!(
        goal <= TOL,
        "‖G_s V₀ − b‖ = {goal:e}: the command misses the goal: {}",
        ctx()
    );
    let with_goal = rank(&vstack(&A, &case.G_s), TOL);
    let without = rank(&A, TOL);
    prop_assert_eq!(
        with_goal,
        without,
        "G_s is not in the row space of [N; C_v]: {}",
        ctx()
    );
    // The physical hand twist of V₀ has the commanded velocity coordinates.
    let L = case.scene.characteristic_length;
    let hand = Vector3::new(v0[3], v0[4], v0[5] / L);
    let coords = sol.twist_basis * hand;
    let from_command = sol.twist_basis * sol.hand_twist;
    for i in 0..h.n_av {
        let k = h.n_af + i;
        prop_assert!(
            (coords[k] - h.w_av[i]).abs() <= TOL && (from_command[k] - h.w_av[i]).abs() <= TOL,
            "velocity coordinate {k}: V₀ gives {}, hand_twist {}, w_av {}: {}",
            coords[k],
            from_command[k],
            h.w_av[i],
            ctx()
        );
    }
    Ok(())
}

/// Property 4: `a = −η_af/K` lies in the projection of the goal cone.
fn check_force_in_goal_cone(
    case: &Case<'_>,
    s: &Setting,
    plan: &Plan,
    outcome: &CandidateOutcome,
    sol: &Solution,
) -> Result<(), TestCaseError> {
    let ctx = || format!("[{}] mode {} of {}", s.name, outcome.mode, case.shown);
    let cone =
        plan.modes.modes[outcome.mode_index.expect("planned modes are enumerated")].intersection();
    prop_assert!(
        cone.is_some(),
        "a solved mode has a pointed goal cone: {}",
        ctx()
    );
    let cone = cone.expect("checked");
    let h = &sol.hfvc;
    let K = case.scene.force_magnitude;
    let a: Vec<f64> = sol.eta_af.iter().map(|e| -e / K).collect();
    let projections: Vec<Vec<f64>> = cone
        .generators()
        .iter()
        .map(|g| (0..h.n_af).map(|k| h.r_a_inv.column(k).dot(g)).collect())
        .collect();
    match h.n_af {
        1 => {
            let p: Vec<f64> = projections.iter().map(|p| p[0]).collect();
            if p.iter().all(|x| *x > 0.0) {
                prop_assert!(
                    a[0] > 0.0,
                    "a = {} but every projection is positive {:?}: {}",
                    a[0],
                    p,
                    ctx()
                );
            }
            if p.iter().all(|x| *x < 0.0) {
                prop_assert!(
                    a[0] < 0.0,
                    "a = {} but every projection is negative {:?}: {}",
                    a[0],
                    p,
                    ctx()
                );
            }
        }
        2 => {
            let p: Vec<Vector2<f64>> = projections
                .iter()
                .map(|p| Vector2::new(p[0], p[1]))
                .collect();
            let a = Vector2::new(a[0], a[1]);
            prop_assert!(
                in_cone_2d(&a, &p),
                "a = {:?} is outside the projected goal cone {:?}: {}",
                a,
                p,
                ctx()
            );
        }
        n => prop_assert!(false, "n_af = {n}: {}", ctx()),
    }
    Ok(())
}

/// Property 5, competitors (paper settings): every competitor is V-feasible by the full LP, and
/// every record that is strictly V-feasible by it is a competitor.
fn check_competitors(
    case: &Case<'_>,
    s: &Setting,
    plan: &Plan,
    outcome: &CandidateOutcome,
    sol: &Solution,
) -> Result<(), TestCaseError> {
    for other in &plan.outcomes {
        if other.mode_index == outcome.mode_index {
            continue;
        }
        let listed = other
            .mode_index
            .is_some_and(|i| sol.competitors.contains(&i));
        let (N, N_u) = case.rows(other);
        let verdict = full_v_lp(&N, &N_u, &sol.hfvc);
        let ctx = || {
            format!(
                "[{}] goal {} competitor {} ({verdict:?}, listed {listed}) of {}",
                s.name, outcome.mode, other.mode, case.shown
            )
        };
        prop_assert!(verdict.is_ok(), "LP failed: {}", ctx());
        let slack = match verdict.as_ref().expect("checked") {
            Some(LpOutcome::Optimal(t)) => Some(*t),
            _ => None,
        };
        if listed {
            prop_assert!(
                slack.is_some_and(|t| t >= -TOL),
                "a competitor that is not V-feasible: {}",
                ctx()
            );
        } else {
            prop_assert!(
                slack.is_none_or(|t| t <= TOL),
                "a V-feasible mode missing from the competitors: {}",
                ctx()
            );
        }
    }
    prop_assert!(
        sol.competitors.windows(2).all(|w| w[0] < w[1])
            && !outcome
                .mode_index
                .is_some_and(|i| sol.competitors.contains(&i)),
        "competitors {:?} not in order or include the goal: [{}] {} of {}",
        sol.competitors,
        s.name,
        outcome.mode,
        case.shown
    );
    Ok(())
}

/// Property 5, rejections, checked independently.
fn check_rejection(
    case: &Case<'_>,
    s: &Setting,
    outcome: &CandidateOutcome,
    rejection: Rejection,
) -> Result<(), TestCaseError> {
    let ctx = || {
        format!(
            "[{}] mode {} {} of {}",
            s.name,
            outcome.mode,
            rejection.reason(),
            case.shown
        )
    };
    let (N, N_u) = case.rows(outcome);
    match rejection {
        Rejection::GoalInconsistent => {
            prop_assert!(
                s.settings.check_goal_consistency,
                "without the check: {}",
                ctx()
            );
            let A = vstack(&N, &case.G_s);
            let rhs = padded(N.nrows(), case.b.as_slice());
            let residual = (&A * min_norm(&A, &rhs, TOL) - &rhs).norm();
            prop_assert!(
                residual > 1e-9,
                "the goal is consistent (residual {residual:e}): {}",
                ctx()
            );
        }
        Rejection::GoalVInfeasible if s.paper => {
            let hfvc = solve_hfvc(&N, &case.G_s, &case.b, true, &Tolerances::DEFAULT);
            prop_assert!(hfvc.is_ok(), "no HFVC on re-derivation: {}", ctx());
            let hfvc = hfvc.expect("checked");
            let verdict = full_v_lp(&N, &N_u, &hfvc);
            prop_assert!(
                matches!(verdict, Ok(None | Some(LpOutcome::Infeasible)))
                    || matches!(verdict, Ok(Some(LpOutcome::Optimal(t))) if t < -TOL),
                "the goal is V-feasible by the full LP ({verdict:?}): {}",
                ctx()
            );
        }
        Rejection::Crashing => {
            let hfvc = solve_hfvc(
                &N,
                &case.G_s,
                &case.b,
                s.settings.check_goal_consistency,
                &Tolerances::DEFAULT,
            );
            prop_assert!(hfvc.is_ok(), "no HFVC on re-derivation: {}", ctx());
            let slack = crash_slack(&case.jac, &hfvc.expect("checked"));
            prop_assert!(
                matches!(slack, Ok(t) if t >= -TOL),
                "C_v does not meet C_AF by the LP ({slack:?}): {}",
                ctx()
            );
        }
        _ => {}
    }
    Ok(())
}

/// The converse of the crashing check: a candidate that got past it does not push robustly into
/// the all-fixed cone.
fn check_not_crashing(
    case: &Case<'_>,
    s: &Setting,
    outcome: &CandidateOutcome,
    hfvc: &Hfvc,
) -> Result<(), TestCaseError> {
    let slack = crash_slack(&case.jac, hfvc);
    prop_assert!(
        matches!(slack, Ok(t) if t <= TOL),
        "[{}] mode {} passed the crashing check but the LP finds C_v inside C_AF ({slack:?}): {}",
        s.name,
        outcome.mode,
        case.shown
    );
    Ok(())
}

/// Properties 1–6 for one scene and one setting.
fn check_setting(case: &Case<'_>, s: &Setting) -> Result<(), TestCaseError> {
    let plan = plan_checked(case, s)?;
    // The candidates are the F-feasible modes with a margin (and a positive one when the
    // setting drops zero-margin modes), in enumeration order.
    let tol = s.settings.analysis.tolerances.positive_margin;
    let expected: Vec<usize> = plan
        .modes
        .modes
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            m.intersection().is_some()
                && m.phi_g()
                    .is_some_and(|p| !s.settings.drop_zero_margin_modes || p > tol)
        })
        .map(|(i, _)| i)
        .collect();
    let candidates: Vec<usize> = plan.outcomes.iter().filter_map(|o| o.mode_index).collect();
    prop_assert_eq!(
        &candidates,
        &expected,
        "[{}] candidates of {}",
        s.name,
        case.shown
    );
    for outcome in &plan.outcomes {
        match &outcome.result {
            Stamped::Solved(sol) => {
                check_solution_shape(case, s, &plan, outcome, sol)?;
                check_force_in_goal_cone(case, s, &plan, outcome, sol)?;
                check_not_crashing(case, s, outcome, &sol.hfvc)?;
                if s.paper {
                    check_goal_realized(case, s, outcome, sol)?;
                    check_competitors(case, s, &plan, outcome, sol)?;
                }
            }
            Stamped::Rejected(rejection) => {
                check_rejection(case, s, outcome, *rejection)?;
            }
        }
    }
    // Selection: the largest Ψ, the first within PSI_TIE.
    let solved: Vec<(usize, f64)> = plan
        .outcomes
        .iter()
        .enumerate()
        .filter_map(|(i, o)| o.result.solution().map(|sol| (i, sol.psi)))
        .collect();
    prop_assert_eq!(
        plan.status,
        if solved.is_empty() {
            PlanStatus::NoFeasibleMode
        } else {
            PlanStatus::Ok
        },
        "[{}] status of {}",
        s.name,
        case.shown
    );
    match plan.selected {
        None => prop_assert!(
            solved.is_empty(),
            "[{}] nothing selected in {}",
            s.name,
            case.shown
        ),
        Some(selected) => {
            let psi = solved.iter().find(|(i, _)| *i == selected).map(|(_, p)| *p);
            prop_assert!(
                psi.is_some(),
                "[{}] the selected outcome is not solved: {}",
                s.name,
                case.shown
            );
            let psi = psi.expect("checked");
            for &(i, other) in &solved {
                let fine = if i < selected {
                    other + PSI_TIE < psi
                } else {
                    other <= psi + PSI_TIE
                };
                prop_assert!(
                    fine,
                    "[{}] outcome {i} (Ψ {other}) beats the selected {selected} (Ψ {psi}) in {}",
                    s.name,
                    case.shown
                );
            }
        }
    }
    Ok(())
}

fn check_scene(scene: &Scene) -> Result<(), TestCaseError> {
    let (G_s, b) = scaled_goal(scene);
    let case = Case {
        scene,
        shown: describe(scene),
        jac: ContactJacobians::new(scene),
        G_s,
        b,
    };
    for s in [
        Setting {
            name: "default",
            settings: PlannerSettings::default(),
            paper: true,
        },
        Setting {
            name: "authors_compat",
            settings: PlannerSettings::authors_compat(),
            paper: false,
        },
    ] {
        check_setting(&case, &s)?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CUBE_CASES))]

    #[test]
    fn plans_of_cubes_with_a_tilted_hand_are_consistent(p in perturbation(4, Some(false))) {
        check_scene(&cube(&p))?;
    }

    #[test]
    fn plans_of_cubes_in_a_tilted_world_are_consistent(p in perturbation(4, Some(true))) {
        check_scene(&cube(&p))?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(FINGER_CASES))]

    #[test]
    fn plans_of_finger_blocks_are_consistent(p in perturbation(3, None), x in -0.04f64..0.04) {
        check_scene(&finger_block(&p, x))?;
    }
}

/// The crashing LP can fail: the §13.5 item 7 example (finger block, pushing down into the
/// table) crashes by it and by [`is_crashing`], pulling up does not, and a zero command crashes
/// by both signs.
#[test]
fn the_crashing_lp_agrees_with_is_crashing() {
    let scene = finger_block(
        &Perturbation {
            offsets: vec![0.0; 6],
            normal_angles: vec![0.0; 3],
            mu_e: 0.3,
            mu_h: 1.0,
            theta: 0.0,
            tilt_world: false,
            goal: Goal::Slide(-0.1),
        },
        0.0,
    );
    let jac = ContactJacobians::new(&scene);
    let tol = Tolerances::default();
    let cone = |edges: &[sg_mechanics::jacobian::FrictionEdges]| {
        let g: Vec<Vector3<f64>> = edges.iter().flat_map(|e| [e.left, e.right]).collect();
        Cone3::from_generators(&g, &tol).expect("finite edges")
    };
    let all_fixed = cone(&jac.env_edges)
        .intersection(&cone(&jac.hand_edges), &tol)
        .expect("pointed");
    assert!(
        all_fixed.contains(&Vector3::y(), &tol),
        "C_AF holds the block up"
    );
    for (velocity_row, w, crash) in [(-1.0, 0.1, true), (1.0, 0.1, false), (1.0, 0.0, true)] {
        let r_a = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, velocity_row, 0.0);
        let hfvc = Hfvc {
            n_af: 2,
            n_av: 1,
            r_a,
            r_a_inv: r_a.transpose(),
            w_av: vec![w],
        };
        assert_eq!(
            is_crashing(&hfvc, &all_fixed, &tol),
            crash,
            "is_crashing, row {velocity_row}, w {w}"
        );
        let slack = crash_slack(&jac, &hfvc).expect("the LP solves");
        assert_eq!(
            slack >= -TOL,
            crash,
            "crashing LP ({slack}), row {velocity_row}, w {w}"
        );
    }
}

/// The unperturbed paper goals P1–P6 of §11.1 pass the same checks (and are solved).
#[test]
fn paper_cube_goals_pass_the_checks() {
    let nominal = |goal| Perturbation {
        offsets: vec![0.0; 8],
        normal_angles: vec![0.0; 4],
        mu_e: 0.25,
        mu_h: 1.2,
        theta: 0.0,
        tilt_world: false,
        goal,
    };
    for goal in [
        Goal::Rotate(0.1),
        Goal::Rotate(-0.1),
        Goal::PivotSlide(-0.1, 0.5),
        Goal::Slide(0.1),
        Goal::Slide(-0.1),
        Goal::PivotSlide(0.1, -0.5),
    ] {
        let scene = cube(&nominal(goal));
        check_scene(&scene).expect("the paper's goals are consistent");
        let plan = plan(&scene, &PlannerSettings::default()).expect("plans");
        assert_eq!(
            plan.status,
            PlanStatus::Ok,
            "{goal:?} is solved in the paper"
        );
    }
}
