//! rollnash-linearize: exact linearization and ZOH discretization (filled by issue 2).
//!
//! This crate is a placeholder in the workspace layout; its contents arrive with the issue that fills it.
