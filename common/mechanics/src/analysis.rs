//! Every mode of a scene with its cones, F-feasibility and Φ_g (`ALGORITHMS.md` §4–§5; the
//! first half of Algorithm 1, lines 1–7).

use std::sync::Arc;

use nalgebra::Vector3;

use crate::cone::{Cone3, ConeError};
use crate::enumeration::body_mode_lists;
use crate::jacobian::{ContactJacobians, Generator, ModeLengthError};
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
    /// The mode (environment letters first). Its rows are
    /// [`ContactJacobians::mode_rows`]; the analysis needs only the generators.
    pub mode: Mode,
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
pub(crate) fn wrenches(generators: &[Generator]) -> Vec<Vector3<f64>> {
    generators.iter().map(|g| g.wrench).collect()
}

/// The verdict of a mode's cones: intersection, F-feasibility and Φ_g.
fn combine(
    mode: Mode,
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
        mode,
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
    let n_env = jacobians.env_edges.len();
    let contacts = n_env + jacobians.hand_edges.len();
    if mode.len() != contacts {
        return Err(ModeLengthError {
            mode: mode.to_string(),
            len: mode.len(),
            contacts,
        });
    }
    let tol = &settings.tolerances;
    let (env, hand) = mode.0.split_at(n_env);
    let env_cone = Cone3::from_generators(&wrenches(&jacobians.env_generators(env)), tol);
    let hand_cone = Cone3::from_generators(&wrenches(&jacobians.hand_generators(hand)), tol);
    Ok(combine(
        mode.clone(),
        env_cone.map(Arc::new),
        hand_cone.map(Arc::new),
        settings,
    ))
}

/// Enumerates the shared-grasp modes of `scene` and analyses each (Algorithm 1, lines 1–7).
///
/// The environment cone of a mode depends only on its environment letters and the hand cone
/// only on its hand letters, so each is built once per per-body mode, not once per mode.
pub fn analyze_modes(scene: &Scene, settings: &AnalysisSettings) -> ModeSet {
    analyze_modes_with(&ContactJacobians::new(scene), scene, settings)
}

/// [`analyze_modes`] with the scene's Jacobians already built.
pub fn analyze_modes_with(
    jacobians: &ContactJacobians,
    scene: &Scene,
    settings: &AnalysisSettings,
) -> ModeSet {
    let tol = &settings.tolerances;
    let (env_list, hand_list) = body_mode_lists(scene, tol);
    let cone = |generators: Vec<Generator>| {
        Cone3::from_generators(&wrenches(&generators), tol).map(Arc::new)
    };
    let hand_cones: Vec<Result<Arc<Cone3>, ConeError>> = hand_list
        .iter()
        .map(|h| cone(jacobians.hand_generators(&h.0)))
        .collect();
    let mut modes = Vec::with_capacity(env_list.len() * hand_list.len());
    for env in &env_list {
        let env_cone = cone(jacobians.env_generators(&env.0));
        for (hand, hand_cone) in hand_list.iter().zip(&hand_cones) {
            modes.push(combine(
                env.concat(hand),
                env_cone.clone(),
                hand_cone.clone(),
                settings,
            ));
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
