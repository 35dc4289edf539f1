//! The driver's two RTDE recipes and their fixed layouts.
//!
//! Output (controller → driver, every cycle): `timestamp`, `actual_TCP_pose`,
//! `actual_TCP_speed`, `robot_mode`, `safety_mode`, `runtime_state`, and the two output
//! integer registers the servo program ([`script`](crate::ur::script)) writes.
//!
//! Input (driver → controller, every cycle): the mode and command counter integer registers
//! and the six double registers of the target pose, read by the servo program.
//!
//! Which registers those are for a register offset, and the offset's range, is the register
//! layout ([`registers`](crate::ur::registers)).

use super::protocol::{DataType, FieldReader, PackageType, ProtocolError};
use crate::ur::registers::{DOUBLE_REGISTERS, ScriptState};

/// The output recipe's field types, in [`output_variable_names`] order.
pub const OUTPUT_TYPES: [DataType; 8] = [
    DataType::Double,
    DataType::Vector6d,
    DataType::Vector6d,
    DataType::Int32,
    DataType::Int32,
    DataType::Uint32,
    DataType::Int32,
    DataType::Int32,
];

/// The input recipe's field types, in [`input_variable_names`] order.
pub const INPUT_TYPES: [DataType; 8] = [
    DataType::Int32,
    DataType::Int32,
    DataType::Double,
    DataType::Double,
    DataType::Double,
    DataType::Double,
    DataType::Double,
    DataType::Double,
];

const fn fields_len(types: &[DataType]) -> usize {
    let mut len = 0;
    let mut k = 0;
    while k < types.len() {
        len += match types[k] {
            DataType::Bool | DataType::Uint8 => 1,
            DataType::Uint32 | DataType::Int32 => 4,
            DataType::Uint64 | DataType::Double => 8,
            DataType::Vector3d | DataType::Vector6Int32 | DataType::Vector6Uint32 => 24,
            DataType::Vector6d => 48,
        };
        k += 1;
    }
    len
}

/// Bytes of an output data package's payload: recipe id + fields (125).
pub const OUTPUT_PAYLOAD_LEN: usize = 1 + fields_len(&OUTPUT_TYPES);
/// Bytes of a whole input data package: header + recipe id + fields (60).
pub const INPUT_PACKAGE_LEN: usize = 3 + 1 + fields_len(&INPUT_TYPES);

/// The output recipe's variable names for register offset `o`.
#[must_use]
pub fn output_variable_names(register_offset: u8) -> Vec<String> {
    let o = u16::from(register_offset);
    vec![
        "timestamp".to_owned(),
        "actual_TCP_pose".to_owned(),
        "actual_TCP_speed".to_owned(),
        "robot_mode".to_owned(),
        "safety_mode".to_owned(),
        "runtime_state".to_owned(),
        format!("output_int_register_{o}"),
        format!("output_int_register_{}", o + 1),
    ]
}

/// The input recipe's variable names for register offset `o`.
#[must_use]
pub fn input_variable_names(register_offset: u8) -> Vec<String> {
    let o = u16::from(register_offset);
    let mut names = vec![
        format!("input_int_register_{o}"),
        format!("input_int_register_{}", o + 1),
    ];
    names.extend(
        (0..u16::from(DOUBLE_REGISTERS)).map(|k| format!("input_double_register_{}", o + k)),
    );
    names
}

/// Decoded output package of our output recipe (base frame = UR robot base; TCP = the TCP set
/// in PolyScope).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// `timestamp`: controller time since its start (s).
    pub timestamp_s: f64,
    /// `actual_TCP_pose`: x y z (m), rx ry rz rotation vector (rad), base frame.
    pub actual_tcp_pose: [f64; 6],
    /// `actual_TCP_speed`: linear (m/s), angular (rad/s), base frame.
    pub actual_tcp_speed: [f64; 6],
    /// `robot_mode` (7 = RUNNING).
    pub robot_mode: i32,
    /// `safety_mode` (1 = NORMAL, 2 = REDUCED, 3 = PROTECTIVE_STOP, ...).
    pub safety_mode: i32,
    /// `runtime_state` (1 = STOPPED, 2 = PLAYING, 4 = PAUSED, ...).
    pub runtime_state: u32,
    /// `output_int_register_{o}`: the servo program's [`ScriptState`] code.
    pub script_state: i32,
    /// `output_int_register_{o+1}`: the last command counter the program consumed.
    pub script_counter: i32,
}

impl RobotState {
    /// Decodes a data package payload (recipe id + fields) of the output recipe `recipe_id`.
    pub fn decode(payload: &[u8], recipe_id: u8) -> Result<Self, ProtocolError> {
        let (&got, fields) = payload.split_first().ok_or(ProtocolError::Truncated {
            package: PackageType::DataPackage.name(),
            needed: OUTPUT_PAYLOAD_LEN,
            got: 0,
        })?;
        if got != recipe_id {
            return Err(ProtocolError::UnexpectedRecipe {
                expected: recipe_id,
                got,
            });
        }
        if payload.len() != OUTPUT_PAYLOAD_LEN {
            return Err(ProtocolError::WrongPayloadLength {
                package: PackageType::DataPackage.name(),
                expected: OUTPUT_PAYLOAD_LEN,
                got: payload.len(),
            });
        }
        let mut r = FieldReader::new(fields, PackageType::DataPackage.name());
        let state = Self {
            timestamp_s: r.f64()?,
            actual_tcp_pose: r.vector6d()?,
            actual_tcp_speed: r.vector6d()?,
            robot_mode: r.i32()?,
            safety_mode: r.i32()?,
            runtime_state: r.u32()?,
            script_state: r.i32()?,
            script_counter: r.i32()?,
        };
        r.finish()?;
        Ok(state)
    }

