//! The repository root and the shipped config files, from this crate's own manifest
//! directory (`common/test-kit`, two levels below the root), so they hold from any crate.

use std::path::{Path, PathBuf};

/// The repository (workspace) root: config paths relative to it are what the binaries take
/// from a test whose working directory is the root.
///
/// # Panics
///
/// Never in this repository: the test-kit lives two levels below the root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("common/test-kit is two levels below the workspace root")
        .to_path_buf()
}

/// The shipped config folder, `config/` under the root.
pub fn config_dir() -> PathBuf {
    workspace().join("config")
}

/// A shipped config file, `rel` relative to `config/` (e.g. `"tasks/finger-block-pivot.toml"`).
pub fn config_path(rel: impl AsRef<Path>) -> PathBuf {
    config_dir().join(rel)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_holds_the_workspace_manifest_and_the_config_folder() {
        assert!(workspace().join("Cargo.toml").is_file());
        assert!(config_dir().is_dir());
        assert_eq!(
            config_path("sim-finger-block.toml"),
            workspace().join("config/sim-finger-block.toml")
        );
    }
}
