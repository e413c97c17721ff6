//! # rollnash-scenarios
//!
//! The paper's simulation scenarios, the closed-loop nonlinear simulation and the Table 2 metrics
//! (docs/conventions.md, sections "Plant simulation", "Scenarios" and "Metrics";
//! file format and formulas in docs/scenarios.md).
//!
//! What it does:
//! - [`config`]: scenario files (TOML, serde, unknown fields rejected, every field validated with a
//!   typed error naming it), with the paper's two scenarios built in ([`builtin`]) and shipped as
//!   `scenarios/paper-scenario1.toml` and `scenarios/paper-scenario2.toml`.
//! - [`limits`]: the documented size limits (samples, horizon, waypoints, f_s) checked before any
//!   allocation.
//! - [`disturbance`]: the square wave plus seeded white Gaussian noise on the payload, or a recorded
//!   CSV disturbance (one row per control sample).
//! - [`reference`]: hover, the pentagram of the conventions, or piecewise-linear CSV waypoints.
//! - [`inputs`]: the CSV files a scenario names (waypoints, a recorded disturbance), read and
//!   checked once into [`ScenarioFiles`].
//! - [`realize`]: turns a scenario and the trims into sampled arrays (start state, reference window,
//!   disturbance) that a run reads.
//! - [`sim`]: the closed loop: the nonlinear model (not the linearization), RK4 with 20 sub-steps per
//!   control period, input and disturbance held over each period; slack, divergence and controller
//!   failures reported with their time, never hidden.
//! - [`weights`]: the paper's cost weights and the one mapping from a scenario's tuning factors
//!   to the rolling Nash game and the LQR weights.
//! - [`fleet_design`]: the N-drone controllers at one design point: the game between drones or
//!   coalitions of them, and the centralized LQR (`cargo xtask gains --drones N`).
//! - [`gains_report`]: the gains of the paper's design point and of N drones as text and JSON,
//!   and the paper's game as a dgame game file (`cargo xtask gains`).
//! - [`fleet_sim`]: the closed loop of N drones on the nonlinear N-drone model with a fixed linear
//!   feedback (Nash first-stage gain or LQR), over a two-drone scenario's reference and disturbance.
//! - [`fleet_weights`]: the same weights for N >= 2 drones (the conventions' block-by-block rule over
//!   the N-drone state order, whose index function [`fleet_weights::coord_index`] is here) and their
//!   centralized LQR weights.
//! - [`actuators`]: the actuator limits of a scenario's rotor model at the trim, and the plant's
//!   allocation-free input clamp that counts the clamped samples per input.
//! - [`delay_margin`]: the spectral radius of the linear closed loop under a communication delay
//!   of d samples (distributed, central on drone 1, central on the ground) and the delay margin.
//! - [`controllers`]: a scenario's controller design (trim, model, game solved once or LQR) and
//!   the adapters that run it in the closed loop.
//! - [`time_varying`]: the payload-pickup table of docs/time-varying.md (schedule known and
//!   unknown, rolling Nash and LQR, adaptations `fixed`, `frozen`, `ltv`; `cargo xtask
//!   time-varying`).
//! - [`trajectory`]: what a run records (the samples) and how it ended (the flags).
//! - [`metrics`]: pos_rmse_m, swing_rmse_deg, effort, effort_delta, formation_rmse_m, tensions, and
//!   [`Metric`], which names them (key, unit, description) for every table, CSV and plot.
//! - [`output`]: `trajectory.csv` and `metrics.json`.
//! - [`run_output`]: one run of a scenario on its loop (two drones or N) written to those two
//!   files, with its summary, flag and manifest fields (`cargo xtask simulate`).
//! - [`wind`]: the air velocity of a `[wind]` table (steady, 1-cosine gust, Dryden turbulence
//!   discretized exactly at the control period) and the quadratic drag on the payload and drones.
//!
//! What it does NOT do: it implements no controller and no solver (the rolling Nash controller
//! lives in `rollnash-rhc`, the game solver in `dgame`, the LQR in `rollnash-baselines`; this crate
//! only builds the paper's game and weights for them, in [`weights`], and plugs them in through
//! [`Controller`]), no plotting and no parallel sweeps (`rollnash-validate` draws the figures and runs many of these
//! closed loops on rayon; every type here that a run needs is `Send`, and a run is deterministic).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod actuators;
pub mod builtin;
pub mod config;
pub mod constraints;
pub mod controller;
pub mod controllers;
pub mod delay_margin;
pub mod disturbance;
pub mod error;
pub mod fleet_design;
pub mod fleet_scenario;
pub mod fleet_schedule;
pub mod fleet_sim;
pub mod fleet_weights;
pub mod gains_report;
pub mod inputs;
pub mod limits;
pub mod metrics;
pub mod network;
pub mod output;
pub mod paper;
pub mod practical;
pub mod realize;
pub mod reference;
pub mod robustness;
pub mod run_output;
pub mod schedule;
pub mod sensors;
pub mod sim;
pub mod time_varying;
pub mod trajectory;
pub mod weights;
pub mod wind;

pub use builtin::{paper_scenario1, paper_scenario2};
pub use config::{
    Axis, ControllerKind, ControllerMode, ControllerSpec, DisturbanceSpec, NoiseSpec,
    ReferenceSpec, Scenario, SquareWaveSpec, StartSpec,
};
pub use controller::{Controller, ControllerError};
pub use error::{OutputError, ScenarioError};
pub use inputs::ScenarioFiles;
pub use metrics::{EventFlag, Flags, Metric, Metrics, SlackFlag, UnknownMetric, compute_metrics};
pub use output::{write_metrics_json, write_outputs, write_trajectory_csv};
pub use realize::{DesignReference, LeaderReference, LeaderSamples, Prepared, Realization};
pub use sim::{SimOptions, SimResult, SolveTimeStats, Trajectory, simulate, simulate_into};
