//! Reading a scene file with an error message that names the file and the problem.

use std::path::{Path, PathBuf};

use sg_mechanics::{Scene, SceneError};
use thiserror::Error;

/// A scene file that could not be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file was read but is not a valid scene. A parse error reads like a compiler's,
    /// `FILE:LINE:COLUMN: field: message`; a broken rule `FILE: field: message`.
    #[error("{}", located(path, source))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: SceneError,
    },
}

/// `path` in front of `source`, joined to a parse error's position as `FILE:LINE:COLUMN:`.
fn located(path: &Path, source: &SceneError) -> String {
    match source {
        SceneError::Parse {
            path: field,
            line,
            column,
            message,
        } => {
            let field = field
                .as_ref()
                .map_or_else(String::new, |f| format!("{f}: "));
            format!("{}:{line}:{column}: {field}{message}", path.display())
        }
        other => format!("{}: {other}", path.display()),
    }
}

/// Reads and validates a scene file.
///
/// # Errors
/// [`SceneFileError`] naming the file and the problem.
pub fn load_scene(path: &Path) -> Result<Scene, SceneFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneFileError::Read {
        path: path.to_owned(),
        source,
    })?;
    Scene::from_json(&text).map_err(|source| SceneFileError::Invalid {
        path: path.to_owned(),
        source,
    })
}

/// A scene shipped in `config/scenes/` (the unit tests' fixture; one loader for every module).
#[cfg(test)]
pub(crate) fn shipped_scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/scenes")
        .join(name);
    load_scene(&path).expect("the shipped scene loads")
}
