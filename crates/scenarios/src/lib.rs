//! # rollnash-scenarios
//!
//! Everything between a scenario file and a finished closed-loop run: the scenario files and
//! their realization, the controller designs (weights, games, gains), the closed loops on the
//! nonlinear models with their practical constraints, schedules and wind, the metrics and the run
//! outputs, and the tables built from such runs (the paper's Table 2, the time-varying and the
//! robustness tables). docs/scenarios.md has the file format and the formulas;
//! docs/conventions.md the conventions ("Plant simulation", "Scenarios", "Metrics");
//! docs/multi-drone.md, docs/time-varying.md and docs/robustness.md the N-drone runs, the schedules
//! and the practical constraints.
//!
//! Two closed loops: a two-drone scenario that asks for nothing more runs on the paper's pipeline
//! ([`sim`], the closed-form two-drone model); a scenario with `drones = N` (or a `drones` array),
//! and a two-drone scenario with a practical table, a schedule, an adaptation other than `fixed`
//! or coalitions (as N = 2, no `drones` field needed), runs on the N-drone loop ([`fleet_sim`],
//! through [`fleet_scenario`]), which integrates any [`rollnash_model::Plant`] (two drones in
//! closed form unless the run has wind). [`Scenario::fleet_drone_count`] decides.
//!
//! What it does, by job:
//!
//! *The scenario file and its realization*
//! - [`config`]: scenario files (TOML, serde, unknown fields rejected, every field validated with a
//!   typed error naming it), with the paper's two scenarios built in ([`builtin`]) and shipped as
//!   `scenarios/paper-scenario1.toml` and `scenarios/paper-scenario2.toml`; [`error`]: the typed
//!   errors of loading, validating and writing.
//! - [`limits`]: the documented size limits (samples, horizon, waypoints, f_s, weight factors)
//!   checked before any allocation.
//! - [`disturbance`]: the square wave plus seeded white Gaussian noise on the payload, or a recorded
//!   CSV disturbance (one row per control sample).
//! - [`reference`](mod@reference): hover, the pentagram of the conventions, or piecewise-linear CSV waypoints.
//! - [`inputs`]: the CSV files a scenario names (waypoints, a recorded disturbance), read and
//!   checked once into [`ScenarioFiles`].
//! - [`realize`]: turns a scenario and the trims into sampled arrays (start state, reference window,
//!   disturbance) that a run reads.
//! - [`schedule`]: parameters that change along a run (payload mass, formation angle), as
//!   piecewise-linear functions of time.
//! - [`practical`]: the scenario-file form of the practical constraints (`[sensors]`,
//!   `[communication]`, `[actuators]`, `[wind]`) and their validation.
//!
//! *Design: weights, games, gains*
//! - [`weights`]: the paper's cost weights and the one mapping from a scenario's tuning factors
//!   (`rho_w1`, `rho_w2`, `q_scaling`) to the rolling Nash game and the LQR weights.
//! - [`fleet_weights`]: the same weights for N >= 2 drones (the conventions' block-by-block rule over
//!   the N-drone state order, whose index function [`fleet_weights::coord_index`] is here) and their
//!   centralized LQR weights.
//! - [`controllers`]: a two-drone scenario's controller design (trim, model, game solved once or
//!   LQR) and the adapters that run it in the closed loop through the [`Controller`] trait
//!   ([`controller`]).
//! - [`fleet_design`]: the N-drone controllers at one design point: the game between drones or
//!   coalitions of them, and the centralized LQR (`cargo xtask gains --drones N`).
//! - [`fleet_schedule`]: the design side of a scheduled N-drone run: a design per distinct
//!   scheduled point and the controllers that follow the schedule (`fixed`, `frozen`, `ltv`).
//! - [`delay_margin`]: the spectral radius of the linear closed loop under a communication delay
//!   of d samples (distributed, central on drone 1, central on the ground) and the delay margin.
//!
//! *Simulation*
//! - [`sim`]: the two-drone closed loop: the nonlinear model (not the linearization), RK4 with 20
//!   sub-steps per control period, input and disturbance held over each period; slack, divergence
//!   and controller failures reported with their time, never hidden.
//! - [`fleet_sim`]: the closed loop of N drones on the nonlinear N-drone model, with a fixed linear
//!   feedback (Nash first-stage gain or LQR) or the rolling Nash controller itself, and the
//!   practical constraints of a run.
//! - [`fleet_scenario`]: a scenario run with N drones (design, constraints, closed loop) and the
//!   table of docs/multi-drone.md (`cargo xtask multi-drone`).
//! - [`constraints`]: the practical constraints of one N-drone run at run time, in their order
//!   (sensors, estimator, communication, actuators, wind); each in its module: [`sensors`] (noise
//!   and bias), [`network`] (delay and packet loss between the drones and a ground station),
//!   [`actuators`] (the rotor model's input limits and the allocation-free clamp), [`wind`] (steady
//!   wind, 1-cosine gust, Dryden turbulence and the quadratic drag); the Kalman filter is
//!   `rollnash-estimation`'s.
//! - [`trajectory`]: what a run records (the samples) and how it ended (the flags).
//! - [`metrics`]: pos_rmse_m, swing_rmse_deg, effort, effort_delta, formation_rmse_m, tensions, and
//!   [`Metric`], which names them (key, unit, description) for every table, CSV and plot.
//! - [`output`]: `trajectory.csv` and `metrics.json`.
//!
//! *Tables built from runs*
//! - [`paper`]: the paper's Table 2 (both scenarios, rolling Nash and LQR, the printed values
//!   beside them) and its golden file; design sets for `reproduce-paper --design`.
//! - [`time_varying`]: the payload-pickup table of docs/time-varying.md (schedule known and
//!   unknown, rolling Nash and LQR, adaptations `fixed`, `frozen`, `ltv`; `cargo xtask
//!   time-varying`).
//! - [`robustness`]: the linear delay margins of each controller and execution and the gust runs
//!   of docs/robustness.md (`cargo xtask robustness`).
//! - [`gains_report`]: the gains of the paper's design point and of N drones as text and JSON,
//!   and the paper's game as a dgame game file (`cargo xtask gains`).
//! - [`run_output`]: one run of a scenario on its loop (two drones or N) written to its two files,
//!   with its summary, flag and manifest fields (`cargo xtask simulate`).
//!
//! What it does NOT do: it implements no controller and no solver (the rolling Nash controller
//! lives in `rollnash-rhc`, the game solver in `dgame`, the LQR in `rollnash-baselines`, the Kalman
//! filter in `rollnash-estimation`; this crate builds the games and weights for them and plugs them
//! in), no plotting and no parallel sweeps (`rollnash-viz` draws the figures, `rollnash-validate`
//! runs many of these closed loops on rayon; every type here that a run needs is `Send`, and a run is
//! deterministic), no command line and no output-directory discipline (the `xtask` binary and
//! `rollnash-outdir`).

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
pub mod robustness_study;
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
