//! Every mode of a scene with its cones, F-feasibility and Φ_g (`ALGORITHMS.md` §4–§5; the
//! first half of Algorithm 1, lines 1–7).

use std::sync::Arc;

use nalgebra::Vector3;

use crate::cone::{Cone3, ConeError};
use crate::enumeration::body_mode_lists;
use crate::jacobian::{ContactJacobians, Generator, ModeLengthError, ModeRows};
use crate::margin::{MarginError, PhiG, PhiGVariant, phi_g};
use crate::mode::Mode;
use crate::scene::Scene;
use crate::tolerances::Tolerances;

/// Settings of the wrench-space analysis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnalysisSettings {
    /// Which Φ_g definition (default: the authors').
    pub phi_g: PhiGVariant,
    /// Numerical tolerances.
    pub tolerances: Tolerances,
}

/// What the cones of one mode say.
// One outcome per mode, created once per plan: the size difference costs nothing that boxing
// would save.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum ConeOutcome {
    /// `C_m = {0}`: the mode cannot hold the object (not F-feasible).
    Infeasible,
    /// `C_m ≠ {0}`, with its unit extreme rays and its margin.
    Feasible {
        /// `C_m = C_e ∩ C_h` (paper eq. (4)).
        intersection: Cone3,
        /// Φ_g, or why it is undefined.
        phi_g: Result<PhiG, MarginError>,
    },
    /// `C_m` contains a line: F-feasible, but without extreme rays or a margin.
    NotPointed,
}

/// One mode's analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeAnalysis {
    /// The mode (environment letters first).
    pub mode: Mode,
    /// The rows and generators it selects.
    pub rows: ModeRows,
    /// `C_e^(m)`, or why it could not be built (shared by the modes with the same environment
    /// letters).
    pub env_cone: Result<Arc<Cone3>, ConeError>,
    /// `C_h^(m)`, or why it could not be built (shared by the modes with the same hand letters).
    pub hand_cone: Result<Arc<Cone3>, ConeError>,
    /// The verdict of the cones.
    pub outcome: Result<ConeOutcome, ConeError>,
}

impl ModeAnalysis {
    /// Whether `C_m ≠ {0}`.
    pub fn f_feasible(&self) -> bool {
        matches!(
            self.outcome,
            Ok(ConeOutcome::Feasible { .. } | ConeOutcome::NotPointed)
        )
    }

    /// Φ_g, if the mode is F-feasible and the margin is defined.
    pub fn phi_g(&self) -> Option<f64> {
        match &self.outcome {
            Ok(ConeOutcome::Feasible { phi_g: Ok(p), .. }) => Some(p.value),
            _ => None,
        }
    }

    /// `C_m`, when F-feasible and pointed.
    pub fn intersection(&self) -> Option<&Cone3> {
        match &self.outcome {
            Ok(ConeOutcome::Feasible { intersection, .. }) => Some(intersection),
            _ => None,
        }
    }

    /// Why the mode could not be evaluated fully, in words (none for an ordinary outcome).
    pub fn problem(&self) -> Option<String> {
        match &self.outcome {
            Err(e) => Some(e.to_string()),
            Ok(ConeOutcome::NotPointed) => Some(ConeError::IntersectionNotPointed.to_string()),
            Ok(ConeOutcome::Feasible { phi_g: Err(e), .. }) => Some(e.to_string()),
            _ => None,
        }
    }
}

/// All enumerated modes of a scene, analysed, and the candidates of Algorithm 1.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeSet {
    /// Every shared-grasp mode in enumeration order (§3.2).
    pub modes: Vec<ModeAnalysis>,
    /// Indices into `modes` of those with Φ_g > [`Tolerances::positive_margin`], in order.
    pub candidates: Vec<usize>,
}

/// The generators' wrenches.
fn wrenches(generators: &[Generator]) -> Vec<Vector3<f64>> {
    generators.iter().map(|g| g.wrench).collect()
}

/// The verdict of a mode's cones: intersection, F-feasibility and Φ_g.
fn combine(
    mode: &Mode,
    rows: ModeRows,
    env_cone: Result<Arc<Cone3>, ConeError>,
    hand_cone: Result<Arc<Cone3>, ConeError>,
    settings: &AnalysisSettings,
) -> ModeAnalysis {
    let tol = &settings.tolerances;
    let outcome = match (&env_cone, &hand_cone) {
        (Ok(env), Ok(hand)) => match env.intersection(hand, tol) {
            Ok(c) if c.is_zero() => Ok(ConeOutcome::Infeasible),
            Ok(intersection) => Ok(ConeOutcome::Feasible {
                phi_g: phi_g(env, hand, &intersection, settings.phi_g, tol),
                intersection,
            }),
            Err(ConeError::IntersectionNotPointed) => Ok(ConeOutcome::NotPointed),
            Err(e) => Err(e),
        },
        (Err(e), _) | (_, Err(e)) => Err(e.clone()),
    };
    ModeAnalysis {
        mode: mode.clone(),
        rows,
        env_cone,
        hand_cone,
        outcome,
    }
}

/// Analyses one mode: its cones, their intersection and Φ_g.
///
/// # Errors
/// [`ModeLengthError`] if the mode does not have one letter per contact.
pub fn analyze_mode(
    jacobians: &ContactJacobians,
    mode: &Mode,
    settings: &AnalysisSettings,
) -> Result<ModeAnalysis, ModeLengthError> {
    let rows = jacobians.mode_rows(mode)?;
    let tol = &settings.tolerances;
    let env_cone = Cone3::from_generators(&wrenches(&rows.env_generators), tol).map(Arc::new);
    let hand_cone = Cone3::from_generators(&wrenches(&rows.hand_generators), tol).map(Arc::new);
    Ok(combine(mode, rows, env_cone, hand_cone, settings))
}

/// Enumerates the shared-grasp modes of `scene` and analyses each (Algorithm 1, lines 1–7).
///
/// The environment cone of a mode depends only on its environment letters and the hand cone
/// only on its hand letters, so each is built once per per-body mode, not once per mode.
pub fn analyze_modes(scene: &Scene, settings: &AnalysisSettings) -> ModeSet {
    let tol = &settings.tolerances;
    let jacobians = ContactJacobians::new(scene);
    let (env_list, hand_list) = body_mode_lists(scene, tol);
    let mut hand_cones: Vec<Result<Arc<Cone3>, ConeError>> = Vec::with_capacity(hand_list.len());
    let mut modes = Vec::with_capacity(env_list.len() * hand_list.len());
    for env in &env_list {
        let mut env_cone: Option<Result<Arc<Cone3>, ConeError>> = None;
        for (j, hand) in hand_list.iter().enumerate() {
            let mode = env.concat(hand);
            // Modes come from the scene's own lists, so their length always matches.
            let Ok(rows) = jacobians.mode_rows(&mode) else {
                continue;
            };
            let env_cone = env_cone
                .get_or_insert_with(|| {
                    Cone3::from_generators(&wrenches(&rows.env_generators), tol).map(Arc::new)
                })
                .clone();
            if hand_cones.len() <= j {
                hand_cones.push(
                    Cone3::from_generators(&wrenches(&rows.hand_generators), tol).map(Arc::new),
                );
            }
            let hand_cone = hand_cones[j].clone();
            modes.push(combine(&mode, rows, env_cone, hand_cone, settings));
        }
    }
    let candidates = modes
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            m.phi_g()
                .is_some_and(|p| p > settings.tolerances.positive_margin)
        })
        .map(|(i, _)| i)
        .collect();
    ModeSet { modes, candidates }
}
