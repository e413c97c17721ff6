//! # rollnash-sim
//!
//! The closed loops on the nonlinear models (docs/conventions.md, "Plant simulation" and
//! "Metrics"; docs/multi-drone.md and docs/robustness.md).
//!
//! - [`sim`]: the two-drone closed loop: the nonlinear model (not the linearization), RK4 with 20
//!   sub-steps per control period, input and disturbance held over each period; slack, divergence
//!   and controller failures reported with their time, never hidden.
//! - [`fleet_sim`]: the closed loop on any [`rollnash_model::Plant`] (N drones, or two in closed
//!   form), with a fixed linear feedback (Nash first-stage gain or LQR), the rolling Nash
//!   controller itself or a scheduled controller, and the practical constraints of a run.
//! - [`constraints`]: the practical constraints of one run at run time, in their order (sensors,
//!   estimator, communication, actuators, wind); each in its module: [`sensors`] (noise and bias),
//!   [`network`] (delay and packet loss between the drones and a ground station), [`actuators`]
//!   (the rotor model's input limits and the allocation-free clamp), [`wind`] (steady wind,
//!   1-cosine gust, Dryden turbulence and the quadratic drag); the Kalman filter is
//!   `rollnash-estimation`'s.
//! - [`trajectory`]: what a run records (the samples) and how it ended (the flags).
//! - [`metrics`]: pos_rmse_m, swing_rmse_deg, effort, effort_delta, formation_rmse_m, tensions, and
//!   [`Metric`], which names them (key, unit, description) for every table, CSV and plot.
//!
//! What it does NOT do: no controller design (`rollnash-design`), no scenario file
//! (`rollnash-scenario-file`), no output files and no tables (`rollnash-scenarios`). Every type a
//! run needs is `Send`, and a run is deterministic.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

// The modules of the scenario file and of the design under their own names, so that paths read
// the same in every crate.
use rollnash_design::{controller, fleet_design, fleet_schedule};
use rollnash_scenario_file::{error, limits, practical, realize};

pub mod actuators;
pub mod constraints;
pub mod fleet_sim;
pub mod metrics;
pub mod network;
pub mod sensors;
pub mod sim;
pub mod trajectory;
pub mod wind;

pub use metrics::{EventFlag, Flags, Metric, Metrics, SlackFlag, UnknownMetric, compute_metrics};
pub use sim::{SimOptions, SimResult, SolveTimeStats, Trajectory, simulate, simulate_into};
