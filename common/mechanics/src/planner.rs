//! Procedure WrenchStamping and Algorithm 1: the most robust contact mode for a velocity goal
//! and its hybrid force-velocity control (`ALGORITHMS.md` §9; the paper's §V).

#![allow(non_snake_case)]

use nalgebra::{DMatrix, DVector, Matrix3, RowVector6, Vector3};
use thiserror::Error;

use crate::analysis::{AnalysisSettings, ModeSet, analyze_modes_with};
use crate::cone::{Cone3, ConeError};
use crate::feasibility::{
    FeasibilityError, VTest, is_crashing, is_crashing_into, is_v_feasible_for,
};
use crate::hfvc::{Hfvc, HfvcRejection, ModeConstraints, solve_hfvc_for};
use crate::jacobian::ContactJacobians;
use crate::mode::Mode;
use crate::scene::{Scene, VelocityGoal};
use crate::stamping::force_command;

/// Ψ values closer than this are a tie, won by the mode that comes first in enumeration order.
pub const PSI_TIE: f64 = 1e-9;

/// Settings of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings {
    /// Cones, Φ_g variant and tolerances.
    pub analysis: AnalysisSettings,
    /// Reject modes whose velocity constraints contradict the goal (§6.5; default on).
    pub check_goal_consistency: bool,
    /// V-feasibility definition (default: the paper's LP).
    pub v_test: VTest,
    /// Drop F-feasible modes with Φ_g ≤ TOL from the records, as the paper's line 7 does
    /// (default on; the authors' code keeps them, §12 item 3).
    pub drop_zero_margin_modes: bool,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            analysis: AnalysisSettings::default(),
            check_goal_consistency: true,
            v_test: VTest::Lp,
            drop_zero_margin_modes: true,
        }
    }
}

impl PlannerSettings {
    /// The authors' pipeline choices, to reproduce their published numbers: no goal
    /// consistency check, the least-squares V-test, zero-margin modes kept.
    pub fn authors_compat() -> Self {
        Self {
            check_goal_consistency: false,
            v_test: VTest::Authors,
            drop_zero_margin_modes: false,
            ..Self::default()
        }
    }
}

/// Why a candidate goal mode has no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum Rejection {
    /// Its velocity constraints contradict the goal (§6.5).
    #[error("goal_inconsistent")]
    GoalInconsistent,
    /// Hybrid servoing found no HFVC (§6.2).
    #[error("no_hfvc")]
    NoHfvc(HfvcRejection),
    /// The velocity-controlled directions push into the all-fixed cone (§7.1).
    #[error("crashing")]
    Crashing,
    /// The goal mode itself is not V-feasible under its HFVC (§7.2).
    #[error("goal_v_infeasible")]
    GoalVInfeasible,
    /// No force command separates it from the V-feasible competitors (§8).
    #[error("f_indistinguishable")]
    FIndistinguishable,
    /// (`stamp_mode` only) the mode is not among the records: not enumerated, not F-feasible,
    /// or with no positive Φ_g.
    #[error("not_a_candidate")]
    NotACandidate,
}

impl Rejection {
    /// The reason as printed in reports (`goal_inconsistent`, `no_hfvc`, …).
    pub fn reason(&self) -> &'static str {
        match self {
            Rejection::GoalInconsistent => "goal_inconsistent",
            Rejection::NoHfvc(_) => "no_hfvc",
            Rejection::Crashing => "crashing",
            Rejection::GoalVInfeasible => "goal_v_infeasible",
            Rejection::FIndistinguishable => "f_indistinguishable",
            Rejection::NotACandidate => "not_a_candidate",
        }
    }
}

