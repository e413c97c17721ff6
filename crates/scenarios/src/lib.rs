//! # rollnash-scenarios
//!
//! Runs a scenario end to end, and the tables built from such runs: one run of a scenario file
//! on its closed loop written to its outputs, the paper's Table 2, the N-drone, time-varying and
//! robustness tables. The parts it puts together are crates of their own, re-exported here under
//! their module names so that one path serves every caller:
//!
//! - the scenario file and its realization: `rollnash-scenario-file` ([`config`], [`builtin`],
//!   [`controller_choice`], [`error`], [`limits`], [`disturbance`], [`reference`](mod@reference),
//!   [`inputs`], [`realize`], [`schedule`], [`practical`], [`q_scaling`], [`overrides`]);
//! - controller design (weights, games, gains): `rollnash-design` ([`weights`],
//!   [`fleet_weights`], [`controllers`], [`controller`], [`fleet_design`], [`fleet_schedule`],
//!   [`delay_margin`]);
//! - simulation (the closed loops, the practical constraints at run time, trajectories, metrics):
//!   `rollnash-sim` ([`sim`], [`fleet_sim`], [`constraints`], [`sensors`], [`network`],
//!   [`actuators`], [`wind`], [`trajectory`], [`metrics`]).
//!
//! One closed loop runs every scenario ([`fleet_sim`], over any [`rollnash_model::Plant`]); it
//! is entered two ways. A two-drone scenario that asks for nothing more is designed on the
//! paper's pipeline (the closed-form model's trim and weights, [`controllers::Design`]) and run
//! by [`sim::simulate`]; a scenario with `drones = N` (or a `drones` array), and a two-drone
//! scenario with a practical table, a schedule, an adaptation other than `fixed` or coalitions
//! (as N = 2, no `drones` field needed), is designed by the N-drone designs and run through
//! [`fleet_scenario`] (two drones in closed form unless the run has wind).
//! [`Scenario::fleet_drone_count`] decides.
//!
//! Its own modules:
//! - [`run`]: a two-drone scenario's run on the paper's pipeline (plant, realization, controller,
//!   closed loop, metrics against the plant's trim).
//! - [`fleet_scenario`]: a scenario run with N drones (design, constraints, closed loop) and the
//!   table of docs/multi-drone.md (`cargo xtask multi-drone`).
//! - [`output`]: `trajectory.csv` and `metrics.json`; [`describe`]: `scenario.json` (the scenario
//!   as run, defaults filled in) and `datapackage.json` (every column's unit and meaning).
//! - [`run_output`]: one run of a scenario on its loop (two drones or N) written to its two files,
//!   with its summary, flag and manifest fields (`cargo xtask simulate`).
//! - [`paper`]: the paper's Table 2 (both scenarios, rolling Nash and LQR, the printed values
//!   beside them) and its golden file; design sets for `reproduce-paper --design`.
//! - [`time_varying`]: the payload-pickup table of docs/time-varying.md (schedule known and
//!   unknown, rolling Nash and LQR, adaptations `fixed`, `frozen`, `ltv`; `cargo xtask
//!   time-varying`).
//! - [`setup`]: what is said before a run: the set-up, each controller's settings, and a
//!   warning for a delay beyond the linear delay margin of the controller's execution.
//! - [`robustness`]: the linear delay margins of each controller and execution and the gust runs
//!   of docs/robustness.md (`cargo xtask robustness`).
//! - [`gains_report`]: the gains of the paper's design point and of N drones as text and JSON,
//!   and the paper's game as a dgame game file (`cargo xtask gains`).
//!
//! What it does NOT do: it implements no controller and no solver (the rolling Nash controller
//! lives in `rollnash-rhc`, the game solver in `dgame`, the LQR in `rollnash-baselines`, the Kalman
//! filter in `rollnash-estimation`), no plotting and no parallel sweeps (`rollnash-viz` draws the
//! figures, `rollnash-validate` runs many of these closed loops on rayon; a run is
//! deterministic), no command line and no output-directory discipline (the `xtask` binary and
//! `rollnash-outdir`).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub use rollnash_design::{
    controller, controllers, delay_margin, fleet_design, fleet_schedule, fleet_weights, weights,
};
pub use rollnash_scenario_file::{
    builtin, config, controller_choice, disturbance, error, inputs, limits, overrides, practical,
    q_scaling, realize, reference, schedule,
};
pub use rollnash_sim::{
    actuators, constraints, fleet_sim, metrics, network, sensors, sim, trajectory, wind,
};

pub mod describe;
pub mod fleet_scenario;
pub mod gains_report;
pub mod output;
pub mod paper;
pub mod robustness;
pub mod robustness_study;
pub mod run;
pub mod run_output;
pub mod setup;
pub mod time_varying;

pub use builtin::{paper_scenario1, paper_scenario2};
pub use config::{
    Axis, ControllerKind, ControllerMode, ControllerSpec, DisturbanceSpec, NoiseSpec,
    ReferenceSpec, Scenario, SquareWaveSpec, StartSpec,
};
pub use controller::{Controller, ControllerError};
pub use controller_choice::{ControllerChoice, UnknownController};
pub use error::{OutputError, ScenarioError};
pub use inputs::ScenarioFiles;
pub use metrics::{EventFlag, Flags, Metric, Metrics, SlackFlag, UnknownMetric, compute_metrics};
pub use output::{write_metrics_json, write_outputs, write_trajectory_csv};
pub use realize::{DesignReference, LeaderReference, LeaderSamples, Prepared, Realization};
pub use sim::{SimOptions, SimResult, SolveTimeStats, Trajectory, simulate, simulate_into};
