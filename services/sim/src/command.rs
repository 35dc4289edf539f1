//! An `ArmCommand` checked and projected into the task plane: what the flange should do.
//!
//! A command that fails `validate()` (NaN, a non-unit quaternion, an unknown kind) or whose
//! projection is not finite is refused; the caller then holds the flange where it is.

use sg_geometry::{Pose2, TaskPlane, ToolPose};
use sg_msgs::{ArmCommand, CommandKind, MsgError};

use crate::Simulator;

/// What a valid command asks of the flange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlangeCommand {
    /// Move toward this `plane_from_flange` pose (`Servo` and `Hold`; the out-of-plane
    /// residual of the target is ignored: the simulated arm lives in the plane).
    MoveTo(Pose2),
    /// Freeze the flange where it is (`Stop`).
    Stop,
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// The payload failed `validate()`.
    #[error("invalid ArmCommand: {0}")]
    Invalid(#[from] MsgError),
    /// The target projects to a non-finite planar pose.
    #[error("ArmCommand target projects to a non-finite planar pose")]
    NotFinite,
}

/// Checks `command` and projects its target into `plane`.
///
/// # Errors
///
/// [`CommandError`] for a command that must not move the flange.
pub fn interpret(command: &ArmCommand, plane: &TaskPlane) -> Result<FlangeCommand, CommandError> {
    command.validate()?;
    match command.kind()? {
        CommandKind::Stop => Ok(FlangeCommand::Stop),
        CommandKind::Servo | CommandKind::Hold => {
            let base_from_tool = ToolPose {
                position_m_in_base: command.target_position_m_in_base,
                orientation_wxyz_in_base: command.target_orientation_wxyz_in_base,
            }
            .to_isometry();
            let (plane_from_flange, _residual) = plane.project(&base_from_tool);
            if plane_from_flange.is_finite() {
                Ok(FlangeCommand::MoveTo(plane_from_flange))
            } else {
                Err(CommandError::NotFinite)
            }
        }
    }
}

/// Applies `command` to `sim`: a valid target becomes the flange target, `Stop` and every
/// refused command hold the flange where it is.
///
/// # Errors
///
/// The [`CommandError`] of a refused command (the flange then holds).
pub fn apply(
    sim: &mut Simulator,
    command: &ArmCommand,
    plane: &TaskPlane,
) -> Result<FlangeCommand, CommandError> {
    match interpret(command, plane) {
        Ok(FlangeCommand::MoveTo(target)) => {
            sim.set_flange_target(target)
                .map_err(|_| CommandError::NotFinite)?;
            Ok(FlangeCommand::MoveTo(target))
        }
        Ok(FlangeCommand::Stop) => {
            sim.hold_flange();
            Ok(FlangeCommand::Stop)
        }
        Err(e) => {
            sim.hold_flange();
            Err(e)
        }
    }
}

/// The `ArmCommand` a client sends to put the flange at `plane_from_flange` (tests, tools).
pub fn servo_command(
    plane: &TaskPlane,
    plane_from_flange: &Pose2,
    seq: u64,
    stamp_ns: u64,
    answers_state_seq: u64,
) -> ArmCommand {
    let tool = ToolPose::from_isometry(
        &plane.lift(plane_from_flange, &sg_geometry::Isometry3::identity()),
    );
    ArmCommand {
        seq,
        stamp_ns,
        answers_state_seq,
        target_position_m_in_base: tool.position_m_in_base,
        target_orientation_wxyz_in_base: tool.orientation_wxyz_in_base,
        kind: CommandKind::Servo.as_u8(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_geometry::Vector2;

    fn upright() -> TaskPlane {
        TaskPlane::from_axes([0.5, 0.0, 0.02], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]).expect("plane")
    }

    #[test]
    fn a_servo_command_projects_back_to_its_planar_pose() {
        let plane = upright();
        let pose = Pose2::new(0.2, Vector2::new(0.01, 0.099));
        let cmd = servo_command(&plane, &pose, 1, 2, 3);
        // Plane y is base z: 0.02 + 0.099.
        assert!((cmd.target_position_m_in_base[2] - 0.119).abs() < 1e-12);
        match interpret(&cmd, &plane).expect("valid") {
            FlangeCommand::MoveTo(p) => {
                assert!((p.theta - 0.2).abs() < 1e-12);
                assert!((p.translation - pose.translation).norm() < 1e-12);
            }
            FlangeCommand::Stop => panic!("a servo command"),
        }
    }

    #[test]
    fn malformed_commands_are_refused() {
        let plane = upright();
        let good = servo_command(&plane, &Pose2::identity(), 1, 2, 3);
        let mut nan = good;
        nan.target_position_m_in_base[1] = f64::NAN;
        assert!(matches!(
            interpret(&nan, &plane),
            Err(CommandError::Invalid(MsgError::NotFinite { .. }))
        ));
        let mut long = good;
        long.target_orientation_wxyz_in_base = [1.0, 0.1, 0.0, 0.0];
        assert!(matches!(
            interpret(&long, &plane),
            Err(CommandError::Invalid(MsgError::QuaternionNotUnit { .. }))
        ));
        let mut kind = good;
        kind.kind = 0;
        assert!(interpret(&kind, &plane).is_err());
        let mut stop = good;
        stop.kind = CommandKind::Stop.as_u8();
        assert_eq!(interpret(&stop, &plane), Ok(FlangeCommand::Stop));
    }
}
