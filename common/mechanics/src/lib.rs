//! The mechanics of shared grasping (Hou, Jia & Mason, RSS 2020), pure and deterministic: no
//! IPC, no files, no logging.
//!
//! The pipeline, in the order of the paper and of `ALGORITHMS.md`:
//!
//! 1. [`scene`]: a validated [`Scene`] (contacts with friction, hand pose, goal) from JSON;
//! 2. [`jacobian`]: velocity rows and friction-cone edges of every contact, scaled by the
//!    characteristic length (§2), and the rows each [`Mode`] letter selects;
//! 3. [`enumeration`]: the kinematically feasible contact modes (§3);
//! 4. [`cone`]: environment and hand wrench cones and their intersection (§4);
//! 5. [`margin`]: the geometric stability margin Φ_g (§5);
//! 6. [`analysis`]: all of it for every mode of a scene;
//! 7. [`hfvc`], [`feasibility`], [`stamping`]: hybrid servoing, the crashing and V-feasibility
//!    checks and the force command of Procedure WrenchStamping (§6–§8);
//! 8. [`planner`]: Algorithm 1, the most robust mode and its HFVC (§9).
//!
//! ```
//! use sg_mechanics::{AnalysisSettings, Scene, analyze_modes};
//! let scene = Scene::from_json(r#"{
//!     "name": "cube_palm",
//!     "env_contacts":  [{"p": [0.02175, 0], "n": [0, 1], "mu": 0.25},
//!                       {"p": [-0.02175, 0], "n": [0, 1], "mu": 0.25}],
//!     "hand_contacts": [{"p": [0.02175, 0], "n": [0, -1], "mu": 1.2},
//!                       {"p": [-0.02175, 0], "n": [0, -1], "mu": 1.2}],
//!     "hand_pose": {"p": [0, 0.0435], "theta": 0}
//! }"#)?;
//! let set = analyze_modes(&scene, &AnalysisSettings::default());
//! assert_eq!((set.modes.len(), set.candidates.len()), (81, 13)); // paper §IV
//! # Ok::<(), sg_mechanics::SceneError>(())
//! ```

pub mod analysis;
pub mod cone;
mod dual;
pub mod enumeration;
pub mod feasibility;
pub mod hfvc;
pub mod jacobian;
pub mod linalg;
pub mod margin;
pub mod mode;
pub mod optimize;
pub mod params;
pub mod planner;
pub mod scene;
pub mod solver;
pub mod stamping;
pub mod sweep;
pub mod tolerances;

pub use analysis::{
    AnalysisSettings, ConeOutcome, ModeAnalysis, ModeSet, analyze_mode, analyze_modes,
    analyze_modes_with,
};
pub use cone::{Cone3, ConeError};
pub use enumeration::{body_mode_lists, enumerate_body_modes, shared_grasp_modes};
pub use feasibility::VTest;
pub use hfvc::Hfvc;
pub use jacobian::{ContactJacobians, ModeRows};
pub use margin::{MarginError, PhiG, PhiGVariant, Sigma, phi_g, sigma};
pub use mode::{ContactMode, Mode};
pub use params::{Parameter, ParameterError};
pub use planner::{
    CandidateOutcome, Plan, PlanError, PlanStatus, PlannerSettings, Rejection, Solution, Stamped,
    plan, stamp_mode, stamp_mode_with_hfvc,
};
pub use scene::{Contact, Scene, SceneError, SceneFile, VelocityGoal};
pub use tolerances::Tolerances;
