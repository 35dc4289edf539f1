//! The 500 Hz hybrid force-velocity control (HFVC) executor (ARCHITECTURE §3-§4; RUNTIME §B):
//! it turns the planner's newest [`sg_msgs::HfvcAction`] into one pose set-point per arm state.
//!
//! On the force axes of `R_a` the hand is a virtual mass-spring-damper driven by the force
//! error plus a clamped integral; on the velocity axes it tracks `w_av` exactly; the twist is
//! integrated from the *measured* pose and sent as a target, after every safety check
//! (Hou, Jia, Mason, "Manipulation with Shared Grasping", RSS 2020, and the authors' force
//! controller). The planner may fall behind: past an action's horizon the executor holds.
//!
//! Layers, pure first:
//!
//! - [`gains`]: the setup's gains in the action's scaled coordinates (`L`).
//! - [`admittance`]: the law of one tick on fixed-size vectors (no allocation, no panic).
//! - [`planar`]: tool pose ↔ planar hand pose and wrench, target integration, increments.
//! - [`safety`]: input freshness, status, wrench, workspace and increment checks.
//! - [`relief`]: the reaction to a wrench over its limit (compliant toward zero wrench).
//! - [`action`]: newest-wins action intake with rejection (and its reason) and expiry.
//! - [`executor`]: [`HfvcExecutor`], the state machine (`Idle` / `Running` / `Holding` /
//!   `Fault`) and `tick(inputs, now_ns) -> TickOutput`.
//! - [`request_gate`]: which arm / disarm requests count.
//! - [`service`]: [`ExecutorService`], the iceoryx2 ports, pacing and statistics.
//! - [`cli`]: the binary's flags.
//!
//! The crate never links the planner's solver stack (`sg-mechanics`, clarabel).
//!
//! # Example
//!
//! ```
//! use sg_hfvc_executor::{HfvcExecutor, TickInputs};
//! use sg_msgs::{ArmState, DriverStatus, ExecutorState, FtSample, FtStatus};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let setup = sg_config::RobotSetup::from_toml_str(r#"
//!     [task_plane]
//!     origin_in_base_m = [0.5, 0.0, 0.0]
//!     x_axis_in_base = [1.0, 0.0, 0.0]
//!     y_axis_in_base = [0.0, 1.0, 0.0]
//!     [limits]
//!     workspace_min_in_base_m = [0.0, -0.5, -0.5]
//!     workspace_max_in_base_m = [1.0, 0.5, 0.5]
//!     [process]
//!     driver = "ur5e"
//!     task_file = "scene.json"
//!     [ur_rtde]
//!     address = "192.168.1.102"
//!     [ft_sensor]
//! "#)?;
//! let mut executor = HfvcExecutor::new(&setup)?;
//! executor.arm();
//! let arm = ArmState {
//!     seq: 1, stamp_ns: 1_000, position_m_in_base: [0.5, 0.0, 0.0],
//!     orientation_wxyz_in_base: [1.0, 0.0, 0.0, 0.0], linear_velocity_m_s_in_base: [0.0; 3],
//!     angular_velocity_rad_s_in_base: [0.0; 3], status: DriverStatus::Running.as_u8(),
//!     safety_mode: 0,
//! };
//! let ft = FtSample {
//!     seq: 1, stamp_ns: 1_000, device_seq: 1, force_n_in_tool: [0.0; 3],
//!     torque_n_m_in_tool: [0.0; 3], status: FtStatus::Ok.as_u8(),
//! };
//! // No action yet: hold at the measured pose.
//! let out = executor.tick(&TickInputs { arm, ft: Some(ft), action: None }, 1_000);
//! assert_eq!(out.status.state, ExecutorState::Holding);
//! let command = out.command.expect("a valid pose was measured");
//! assert_eq!(command.answers_state_seq, 1);
//! assert_eq!(command.target_position_m_in_base, arm.position_m_in_base);
//! # Ok(())
//! # }
//! ```

pub mod action;
pub mod admittance;
pub mod cli;
pub mod executor;
pub mod gains;
pub mod planar;
pub mod relief;
pub mod request_gate;
pub mod safety;
pub mod service;

#[cfg(test)]
mod testutil;

pub use executor::{ExecutorError, HfvcExecutor, LawReport, StatusReport, TickInputs, TickOutput};
pub use service::{ClockSource, CreateError, ExecutorService, ServiceOptions, StepError};
