//! The pose estimator (work in progress).
