//! # rollnash
//!
//! Facade over the rollnash workspace: game-theoretic (rolling open-loop Nash) control of two
//! quadrotors carrying a cable-suspended payload, compared with a centralized LQR.
//!
//! Each member crate has one job and can be used alone:
//! - [`model`]: the 13-DOF Euler-Lagrange model, trim, derived quantities, RK4.
//! - [`linearize`]: exact Jacobians by automatic differentiation and zero-order-hold discretization.
//! - [`dgame`]: a general N-player open-loop Nash solver for discrete-time LQ games (no quadrotor code).
//! - [`rhc`]: the rolling (receding-horizon) Nash controller over any dgame game.
//! - [`baselines`]: the centralized LQR baseline (any number of players) and its DARE solver.
//! - [`linalg`]: the nalgebra/faer conversions at crate boundaries and the one eigenvalue routine.
//! - [`scenarios`]: the paper's scenarios, its weights and game, the closed-loop nonlinear
//!   simulation and the Table 2 metrics.
//! - [`validate`]: the validation matrix (spec, shards, parallel executor, statistics, summary,
//!   merge) and the paper's Table 2 report text (its plots and figures are `rollnash-viz`'s).
//!
//! This crate adds no code of its own; it exists so that workspace-level `tests/` and `benches/`
//! can exercise the crates together.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub use dgame;
pub use rollnash_baselines as baselines;
pub use rollnash_linalg as linalg;
pub use rollnash_linearize as linearize;
pub use rollnash_model as model;
pub use rollnash_rhc as rhc;
pub use rollnash_scenarios as scenarios;
pub use rollnash_validate as validate;
