//! Procedure WrenchStamping and Algorithm 1: the most robust contact mode for a velocity goal
//! and its hybrid force-velocity control (`ALGORITHMS.md` §9; the paper's §IV-D and §V-A).
//!
//! The three entry points share one `Context` (built once per scene: Algorithm 1's lines
//! 1–3, which are Procedure WrenchStamping's lines 3–11 done for every mode at once) and
//! differ only in which goal modes they stamp:
//!
//! - [`plan`]: Algorithm 1, WrenchStamping for every record (lines 4–7), the largest Ψ wins
//!   (line 8);
//! - [`stamp_mode`]: Procedure WrenchStamping for one given goal mode;
//! - [`stamp_mode_with_hfvc`]: WrenchStamping from line 2 on, under a given HFVC instead of
//!   the one of line 1 (a nominal scene's control applied to a perturbed one, Fig. 9).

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
use crate::tolerances::Tolerances;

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
#[error("{}", self.reason())]
#[non_exhaustive]
pub enum Rejection {
    /// Its velocity constraints contradict the goal (§6.5).
    GoalInconsistent,
    /// Hybrid servoing found no HFVC (§6.2).
    NoHfvc(HfvcRejection),
    /// The velocity-controlled directions push into the all-fixed cone (§7.1).
    Crashing,
    /// The goal mode itself is not V-feasible under its HFVC (§7.2).
    GoalVInfeasible,
    /// No force command separates it from the V-feasible competitors (§8).
    FIndistinguishable,
    /// (`stamp_mode` only) the mode is not among the records: not enumerated, not F-feasible,
    /// or with no positive Φ_g.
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
    pub result: Stamped,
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
        outcome.result.solution().map(|s| (outcome, s))
    }
}

/// A record of the wrench-cone filter (Procedure WrenchStamping lines 4–11, §9.1 B): an
/// F-feasible mode with its margin and rows.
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

/// What Procedure WrenchStamping concluded for one goal mode.
// By value on purpose: one per candidate, read in place; boxing the solution would only add an
// allocation per candidate to the planning loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum Stamped {
    /// It ran to line 24: a control and its margin Ψ.
    Solved(Solution),
    /// It returned ∅ (or the mode was never a candidate), for this reason.
    Rejected(Rejection),
}

impl Stamped {
    /// The solution, if solved.
    pub fn solution(&self) -> Option<&Solution> {
        match self {
            Stamped::Solved(solution) => Some(solution),
            Stamped::Rejected(_) => None,
        }
    }

    /// Why not, if rejected.
    pub fn rejection(&self) -> Option<&Rejection> {
        match self {
            Stamped::Solved(_) => None,
            Stamped::Rejected(rejection) => Some(rejection),
        }
    }
}

fn rows_matrix(rows: &[RowVector6<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), 6, |i, j| rows[i][j])
}

/// Procedure WrenchStamping lines 4–11 for every enumerated mode (Algorithm 1 line 3): keep
/// the F-feasible ones (line 5) with a positive Φ_g (lines 6–7) and assemble their rows
/// (line 8).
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

/// Everything Procedure WrenchStamping needs about one scene, computed once and shared by
/// every goal mode it stamps.
struct Context<'a> {
    /// Every enumerated mode (Algorithm 1 line 2).
    modes: &'a ModeSet,
    /// The F-feasible modes with a positive Φ_g, 𝕄 (Algorithm 1 line 3).
    records: Vec<Record<'a>>,
    /// The cones of all environment and of all hand edges, and `C_AF`, their intersection
    /// (Algorithm 1 line 1; unless it contains a line: then the crash check intersects with
    /// both).
    all_env: Cone3,
    all_hand: Cone3,
    all_fixed: Option<Cone3>,
    /// The goal `G_s V = b` in the scaled space.
    g_s: DMatrix<f64>,
    b: DVector<f64>,
    scene: &'a Scene,
    settings: &'a PlannerSettings,
}

