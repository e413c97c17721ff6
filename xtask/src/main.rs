//! `cargo xtask`: the rollnash task runner, one subcommand a module.
//!
//! Run `cargo xtask` with no arguments for the list of subcommands.

use clap::{Parser, Subcommand};

mod figures;
mod gains;
mod linearize;
mod reproduce;
mod simulate;
mod solve_game;
mod validate;

/// rollnash tasks: reproduce the paper, inspect the model, solve games, run the validation matrix.
#[derive(Parser)]
#[command(name = "cargo xtask", arg_required_else_help = true, version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Regenerate the paper's Table 2 and Figures 3-6 (both scenarios, rolling Nash and LQR).
    ReproducePaper(reproduce::Args),
    /// Trim and linearize the model; print a summary or (with --json) the full linear model.
    Linearize(linearize::Args),
    /// Solve an N-player open-loop LQ game from a JSON file.
    SolveGame(solve_game::Args),
    /// Run one closed-loop scenario and write trajectory.csv and metrics.json.
    Simulate(simulate::Args),
    /// Print the rolling-Nash first-stage gains and the LQR gain.
    Gains(gains::Args),
    /// Run the validation matrix in parallel (or a shard of it), or merge shards.
    Validate(validate::Args),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::ReproducePaper(a) => reproduce::run(a),
        Command::Linearize(a) => linearize::run(a),
        Command::SolveGame(a) => solve_game::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Gains(a) => gains::run(a),
        Command::Validate(a) => validate::run(a),
    }
}
