//! dgame: open-loop Nash equilibria of N-player LQ dynamic games (filled by issue 3).
//!
//! This crate is a placeholder in the workspace layout; its contents arrive with the issue that fills it.
