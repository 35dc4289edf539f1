//! `sg modes SCENE.json`: every enumerated contact mode with its F-feasibility, Φ_g and cone.

use std::path::{Path, PathBuf};

use serde::Serialize;
use sg_mechanics::{AnalysisSettings, ModeSet, PhiGVariant, Scene, analyze_modes};
use thiserror::Error;

use crate::scene_file::{SceneFileError, load_scene};

/// The flags of `sg modes`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Definition of Φ_g.
    #[arg(long, value_enum, default_value_t = PhiGVariant::Authors)]
    pub phi_g: PhiGVariant,
}

/// Why `sg modes` printed no report.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ModesCommandError {
    /// The scene file could not be used.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// The report could not be serialized.
    #[error("{}: {source}", path.display())]
    Json {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: serde_json::Error,
    },
}

/// `sg modes SCENE`: the report as pretty JSON.
///
/// # Errors
/// [`ModesCommandError`] naming the file and the problem.
pub fn run(args: &Args) -> Result<String, ModesCommandError> {
    report(&args.scene, args.phi_g)
}

fn report(path: &Path, phi_g: PhiGVariant) -> Result<String, ModesCommandError> {
    let scene = load_scene(path)?;
    let settings = AnalysisSettings {
        phi_g,
        ..AnalysisSettings::default()
    };
    let report = ModesReport::new(&scene, &analyze_modes(&scene, &settings));
    serde_json::to_string_pretty(&report).map_err(|source| ModesCommandError::Json {
        path: path.to_owned(),
        source,
    })
}

/// The JSON printed by `sg modes`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModesReport {
    /// The scene's name.
    pub scene: String,
    /// Number of enumerated shared-grasp modes.
    pub enumerated_modes: usize,
    /// Every mode in enumeration order.
    pub modes: Vec<ModeEntry>,
    /// Modes with Φ_g above the positive-margin tolerance, in enumeration order.
    pub candidates: Vec<String>,
}

/// One mode of [`ModesReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeEntry {
    /// Mode letters, environment contacts first.
    pub mode: String,
    /// Whether the environment and hand cones share a non-zero wrench.
    pub f_feasible: bool,
    /// Φ_g; `null` when not F-feasible (or undefined, see `problem`).
    pub phi_g: Option<f64>,
    /// Unit extreme rays of `C_m` in scaled wrench coordinates `[f_x, f_y, τ/L]`.
    pub cone: Vec<[f64; 3]>,
    /// Why the mode could not be evaluated fully, if it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub problem: Option<String>,
}

impl ModesReport {
    /// The report of an analysed scene.
    pub fn new(scene: &Scene, set: &ModeSet) -> Self {
        let modes: Vec<ModeEntry> = set
            .modes
            .iter()
            .map(|m| ModeEntry {
                mode: m.mode.to_string(),
                f_feasible: m.f_feasible(),
                phi_g: m.phi_g(),
                cone: m
                    .intersection()
                    .map(|c| c.generators().iter().map(|g| [g.x, g.y, g.z]).collect())
                    .unwrap_or_default(),
                problem: m.problem(),
            })
            .collect();
        Self {
            scene: scene.name.clone(),
            enumerated_modes: modes.len(),
            candidates: set
                .candidates
                .iter()
                .map(|&i| modes[i].mode.clone())
                .collect(),
            modes,
        }
    }
}
