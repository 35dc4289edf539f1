//! The `sg` command's library half: each subcommand builds a serializable report from library
//! results, so the reports are unit-tested without spawning the binary.
//!
//! The offline tools of a researcher: `sg modes`, `sg plan`, `sg optimize`, `sg sweep` (and
//! `sg plot`); and the runtime: `sg launch` (starts and supervises the process set of a robot
//! setup), `sg action publish` (a fixed HFVC action for the servo half) and
//! `sg executor arm|disarm`.

pub mod action;
pub mod chart;
pub mod cone_plot;
pub mod launch;
pub mod mode_arg;
pub mod modes;
pub mod named;
pub mod optimize;
pub mod plan;
pub mod publish;
pub mod scene_file;
pub mod sweep;
