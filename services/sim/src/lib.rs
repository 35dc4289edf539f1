//! Quasi-static planar simulator (work in progress).
