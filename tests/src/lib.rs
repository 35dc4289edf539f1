//! Cross-crate and system tests of shared-grasp. The tests live in `tests/tests/`: today they
//! check every shipped config file; later they start the real process set.
