//! # rollnash
//!
//! Facade over the rollnash workspace: game-theoretic control (rolling open-loop or feedback Nash)
//! of two or more quadrotors carrying a cable-suspended payload, compared with a centralized LQR.
//! The paper's two-drone case is reproduced (Table 2, Figures 3-6, `cargo xtask reproduce-paper`)
//! and extended: N drones and coalitions, payloads and formations that change along a run,
//! practical constraints (sensors, Kalman filter, delays and packet loss, actuator limits, wind),
//! a validation matrix and a weight search.
//!
//! Each member crate has one job and can be used alone. In the order of the pipeline, with the
//! page of `docs/` that explains it:
//! - [`model`]: the nonlinear models: the paper's 13-DOF two-drone Euler-Lagrange model in closed
//!   form and the N-drone model, tensions, energy, RK4 (docs/model.md).
//! - [`linearize`]: the trim, exact Jacobians by automatic differentiation and zero-order-hold
//!   discretization, for both models (docs/linearize.md).
//! - [`linalg`]: the nalgebra/faer conversions at crate boundaries and the one eigenvalue routine.
//! - [`dgame`]: a general N-player open-loop and feedback Nash solver for discrete-time LQ games,
//!   with coalitions and best-response certificates; no quadrotor code (docs/dgame.md,
//!   docs/feedback-nash.md).
//! - [`rhc`]: the rolling (receding-horizon) Nash controller over any dgame game (its crate docs).
//! - [`baselines`]: the centralized LQR baseline (any number of players), its DARE solver and the
//!   time-varying finite-horizon LQR (docs/baselines.md).
//! - [`scenario_file`]: scenario files and their realization (references, disturbances,
//!   schedules, the practical-constraint tables) (docs/scenarios.md).
//! - [`design`]: the weights and designs: the paper's game and LQR, the N-drone games and
//!   coalitions, scheduled designs, delay margins (docs/conventions.md, docs/multi-drone.md).
//! - [`sim`]: the closed loops on the nonlinear plant with the practical constraints and wind, the
//!   trajectories, flags and metrics (docs/scenarios.md, docs/robustness.md).
//! - [`scenarios`]: a scenario run end to end, its outputs, and the tables built from runs: the
//!   paper's Table 2, the multi-drone, time-varying and robustness tables (docs/multi-drone.md,
//!   docs/time-varying.md, docs/robustness.md; the conventions they follow in
//!   docs/conventions.md). It re-exports the three crates above under their module names.
//! - [`validate`]: the validation matrix (spec, shards, parallel executor, statistics, summary,
//!   merge) and the paper's Table 2 report text (its plots and figures are `rollnash-viz`'s)
//!   (docs/validate.md).
//!
//! The other crates of the workspace are not re-exported here; they serve the ones above or the
//! command line:
//! - `rollnash-estimation` (`crates/estimation`): the Kalman filters of runs with sensor noise
//!   (docs/robustness.md, "Estimation: the Kalman filter").
//! - `rollnash-tune` (`crates/tune`): the weight search, NSGA-II and Bayesian optimization
//!   (docs/tuning.md).
//! - `rollnash-viz` (`crates/viz`): plots, animations and the HTML reports of runs
//!   (docs/visualization.md).
//! - `rollnash-outdir` (`crates/outdir`) and `rollnash-infile` (`crates/infile`): output
//!   directories written as a set, and input files read with a byte limit.
//! - `xtask`: the `cargo xtask` command line; the README lists its subcommands.
//!
//! A newcomer starts with the README (build, commands, the table of crates), then
//! docs/conventions.md (the state order, the signs and how the paper's ambiguities were read),
//! docs/decisions.md (why the code is laid out as it is) and docs/performance.md (the speed
//! figures).
//!
//! What this crate does not do: it adds no code of its own and has no command line; it exists so
//! that the workspace-level `tests/` and `benches/` can exercise the crates together.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub use dgame;
pub use rollnash_baselines as baselines;
pub use rollnash_design as design;
pub use rollnash_linalg as linalg;
pub use rollnash_linearize as linearize;
pub use rollnash_model as model;
pub use rollnash_rhc as rhc;
pub use rollnash_scenario_file as scenario_file;
pub use rollnash_scenarios as scenarios;
pub use rollnash_sim as sim;
pub use rollnash_validate as validate;
