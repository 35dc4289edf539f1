//! The shipped Fig. 7 task (`config/tasks/finger-block-pivot.toml`): one copy of its text for
//! the tests that parse it in memory, and its path for those that hand it to a process.

use std::path::PathBuf;

use crate::paths::workspace;

/// The Fig. 7 task (a point finger pivots the 10 cm block about its left corner to 0.3 rad,
/// mode "sff"), relative to the repository root.
pub const FIG7_TASK: &str = "config/tasks/finger-block-pivot.toml";

/// The text of [`FIG7_TASK`], as shipped (parse it with `sg_task::Task::from_toml_str`).
pub const FIG7_TASK_TOML: &str = include_str!("../../../config/tasks/finger-block-pivot.toml");

/// [`FIG7_TASK`], absolute.
pub fn fig7_task_path() -> PathBuf {
    workspace().join(FIG7_TASK)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_is_the_shipped_file() {
        let on_disk = std::fs::read_to_string(fig7_task_path()).expect("the shipped task");
        assert_eq!(FIG7_TASK_TOML, on_disk);
        assert!(FIG7_TASK_TOML.contains("[object]") && FIG7_TASK_TOML.contains("[[stages]]"));
    }
}
