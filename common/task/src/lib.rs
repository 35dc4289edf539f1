//! Tasks and scene building (work in progress).
