//! Small validation helpers shared by the config sections: each names the dotted field path in
//! the [`ConfigError`] it returns.

use crate::ConfigError;

/// Tolerance on unit length and orthogonality of the task-plane axes (dimensionless).
pub const AXIS_TOLERANCE: f64 = 1e-6;

/// Tolerance on a polygon's cross products (m²): a turn whose cross product is within this of
/// zero counts as collinear (a degenerate vertex).
pub const POLYGON_CROSS_TOLERANCE_M2: f64 = 1e-12;

/// Shortest allowed segment (m): environment segments and palms shorter than this are degenerate.
pub const MIN_SEGMENT_LENGTH_M: f64 = 1e-6;

/// Checks that `value` is finite.
pub(crate) fn finite(field: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            "must be a finite number",
        ))
    }
}

/// Checks that every component of `values` is finite, naming the component as `field[i]`.
pub(crate) fn finite_all(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        finite(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            "must be greater than zero",
        ))
    }
}

/// Checks that every component of `values` is finite and strictly positive.
pub(crate) fn positive_all(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        positive(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, value, "must not be negative"))
    }
}

/// Checks that `value` is finite and at least `min` (`what` describes `min` in the message).
pub(crate) fn at_least(field: &str, value: f64, min: f64, what: &str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value >= min {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            format!("must be at least {what} ({min})"),
        ))
    }
}

/// Checks that `value` is finite and at most `max` (`what` describes `max` in the message).
pub(crate) fn at_most(field: &str, value: f64, max: f64, what: &str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value <= max {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            format!("must not exceed {what} ({max})"),
        ))
    }
}

/// Checks that a 3-vector is finite and has unit length within [`AXIS_TOLERANCE`].
pub(crate) fn unit3(field: &str, v: [f64; 3]) -> Result<(), ConfigError> {
    finite_all(field, &v)?;
    let norm = dot3(v, v).sqrt();
    if (norm - 1.0).abs() <= AXIS_TOLERANCE {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("{v:?}"),
            format!("must be a unit vector within {AXIS_TOLERANCE} (its length is {norm})"),
        ))
    }
}

/// Dot product of two 3-vectors.
pub(crate) fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product of two 3-vectors.
pub(crate) fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// z component of the cross product of two planar vectors (m² for vectors in m).
pub(crate) fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Difference `b - a` of two planar points.
pub(crate) fn sub2(b: [f64; 2], a: [f64; 2]) -> [f64; 2] {
    [b[0] - a[0], b[1] - a[1]]
}

/// Checks a planar segment: finite endpoints at least [`MIN_SEGMENT_LENGTH_M`] apart.
pub(crate) fn segment(
    start_field: &str,
    start: [f64; 2],
    end_field: &str,
    end: [f64; 2],
) -> Result<(), ConfigError> {
    finite_all(start_field, &start)?;
    finite_all(end_field, &end)?;
    let d = sub2(end, start);
    let length = d[0].hypot(d[1]);
    if length >= MIN_SEGMENT_LENGTH_M {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            end_field,
            format!("{end:?}"),
            format!(
                "segment from {start_field} {start:?} is degenerate (length {length} m, \
                 at least {MIN_SEGMENT_LENGTH_M} m)"
            ),
        ))
    }
}

/// Checks that `s` is a usable iceoryx2 prefix: 1 to 32 characters from `[A-Za-z0-9_.-]`.
pub(crate) fn file_name_prefix(field: &str, s: &str) -> Result<(), ConfigError> {
    const MAX_LEN: usize = 32;
    let ok_chars = s
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !s.is_empty() && s.len() <= MAX_LEN && ok_chars {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            format!("{s:?}"),
            format!("must be 1 to {MAX_LEN} characters from [A-Za-z0-9_.-]"),
        ))
    }
}
