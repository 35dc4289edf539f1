//! The UR controller's robot and safety modes, and what they mean for the servo: the
//! [`DriverStatus`] the driver publishes in `ArmState` (with the raw safety mode beside it).
//!
//! Codes as the RTDE outputs `robot_mode` and `safety_mode` report them (UR's RTDE guide; the
//! same numbers in UR's client library and ur_rtde).

use sg_msgs::DriverStatus;

/// RTDE `robot_mode` of a powered arm with released brakes, ready to move.
pub const ROBOT_MODE_RUNNING: i32 = 7;

/// RTDE `runtime_state` while a program is playing.
pub const RUNTIME_STATE_PLAYING: u32 = 2;

/// RTDE `safety_mode`, the controller's safety state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafetyMode {
    /// 1: normal operation.
    Normal,
    /// 2: reduced mode (slower limits), still operational.
    Reduced,
    /// 3: protective stop (a collision, a limit): the operator must clear it.
    ProtectiveStop,
    /// 4: recovery mode (a joint beyond its limit, to be moved back by hand).
    Recovery,
    /// 5: safeguard stop (a safety input, e.g. a light curtain).
    SafeguardStop,
    /// 6: system emergency stop (an external e-stop input).
    SystemEmergencyStop,
    /// 7: robot emergency stop (the teach pendant's button).
    RobotEmergencyStop,
    /// 8: safety violation.
    Violation,
    /// 9: safety fault.
    Fault,
    /// 10: validating joint ids.
    ValidateJointId,
    /// 11: undefined safety mode.
    Undefined,
    /// 12: automatic-mode safeguard stop.
    AutomaticModeSafeguardStop,
    /// 13: three-position enabling device released.
    ThreePositionEnablingStop,
    /// Any other code (a newer controller): treated as a fault.
    Unknown(i32),
}

impl SafetyMode {
    /// The mode of an RTDE `safety_mode` code.
    #[must_use]
    pub fn from_code(code: i32) -> Self {
        match code {
            1 => Self::Normal,
            2 => Self::Reduced,
            3 => Self::ProtectiveStop,
            4 => Self::Recovery,
            5 => Self::SafeguardStop,
            6 => Self::SystemEmergencyStop,
            7 => Self::RobotEmergencyStop,
            8 => Self::Violation,
            9 => Self::Fault,
            10 => Self::ValidateJointId,
            11 => Self::Undefined,
            12 => Self::AutomaticModeSafeguardStop,
            13 => Self::ThreePositionEnablingStop,
            other => Self::Unknown(other),
        }
    }

    /// Whether the arm may move under program control in this mode.
    #[must_use]
    pub fn is_operational(self) -> bool {
        matches!(self, Self::Normal | Self::Reduced)
    }

    /// The driver status this safety mode forces, or `None` when operational: stops a person
    /// clears (protective, safeguard, recovery, enabling device) are `ProtectiveStop`, the two
    /// emergency stops `EmergencyStop`, everything else (violation, fault, unknown) `Fault`.
    #[must_use]
    pub fn forced_status(self) -> Option<DriverStatus> {
        match self {
            Self::Normal | Self::Reduced => None,
            Self::ProtectiveStop
            | Self::Recovery
            | Self::SafeguardStop
            | Self::AutomaticModeSafeguardStop
            | Self::ThreePositionEnablingStop => Some(DriverStatus::ProtectiveStop),
            Self::SystemEmergencyStop | Self::RobotEmergencyStop => {
                Some(DriverStatus::EmergencyStop)
            }
            Self::Violation
            | Self::Fault
            | Self::ValidateJointId
            | Self::Undefined
            | Self::Unknown(_) => Some(DriverStatus::Fault),
        }
    }
}

/// The raw safety code as `ArmState::safety_mode` carries it: 1..=255 as is, anything outside
/// (never seen from a UR) as 255, so that "0 = not reported" stays unambiguous.
#[must_use]
pub fn safety_code_byte(code: i32) -> u8 {
    u8::try_from(code)
        .ok()
        .filter(|c| *c != 0)
        .unwrap_or(u8::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_documented_code_maps_and_only_normal_and_reduced_may_move() {
        let operational: Vec<i32> = (-2..=15)
            .filter(|c| SafetyMode::from_code(*c).is_operational())
            .collect();
        assert_eq!(operational, vec![1, 2]);
        assert_eq!(
            SafetyMode::from_code(3).forced_status(),
            Some(DriverStatus::ProtectiveStop)
        );
        assert_eq!(
            SafetyMode::from_code(5).forced_status(),
            Some(DriverStatus::ProtectiveStop)
        );
        assert_eq!(
            SafetyMode::from_code(6).forced_status(),
            Some(DriverStatus::EmergencyStop)
        );
        assert_eq!(
            SafetyMode::from_code(7).forced_status(),
            Some(DriverStatus::EmergencyStop)
        );
        assert_eq!(
            SafetyMode::from_code(9).forced_status(),
            Some(DriverStatus::Fault)
        );
        assert_eq!(SafetyMode::from_code(42), SafetyMode::Unknown(42));
        assert_eq!(
            SafetyMode::from_code(42).forced_status(),
            Some(DriverStatus::Fault)
        );
        assert_eq!(SafetyMode::from_code(1).forced_status(), None);
    }

    #[test]
    fn safety_code_byte_keeps_zero_for_not_reported() {
        assert_eq!(safety_code_byte(3), 3);
        assert_eq!(safety_code_byte(0), 255);
        assert_eq!(safety_code_byte(-1), 255);
        assert_eq!(safety_code_byte(300), 255);
    }
}
