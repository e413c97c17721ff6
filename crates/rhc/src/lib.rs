//! rollnash-rhc: the rolling Nash controller (filled by issue 4).
//!
//! This crate is a placeholder in the workspace layout; its contents arrive with the issue that fills it.
