//! `sg optimize SCENE.json --mode MODE --param hand0.x`: Algorithm 2 on a scene, with its trace
//! as JSON and, optionally, a Fig. 8-like picture.

use std::path::Path;

use serde::Serialize;
use sg_mechanics::mode::ModeParseError;
use sg_mechanics::optimize::{
    Gradient, OptimizeError, OptimizeResult, OptimizeSettings, Plateau, StepPolicy, StopReason,
    optimize,
};
use sg_mechanics::{Mode, Parameter, ParameterError};
use thiserror::Error;

use crate::named::Named;
use crate::scene_file::{SceneFileError, load_scene};

/// What `sg optimize` was asked.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeRequest {
    /// Goal mode letters.
    pub mode: String,
    /// Parameter names (`hand0.x`, …).
    pub params: Vec<String>,
    /// Which gradient.
    pub gradient: Gradient,
    /// Iteration limit.
    pub iterations: usize,
    /// Step δ.
    pub step: f64,
    /// Step policy.
    pub step_policy: StepPolicy,
    /// Stop after this many iterations without improvement (tolerance 1e-9), if given.
    pub plateau: Option<usize>,
}

/// Why `sg optimize` failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OptimizeCliError {
    /// The scene file.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// The mode string.
    #[error("--mode: {0}")]
    Mode(#[from] ModeParseError),
    /// A parameter name.
    #[error("--param: {0}")]
    Parameter(#[from] ParameterError),
    /// Algorithm 2 itself.
    #[error("{0}")]
    Optimize(#[from] OptimizeError),
    /// The mode does not fit the scene.
    #[error("--mode {mode}: {len} letters, but the scene has {contacts} contacts")]
    ModeLength {
        /// The mode.
        mode: String,
        /// Its length.
        len: usize,
        /// Contacts.
        contacts: usize,
    },
    /// JSON output.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// One iteration of the trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationEntry {
    /// 0-based iteration.
    pub i: usize,
    /// Parameters at which Φ_g was evaluated (before this iteration's update).
    pub params: Named,
    /// Φ_g there.
    pub phi_g: f64,
    /// The gradient used.
    pub gradient: Named,
}

/// The JSON printed by `sg optimize`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeReport {
    /// Scene name.
    pub scene: String,
    /// Goal mode.
    pub mode: String,
    /// `authors` or `exact`.
    pub gradient: &'static str,
    /// Step δ.
    pub step: f64,
    /// Every iteration.
    pub iterations: Vec<IterationEntry>,
    /// The iteration with the largest Φ_g.
    pub best: IterationEntry,
    /// Parameters after the last update.
    pub final_params: Named,
    /// `iteration_limit`, `plateau` or `force_balance_lost`.
    pub stop: &'static str,
}

impl OptimizeReport {
    /// The report of a trace.
    pub fn new(
        scene: &str,
        mode: &Mode,
        request: &OptimizeRequest,
        params: &[Parameter],
        result: &OptimizeResult,
    ) -> Self {
        let named = |values: &[f64]| {
            Named(
                params
                    .iter()
                    .zip(values)
                    .map(|(p, v)| (p.to_string(), *v))
                    .collect(),
            )
        };
        let iterations: Vec<IterationEntry> = result
            .iterations
            .iter()
            .map(|it| IterationEntry {
                i: it.i,
                params: named(&it.params),
                phi_g: it.phi_g,
                gradient: named(&it.gradient),
            })
            .collect();
        let best = iterations
            .get(result.best)
            .cloned()
            .unwrap_or(IterationEntry {
                i: 0,
                params: named(&result.final_params),
                phi_g: 0.0,
                gradient: named(&[]),
            });
        Self {
            scene: scene.to_owned(),
            mode: mode.to_string(),
            gradient: match request.gradient {
                Gradient::Authors => "authors",
                Gradient::Exact => "exact",
            },
            step: request.step,
            best,
            iterations,
            final_params: named(&result.final_params),
            stop: match result.stop {
                StopReason::IterationLimit => "iteration_limit",
                StopReason::Plateau => "plateau",
                StopReason::ForceBalanceLost => "force_balance_lost",
            },
        }
    }
}

/// Runs `sg optimize` and returns the JSON to print.
///
/// # Errors
/// [`OptimizeCliError`] naming the problem.
pub fn run(scene_path: &Path, request: &OptimizeRequest) -> Result<String, OptimizeCliError> {
    let scene = load_scene(scene_path)?;
    let mode: Mode = request.mode.parse()?;
    if mode.len() != scene.contact_count() {
        return Err(OptimizeCliError::ModeLength {
            mode: request.mode.clone(),
            len: mode.len(),
            contacts: scene.contact_count(),
        });
    }
    let params: Vec<Parameter> = request
        .params
        .iter()
        .map(|p| {
            p.parse::<Parameter>()
                .and_then(|q| q.check(&scene).map(|()| q))
        })
        .collect::<Result<_, _>>()?;
    let settings = OptimizeSettings {
        gradient: request.gradient,
        step: request.step,
        step_policy: request.step_policy,
        iterations: request.iterations,
        plateau: request.plateau.map(|window| Plateau {
            window,
            tolerance: 1e-9,
        }),
        ..OptimizeSettings::authors(mode.clone(), params.clone())
    };
    let result = optimize(&scene, &settings)?;
    let report = OptimizeReport::new(&scene.name, &mode, request, &params, &result);
    Ok(serde_json::to_string_pretty(&report)?)
}
