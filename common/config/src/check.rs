//! Small validation helpers shared by the config sections: each names the dotted field path in
//! the [`ConfigError`] it returns and echoes numbers compactly ([`sg_geometry::compact`]).
//!
//! Public so that files with the same kinds of fields (sg-task's tasks) check them with the
//! same rules and the same words; their errors come without a file, which the caller adds
//! ([`ConfigError::in_file`]).

use sg_geometry::bounds::{MAX_COORDINATE_M, MAX_FRICTION_COEFFICIENT};
use sg_geometry::{compact, compact_list};

use crate::ConfigError;

/// Tolerance on unit length and orthogonality of the task-plane axes (dimensionless).
pub const AXIS_TOLERANCE: f64 = 1e-6;

/// Tolerance on a polygon's cross products (m²): a turn whose cross product is within this of
/// zero counts as collinear (a degenerate vertex).
pub const POLYGON_CROSS_TOLERANCE_M2: f64 = 1e-12;

/// Shortest allowed segment (m): environment segments and palms shorter than this are degenerate.
pub const MIN_SEGMENT_LENGTH_M: f64 = 1e-6;

/// Checks that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<(), ConfigError> {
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
pub fn finite_all(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        finite(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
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
pub fn positive_all(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        positive(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(field: &str, value: f64) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, value, "must not be negative"))
    }
}

/// Checks that `value` is finite and at least `min` (`what` describes `min` in the message).
pub fn at_least(field: &str, value: f64, min: f64, what: &str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value >= min {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            format!("must be at least {what} ({})", compact(min)),
        ))
    }
}

/// Checks that `value` is finite and at most `max` (`what` describes `max` in the message).
pub fn at_most(field: &str, value: f64, max: f64, what: &str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value <= max {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            format!("must not exceed {what} ({})", compact(max)),
        ))
    }
}

/// Checks that `value` is finite and within ±`max` (`what` describes `max` in the message).
pub fn magnitude_at_most(field: &str, value: f64, max: f64, what: &str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if value.abs() <= max {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            value,
            format!("must lie within ±{} ({what})", compact(max)),
        ))
    }
}

/// Checks a coordinate of a point or pose (m): finite and within
/// ±[`MAX_COORDINATE_M`], the workspace bound.
pub fn coordinate(field: &str, value: f64) -> Result<(), ConfigError> {
    magnitude_at_most(field, value, MAX_COORDINATE_M, "m, the workspace bound")
}

/// Checks every component of a point with [`coordinate`], naming it as `field[i]`.
pub fn point(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, &v) in values.iter().enumerate() {
        coordinate(&format!("{field}[{i}]"), v)?;
    }
    Ok(())
}

/// Checks a Coulomb friction coefficient: finite, ≥ 0 and at most
/// [`MAX_FRICTION_COEFFICIENT`].
pub fn friction(field: &str, mu: f64) -> Result<(), ConfigError> {
    non_negative(field, mu)?;
    at_most(
        field,
        mu,
        MAX_FRICTION_COEFFICIENT,
        "the largest sane friction coefficient",
    )
}

/// Checks that a 3-vector is finite and has unit length within [`AXIS_TOLERANCE`].
pub fn unit3(field: &str, v: [f64; 3]) -> Result<(), ConfigError> {
    finite_all(field, &v)?;
    let norm = dot3(v, v).sqrt();
    if (norm - 1.0).abs() <= AXIS_TOLERANCE {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            field,
            v,
            format!(
                "must be a unit vector within {AXIS_TOLERANCE} (its length is {})",
                compact(norm)
            ),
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

/// Checks a planar segment: endpoints inside the workspace bound ([`point`]) and at least
/// [`MIN_SEGMENT_LENGTH_M`] apart.
pub fn segment(
    start_field: &str,
    start: [f64; 2],
    end_field: &str,
    end: [f64; 2],
) -> Result<(), ConfigError> {
    point(start_field, &start)?;
    point(end_field, &end)?;
    let d = sub2(end, start);
    let length = d[0].hypot(d[1]);
    if length >= MIN_SEGMENT_LENGTH_M {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            end_field,
            end,
            format!(
                "segment from {start_field} {} is degenerate (length {} m, at least \
                 {MIN_SEGMENT_LENGTH_M} m)",
                compact_list(&start),
                compact(length)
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
