//! The shipped font of the plots and figures: `rollnash_viz::font` (one loader for every crate that
//! draws), re-exported here so that the figures keep their `crate::font` paths.

pub use rollnash_viz::font::{FAMILY, register};