    /// The servo program's state, `None` for a code it never writes.
    #[must_use]
    pub fn script_state(&self) -> Option<ScriptState> {
        ScriptState::from_code(self.script_state)
    }
}

/// Our input recipe: what the driver writes each cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoRegisters {
    /// `input_int_register_{o}`: the [`ScriptMode`](crate::ur::registers::ScriptMode) code.
    pub mode: i32,
    /// `input_int_register_{o+1}`: +1 per new set-point (wrapping).
    pub counter: i32,
    /// `input_double_register_{o}`..`{o+5}`: x y z (m), rx ry rz (rad), base frame.
    pub target_pose: [f64; 6],
}

impl ServoRegisters {
    /// Appends the whole data package (header, `recipe_id`, fields) to `out`.
    pub fn encode_into(&self, recipe_id: u8, out: &mut Vec<u8>) {
        // INPUT_PACKAGE_LEN (60) fits the u16 size.
        out.extend_from_slice(&(INPUT_PACKAGE_LEN as u16).to_be_bytes());
        out.push(PackageType::DataPackage.code());
        out.push(recipe_id);
        out.extend_from_slice(&self.mode.to_be_bytes());
        out.extend_from_slice(&self.counter.to_be_bytes());
        for x in self.target_pose {
            out.extend_from_slice(&x.to_be_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_offset() {
        assert_eq!(
            output_variable_names(24),
            [
                "timestamp",
                "actual_TCP_pose",
                "actual_TCP_speed",
                "robot_mode",
                "safety_mode",
                "runtime_state",
                "output_int_register_24",
                "output_int_register_25"
            ]
        );
        assert_eq!(
            input_variable_names(30),
            [
                "input_int_register_30",
                "input_int_register_31",
                "input_double_register_30",
                "input_double_register_31",
                "input_double_register_32",
                "input_double_register_33",
                "input_double_register_34",
                "input_double_register_35"
            ]
        );
        assert_eq!(output_variable_names(255)[7], "output_int_register_256");
        assert_eq!(OUTPUT_PAYLOAD_LEN, 125);
        assert_eq!(INPUT_PACKAGE_LEN, 60);
    }

    #[test]
    fn encodes_servo_registers_byte_exact() {
        let regs = ServoRegisters {
            mode: 1,
            counter: -2,
            target_pose: [1.0, -0.5, 0.0, 0.25, 2.0, -1.0],
        };
        let mut out = Vec::new();
        regs.encode_into(5, &mut out);
        let mut want = vec![0x00, 0x3c, 0x55, 0x05];
        want.extend_from_slice(&[0, 0, 0, 1]);
        want.extend_from_slice(&[0xff, 0xff, 0xff, 0xfe]);
        for bits in [
            0x3ff0_0000_0000_0000u64,
            0xbfe0_0000_0000_0000,
            0,
            0x3fd0_0000_0000_0000,
            0x4000_0000_0000_0000,
            0xbff0_0000_0000_0000,
        ] {
            want.extend_from_slice(&bits.to_be_bytes());
        }
        assert_eq!(out, want);
    }

    fn output_payload(recipe_id: u8) -> Vec<u8> {
        let mut p = vec![recipe_id];
        p.extend_from_slice(&0.002f64.to_be_bytes());
        for k in 0..12 {
            p.extend_from_slice(&(f64::from(k) * 0.125).to_be_bytes());
        }
        p.extend_from_slice(&7i32.to_be_bytes());
        p.extend_from_slice(&1i32.to_be_bytes());
        p.extend_from_slice(&2u32.to_be_bytes());
        p.extend_from_slice(&2i32.to_be_bytes());
        p.extend_from_slice(&(-5i32).to_be_bytes());
        p
    }

    #[test]
    fn decodes_robot_state() {
        let state = RobotState::decode(&output_payload(1), 1).expect("decode");
        assert_eq!(
            state,
            RobotState {
                timestamp_s: 0.002,
                actual_tcp_pose: [0.0, 0.125, 0.25, 0.375, 0.5, 0.625],
                actual_tcp_speed: [0.75, 0.875, 1.0, 1.125, 1.25, 1.375],
                robot_mode: 7,
                safety_mode: 1,
                runtime_state: 2,
                script_state: 2,
                script_counter: -5,
            }
        );
        assert_eq!(state.script_state(), Some(ScriptState::Servoing));
    }

    #[test]
    fn robot_state_rejects_bad_packages() {
        let good = output_payload(1);
        assert_eq!(
            RobotState::decode(&good, 2),
            Err(ProtocolError::UnexpectedRecipe {
                expected: 2,
                got: 1
            })
        );
        for cut in 0..good.len() {
            assert!(RobotState::decode(&good[..cut], 1).is_err(), "cut {cut}");
        }
        let mut long = good.clone();
        long.push(0);
        assert!(matches!(
            RobotState::decode(&long, 1),
            Err(ProtocolError::WrongPayloadLength {
                expected: 125,
                got: 126,
                ..
            })
        ));
    }
}
