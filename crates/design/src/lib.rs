//! # rollnash-design
//!
//! Controller design: from a scenario's controller table and design point to the games and gains
//! a closed loop runs (docs/conventions.md, "Controllers"; docs/multi-drone.md for N drones).
//!
//! - [`weights`]: the paper's two-drone cost weights (the printed diagonals under their two-drone
//!   names, a scenario's tuning factors `rho_w1`, `rho_w2` and `q_scaling`, and their
//!   validation), the N = 2 case of
//!   [`fleet_weights::FleetWeights`] ([`weights::PaperWeights::fleet`]).
//! - [`fleet_weights`]: the printed diagonals and the weights for N >= 2 drones built from them
//!   (the conventions' block-by-block rule over
//!   the N-drone state order, whose index function [`fleet_weights::coord_index`] is here), the one
//!   construction of `R_jj` ([`fleet_weights::r_diag`]), and the one construction, for any N and
//!   any coalitions, of the rolling Nash game ([`fleet_weights::FleetWeights::nash_game`]) and of
//!   the centralized LQR weights ([`fleet_weights::FleetWeights::lqr_weights`]), used by the
//!   two-drone and the N-drone designs alike.
//! - [`controllers`]: a two-drone scenario's controller design (the closed-form model's trim and
//!   zero-order hold, then the shared design of both controllers, the rolling Nash game solved
//!   once) and the adapters that run it in the closed loop through the [`Controller`] trait
//!   ([`controller`], with the one fixed-gain kernel [`controller::linear_law`]).
//! - [`fleet_design`]: the one design result of every N ([`fleet_design::FleetGains`]) and its
//!   assembly: the game between drones or coalitions of them, its first-stage gains, and the
//!   centralized LQR (`cargo xtask gains --drones N`).
//! - [`fleet_schedule`]: the design side of a scheduled N-drone run: a design per distinct
//!   scheduled point, the scheduled formation, and the controllers that follow the schedule
//!   (`fixed`, `frozen`, `ltv`).
//! - [`delay_margin`]: the spectral radius of the linear closed loop under a communication delay
//!   of d samples (distributed, central on drone 1, central on the ground) and the delay margin.
//!
//! What it does NOT do: it implements no solver (the game solver is `dgame`'s, the rolling
//! controller `rollnash-rhc`'s, the LQR `rollnash-baselines`'), reads no file (the scenario is
//! `rollnash-scenario-file`'s) and runs no closed loop (`rollnash-sim`).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

// The scenario file's modules under their own names, so that paths read the same in every crate.
use rollnash_scenario_file::{config, error, practical, realize, schedule};

pub mod controller;
pub mod controllers;
pub mod delay_margin;
pub mod fleet_design;
pub mod fleet_schedule;
pub mod fleet_weights;
pub mod weights;

pub use controller::{Controller, ControllerError};
pub use controllers::{Design, DesignError, DesignKey};
