//! Everything of the UR e-Series controller: the RTDE link that carries its state and the
//! driver's set-points, the URScript servo program that turns those set-points into motion on
//! the controller, the register layout the two share, and the controller's safety modes.
//!
//! - [`rtde`]: the RTDE protocol (version 2), the driver's output and input recipes, the TCP
//!   client.
//! - [`registers`]: which RTDE registers carry the mode, the command counter, the target pose
//!   and the program's state, the allowed register offsets, and the mode and state codes.
//! - [`script`]: the URScript servo program the driver uploads (set-points in input
//!   registers, `servoj` each cycle, its own stale-counter stop) and its uploader.
//! - [`safety`]: the controller's safety and robot modes, mapped to `DriverStatus`.

pub mod registers;
pub mod rtde;
pub mod safety;
pub mod script;

pub use registers::{ScriptMode, ScriptState};
