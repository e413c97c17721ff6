//! # rollnash-viz
//!
//! Seeing a flight and its results: what a person looks at before the numbers of a run, and every
//! figure and plot of the workspace's reports.
//!
//! - [`run`]: a run read back from its directory (trajectory.csv by column name, any number of
//!   drones; metrics.json's metrics and flags), with errors that name the file, the line and the
//!   column ([`VizError`]).
//! - [`geometry`]: a drone's X frame tilted by its attitude (the conventions' ZYX Euler angles, as
//!   in `rollnash_model`), the perspective camera and the top view of the animation.
//! - [`plot`]: the standard figures of one or more runs (paths, position errors, cable angles,
//!   tensions with the slack line, inputs about the trim, disturbance and wind), SVG and PNG;
//!   several runs overlaid with a legend.
//! - [`animate`]: a GIF of the flight, a 3-D perspective view beside a top view per run (two runs
//!   side by side), slack cables and divergence in red when they happen; frames drawn in parallel,
//!   the same bytes whatever the thread count.
//! - [`report`]: the self-contained HTML page (`index.html`) of a run directory: inline SVG,
//!   tables, the animation, links to the files; no script, no network.
//! - [`figures`]: the paper's Figures 3-6 and the figures of the time-varying, multi-drone and
//!   gust studies, from the in-memory results of the scenarios crate's runs (SVG and PNG).
//! - [`matrix`]: the plots of a validation summary (`rollnash_validate::Summary`): heat maps over
//!   the rho grid, box plots over seeds, line plots against the robustness axes, under the file
//!   names `rollnash_validate::plot_names` plans.
//! - [`font`]: the shipped font every plot and figure of the workspace draws its text with (the
//!   one loader; rollnash-tune's plots use it too).
//! - [`game`]: text reports of a solved game (`cargo xtask solve-game`): the open-loop, feedback
//!   and stationary summaries, the certificate's verdict, the JSON objects, the solve timing.
//! - [`solve_game`]: a game file read, solved (open-loop, feedback or stationary), certified and
//!   rendered with [`game`]'s views, as `cargo xtask solve-game` prints it.
//! - [`paper_set`]: the files of the paper's reproduction (the runs, Table 2, Figures 3-6, the
//!   report) staged into its output set.
//! - [`staging`]: a simulated run's report staged beside its files, and the lines that end the run;
//!   several controllers' runs of one scenario staged with their comparison table.
//! - [`validate_set`]: a complete validation run's summaries, plots and report (or a merge of
//!   shards) staged into its output set.
//!
//! What it does NOT do: it computes no metric or statistic and simulates nothing itself (it draws
//! what a run wrote, what a run returned, or a summary validate computed; [`game`] only re-solves
//! a game to time it, [`solve_game`] solves the game a file holds, and
//! [`staging::stage_comparison`] has `rollnash_scenarios::run_output` run the compared
//! controllers); it does not commit output directories as a set (it stages files into an
//! `rollnash_outdir::OutDir` the caller prepared and commits); the drone arms are drawn at a
//! fixed length, the model has none.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod animate;
mod error;
pub mod figures;
pub mod font;
pub mod game;
pub mod game_json;
pub mod geometry;
pub mod matrix;
pub mod paper_set;
pub mod plot;
pub mod report;
pub mod run;
pub mod solve_game;
pub mod staging;
mod style;
pub mod validate_set;

pub use error::{PlotError, VizError};
pub use run::Run;