impl<'a> Context<'a> {
    /// Algorithm 1 lines 1–3 for `scene`, with the goal `(g_s, b)`.
    fn new(
        scene: &'a Scene,
        settings: &'a PlannerSettings,
        jacobians: &ContactJacobians,
        modes: &'a ModeSet,
        (g_s, b): (DMatrix<f64>, DVector<f64>),
    ) -> Result<Self, PlanError> {
        let tolerances = &settings.analysis.tolerances;
        // Line 1: C_AF = C_e ∩ C_h.
        let (all_env, all_hand) =
            jacobians
                .all_edge_cones(tolerances)
                .map_err(|source| PlanError::Cone {
                    source,
                    note: scene.extreme_input_note(),
                })?;
        // Lines 2–3: the records 𝕄.
        let records = records(modes, jacobians, scene, settings)?;
        let all_fixed = all_env.intersection(&all_hand, tolerances).ok();
        Ok(Self {
            modes,
            records,
            all_env,
            all_hand,
            all_fixed,
            g_s,
            b,
            scene,
            settings,
        })
    }

    fn tolerances(&self) -> &Tolerances {
        &self.settings.analysis.tolerances
    }

    /// Procedure WrenchStamping for record `r` (§9.1 C).
    fn stamp(&self, r: &Record<'_>) -> Result<Stamped, PlanError> {
        // Line 1: hybrid servoing with N_m*, G, b_G. (Rejecting a goal that contradicts the
        // mode's contacts is ours, §6.5; the paper's least-squares compromise is
        // `check_goal_consistency = false`.)
        let hfvc = match solve_hfvc_for(
            &r.constraints,
            &self.g_s,
            &self.b,
            self.settings.check_goal_consistency,
            self.tolerances(),
        ) {
            Ok(h) => h,
            Err(HfvcRejection::GoalInconsistent) => {
                return Ok(Stamped::Rejected(Rejection::GoalInconsistent));
            }
            Err(e) => return Ok(Stamped::Rejected(Rejection::NoHfvc(e))),
        };
        self.assess(r, hfvc)
    }

    /// Procedure WrenchStamping from line 2 on, under `hfvc`: the crash check, V-feasibility
    /// of the goal and of every other record, the force command and Ψ.
    fn assess(&self, r: &Record<'_>, hfvc: Hfvc) -> Result<Stamped, PlanError> {
        let tol = self.tolerances();
        // Line 2: crashing, eqs. (11)–(12).
        let crashing = match &self.all_fixed {
            Some(c_af) => is_crashing(&hfvc, c_af, tol),
            None => is_crashing_into(&hfvc, &self.all_env, &self.all_hand, tol),
        };
        if crashing {
            return Ok(Stamped::Rejected(Rejection::Crashing));
        }
        // Lines 3–11 ran once for every mode: the records.
        // Lines 13–15: V-feasibility, eqs. (7) and (9). The goal first (§9.1 C): if it is not
        // V-feasible under its own control, the others need not be tested.
        if !self.v_feasible(r, r, &hfvc)? {
            return Ok(Stamped::Rejected(Rejection::GoalVInfeasible));
        }
        let mut competitors = Vec::new();
        for n in self.records.iter().filter(|n| n.index != r.index) {
            if self.v_feasible(r, n, &hfvc)? {
                competitors.push(n);
            }
        }
        // Lines 16–23: project the goal's and the competitors' cones onto the force-controlled
        // subspace, take their difference, pick η_af in it and compute Φ_c.
        let competitor_cones: Vec<&Cone3> = competitors.iter().map(|n| n.cone).collect();
        let Ok(force) = force_command(
            &hfvc,
            r.cone,
            &competitor_cones,
            self.scene.force_magnitude,
            tol,
        ) else {
            return Ok(Stamped::Rejected(Rejection::FIndistinguishable));
        };
        // Line 24: Ψ = min(Φ_c, Φ_g), eq. (18).
        let psi = force.phi_c.min(r.phi_g);
        let competitors = competitors.iter().map(|n| n.index).collect();
        let length = self.scene.characteristic_length;
        let solution = Solution::in_physical_units(
            hfvc,
            force.eta_af,
            r,
            force.phi_c,
            psi,
            competitors,
            length,
        );
        match solution.first_non_finite() {
            None => Ok(Stamped::Solved(solution)),
            Some(quantity) => Err(PlanError::NonFinite {
                mode: r.mode.to_string(),
                quantity,
                note: self.scene.extreme_input_note(),
            }),
        }
    }

