//! The real-robot driver: a UR e-Series over RTDE and an ATI Net F/T sensor behind the same
//! topics the simulator serves (`sg/arm/state`, `sg/arm/ft`, `sg/arm/command`), so that
//! `sg launch config/ur5e-mini40.toml` runs the process set of the simulator setups with this
//! driver in the simulator's place.
//!
//! The folders follow the hardware:
//!
//! - [`ur`]: everything of the UR controller: the RTDE link ([`ur::rtde`]), the URScript servo
//!   program ([`ur::script`]), the register layout the two share ([`ur::registers`]), and the
//!   controller's safety modes ([`ur::safety`]).
//! - [`netft`]: everything of the ATI Net F/T sensor: the RDT wire format, sequence checks and
//!   staleness, counts → SI, sensor → tool transform, bias, gravity, low-pass, and the client.
//! - [`servo_gate`]: [`servo_gate::ServoGate`], the last line of defence between the two:
//!   refused NaN / out-of-range commands, per-tick step and workspace limits, the command-loss
//!   stop.
//! - [`service`]: [`service::DriverService`], the process: RTDE loop, FT thread, ports.
//! - [`probe`]: `--probe`, the commissioning check: connect, report, move nothing.
//! - [`cli`]: the `sg-arm-driver` command line.
//!
//! The setup's `[ur_rtde]` and `[ft_sensor]` sections are defined in sg-config (re-exported
//! here as [`UrRtde`] and [`NetFtConfig`]), so that one setup file validates as a whole.
//!
//! Tested against loopback emulators of the Net F/T box and of the UR controller written from
//! the public protocol descriptions (`tests/emulator/`), never against real hardware.

pub mod cli;
pub mod netft;
pub mod probe;
pub mod service;
pub mod servo_gate;
pub mod ur;

pub use netft::{NetFtClient, NetFtCounters, NetFtError, Wrench};
pub use sg_config::{ConfigError, FramePose, NetFtConfig, UrRtde};
