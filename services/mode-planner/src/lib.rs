//! The mode planner (work in progress).
