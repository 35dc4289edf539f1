//! Test fixtures shared by the unit tests (`crate::testutil`) and the integration tests
//! (`tests/common`, included by path): a setup, arm states, FT samples and actions. Uses only
//! the shared crates, so it compiles in both places.

#![allow(dead_code, clippy::expect_used)]

use sg_config::RobotSetup;
use sg_geometry::{Isometry3, Pose2, TaskPlane, ToolPose, Vector2};
use sg_msgs::{ArmState, DriverStatus, FtSample, FtStatus, HfvcAction, mode};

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

/// A running arm at `pose`, at rest.
pub fn arm_state_at(pose: &ToolPose, seq: u64, stamp_ns: u64) -> ArmState {
    ArmState {
        seq,
        stamp_ns,
        position_m_in_base: pose.position_m_in_base,
        orientation_wxyz_in_base: pose.orientation_wxyz_in_base,
        linear_velocity_m_s_in_base: [0.0; 3],
        angular_velocity_rad_s_in_base: [0.0; 3],
        status: DriverStatus::Running.as_u8(),
        safety_mode: 0,
    }
}

/// A running arm at [`home_hand`].
pub fn arm_state(seq: u64, stamp_ns: u64) -> ArmState {
    arm_state_at(&tool_at(&home_hand()), seq, stamp_ns)
}

/// A zero wrench, status Ok.
pub fn ft_sample(seq: u64, stamp_ns: u64) -> FtSample {
    FtSample {
        seq,
        stamp_ns,
        device_seq: seq,
        force_n_in_tool: [0.0; 3],
        torque_n_m_in_tool: [0.0; 3],
        status: FtStatus::Ok.as_u8(),
    }
}

/// A valid action with the given `R_a` rows, `n_af`, `w_av` and `η_af` (L = 0.15 m, mode
/// "sff", valid for 100 ms from stamp 0).
pub fn action_with(r_a: [[f64; 3]; 3], n_af: u8, w_av: [f64; 3], eta_af: [f64; 3]) -> HfvcAction {
    let (letters, len) = mode::encode("mode", "sff").expect("valid mode");
    HfvcAction {
        seq: 1,
        stamp_ns: 0,
        based_on_estimate_seq: 1,
        estimate_object_pose_in_plane: [0.0, 0.05, 0.0],
        estimate_hand_pose_in_plane: [0.0, 0.1, 0.0],
        valid_for_ns: 100_000_000,
        psi: 0.26,
        characteristic_length_m: 0.15,
        r_a,
        w_av,
        eta_af,
        stage: 0,
        mode: letters,
        mode_len: len,
        n_af,
        n_av: 3 - n_af,
    }
}

/// `R_a = I`, `n_af = 1` (hand x force-controlled, η = 0), hand y at 0.01 m/s, `L·ω` at
/// 0.003 m/s.
pub fn velocity_action() -> HfvcAction {
    action_with(
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        1,
        [0.01, 0.003, 0.0],
        [0.0; 3],
    )
}

/// The `sg plan config/scenes/finger_block_sff.json` action (mode "sff", `n_af = 2`, L = 0.15).
pub fn finger_block_sff_action() -> HfvcAction {
    action_with(
        [
            [
                0.4472135954999579,
                0.8944271909999159,
                -1.4651170415780917e-18,
            ],
            [6.206335383118182e-18, -1.4651170415780917e-18, 1.0],
            [
                -0.8944271909999159,
                0.4472135954999579,
                6.206335383118182e-18,
            ],
        ],
        2,
        [0.011180339887498947, 0.0, 0.0],
        [-15.0, -2.197675562367138e-17, 0.0],
    )
}
