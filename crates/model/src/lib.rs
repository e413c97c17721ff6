//! rollnash-model: the 13-DOF Euler-Lagrange model (filled by issue 2).
//!
//! This crate is a placeholder in the workspace layout; its contents arrive with the issue that fills it.
