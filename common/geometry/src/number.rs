//! Numbers as error messages echo them: short, whatever their magnitude.
//!
//! Rust's `{}` prints an `f64` in full positional notation, so `1e308` becomes a 309-digit
//! number and `5e-324` a 326-character one. Every error that shows a value a user wrote (a
//! config field, a scene number, a command-line flag) formats it with [`compact`], so the
//! message stays readable and shows the number the way it was most likely typed.

/// Magnitudes from this up to [`POSITIONAL_MAX`] print positionally (`0.0001`, `2.5`, `1500`).
const POSITIONAL_MIN: f64 = 1e-4;

/// Magnitudes below this print positionally; from it on, in exponent form (`1e16`).
const POSITIONAL_MAX: f64 = 1e16;

/// `x` in the shortest form that reads back as the same `f64`: positional for magnitudes in
/// [1e-4, 1e16) and for zero (`0.15`, `-3`, `0`), exponent form otherwise (`1e308`, `5e-324`,
/// `-1.5e-7`); `NaN`, `inf` and `-inf` as Rust spells them.
#[must_use]
pub fn compact(x: f64) -> String {
    let magnitude = x.abs();
    if !x.is_finite() || x == 0.0 || (POSITIONAL_MIN..POSITIONAL_MAX).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `values` as `[a, b, …]`, each number by [`compact`].
#[must_use]
pub fn compact_list(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().copied().map(compact).collect();
    format!("[{}]", parts.join(", "))
}

/// `message` with every number quoted in backticks re-printed by [`compact`], for messages
/// written by parsers (serde's ``invalid type: floating point `1000…0.0`, expected u64``) that
/// echo a number in full; everything else is kept as it is.
#[must_use]
pub fn compact_quoted_numbers(message: &str) -> String {
    message
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            let quoted = i % 2 == 1;
            match part.parse::<f64>() {
                Ok(x) if quoted && part.len() > compact(x).len() => compact(x),
                _ => part.to_owned(),
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_tiny_numbers_use_the_exponent_form() {
        assert_eq!(compact(1e308), "1e308");
        assert_eq!(compact(-1e308), "-1e308");
        assert_eq!(compact(5e-324), "5e-324");
        assert_eq!(compact(9.2e18), "9.2e18");
        assert_eq!(compact(1.5e-7), "1.5e-7");
        assert_eq!(compact(f64::MAX), "1.7976931348623157e308");
    }

    #[test]
    fn ordinary_numbers_stay_positional() {
        assert_eq!(compact(0.15), "0.15");
        assert_eq!(compact(-3.0), "-3");
        assert_eq!(compact(0.0), "0");
        assert_eq!(compact(1e-4), "0.0001");
        assert_eq!(compact(1234567.5), "1234567.5");
        assert_eq!(compact(f64::NAN), "NaN");
        assert_eq!(compact(f64::NEG_INFINITY), "-inf");
        assert_eq!(compact_list(&[0.0, 1e308]), "[0, 1e308]");
        assert_eq!(compact_list(&[]), "[]");
    }

    #[test]
    fn parser_messages_get_their_quoted_numbers_compacted() {
        let long = format!("{}", 1e308);
        let message = format!("invalid type: floating point `{long}.0`, expected u64");
        assert_eq!(
            compact_quoted_numbers(&message),
            "invalid type: floating point `1e308`, expected u64"
        );
        let kept = "unknown field `mu_hand`, expected `mu` or `p`; integer `3`";
        assert_eq!(compact_quoted_numbers(kept), kept);
        assert_eq!(compact_quoted_numbers("`0.15`"), "`0.15`");
    }

    #[test]
    fn every_form_reads_back_exactly() {
        for x in [1e308, 5e-324, 0.15, -2.5e-9, 123.456, 1e16, 9.999e15] {
            assert_eq!(compact(x).parse::<f64>(), Ok(x), "{x}");
        }
    }
}
