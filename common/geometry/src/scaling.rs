//! The characteristic length `L` of the paper's scaled coordinates (ALGORITHMS.md §1.1, §4):
//! twists `[v_x, v_y, L·ω]` and wrenches `[f_x, f_y, τ/L]`, so that translation and rotation
//! weigh alike in Φ_g, the HFVC and the executor's admittance.
//!
//! `L` is the size of the object (a few cm in the paper). Far outside the range below the
//! scaled rows mix metres with nanometres or kilometres: cones and margins lose every digit to
//! rounding (`L = 5e-324` makes the all-fixed cone's generators infinite). Every input that
//! carries an `L` (a scene file, a task, an `HfvcAction`) is checked against this one range.

/// Smallest accepted characteristic length (m): 1 mm.
pub const MIN_CHARACTERISTIC_LENGTH_M: f64 = 1e-3;
/// Largest accepted characteristic length (m): 10 m.
pub const MAX_CHARACTERISTIC_LENGTH_M: f64 = 10.0;

/// Whether `length_m` is a usable characteristic length: finite and within
/// [`MIN_CHARACTERISTIC_LENGTH_M`, `MAX_CHARACTERISTIC_LENGTH_M`].
#[must_use]
pub fn is_sane_characteristic_length(length_m: f64) -> bool {
    (MIN_CHARACTERISTIC_LENGTH_M..=MAX_CHARACTERISTIC_LENGTH_M).contains(&length_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_range_is_closed_and_rejects_non_finite_lengths() {
        assert!(is_sane_characteristic_length(1e-3));
        assert!(is_sane_characteristic_length(0.15));
        assert!(is_sane_characteristic_length(10.0));
        assert!(!is_sane_characteristic_length(9.99e-4));
        assert!(!is_sane_characteristic_length(10.000001));
        assert!(!is_sane_characteristic_length(5e-324));
        assert!(!is_sane_characteristic_length(f64::NAN));
        assert!(!is_sane_characteristic_length(f64::INFINITY));
    }
}