/// A planning failure that is not an outcome: the numerics could not answer.
///
/// On a validated scene (every number within its sane range, [`crate::SceneFile::validate`])
/// none of these is expected; each names the scene input most likely to blame (the one
/// farthest from 1 in order of magnitude, [`Scene::most_extreme_input`]), since a failure deep
/// in the numerics says nothing about the file by itself.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// V-feasibility could not be decided (a decomposition did not converge, the LP failed).
    #[error("mode {mode}: {source} ({note}; check it and the contact geometry)")]
    Feasibility {
        /// The candidate being planned.
        mode: String,
        /// What failed.
        source: FeasibilityError,
        /// Which input to look at ([`Scene::most_extreme_input`]).
        note: String,
    },
    /// The cones of all environment and all hand friction-cone edges could not be built.
    #[error(
        "the cones of all contact edges: {source} ({note}; check it, the contact points and \
         the characteristic_length)"
    )]
    Cone {
        /// What failed.
        source: ConeError,
        /// Which input to look at ([`Scene::most_extreme_input`]).
        note: String,
    },
    /// A solved candidate came out with a NaN or infinite number: an overflow. No plan with
    /// a non-finite number is ever returned as solved.
    #[error("mode {mode}: the planned {quantity} is not finite, an overflow ({note}; check it)")]
    NonFinite {
        /// The candidate being planned.
        mode: String,
        /// The first non-finite quantity of the solution, e.g. `hand twist`.
        quantity: &'static str,
        /// Which input to look at ([`Scene::most_extreme_input`]).
        note: String,
    },
    /// `stamp_mode` got a mode with the wrong number of letters.
    #[error("mode {mode} has {len} letters but the scene has {contacts} contacts")]
    ModeLength {
        /// The mode.
        mode: String,
        /// Its length.
        len: usize,
        /// Contacts in the scene.
        contacts: usize,
    },
}

/// A solved candidate: its HFVC, margins and commands.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The hybrid force-velocity control (scaled space).
    pub hfvc: Hfvc,
    /// Force command `η_af` in the force-controlled coordinates (scaled, N).
    pub eta_af: Vec<f64>,
    /// Φ_g of the mode.
    pub phi_g: f64,
    /// Φ_c of the force command (`+∞` without competitors).
    pub phi_c: f64,
    /// Ψ = min(Φ_c, Φ_g), eq. (18).
    pub psi: f64,
    /// The V-feasible competitors, as indices into [`Plan::modes`]`.modes`.
    pub competitors: Vec<usize>,
    /// Commanded hand twist `V_T` in the hand frame (m/s, m/s, rad/s), §9.3.
    pub hand_twist: Vector3<f64>,
    /// Commanded hand wrench `F_T` on the object, in the hand frame (N, N, N·m), §9.3.
    pub hand_wrench: Vector3<f64>,
    /// `R_a` as a change of basis of the physical hand twist: `R_a · diag(1, 1, L)`. Its last
    /// `n_av` rows are the velocity-controlled directions `T_v` (command `T_v ξ_H = w_av`).
    pub twist_basis: Matrix3<f64>,
    /// The dual change of basis of the physical hand wrench, `R_a · diag(1, 1, 1/L)` (the
    /// inverse transpose of `twist_basis`). Its first `n_af` rows are the force-controlled
    /// directions `T_f` (command `T_f f_H = η_af`).
    pub wrench_basis: Matrix3<f64>,
}

/// One candidate goal mode and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateOutcome {
    /// Index into [`Plan::modes`]`.modes`; `None` only for a mode given to [`stamp_mode`] that
    /// the enumeration does not contain.
    pub mode_index: Option<usize>,
    /// The mode.
    pub mode: Mode,
    /// Its Φ_g; `None` when the mode has none (not enumerated, or not F-feasible).
    pub phi_g: Option<f64>,
    /// Solved, or why not.
    pub result: Result<Solution, Rejection>,
}

/// The overall result of planning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanStatus {
    /// A mode was selected.
    Ok,
    /// No candidate mode has a solution.
    NoFeasibleMode,
    /// The scene has no goal, so there is nothing to plan.
    NoGoal,
}

impl PlanStatus {
    /// The status as printed in reports: `ok`, `no_feasible_mode`, `no_goal`.
    pub fn name(self) -> &'static str {
        match self {
            PlanStatus::Ok => "ok",
            PlanStatus::NoFeasibleMode => "no_feasible_mode",
            PlanStatus::NoGoal => "no_goal",
        }
    }
}

/// The result of Algorithm 1 (or of WrenchStamping for one mode).
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every enumerated mode with its cones and Φ_g.
    pub modes: ModeSet,
    /// Every candidate goal mode, in enumeration order.
    pub outcomes: Vec<CandidateOutcome>,
    /// Index into `outcomes` of the winner.
    pub selected: Option<usize>,
    /// Overall status.
    pub status: PlanStatus,
}

