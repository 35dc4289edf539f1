//! The `sg` command's library half: each subcommand builds a serializable report from library
//! results, so the reports are unit-tested without spawning the binary.
//!
//! Today: `sg modes`. The process launcher (`sg launch`) joins later.

pub mod modes;
pub mod scene_file;