    /// Whether record `n` is V-feasible under `hfvc` (line 14), for the candidate `r`.
    fn v_feasible(&self, r: &Record<'_>, n: &Record<'_>, hfvc: &Hfvc) -> Result<bool, PlanError> {
        is_v_feasible_for(
            &n.constraints,
            &n.inequality,
            &n.inequality_on_free,
            hfvc,
            self.settings.v_test,
            self.tolerances(),
        )
        .map_err(|source| PlanError::Feasibility {
            mode: r.mode.to_string(),
            source,
            note: self.scene.extreme_input_note(),
        })
    }

    /// The outcome of every record stamped by `stamp` (Algorithm 1 lines 4–7).
    fn every_record(
        &self,
        stamp: impl Fn(&Record<'_>) -> Result<Stamped, PlanError>,
    ) -> Result<Vec<CandidateOutcome>, PlanError> {
        self.records
            .iter()
            .map(|r| {
                Ok(CandidateOutcome {
                    mode_index: Some(r.index),
                    mode: r.mode.clone(),
                    phi_g: Some(r.phi_g),
                    result: stamp(r)?,
                })
            })
            .collect()
    }

    /// The outcome of one given goal mode: stamped by `stamp` if it is a record, else
    /// [`Rejection::NotACandidate`].
    fn one_mode(
        &self,
        mode: &Mode,
        stamp: impl FnOnce(&Record<'_>) -> Result<Stamped, PlanError>,
    ) -> Result<CandidateOutcome, PlanError> {
        let index = self.modes.modes.iter().position(|m| &m.mode == mode);
        let record = self.records.iter().find(|r| Some(r.index) == index);
        Ok(match (index, record) {
            (Some(i), Some(r)) => CandidateOutcome {
                mode_index: Some(i),
                mode: mode.clone(),
                phi_g: Some(r.phi_g),
                result: stamp(r)?,
            },
            (i, _) => CandidateOutcome {
                mode_index: i,
                mode: mode.clone(),
                phi_g: i.and_then(|i| self.modes.modes[i].phi_g()),
                result: Stamped::Rejected(Rejection::NotACandidate),
            },
        })
    }
}

impl Solution {
    /// The solution of record `r` under `hfvc` with its force command, and the control in
    /// physical units (§9.3: `S_v = diag(1, 1, L)`, `S_f = diag(1, 1, 1/L)`).
    fn in_physical_units(
        hfvc: Hfvc,
        eta_af: Vec<f64>,
        r: &Record<'_>,
        phi_c: f64,
        psi: f64,
        competitors: Vec<usize>,
        length: f64,
    ) -> Self {
        let s_v = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, length));
        let s_f = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / length));
        let mut velocity_coords = Vector3::zeros();
        let mut force_coords = Vector3::zeros();
        for (i, w) in hfvc.w_av.iter().enumerate() {
            velocity_coords[hfvc.n_af + i] = *w;
        }
        for (i, eta) in eta_af.iter().enumerate() {
            force_coords[i] = *eta;
        }
        let hand_twist = s_f * hfvc.r_a_inv * velocity_coords; // S_v⁻¹ = S_f
        let hand_wrench = s_v * hfvc.r_a_inv * force_coords;
        Self {
            twist_basis: hfvc.r_a * s_v,
            wrench_basis: hfvc.r_a * s_f,
            hfvc,
            eta_af,
            phi_g: r.phi_g,
            phi_c,
            psi,
            competitors,
            hand_twist,
            hand_wrench,
        }
    }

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

