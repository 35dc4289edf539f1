//! Shared checks behind the payloads' `validate()`.

use crate::{MsgError, QUATERNION_NORM_TOL, R_A_MIN_ABS_DET, R_A_ORTHONORMAL_TOL};

pub(crate) fn finite(field: &'static str, values: &[f64]) -> Result<(), MsgError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(MsgError::NotFinite { field, index }),
        None => Ok(()),
    }
}

pub(crate) fn finite_matrix(field: &'static str, m: &[[f64; 3]; 3]) -> Result<(), MsgError> {
    finite(field, m.as_flattened())
}

pub(crate) fn unit_quaternion(field: &'static str, q: &[f64; 4]) -> Result<(), MsgError> {
    finite(field, q)?;
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOL {
        return Err(MsgError::QuaternionNotUnit { field, norm });
    }
    Ok(())
}

pub(crate) fn code<T: TryFrom<u8>>(field: &'static str, value: u8) -> Result<T, MsgError> {
    T::try_from(value).map_err(|_| MsgError::InvalidCode {
        field,
        value: u16::from(value),
    })
}

pub(crate) fn non_negative(field: &'static str, values: &[f64]) -> Result<(), MsgError> {
    match values.iter().position(|v| *v < 0.0) {
        Some(index) => Err(MsgError::Negative {
            field,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

pub(crate) fn unused_zero(
    field: &'static str,
    values: &[f64],
    used: usize,
) -> Result<(), MsgError> {
    match values.iter().skip(used).position(|v| *v != 0.0) {
        Some(offset) => Err(MsgError::UnusedNotZero {
            field,
            index: used + offset,
        }),
        None => Ok(()),
    }
}

pub(crate) fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Invertible first (so a singular matrix reports `Singular`), then orthonormal.
pub(crate) fn orthonormal(field: &'static str, m: &[[f64; 3]; 3]) -> Result<(), MsgError> {
    let det = det3(m);
    if det.abs() <= R_A_MIN_ABS_DET {
        return Err(MsgError::Singular { field, det });
    }
    let mut max_deviation: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            let target = if i == j { 1.0 } else { 0.0 };
            max_deviation = max_deviation.max((dot - target).abs());
        }
    }
    if max_deviation > R_A_ORTHONORMAL_TOL {
        return Err(MsgError::NotOrthonormal {
            field,
            max_deviation,
        });
    }
    Ok(())
}

pub(crate) fn stats_ordered(
    field: &'static str,
    p50: u64,
    p99: u64,
    max: u64,
) -> Result<(), MsgError> {
    if p50 <= p99 && p99 <= max {
        Ok(())
    } else {
        Err(MsgError::StatsNotOrdered { field })
    }
}
