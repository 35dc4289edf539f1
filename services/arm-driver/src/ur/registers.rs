//! The register layout shared by the driver and its servo program: which RTDE registers carry
//! what, and the codes written to them. The recipes ([`crate::ur::rtde::recipe`]) name these
//! registers on the wire and the program ([`crate::ur::script`]) reads and writes them on the
//! controller; both take the layout from here, so neither depends on the other.
//!
//! From the register offset `o` (default 24), the driver writes every cycle
//! ([`ServoRegisters`](crate::ur::rtde::ServoRegisters)):
//!
//! - `input_int_register_{o}`: the [`ScriptMode`] code;
//! - `input_int_register_{o+1}`: the command counter, +1 (wrapping) per new set-point;
//! - `input_double_register_{o}`..`{o+5}`: the target TCP pose `p[x, y, z, rx, ry, rz]`
//!   (m, rotation vector in rad, base frame);
//!
//! and reads ([`RobotState`](crate::ur::rtde::RobotState)):
//!
//! - `output_int_register_{o}`: the [`ScriptState`] code;
//! - `output_int_register_{o+1}`: the last counter the program consumed.
//!
//! Registers 24–47 of each kind are the ones the controller leaves to external RTDE clients
//! (0–23 belong to the fieldbus/PLC interfaces; URScript manual, `read_input_integer_register`),
//! so the register offset `o` must keep `o..=o+5` within 24–47: `o` in 24..=42.

/// The first register left to external RTDE clients.
pub const FIRST_EXTERNAL_REGISTER: u8 = 24;
/// The last register left to external RTDE clients.
pub const LAST_EXTERNAL_REGISTER: u8 = 47;
/// The default register offset: the first external register.
pub const DEFAULT_REGISTER_OFFSET: u8 = 24;
/// Integer registers used from the offset on (mode/state, counter).
pub const INT_REGISTERS: u8 = 2;
/// Double registers used from the offset on (the target pose).
pub const DOUBLE_REGISTERS: u8 = 6;

/// Checks that registers `o..=o+1` (integers) and `o..=o+5` (doubles) all lie in the range
/// 24–47 left to external RTDE clients.
pub fn check_register_offset(o: u8) -> Result<(), String> {
    let first = u16::from(o);
    let last_double = first + u16::from(DOUBLE_REGISTERS) - 1;
    let last_int = first + u16::from(INT_REGISTERS) - 1;
    let limit = u16::from(LAST_EXTERNAL_REGISTER);
    if o < FIRST_EXTERNAL_REGISTER {
        return Err(format!(
            "register_offset {o} is below 24: registers 0-23 belong to the fieldbus/PLC \
             interfaces, external RTDE clients use 24-47 (choose 24 to 42)"
        ));
    }
    if last_double > limit || last_int > limit {
        return Err(format!(
            "register_offset {o} needs input_double_register_{o}..{last_double}, past 47, the \
             last register (choose 24 to 42)"
        ));
    }
    Ok(())
}

/// Mode the driver writes to `input_int_register_{o}`; the program's reaction is on each variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScriptMode {
    /// 0: hold still: `stopl` if moving, else nothing; clears a trip; state Idle.
    Idle,
    /// 1: `servoj` to the target pose every cycle while the counter advances; the counter
    /// unchanged for `watchdog_cycles` cycles: `stopl` and state Tripped until the mode leaves
    /// Servo.
    Servo,
    /// 2: stop: `stopl` if moving; clears a trip; state Stopped. Unknown codes act as Stop.
    Stop,
    /// 3: `stopl`, state NotRunning, and the program ends.
    Exit,
}

impl ScriptMode {
    /// The register code.
    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            Self::Idle => 0,
            Self::Servo => 1,
            Self::Stop => 2,
            Self::Exit => 3,
        }
    }

    /// The mode of a code, `None` if unknown.
    #[must_use]
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::Idle),
            1 => Some(Self::Servo),
            2 => Some(Self::Stop),
            3 => Some(Self::Exit),
            _ => None,
        }
    }
}

/// State the program reports in `output_int_register_{o}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScriptState {
    /// 0: the program ended on Exit (also the register's value before any program ran).
    NotRunning,
    /// 1: running, not moving (mode Idle, or just started).
    Idle,
    /// 2: `servoj` to the driver's target this cycle.
    Servoing,
    /// 3: stopped on mode Stop (or an unknown mode code).
    Stopped,
    /// 4: stopped by the program's own watchdog: the counter did not advance for
    /// `watchdog_cycles` cycles in mode Servo.
    Tripped,
}

impl ScriptState {
    /// The register code.
    #[must_use]
    pub fn code(self) -> i32 {
        match self {
            Self::NotRunning => 0,
            Self::Idle => 1,
            Self::Servoing => 2,
            Self::Stopped => 3,
            Self::Tripped => 4,
        }
    }

    /// The state of a code, `None` if unknown.
    #[must_use]
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::NotRunning),
            1 => Some(Self::Idle),
            2 => Some(Self::Servoing),
            3 => Some(Self::Stopped),
            4 => Some(Self::Tripped),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn register_offset_range() {
        for o in 24..=42 {
            assert_eq!(check_register_offset(o), Ok(()), "offset {o}");
        }
        for o in (0..24).chain(43..=255) {
            assert!(check_register_offset(o).is_err(), "offset {o}");
        }
        let msg = check_register_offset(43).expect_err("43");
        assert!(msg.contains("input_double_register_43..48"), "{msg}");
        assert!(
            check_register_offset(0)
                .expect_err("0")
                .contains("fieldbus")
        );
    }

    #[test]
    fn codes_round_trip() {
        for m in [
            ScriptMode::Idle,
            ScriptMode::Servo,
            ScriptMode::Stop,
            ScriptMode::Exit,
        ] {
            assert_eq!(ScriptMode::from_code(m.code()), Some(m));
        }
        assert_eq!(ScriptMode::Servo.code(), 1);
        assert_eq!(ScriptMode::from_code(4), None);
        assert_eq!(ScriptMode::from_code(-1), None);
        let states = [
            ScriptState::NotRunning,
            ScriptState::Idle,
            ScriptState::Servoing,
            ScriptState::Stopped,
            ScriptState::Tripped,
        ];
        for (k, s) in states.into_iter().enumerate() {
            assert_eq!(s.code(), i32::try_from(k).expect("small"));
            assert_eq!(ScriptState::from_code(s.code()), Some(s));
        }
        assert_eq!(ScriptState::from_code(5), None);
    }
}
