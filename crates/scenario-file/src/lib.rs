//! # rollnash-scenario-file
//!
//! The scenario file and its realization: what a run is asked to do, checked before any work
//! starts, and turned into the sampled arrays a closed loop reads. docs/scenarios.md has the file
//! format and the formulas; docs/conventions.md the conventions ("Scenarios").
//!
//! - [`config`]: scenario files (TOML, serde, unknown fields rejected, every field validated with a
//!   typed error naming it), with the paper's two scenarios built in ([`builtin`]) and shipped as
//!   `scenarios/paper-scenario1.toml` and `scenarios/paper-scenario2.toml`; [`error`]: the typed
//!   errors of loading, validating and writing.
//! - [`limits`]: the documented size limits (samples, horizon, waypoints, f_s, weight factors)
//!   checked before any allocation.
//! - [`disturbance`]: the square wave plus seeded white Gaussian noise on the payload, or a recorded
//!   CSV disturbance (one row per control sample).
//! - [`reference`](mod@reference): hover, the pentagram of the conventions, or piecewise-linear CSV
//!   waypoints.
//! - [`inputs`]: the CSV files a scenario names (waypoints, a recorded disturbance), read and
//!   checked once into [`ScenarioFiles`].
//! - [`realize`]: turns a scenario and the trims into sampled arrays (start state, reference window,
//!   disturbance, a scheduled formation) that a run reads.
//! - [`schedule`]: parameters that change along a run (payload mass, formation angle), as
//!   piecewise-linear functions of time.
//! - [`controller_choice`]: [`ControllerChoice`], which controller a run uses (`nash`,
//!   `nash_feedback`, `lqr`), with its one name and parser for files, validation, tuning and the
//!   command line.
//! - [`practical`]: the scenario-file form of the practical constraints (`[sensors]`,
//!   `[communication]`, `[actuators]`, `[wind]`) and their validation.
//! - [`q_scaling`]: the per-block scalings of the state weights (`[controller.q_scaling]`).
//! - [`overrides`]: [`ScenarioOverrides`], the command line's changes to a loaded scenario and its
//!   expansion into one validated scenario per listed controller.
//!
//! What it does NOT do: no controller design (`rollnash-design` turns the controller table into
//! games and gains), no simulation (`rollnash-sim`), no runs or tables (`rollnash-scenarios`).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod builtin;
pub mod config;
pub mod controller_choice;
pub mod disturbance;
pub mod error;
pub mod inputs;
pub mod limits;
pub mod overrides;
pub mod practical;
pub mod q_scaling;
pub mod realize;
pub mod reference;
pub mod schedule;

pub use builtin::{paper_scenario1, paper_scenario2};
pub use config::{
    Axis, ControllerKind, ControllerMode, ControllerSpec, DisturbanceSpec, NoiseSpec,
    ReferenceSpec, Scenario, SquareWaveSpec, StartSpec,
};
pub use controller_choice::{ControllerChoice, UnknownController};
pub use error::{OutputError, ScenarioError};
pub use inputs::ScenarioFiles;
pub use overrides::{OverrideError, ScenarioOverrides};
pub use realize::{DesignReference, LeaderReference, LeaderSamples, Prepared, Realization};
