//! Verification and comparison: the analytic consolidation solution, result comparison.

pub mod bench;
pub mod compare;
pub mod consolidation;
pub mod convergence;
pub mod crosscheck;
pub mod stress;
pub mod target;
