//! The `--mode` argument of `sg plan`, `sg plot`, `sg optimize` and `sg sweep`: letters, and one
//! per contact of the scene.

use std::path::{Path, PathBuf};

use sg_mechanics::mode::ModeParseError;
use sg_mechanics::{Mode, Scene};
use thiserror::Error;

/// A `--mode` that does not fit the scene.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ModeArgError {
    /// A letter that is not one of s, f, r, l.
    #[error("{}: {source}", path.display())]
    Letters {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        source: ModeParseError,
    },
    /// Not one letter per contact.
    #[error(
        "{}: mode {mode:?} has {len} letters but the scene has {contacts} contacts",
        path.display()
    )]
    Length {
        /// The scene file.
        path: PathBuf,
        /// The mode.
        mode: String,
        /// Its number of letters.
        len: usize,
        /// Contacts of the scene.
        contacts: usize,
    },
}

/// Parses `text` as a mode of `scene` (read from `path`, which the errors name).
///
/// # Errors
/// [`ModeArgError`].
pub fn parse_mode(path: &Path, scene: &Scene, text: &str) -> Result<Mode, ModeArgError> {
    let mode: Mode = text.parse().map_err(|source| ModeArgError::Letters {
        path: path.to_owned(),
        source,
    })?;
    if mode.len() != scene.contact_count() {
        return Err(ModeArgError::Length {
            path: path.to_owned(),
            mode: text.to_owned(),
            len: mode.len(),
            contacts: scene.contact_count(),
        });
    }
    Ok(mode)
}
