//! The UR e-Series Real-Time Data Exchange (RTDE) link (RUNTIME.md §B.7): one TCP connection
//! to port 30004 that streams the controller's state at up to 500 Hz and carries the driver's
//! servo registers back.
//!
//! - [`protocol`]: the protocol-2 wire format (package header, request encoding, reply and
//!   data decoding, stream framing).
//! - [`recipe`]: the driver's output and input recipes ([`RobotState`], [`ServoRegisters`]) and
//!   their variable names for a register offset.
//! - [`client`]: [`RtdeClient`], the handshake and the per-cycle receive/send.
//!
//! The registers the recipes carry are laid out in [`crate::ur::registers`]; the program that
//! reads them on the controller is [`crate::ur::script`]. Tested against a loopback controller
//! emulator written from the protocol description (`tests/emulator/rtde.rs`, used by
//! `tests/rtde_client.rs`), not against a real controller.

pub mod client;
pub mod protocol;
pub mod recipe;

pub use client::{RtdeClient, RtdeClientConfig, RtdeCounters, RtdeError};
pub use protocol::{ControllerVersion, ProtocolError, RTDE_PORT};
pub use recipe::{RobotState, ServoRegisters, input_variable_names, output_variable_names};
