//! Simulated rig (in progress).
