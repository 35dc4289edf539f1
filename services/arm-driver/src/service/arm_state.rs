//! From the controller's output package to `sg_msgs::ArmState`: pose and twist in the base
//! frame, the [`DriverStatus`] the servo needs, the raw safety mode beside it.

use sg_msgs::{ArmState, DriverStatus};

use crate::servo_gate::{GateState, MeasuredPose};
use crate::ur::ScriptState;
use crate::ur::rtde::RobotState;
use crate::ur::safety::{self, ROBOT_MODE_RUNNING, RUNTIME_STATE_PLAYING, SafetyMode};

/// Whether our program runs: the controller says a program is playing (a program stopped from
/// outside leaves its registers at their last values, so the script state alone cannot tell).
#[must_use]
pub fn program_playing(robot: &RobotState) -> bool {
    robot.runtime_state == RUNTIME_STATE_PLAYING
        && ScriptState::from_code(robot.script_state).is_some_and(|s| s != ScriptState::NotRunning)
}

/// Whether the controller can move the arm under our program now: safety operational, arm
/// running, program running and not tripped by its own watchdog (a tripped program needs a
/// `Stop` from the gate before it servoes again).
#[must_use]
pub fn robot_ready(robot: &RobotState) -> bool {
    SafetyMode::from_code(robot.safety_mode).is_operational()
        && robot.robot_mode == ROBOT_MODE_RUNNING
        && program_playing(robot)
        && matches!(
            ScriptState::from_code(robot.script_state),
            Some(ScriptState::Idle | ScriptState::Servoing | ScriptState::Stopped)
        )
}

/// The driver status of a state: the controller's safety stops first, then the gate's latched
/// fault, then `Running` exactly while the gate forwards set-points to a ready robot, `Idle`
/// otherwise (nothing commanded yet, stopped after command loss, program not running).
#[must_use]
pub fn driver_status(robot: &RobotState, gate: &GateState) -> DriverStatus {
    if let Some(forced) = SafetyMode::from_code(robot.safety_mode).forced_status() {
        return forced;
    }
    match gate {
        GateState::Faulted(_) => DriverStatus::Fault,
        GateState::Servoing if robot_ready(robot) => DriverStatus::Running,
        _ => DriverStatus::Idle,
    }
}

/// The `ArmState` of `robot`, stamped `stamp_ns`, with sequence number `seq`.
#[must_use]
pub fn arm_state(robot: &RobotState, status: DriverStatus, seq: u64, stamp_ns: u64) -> ArmState {
    let pose = MeasuredPose::from_pose_vector(&robot.actual_tcp_pose);
    let q = pose.orientation.quaternion();
    let [vx, vy, vz, wx, wy, wz] = robot.actual_tcp_speed;
    ArmState {
        seq,
        stamp_ns,
        position_m_in_base: pose.position_m,
        orientation_wxyz_in_base: [q.w, q.i, q.j, q.k],
        linear_velocity_m_s_in_base: [vx, vy, vz],
        angular_velocity_rad_s_in_base: [wx, wy, wz],
        status: status.as_u8(),
        safety_mode: safety::safety_code_byte(robot.safety_mode),
    }
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;
    use crate::servo_gate::{Refusal, StopCause};

    fn robot() -> RobotState {
        RobotState {
            timestamp_s: 1.0,
            actual_tcp_pose: [0.4, -0.1, 0.3, 0.0, std::f64::consts::PI / 2.0, 0.0],
            actual_tcp_speed: [0.01, 0.0, -0.02, 0.0, 0.1, 0.0],
            robot_mode: ROBOT_MODE_RUNNING,
            safety_mode: 1,
            runtime_state: 2,
            script_state: ScriptState::Servoing.code(),
            script_counter: 5,
        }
    }

    #[test]
    fn pose_and_twist_in_the_base_frame_and_a_unit_quaternion() {
        let s = arm_state(&robot(), DriverStatus::Running, 3, 42);
        s.validate().expect("a valid state");
        assert_eq!(s.position_m_in_base, [0.4, -0.1, 0.3]);
        // Rotation vector (0, π/2, 0): a quarter turn about y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = s.orientation_wxyz_in_base;
        assert!(
            (q[0] - h).abs() < 1e-15 && (q[2] - h).abs() < 1e-15,
            "{q:?}"
        );
        assert_eq!(s.linear_velocity_m_s_in_base, [0.01, 0.0, -0.02]);
        assert_eq!(s.angular_velocity_rad_s_in_base, [0.0, 0.1, 0.0]);
        assert_eq!((s.seq, s.stamp_ns, s.safety_mode), (3, 42, 1));
    }

    #[test]
    fn safety_stops_override_the_gate_and_the_raw_mode_is_kept() {
        let mut r = robot();
        assert_eq!(
            driver_status(&r, &GateState::Servoing),
            DriverStatus::Running
        );
        assert_eq!(driver_status(&r, &GateState::Idle), DriverStatus::Idle);
        let stopped = GateState::Stopped(StopCause::CommandTimeout);
        assert_eq!(driver_status(&r, &stopped), DriverStatus::Idle);
        let fault = GateState::Faulted(Refusal::StepTooLarge {
            translation_m: 0.01,
            rotation_rad: 0.0,
        });
        assert_eq!(driver_status(&r, &fault), DriverStatus::Fault);
        r.safety_mode = 3;
        assert_eq!(
            driver_status(&r, &GateState::Servoing),
            DriverStatus::ProtectiveStop
        );
        assert!(!robot_ready(&r));
        assert_eq!(
            arm_state(&r, DriverStatus::ProtectiveStop, 1, 0).safety_mode,
            3
        );
        r.safety_mode = 7;
        assert_eq!(driver_status(&r, &fault), DriverStatus::EmergencyStop);
        // A program tripped by its own watchdog is not ready (the gate must send Stop first).
        let mut r = robot();
        r.script_state = ScriptState::Tripped.code();
        assert!(!robot_ready(&r));
        assert_eq!(driver_status(&r, &GateState::Servoing), DriverStatus::Idle);
        r.script_state = ScriptState::NotRunning.code();
        assert!(!robot_ready(&r));
        let mut r = robot();
        r.robot_mode = 5; // idle: brakes on
        assert!(!robot_ready(&r));
        // Stopped from the pendant: the registers still say Servoing, the runtime state not.
        let mut r = robot();
        r.runtime_state = 1;
        assert!(!program_playing(&r) && !robot_ready(&r));
        assert_eq!(driver_status(&r, &GateState::Servoing), DriverStatus::Idle);
    }
}
