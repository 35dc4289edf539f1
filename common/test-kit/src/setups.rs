//! The shipped robot setups: the paper's Fig. 7 finger-and-block setup
//! (`config/sim-finger-block.toml`), its path, the parsed setup and its task plane.

use std::path::PathBuf;
use std::sync::OnceLock;

use sg_config::RobotSetup;
use sg_geometry::{Isometry3, Pose2, TaskPlane, ToolPose};

use crate::paths::{config_path, workspace};

/// The Fig. 7 setup (the simulator, a point finger pivoting a 10 cm block about its left
/// corner), relative to the repository root: the form the binaries take as `--setup` from a
/// test whose working directory is the root.
pub const FIG7_SETUP: &str = "config/sim-finger-block.toml";

/// [`FIG7_SETUP`], absolute.
pub fn fig7_setup_path() -> PathBuf {
    workspace().join(FIG7_SETUP)
}

/// [`FIG7_SETUP`], loaded (its `task_file` and `world_file` resolved against `config/`);
/// loaded once per test binary, a fresh copy per call.
///
/// # Panics
///
/// When the shipped file does not load.
pub fn fig7_setup() -> RobotSetup {
    static SETUP: OnceLock<RobotSetup> = OnceLock::new();
    SETUP
        .get_or_init(|| {
            sg_config::load_robot_setup(config_path("sim-finger-block.toml"))
                .unwrap_or_else(|e| panic!("{FIG7_SETUP} loads: {e}"))
        })
        .clone()
}

/// The task plane of `setup` as a rigid transform.
///
/// # Panics
///
/// When the plane is invalid (a validated setup's never is).
pub fn task_plane(setup: &RobotSetup) -> TaskPlane {
    let p = &setup.task_plane;
    TaskPlane::from_axes(p.origin_in_base_m, p.x_axis_in_base, p.y_axis_in_base)
        .unwrap_or_else(|e| panic!("the setup's task plane: {e}"))
}

/// The task plane of [`fig7_setup`]: upright, 0.5 m in front of the base, plane x = base x,
/// plane y = base z, origin 2 cm above the base.
pub fn fig7_plane() -> TaskPlane {
    static PLANE: OnceLock<TaskPlane> = OnceLock::new();
    *PLANE.get_or_init(|| task_plane(&fig7_setup()))
}

/// The tool pose of planar hand pose `hand` in [`fig7_plane`] (no out-of-plane residual).
pub fn fig7_tool_at(hand: &Pose2) -> ToolPose {
    ToolPose::from_isometry(&fig7_plane().lift(hand, &Isometry3::identity()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fig7_setup_loads_and_names_the_shipped_task() {
        assert!(fig7_setup_path().is_file());
        let setup = fig7_setup();
        assert_eq!(setup.process.task_file, crate::fig7_task_path());
        assert_eq!(setup.task_plane.origin_in_base_m, [0.5, 0.0, 0.02]);
    }
}
