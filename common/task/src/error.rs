//! [`TaskError`]: everything that can go wrong while reading, parsing or validating a task file.

use sg_config::{ConfigError, display_position, line_column};
use std::path::{Path, PathBuf};

/// The path used in errors for text that did not come from a file.
pub const IN_MEMORY_PATH: &str = "<string>";

/// Why a task file or string could not be turned into a valid [`crate::Task`].
///
/// Parse errors name the file, the 1-based line and column and (when serde knows it) the dotted
/// path of the field; validation errors name the dotted field path (`stages[1].goal`,
/// `object.vertices_m[2]`) and the offending value.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The text is not valid TOML, or does not match the schema (unknown field, wrong type,
    /// missing required field, wrong `kind`).
    #[error("{}{}: {field}: {message}", path.display(), display_position(*line, *column))]
    Parse {
        /// The file being parsed ([`IN_MEMORY_PATH`] for text parsed from memory).
        path: PathBuf,
        /// 1-based line of the error, when the TOML parser reports a position.
        line: Option<usize>,
        /// 1-based column (in characters) of the error, when the parser reports a position.
        column: Option<usize>,
        /// Dotted path of the field where parsing failed (`.` for the top level).
        field: String,
        /// The parser's message, e.g. "unknown field `goall`, expected one of …".
        message: String,
    },
    /// A setup's task and world describe different bodies: a task's geometry sections
    /// (`[object]`, `[[environment]]`, `[friction]`, `[hand.shape]`) must be the simulator
    /// world's, or the planner plans for a world the simulator does not run
    /// ([`crate::check_world_matches_task`]).
    #[error(
        "{} and {} disagree on `{field}`: the task has {task_value}, the world {world_value} \
         (a task's [object], [[environment]], [friction] and [hand.shape] must be its world's)",
        task_path.display(),
        world_path.display()
    )]
    WorldMismatch {
        /// The task file.
        task_path: PathBuf,
        /// The world file.
        world_path: PathBuf,
        /// Dotted path of the first field that differs, the same in both files.
        field: String,
        /// The task's value, formatted for humans.
        task_value: String,
        /// The world's value, formatted for humans.
        world_value: String,
    },
    /// The file parsed but a value breaks a rule.
    #[error("{}: invalid `{field}` = {value}: {reason}", path.display())]
    Invalid {
        /// The file ([`IN_MEMORY_PATH`] for text parsed from memory).
        path: PathBuf,
        /// Dotted path of the offending field, e.g. `stages[0].replan_period_s`.
        field: String,
        /// The offending value, formatted for humans.
        value: String,
        /// The rule that the value breaks, in lower case.
        reason: String,
    },
}

/// A rule broken by one field, before the file it came from is known ([`TaskError::Invalid`]
/// without the path).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Invalid {
    pub(crate) field: String,
    pub(crate) value: String,
    pub(crate) reason: String,
}

impl Invalid {
    /// A broken rule; `value` is text, so a number reaches it through
    /// [`sg_geometry::compact`] (the messages echo `1e308`, not 309 digits).
    pub(crate) fn new(
        field: impl Into<String>,
        value: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    pub(crate) fn in_file(self, path: &Path) -> TaskError {
        TaskError::Invalid {
            path: path.to_path_buf(),
            field: self.field,
            value: self.value,
            reason: self.reason,
        }
    }
}

/// A rule of sg-config's shared checks ([`sg_config::check`], the simulator world's
/// validation) broken by a task field: the same field path, value and reason.
impl From<ConfigError> for Invalid {
    fn from(error: ConfigError) -> Self {
        match error {
            ConfigError::Invalid {
                field,
                value,
                reason,
                ..
            } => Self {
                field,
                value,
                reason,
            },
            // The checks only build `Invalid`; anything else is still reported, at the top.
            other => Self::new(".", "", other.to_string()),
        }
    }
}

impl TaskError {
    /// Converts a deserialization error on `text` (read from `path`) into [`TaskError::Parse`],
    /// turning the byte span into a 1-based line and column.
    pub(crate) fn from_toml(path: &Path, text: &str, field: String, err: &toml::de::Error) -> Self {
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
            field,
            message: sg_geometry::compact_quoted_numbers(err.message().trim_end()),
        }
    }

    /// The dotted field path of a parse, validation or mismatch error (`None` for I/O
    /// errors).
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Io { .. } => None,
            Self::Parse { field, .. }
            | Self::Invalid { field, .. }
            | Self::WorldMismatch { field, .. } => Some(field),
        }
    }
}