impl Plan {
    /// The winning outcome and its solution.
    pub fn selected_solution(&self) -> Option<(&CandidateOutcome, &Solution)> {
        let outcome = &self.outcomes[self.selected?];
        outcome.result.as_ref().ok().map(|s| (outcome, s))
    }
}

/// A record of the wrench-cone filter (§9.1 B): an F-feasible mode with its margin and rows.
struct Record<'a> {
    index: usize,
    mode: &'a Mode,
    cone: &'a Cone3,
    phi_g: f64,
    /// `N_m`, decomposed once: it serves as the goal's constraints and as a competitor's.
    constraints: ModeConstraints,
    /// `N_u,m`.
    inequality: DMatrix<f64>,
    /// `N_u,m U`: the inequalities on the free motions.
    inequality_on_free: DMatrix<f64>,
}

fn rows_matrix(rows: &[RowVector6<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j])
}

fn records<'a>(
    modes: &'a ModeSet,
    jacobians: &ContactJacobians,
    scene: &Scene,
    settings: &PlannerSettings,
) -> Result<Vec<Record<'a>>, PlanError> {
    let tol = settings.analysis.tolerances.positive_margin;
    let mut records = Vec::new();
    for (index, m) in modes.modes.iter().enumerate() {
        let (Some(cone), Some(phi_g)) = (m.intersection(), m.phi_g()) else {
            continue;
        };
        if settings.drop_zero_margin_modes && phi_g <= tol {
            continue;
        }
        // Records come from the scene's own modes, so the length always matches.
        let Ok(rows) = jacobians.mode_rows(&m.mode) else {
            continue;
        };
        let constraints = ModeConstraints::new(&rows_matrix(&rows.equality)).map_err(|e| {
            PlanError::Feasibility {
                mode: m.mode.to_string(),
                source: e.into(),
                note: scene.extreme_input_note(),
            }
        })?;
        let inequality = rows_matrix(&rows.inequality);
        records.push(Record {
            index,
            mode: &m.mode,
            cone,
            phi_g,
            inequality_on_free: &inequality * &constraints.free_motions,
            inequality,
            constraints,
        });
    }
    Ok(records)
}

/// The goal in the scaled space: `G_s = G · diag(1, 1, 1/L, 1, 1, 1/L)` and `b`.
fn scaled_goal(goal: &VelocityGoal, length: f64) -> (DMatrix<f64>, DVector<f64>) {
    let g = DMatrix::from_fn(goal.rows.len(), 6, |i, j| {
        let scale = if j == 2 || j == 5 { 1.0 / length } else { 1.0 };
        goal.rows[i][j] * scale
    });
    (g, DVector::from_column_slice(&goal.b))
}

/// Everything Algorithm 1 needs about one scene, computed once.
struct Context<'a> {
    records: Vec<Record<'a>>,
    /// The cones of all environment and of all hand edges, and `C_AF`, their intersection
    /// (unless it contains a line; then the crash check intersects with both).
    all_env: Cone3,
    all_hand: Cone3,
    all_fixed: Option<Cone3>,
    g_s: DMatrix<f64>,
    b: DVector<f64>,
    scene: &'a Scene,
    settings: &'a PlannerSettings,
}

