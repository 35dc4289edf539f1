//! [`ConfigError`]: everything that can go wrong while reading, parsing or validating a config.

use std::path::{Path, PathBuf};

/// Why a config file or string could not be turned into a valid config.
///
/// Display messages name the file and, for parse errors, the 1-based line and column; for
/// validation errors the dotted field path (`executor.force.translation.stiffness_n_per_m`) and
/// the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The text is not valid TOML, or does not match the schema (unknown field, wrong type,
    /// missing required field).
    #[error("{}:{}:{}: {message}", path.display(), display_pos(*line), display_pos(*column))]
    Parse {
        /// The file being parsed (`<string>` for text parsed from memory).
        path: PathBuf,
        /// 1-based line of the error, when the TOML parser reports a position.
        line: Option<usize>,
        /// 1-based column (in characters) of the error, when the TOML parser reports a position.
        column: Option<usize>,
        /// The TOML parser's message, e.g. "unknown field `stifness_n_per_m`, expected one of …".
        message: String,
    },
    /// The file parsed but a value breaks a rule.
    #[error("invalid `{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the offending field, e.g. `limits.workspace_min_m[2]`.
        field: String,
        /// The offending value, formatted for humans.
        value: String,
        /// The rule that the value breaks, in lower case.
        reason: String,
    },
}

/// The path used in [`ConfigError::Parse`] for text that did not come from a file.
pub const IN_MEMORY_PATH: &str = "<string>";

fn display_pos(pos: Option<usize>) -> String {
    pos.map_or_else(|| "?".to_owned(), |p| p.to_string())
}

impl ConfigError {
    /// Builds an [`ConfigError::Invalid`] from anything displayable.
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// Converts a TOML deserialization error on `text` (read from `path`) into
    /// [`ConfigError::Parse`], turning the byte span into a 1-based line and column.
    pub(crate) fn from_toml(path: &Path, text: &str, err: &toml::de::Error) -> Self {
        let (line, column) = match err.span() {
            Some(span) => {
                let (l, c) = line_column(text, span.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        Self::Parse {
            path: path.to_path_buf(),
            line,
            column,
            message: err.message().trim_end().to_owned(),
        }
    }
}

/// 1-based line and column (in characters) of byte offset `offset` in `text`: where a TOML
/// parse error points (also used by sg-task's task files).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    // Back off to a char boundary so slicing never panics.
    let offset = (0..=offset)
        .rev()
        .find(|&o| text.is_char_boundary(o))
        .unwrap_or(0);
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::line_column;

    #[test]
    fn line_column_is_one_based() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        // 'é' is two bytes; the '=' after "bé " is the 4th character of line 2.
        assert_eq!(line_column(text, 10), (2, 4));
        assert_eq!(line_column(text, 1000), (3, 1));
    }
}
