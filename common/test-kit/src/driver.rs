//! Valid driver samples: `ArmState` (a running arm at a given tool pose, at rest) and
//! `FtSample` (a zero wrench, status Ok). A test that needs other values sets the fields on
//! the result.

use sg_geometry::ToolPose;
use sg_msgs::{ArmState, DriverStatus, FtSample, FtStatus};

/// Arm state `seq`, stamped `stamp_ns`: the tool at `pose`, zero twist, driver running,
/// safety mode 0 (normal).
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

/// FT sample `seq` (also its `device_seq`), stamped `stamp_ns`: a zero wrench, status Ok.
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

#[cfg(test)]
mod tests {
    use super::*;
    use sg_geometry::{Pose2, Vector2};

    #[test]
    fn the_samples_validate() {
        let tool = crate::fig7_tool_at(&Pose2::new(0.0, Vector2::new(0.0, 0.1)));
        let arm = arm_state_at(&tool, 3, 7);
        arm.validate().expect("a valid arm state");
        assert_eq!((arm.seq, arm.stamp_ns), (3, 7));
        let ft = ft_sample(4, 9);
        ft.validate().expect("a valid FT sample");
        assert_eq!((ft.seq, ft.device_seq, ft.stamp_ns), (4, 4, 9));
    }
}
