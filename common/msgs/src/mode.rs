//! Contact-mode strings on the wire: a fixed `[u8; 16]` of ASCII letters plus a length.
//!
//! One letter per contact, environment contacts first, then hand contacts (e.g. `"ffsl"`), as in
//! the paper: `s` separating, `f` fixed (sticking), `l` / `r` sliding left / right. Bytes past the
//! length must be zero, so two equal modes are equal payloads.

use crate::MsgError;

/// Capacity of a mode on the wire (contacts per mode).
pub const MAX_MODE_LEN: usize = 16;

crate::code_enum! {
    /// One contact's mode letter (the code is the ASCII letter).
    pub enum ModeLetter {
        /// `s`: separating.
        Separating = b's',
        /// `f`: fixed (sticking).
        Fixed = b'f',
        /// `l`: sliding left.
        SlidingLeft = b'l',
        /// `r`: sliding right.
        SlidingRight = b'r',
    }
}

/// Encodes `mode` (e.g. `"ffsl"`) as wire letters and length; checked like `validate()`.
pub fn encode(field: &'static str, mode: &str) -> Result<([u8; MAX_MODE_LEN], u8), MsgError> {
    let bytes = mode.as_bytes();
    if bytes.is_empty() || bytes.len() > MAX_MODE_LEN {
        let len = u8::try_from(bytes.len()).unwrap_or(u8::MAX);
        return Err(MsgError::ModeLength { field, len });
    }
    let mut letters = [0u8; MAX_MODE_LEN];
    letters[..bytes.len()].copy_from_slice(bytes);
    // The length is at most 16 here.
    let len = bytes.len() as u8;
    check(field, &letters, len, false)?;
    Ok((letters, len))
}

/// The used letters as a `&str` (empty if the length is out of range or a byte is not ASCII).
pub fn as_str(letters: &[u8; MAX_MODE_LEN], len: u8) -> &str {
    letters
        .get(..usize::from(len))
        .and_then(|used| core::str::from_utf8(used).ok())
        .unwrap_or("")
}

/// Checks length (`1..=16`, or `0..=16` if `allow_empty`), letters and zero padding.
pub(crate) fn check(
    field: &'static str,
    letters: &[u8; MAX_MODE_LEN],
    len: u8,
    allow_empty: bool,
) -> Result<(), MsgError> {
    let used = usize::from(len);
    if used > MAX_MODE_LEN || (used == 0 && !allow_empty) {
        return Err(MsgError::ModeLength { field, len });
    }
    for (index, &byte) in letters.iter().enumerate() {
        if index < used {
            if ModeLetter::try_from(byte).is_err() {
                return Err(MsgError::ModeLetter { field, index, byte });
            }
        } else if byte != 0 {
            return Err(MsgError::ModePadding { field, index });
        }
    }
    Ok(())
}
