//! Test fixtures shared by the unit tests (`crate::testutil`) and the integration tests
//! (`tests/common`, included by path): a setup, arm states, FT samples and actions. The samples
//! and actions are sg-test-kit's (every action built by `HfvcAction::new`); this file adds the
//! executor's own test setup and its defaults. Uses only the shared crates, so it compiles in
//! both places.

#![allow(dead_code, clippy::expect_used)]

use sg_config::RobotSetup;
use sg_geometry::{Isometry3, Pose2, TaskPlane, ToolPose, Vector2};
use sg_msgs::{ArmState, HfvcAction};

pub use sg_test_kit::{action_with, arm_state_at, ft_sample};

/// The test setup: an upright plane 0.5 m in front of the base (plane x = base x, plane y =
/// base z), default gains, 500 Hz, default limits, a box around the plane.
pub const SETUP_TOML: &str = r#"
kind = "robot_setup"

[task_plane]
origin_in_base_m = [0.5, 0.0, 0.02]
x_axis_in_base = [1.0, 0.0, 0.0]
y_axis_in_base = [0.0, 0.0, 1.0]

[limits]
workspace_min_in_base_m = [0.2, -0.05, 0.02]
workspace_max_in_base_m = [0.8, 0.05, 0.4]

[process]
driver = "ur5e"
task_file = "scenes/finger_block_sff.json"

[ur_rtde]
address = "192.168.1.102"

[ft_sensor]
"#;

/// [`SETUP_TOML`], parsed.
pub fn setup() -> RobotSetup {
    RobotSetup::from_toml_str(SETUP_TOML).expect("the test setup is valid")
}

/// The task plane of [`setup`].
pub fn plane() -> TaskPlane {
    TaskPlane::from_axes([0.5, 0.0, 0.02], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]).expect("valid plane")
}

/// The default planar hand pose of the fixtures: 10 cm up the plane, θ = 0.
pub fn home_hand() -> Pose2 {
    Pose2::new(0.0, Vector2::new(0.0, 0.1))
}

/// The tool pose of planar hand pose `hand` (no out-of-plane residual).
pub fn tool_at(hand: &Pose2) -> ToolPose {
    ToolPose::from_isometry(&plane().lift(hand, &Isometry3::identity()))
}

/// A running arm at [`home_hand`].
pub fn arm_state(seq: u64, stamp_ns: u64) -> ArmState {
    arm_state_at(&tool_at(&home_hand()), seq, stamp_ns)
}

/// `R_a = I`, `n_af = 1` (hand x force-controlled, η = 0), hand y at 0.01 m/s, `L·ω` at
/// 0.003 m/s.
pub fn velocity_action() -> HfvcAction {
    action_with(sg_test_kit::IDENTITY, 1, [0.01, 0.003, 0.0], [0.0; 3])
}

/// The `sg plan config/scenes/finger_block_sff.json` action (mode "sff", `n_af = 2`, L = 0.15).
pub fn finger_block_sff_action() -> HfvcAction {
    sg_test_kit::fig7_sff_action()
}
