//! Validation errors.

/// A byte that is not the code of any variant of a wire enum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{value} is not a valid {enum_name} code")]
pub struct UnknownCode {
    /// Name of the enum type.
    pub enum_name: &'static str,
    /// The rejected byte.
    pub value: u8,
}

/// Why a payload failed `validate()`. Every variant names the offending field.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MsgError {
    /// A number is NaN or infinite.
    #[error("{field}[{index}] is not finite")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// Index into the field, flattened row-major for matrices (0 for a scalar).
        index: usize,
    },
    /// A quaternion's norm differs from 1 by more than [`crate::QUATERNION_NORM_TOL`].
    #[error("{field} is not a unit quaternion (norm {norm})")]
    QuaternionNotUnit {
        /// Field name.
        field: &'static str,
        /// The norm found.
        norm: f64,
    },
    /// An integer code is not a variant of its enum.
    #[error("{field} holds invalid code {value}")]
    InvalidCode {
        /// Field name.
        field: &'static str,
        /// The rejected code.
        value: u16,
    },
    /// The mode length is 0 (where a mode is required) or above [`crate::MAX_MODE_LEN`].
    #[error("{field} length {len} is out of range")]
    ModeLength {
        /// Field name.
        field: &'static str,
        /// The length found.
        len: u8,
    },
    /// A mode letter is not one of `s`, `f`, `l`, `r`.
    #[error("{field}[{index}] = {byte:#04x} is not a mode letter (s, f, l, r)")]
    ModeLetter {
        /// Field name.
        field: &'static str,
        /// Position of the letter.
        index: usize,
        /// The byte found.
        byte: u8,
    },
    /// A byte after the last mode letter is not zero.
    #[error("{field}[{index}] after the mode's end is not zero")]
    ModePadding {
        /// Field name.
        field: &'static str,
        /// Position of the byte.
        index: usize,
    },
    /// More set-points than the three planar axes.
    #[error("{field} has {len} set-points, more than the 3 planar axes")]
    SetPointCount {
        /// Field name.
        field: &'static str,
        /// The number given.
        len: usize,
    },
    /// `n_af + n_av != 3`.
    #[error("n_af ({n_af}) + n_av ({n_av}) must be 3")]
    AxisCount {
        /// Force-controlled axes.
        n_af: u8,
        /// Velocity-controlled axes.
        n_av: u8,
    },
    /// `n_av` is not in `1..=2`.
    #[error("n_av ({n_av}) must be 1 or 2")]
    VelocityAxisCount {
        /// Velocity-controlled axes.
        n_av: u8,
    },
    /// A matrix is singular (`|det| <= ` [`crate::R_A_MIN_ABS_DET`]).
    #[error("{field} is singular (det {det})")]
    Singular {
        /// Field name.
        field: &'static str,
        /// The determinant found.
        det: f64,
    },
    /// A matrix is not orthonormal within [`crate::R_A_ORTHONORMAL_TOL`].
    #[error("{field} is not orthonormal (max |R Rᵀ - I| entry {max_deviation})")]
    NotOrthonormal {
        /// Field name.
        field: &'static str,
        /// Largest absolute entry of `R Rᵀ - I`.
        max_deviation: f64,
    },
    /// A number that must be ≥ 0 is negative.
    #[error("{field}[{index}] = {value} is negative")]
    Negative {
        /// Field name.
        field: &'static str,
        /// Index into the field (0 for a scalar).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// An entry past the used length of a fixed array is not zero.
    #[error("{field}[{index}] is past the used length but not zero")]
    UnusedNotZero {
        /// Field name.
        field: &'static str,
        /// Position of the entry.
        index: usize,
    },
    /// A duration or count that must be positive is zero.
    #[error("{field} must be positive")]
    NotPositive {
        /// Field name.
        field: &'static str,
    },
    /// A number outside its sane range.
    #[error("{field} = {} is outside [{min}, {max}]", Compact(*value))]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value found.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// Statistics are not ordered `p50 <= p99 <= max`.
    #[error("{field}: p50 <= p99 <= max does not hold")]
    StatsNotOrdered {
        /// Field group name (e.g. `period`).
        field: &'static str,
    },
    /// The fault code disagrees with the state: non-zero exactly when the state is `Fault`.
    /// `fault_code` / `hold_reason` must be non-zero exactly in the `Fault` / `Holding` state.
    #[error("{field} {code} does not match state {state}")]
    CodeStateMismatch {
        /// `fault_code` or `hold_reason`.
        field: &'static str,
        /// The state code.
        state: u8,
        /// The code in the field.
        code: u8,
    },
}

/// A number for a message: plain for ordinary magnitudes, in exponent notation for huge or
/// tiny ones (1e308 would otherwise print as 309 digits).
struct Compact(f64);

impl std::fmt::Display for Compact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let magnitude = self.0.abs();
        if self.0 == 0.0 || !self.0.is_finite() || (1e-4..1e6).contains(&magnitude) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}