impl Context<'_> {
    /// Procedure WrenchStamping for record `r` (§9.1 C).
    fn stamp(&self, r: &Record<'_>) -> Result<Result<Solution, Rejection>, PlanError> {
        let hfvc = match solve_hfvc_for(
            &r.constraints,
            &self.g_s,
            &self.b,
            self.settings.check_goal_consistency,
        ) {
            Ok(h) => h,
            Err(HfvcRejection::GoalInconsistent) => return Ok(Err(Rejection::GoalInconsistent)),
            Err(e) => return Ok(Err(Rejection::NoHfvc(e))),
        };
        self.assess(r, hfvc)
    }

    /// Procedure WrenchStamping after the HFVC (§9.1 C from the crash check on): crashing,
    /// V-feasibility of the goal and of every other record, the force command and Ψ.
    fn assess(&self, r: &Record<'_>, hfvc: Hfvc) -> Result<Result<Solution, Rejection>, PlanError> {
        let tol = &self.settings.analysis.tolerances;
        let crashing = match &self.all_fixed {
            Some(c_af) => is_crashing(&hfvc, c_af, tol),
            None => is_crashing_into(&hfvc, &self.all_env, &self.all_hand, tol),
        };
        if crashing {
            return Ok(Err(Rejection::Crashing));
        }
        let feasible = |n: &Record<'_>| {
            is_v_feasible_for(
                &n.constraints,
                &n.inequality,
                &n.inequality_on_free,
                &hfvc,
                self.settings.v_test,
                tol,
            )
            .map_err(|source| PlanError::Feasibility {
                mode: r.mode.to_string(),
                source,
                note: self.scene.extreme_input_note(),
            })
        };
        // The goal first: if it is not V-feasible the others need not be tested.
        if !feasible(r)? {
            return Ok(Err(Rejection::GoalVInfeasible));
        }
        let mut competitors = Vec::new();
        for n in self.records.iter().filter(|n| n.index != r.index) {
            if feasible(n)? {
                competitors.push(n);
            }
        }
        let competitor_cones: Vec<&Cone3> = competitors.iter().map(|n| n.cone).collect();
        let Ok(force) = force_command(&hfvc, r.cone, &competitor_cones, self.scene.force_magnitude)
        else {
            return Ok(Err(Rejection::FIndistinguishable));
        };
        let psi = force.phi_c.min(r.phi_g);
        let length = self.scene.characteristic_length;
        let s_v = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, length));
        let s_f = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / length));
        let mut velocity_coords = Vector3::zeros();
        let mut force_coords = Vector3::zeros();
        for (i, w) in hfvc.w_av.iter().enumerate() {
            velocity_coords[hfvc.n_af + i] = *w;
        }
        for (i, eta) in force.eta_af.iter().enumerate() {
            force_coords[i] = *eta;
        }
        let hand_twist = s_f * hfvc.r_a_inv * velocity_coords; // S_v⁻¹ = S_f
        let hand_wrench = s_v * hfvc.r_a_inv * force_coords;
        let solution = Solution {
            twist_basis: hfvc.r_a * s_v,
            wrench_basis: hfvc.r_a * s_f,
            hfvc,
            eta_af: force.eta_af,
            phi_g: r.phi_g,
            phi_c: force.phi_c,
            psi,
            competitors: competitors.iter().map(|n| n.index).collect(),
            hand_twist,
            hand_wrench,
        };
        match solution.first_non_finite() {
            None => Ok(Ok(solution)),
            Some(quantity) => Err(PlanError::NonFinite {
                mode: r.mode.to_string(),
                quantity,
                note: self.scene.extreme_input_note(),
            }),
        }
    }
}

impl Solution {
    /// The first quantity of this solution with a NaN or infinite number, by name; `None`
    /// when every number is finite (Φ_c may be `+∞`: no competitors).
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        let checks: [(&'static str, bool); 11] = [
            ("R_a", finite(self.hfvc.r_a.as_slice())),
            ("R_a inverse", finite(self.hfvc.r_a_inv.as_slice())),
            ("velocity command w_av", finite(&self.hfvc.w_av)),
            ("force command eta_af", finite(&self.eta_af)),
            ("Φ_g", self.phi_g.is_finite()),
            (
                "Φ_c",
                !self.phi_c.is_nan() && self.phi_c != f64::NEG_INFINITY,
            ),
            ("Ψ", self.psi.is_finite()),
            ("hand twist", finite(self.hand_twist.as_slice())),
            ("hand wrench", finite(self.hand_wrench.as_slice())),
            ("twist basis", finite(self.twist_basis.as_slice())),
            ("wrench basis", finite(self.wrench_basis.as_slice())),
        ];
        checks.iter().find(|(_, ok)| !ok).map(|(name, _)| *name)
    }
}

