//! Contact modes: one letter per contact (`ALGORITHMS.md` §2.4).

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

/// What one contact does, as the velocity of the object relative to the other body there.
///
/// The discriminant is the authors' integer code; patterns sort lexicographically by it, which
/// is the order of the authors' mode lists (§3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum ContactMode {
    /// `s`: separating, the normal velocity is positive.
    Separating = 0,
    /// `f`: fixed (sticking), zero relative velocity.
    Fixed = 1,
    /// `r`: sliding to the right, along the normal rotated by −90°.
    SlidingRight = 2,
    /// `l`: sliding to the left, along the normal rotated by +90°.
    SlidingLeft = 3,
}

impl ContactMode {
    /// All four letters in code order.
    pub const ALL: [ContactMode; 4] = [
        ContactMode::Separating,
        ContactMode::Fixed,
        ContactMode::SlidingRight,
        ContactMode::SlidingLeft,
    ];

    /// The mode's letter: `s`, `f`, `r` or `l`.
    pub fn letter(self) -> char {
        match self {
            ContactMode::Separating => 's',
            ContactMode::Fixed => 'f',
            ContactMode::SlidingRight => 'r',
            ContactMode::SlidingLeft => 'l',
        }
    }

    /// The mode of a letter, if it is one of `s`, `f`, `r`, `l`.
    pub fn from_letter(letter: char) -> Option<Self> {
        match letter {
            's' => Some(ContactMode::Separating),
            'f' => Some(ContactMode::Fixed),
            'r' => Some(ContactMode::SlidingRight),
            'l' => Some(ContactMode::SlidingLeft),
            _ => None,
        }
    }
}

/// A contact mode of a set of contacts: one [`ContactMode`] per contact. For a shared grasp the
/// environment contacts come first, then the hand contacts (e.g. `"sfff"`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Mode(pub Vec<ContactMode>);

impl Mode {
    /// The same letter for `n` contacts.
    pub fn uniform(letter: ContactMode, n: usize) -> Self {
        Mode(vec![letter; n])
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether the mode covers no contact.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The letters of contacts `range` as a mode of their own.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Mode {
        Mode(self.0[range].to_vec())
    }

    /// `self` followed by `other` (environment part, then hand part).
    pub fn concat(&self, other: &Mode) -> Mode {
        Mode(self.0.iter().chain(&other.0).copied().collect())
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.iter().try_for_each(|m| write!(f, "{}", m.letter()))
    }
}

/// A mode string with a letter other than `s`, `f`, `r`, `l`.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("mode {mode:?}: letter {letter:?} at position {index} is not one of s, f, r, l")]
pub struct ModeParseError {
    /// The whole string.
    pub mode: String,
    /// The offending character.
    pub letter: char,
    /// Its 0-based position.
    pub index: usize,
}

impl FromStr for Mode {
    type Err = ModeParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.chars()
            .enumerate()
            .map(|(index, letter)| {
                ContactMode::from_letter(letter).ok_or_else(|| ModeParseError {
                    mode: s.to_owned(),
                    letter,
                    index,
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Mode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_its_letters() {
        let mode: Mode = "sfrl".parse().expect("valid letters");
        assert_eq!(
            mode.0,
            vec![
                ContactMode::Separating,
                ContactMode::Fixed,
                ContactMode::SlidingRight,
                ContactMode::SlidingLeft
            ]
        );
        assert_eq!(mode.to_string(), "sfrl");
    }

    #[test]
    fn rejects_other_letters_and_names_them() {
        let err = "sfxf".parse::<Mode>().expect_err("x is not a mode letter");
        assert_eq!((err.letter, err.index), ('x', 2));
    }

    #[test]
    fn sorts_in_the_authors_code_order() {
        let mut modes: Vec<Mode> = ["ll", "sf", "rs", "fs", "sl"]
            .iter()
            .map(|s| s.parse().expect("valid"))
            .collect();
        modes.sort();
        let letters: Vec<String> = modes.iter().map(Mode::to_string).collect();
        assert_eq!(letters, ["sf", "sl", "fs", "rs", "ll"]);
    }
}
