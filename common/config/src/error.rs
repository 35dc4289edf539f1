//! [`ConfigError`]: everything that can go wrong while reading, parsing or validating a config.

use std::path::{Path, PathBuf};

/// Why a config file or string could not be turned into a valid config.
///
/// Display messages name the file (`config/worlds/cube-palm.toml: invalid …`) and, for parse
/// errors, the 1-based line and column; for validation errors the dotted field path
/// (`executor.force.translation.stiffness_n_per_m`) and the offending value. Only a struct
/// validated in memory (`SimWorld::validate` on a value built in code) has no file to name.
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
    #[error("{}{}: {message}", path.display(), display_position(*line, *column))]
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
    #[error("{}invalid `{field}` = {value}: {reason}", file_prefix(path.as_deref()))]
    Invalid {
        /// The file the value came from ([`IN_MEMORY_PATH`] for text parsed from memory);
        /// `None` only for a struct validated in memory, which has no file.
        path: Option<PathBuf>,
        /// Dotted path of the offending field, e.g. `limits.workspace_min_m[2]`.
        field: String,
        /// The offending value, formatted for humans (numbers by [`sg_geometry::compact`]).
        value: String,
        /// The rule that the value breaks, in lower case.
        reason: String,
    },
}

/// The path used in [`ConfigError::Parse`] for text that did not come from a file.
pub const IN_MEMORY_PATH: &str = "<string>";

/// `":LINE:COLUMN"` after a file name, or nothing when the parser gave no position (never a
/// `?` in its place).
pub fn display_position(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// `"<path>: "`, or nothing for a value validated in memory.
fn file_prefix(path: Option<&Path>) -> String {
    path.map_or_else(String::new, |p| format!("{}: ", p.display()))
}

/// A value as a validation error echoes it: numbers compactly ([`sg_geometry::compact`], so
/// `1e308` is not printed as 309 digits), text as given. Every value that reaches
/// [`ConfigError::Invalid`] goes through this, whatever its type.
pub(crate) trait Echo {
    fn echo(&self) -> String;
}

impl Echo for f64 {
    fn echo(&self) -> String {
        sg_geometry::compact(*self)
    }
}

impl<const N: usize> Echo for [f64; N] {
    fn echo(&self) -> String {
        sg_geometry::compact_list(self)
    }
}

impl Echo for [[f64; 2]] {
    fn echo(&self) -> String {
        let points: Vec<String> = self.iter().map(|p| sg_geometry::compact_list(p)).collect();
        format!("[{}]", points.join(", "))
    }
}

impl Echo for str {
    fn echo(&self) -> String {
        self.to_owned()
    }
}

impl Echo for String {
    fn echo(&self) -> String {
        self.clone()
    }
}

impl Echo for toml::Value {
    fn echo(&self) -> String {
        match self {
            toml::Value::Float(x) => x.echo(),
            other => other.to_string(),
        }
    }
}

macro_rules! echo_by_display {
    ($($t:ty),*) => {$(
        impl Echo for $t {
            fn echo(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
echo_by_display!(bool, i32, i64, u8, u16, u32, u64, usize);

impl<T: Echo + ?Sized> Echo for &T {
    fn echo(&self) -> String {
        (**self).echo()
    }
}

impl ConfigError {
    /// Builds a [`ConfigError::Invalid`] without a file (validation labels it with
    /// [`ConfigError::in_file`] once the file is known); the value is echoed by [`Echo`].
    pub(crate) fn invalid(
        field: impl Into<String>,
        value: impl Echo,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            path: None,
            field: field.into(),
            value: value.echo(),
            reason: reason.into(),
        }
    }

    /// This error labelled with the file it is about: a [`ConfigError::Invalid`] without a
    /// file gets `path`; every other error, and one that already names its file (say, the
    /// world file of a setup), is returned as it is.
    #[must_use]
    pub fn in_file(self, path: &Path) -> Self {
        match self {
            Self::Invalid {
                path: None,
                field,
                value,
                reason,
            } => Self::Invalid {
                path: Some(path.to_path_buf()),
                field,
                value,
                reason,
            },
            other => other,
        }
    }

    /// The file the error is about, when known.
    #[must_use]
    pub fn path(&self) -> Option<&Path> {
        match self {
            Self::Io { path, .. } | Self::Parse { path, .. } => Some(path),
            Self::Invalid { path, .. } => path.as_deref(),
        }
    }

    /// The dotted path of the offending field of a validation error (`None` for the others).
    #[must_use]
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid { field, .. } => Some(field),
            Self::Io { .. } | Self::Parse { .. } => None,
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
            message: sg_geometry::compact_quoted_numbers(err.message().trim_end()),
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
    use super::{ConfigError, display_position, line_column};

    #[test]
    fn a_parse_error_without_a_position_prints_no_question_marks() {
        assert_eq!(display_position(Some(3), Some(7)), ":3:7");
        assert_eq!(display_position(None, None), "");
        let err = ConfigError::Parse {
            path: "w.toml".into(),
            line: None,
            column: None,
            message: "missing field `object`".to_owned(),
        };
        assert_eq!(err.to_string(), "w.toml: missing field `object`");
    }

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
