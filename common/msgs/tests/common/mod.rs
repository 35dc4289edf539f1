//! Shared test helpers: a valid sample of every payload (the driver samples and the action
//! built on sg-test-kit's fixtures), and isolated iceoryx2 nodes.

// Each test binary uses a different subset of these helpers.
#![allow(dead_code)]

use iceoryx2::prelude::*;
use sg_geometry::ToolPose;
use sg_msgs::{
    ActionStamp, ArmCommand, ArmState, CommandKind, ExecutorState, ExecutorStatus, FtSample,
    HfvcAction, ObjectEstimate, PlannedControl, mode,
};

/// A moving arm: every field set (sg-test-kit's arm at rest, plus a twist).
pub fn arm_state() -> ArmState {
    let tool = ToolPose {
        position_m_in_base: [0.4, -0.1, 0.3],
        orientation_wxyz_in_base: [0.0, 1.0, 0.0, 0.0],
    };
    let mut m = sg_test_kit::arm_state_at(&tool, 7, 1_000_000);
    m.linear_velocity_m_s_in_base = [0.01, 0.0, -0.02];
    m.angular_velocity_rad_s_in_base = [0.0, 0.0, 0.1];
    m
}

/// A non-zero wrench, the device counting on its own (sg-test-kit's sample, every field set).
pub fn ft_sample() -> FtSample {
    let mut m = sg_test_kit::ft_sample(8, 1_000_500);
    m.device_seq = 123_456;
    m.force_n_in_tool = [1.0, -2.0, 5.0];
    m.torque_n_m_in_tool = [0.01, 0.02, -0.03];
    m
}

pub fn arm_command() -> ArmCommand {
    ArmCommand {
        seq: 9,
        stamp_ns: 1_001_000,
        answers_state_seq: 7,
        target_position_m_in_base: [0.4, -0.1, 0.3],
        target_orientation_wxyz_in_base: [0.5, 0.5, 0.5, 0.5],
        kind: CommandKind::Servo.as_u8(),
    }
}

pub fn object_estimate() -> ObjectEstimate {
    let (letters, len) = mode::encode("mode", "ffsl").expect("valid mode");
    ObjectEstimate {
        seq: 10,
        stamp_ns: 1_002_000,
        object_pose_in_plane: [0.1, 0.05, 0.3],
        hand_pose_in_plane: [0.12, 0.1, 0.0],
        stage: 2,
        mode: letters,
        mode_len: len,
    }
}

/// A valid action: 1 force axis, 2 velocity axes, `R_a` a rotation about the normal, a
/// four-letter mode (built by `HfvcAction::new`, through sg-test-kit).
pub fn hfvc_action() -> HfvcAction {
    let (s, c) = 0.3_f64.sin_cos();
    let mut action = sg_test_kit::hfvc_action(
        &PlannedControl {
            mode: "ffsl",
            r_a: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            w_av: &[0.01, 0.2],
            eta_af: &[-3.5],
            psi: 0.108_185,
            characteristic_length_m: 0.15,
        },
        &ActionStamp {
            stamp_ns: 1_003_000,
            valid_for_ns: 50_000_000,
            stage: 2,
            based_on_estimate_seq: 10,
            estimate_object_pose_in_plane: [0.1, 0.05, 0.3],
            estimate_hand_pose_in_plane: [0.12, 0.1, 0.3],
        },
    );
    action.seq = 11;
    action
}

pub fn executor_status() -> ExecutorStatus {
    ExecutorStatus {
        seq: 12,
        stamp_ns: 1_004_000,
        tick_count: 5_000,
        overrun_count: 1,
        period_p50_ns: 2_000_000,
        period_p99_ns: 2_050_000,
        period_max_ns: 2_400_000,
        latency_p50_ns: 40_000,
        latency_p99_ns: 90_000,
        latency_max_ns: 300_000,
        rejected_action_count: 0,
        action_seq: 11,
        fault_counts: [0; sg_msgs::FAULT_COUNT_SLOTS],
        state: ExecutorState::Running.as_u8(),
        fault_code: 0,
        hold_reason: 0,
        fault_reaction: 0,
    }
}

/// An isolated iceoryx2 prefix (sg-ipc's, which removes its `/dev/shm` files on drop).
pub use sg_ipc::testing::IsolatedPrefix as Isolated;

/// A node of service variant `S` (ipc or local) under `iso`'s prefix, signal handling off.
pub fn node<S: Service>(iso: &Isolated) -> Node<S> {
    NodeBuilder::new()
        .config(iso.context().config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .expect("node")
}
