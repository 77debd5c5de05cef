//! Dynamic scaling (in progress).