impl Plan {
    /// A scene without a goal: nothing to plan.
    fn no_goal(modes: ModeSet) -> Self {
        Self {
            modes,
            outcomes: Vec::new(),
            selected: None,
            status: PlanStatus::NoGoal,
        }
    }

    /// Algorithm 1 line 8: the solved outcome with the largest Ψ wins; a later one must beat
    /// the best by more than [`Tolerances::psi_tie`] (ties go to the first in enumeration
    /// order).
    fn select(modes: ModeSet, outcomes: Vec<CandidateOutcome>, tolerances: &Tolerances) -> Self {
        let mut selected: Option<(usize, f64)> = None;
        for (i, o) in outcomes.iter().enumerate() {
            if let Some(s) = o.result.solution()
                && selected.is_none_or(|(_, best)| s.psi > best + tolerances.psi_tie)
            {
                selected = Some((i, s.psi));
            }
        }
        Self {
            modes,
            status: if selected.is_some() {
                PlanStatus::Ok
            } else {
                PlanStatus::NoFeasibleMode
            },
            selected: selected.map(|(i, _)| i),
            outcomes,
        }
    }
}

/// Algorithm 1: every record is a candidate goal mode; the one with the largest Ψ wins (ties,
/// within [`Tolerances::psi_tie`], go to the first in enumeration order).
///
/// # Errors
/// [`PlanError`] when the numerics fail; infeasibility is an outcome ([`PlanStatus`]).
pub fn plan(scene: &Scene, settings: &PlannerSettings) -> Result<Plan, PlanError> {
    let jacobians = ContactJacobians::new(scene);
    let modes = analyze_modes_with(&jacobians, scene, &settings.analysis);
    let Some(goal) = &scene.goal else {
        return Ok(Plan::no_goal(modes));
    };
    let goal = scaled_goal(goal, scene.characteristic_length);
    let outcomes = {
        let context = Context::new(scene, settings, &jacobians, &modes, goal)?;
        // Lines 4–7: S ← {S, WrenchStamping(m)} for every m in 𝕄.
        context.every_record(|r| context.stamp(r))?
    };
    Ok(Plan::select(modes, outcomes, &settings.analysis.tolerances))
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
    let jacobians = ContactJacobians::new(scene);
    let modes = analyze_modes_with(&jacobians, scene, &settings.analysis);
    let Some(goal) = &scene.goal else {
        return Ok(Plan::no_goal(modes));
    };
    let goal = scaled_goal(goal, scene.characteristic_length);
    let outcome = {
        let context = Context::new(scene, settings, &jacobians, &modes, goal)?;
        context.one_mode(mode, |r| context.stamp(r))?
    };
    Ok(Plan::select(
        modes,
        vec![outcome],
        &settings.analysis.tolerances,
    ))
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
/// Fig. 9): line 1 is skipped, the goal is not used to build the control, only the scene's
/// contacts.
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
    let jacobians = ContactJacobians::new(scene);
    let modes = analyze_modes_with(&jacobians, scene, &settings.analysis);
    // A given control needs no goal.
    let goal = match &scene.goal {
        Some(goal) => scaled_goal(goal, scene.characteristic_length),
        None => (DMatrix::zeros(0, 6), DVector::zeros(0)),
    };
    let outcome = {
        let context = Context::new(scene, settings, &jacobians, &modes, goal)?;
        context.one_mode(mode, |r| context.assess(r, hfvc.clone()))?
    };
    Ok(Plan::select(
        modes,
        vec![outcome],
        &settings.analysis.tolerances,
    ))
}