/// Runs `stamp` on the chosen records and picks the winner.
fn run(
    scene: &Scene,
    settings: &PlannerSettings,
    only: Option<&Mode>,
    given_hfvc: Option<&Hfvc>,
) -> Result<Plan, PlanError> {
    let jacobians = ContactJacobians::new(scene);
    let modes = analyze_modes_with(&jacobians, scene, &settings.analysis);
    let (g_s, b) = match (&scene.goal, given_hfvc) {
        (Some(goal), _) => scaled_goal(goal, scene.characteristic_length),
        // A given control needs no goal.
        (None, Some(_)) => (DMatrix::zeros(0, 6), DVector::zeros(0)),
        (None, None) => {
            return Ok(Plan {
                modes,
                outcomes: Vec::new(),
                selected: None,
                status: PlanStatus::NoGoal,
            });
        }
    };
    let (all_env, all_hand) = jacobians
        .all_edge_cones(&settings.analysis.tolerances)
        .map_err(|source| PlanError::Cone {
            source,
            note: scene.extreme_input_note(),
        })?;
    let records = records(&modes, &jacobians, scene, settings)?;
    let all_fixed = all_env
        .intersection(&all_hand, &settings.analysis.tolerances)
        .ok();
    let context = Context {
        records,
        all_env,
        all_hand,
        all_fixed,
        g_s,
        b,
        scene,
        settings,
    };
    let mut outcomes = Vec::new();
    match only {
        None => {
            for r in &context.records {
                outcomes.push(CandidateOutcome {
                    mode_index: Some(r.index),
                    mode: r.mode.clone(),
                    phi_g: Some(r.phi_g),
                    result: context.stamp(r)?,
                });
            }
        }
        Some(mode) => {
            let index = modes.modes.iter().position(|m| &m.mode == mode);
            let record = context.records.iter().find(|r| Some(r.index) == index);
            outcomes.push(match (index, record) {
                (Some(i), Some(r)) => CandidateOutcome {
                    mode_index: Some(i),
                    mode: mode.clone(),
                    phi_g: Some(r.phi_g),
                    result: match given_hfvc {
                        Some(h) => context.assess(r, h.clone())?,
                        None => context.stamp(r)?,
                    },
                },
                (i, _) => CandidateOutcome {
                    mode_index: i,
                    mode: mode.clone(),
                    phi_g: i.and_then(|i| modes.modes[i].phi_g()),
                    result: Err(Rejection::NotACandidate),
                },
            });
        }
    }
    // The largest Ψ wins; a later mode must beat the best by more than PSI_TIE.
    let mut selected: Option<(usize, f64)> = None;
    for (i, o) in outcomes.iter().enumerate() {
        if let Ok(s) = &o.result
            && selected.is_none_or(|(_, best)| s.psi > best + PSI_TIE)
        {
            selected = Some((i, s.psi));
        }
    }
    Ok(Plan {
        modes,
        status: if selected.is_some() {
            PlanStatus::Ok
        } else {
            PlanStatus::NoFeasibleMode
        },
        selected: selected.map(|(i, _)| i),
        outcomes,
    })
}

/// Algorithm 1: every record is a candidate goal mode; the one with the largest Ψ wins (ties,
/// within [`PSI_TIE`], go to the first in enumeration order).
///
/// # Errors
/// [`PlanError`] when the numerics fail; infeasibility is an outcome ([`PlanStatus`]).
pub fn plan(scene: &Scene, settings: &PlannerSettings) -> Result<Plan, PlanError> {
    run(scene, settings, None, None)
}

/// Procedure WrenchStamping for one given goal mode (its competitors are still all records).
///
/// # Errors
/// [`PlanError`] when the numerics fail or the mode has the wrong length.
pub fn stamp_mode(
    scene: &Scene,
    mode: &Mode,
    settings: &PlannerSettings,
) -> Result<Plan, PlanError> {
    check_mode_length(scene, mode)?;
    run(scene, settings, Some(mode), None)
}

fn check_mode_length(scene: &Scene, mode: &Mode) -> Result<(), PlanError> {
    if mode.len() == scene.contact_count() {
        Ok(())
    } else {
        Err(PlanError::ModeLength {
            mode: mode.to_string(),
            len: mode.len(),
            contacts: scene.contact_count(),
        })
    }
}

/// WrenchStamping for one mode under a **given** HFVC (for instance the one planned for a
/// nominal scene, applied to a perturbed one: the sensitivity study the paper describes for
/// Fig. 9). The goal is not used to build the control, only the scene's contacts.
///
/// # Errors
/// [`PlanError`] when the numerics fail or the mode has the wrong length.
pub fn stamp_mode_with_hfvc(
    scene: &Scene,
    mode: &Mode,
    hfvc: &Hfvc,
    settings: &PlannerSettings,
) -> Result<Plan, PlanError> {
    check_mode_length(scene, mode)?;
    run(scene, settings, Some(mode), Some(hfvc))
}
