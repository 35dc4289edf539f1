//! Test fixtures shared by every crate's tests: a dev-dependency only, never linked into a
//! binary. It knows the wire types (`sg-msgs`) and the configuration (`sg-config`), nothing of
//! the planning stack.
//!
//! - [`paths`]: the repository root and the shipped config files.
//! - [`setups`]: the shipped robot setups, the Fig. 7 finger-block one first.
//! - [`tasks`]: the shipped Fig. 7 task, its path and its text.
//! - [`driver`]: valid `ArmState` and `FtSample` samples.
//! - [`actions`]: valid `HfvcAction`s, every one built by `HfvcAction::new`.
//!
//! A crate this one depends on (`sg-msgs`, `sg-config`, `sg-geometry`) can use it from its
//! integration tests (`tests/*.rs`) only: its unit tests would see a second copy of its types.

pub mod actions;
pub mod driver;
pub mod paths;
pub mod setups;
pub mod tasks;

pub use actions::{
    FIG7_L_M, FIG7_SFF_ETA_AF, FIG7_SFF_PSI, FIG7_SFF_R_A, FIG7_SFF_W_AV, IDENTITY, action_with,
    fig7_sff_action, fig7_sff_control, fig7_stamp, hfvc_action,
};
pub use driver::{arm_state_at, ft_sample};
pub use paths::{config_dir, config_path, workspace};
pub use setups::{FIG7_SETUP, fig7_plane, fig7_setup, fig7_setup_path, fig7_tool_at, task_plane};
pub use tasks::{FIG7_TASK, FIG7_TASK_TOML, fig7_task_path};
