//! `cargo xtask`: the rollnash task runner, one subcommand a module.
//!
//! Run `cargo xtask` with no arguments for the list of subcommands.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

// Feature pins only (xtask/Cargo.toml, docs/decisions.md B4): not used in code.
use itertools as _;
use zerocopy as _;

use clap::builder::TypedValueParser as _;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod animate;
mod flags;
mod gains;
mod interrupt;
mod linearize;
mod multi_drone;
mod outdir;
mod plot;
mod progress;
mod reproduce;
mod robustness;
mod simulate;
mod solve_game;
mod time_varying;
mod tune;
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
    /// Solve an N-player LQ game (open-loop or feedback Nash) from a JSON file.
    SolveGame(solve_game::Args),
    /// Run one closed-loop scenario and write trajectory.csv and metrics.json.
    Simulate(simulate::Args),
    /// Print the rolling-Nash first-stage gains and the LQR gain.
    Gains(gains::Args),
    /// Run the validation matrix in parallel (or a shard of it), or merge shards.
    Validate(validate::Args),
    /// Fly the paper's scenarios with N drones and coalitions (the table of docs/multi-drone.md).
    MultiDrone(multi_drone::Args),
    /// Run a scheduled scenario (payload pickup, turning formation) with the schedule known and
    /// unknown, both controllers and every adaptation (the tables and figures of
    /// docs/time-varying.md).
    TimeVarying(time_varying::Args),
    /// The linear delay margins of each controller and execution, and the gust response figure
    /// (docs/robustness.md).
    Robustness(robustness::Args),
    /// Search the weights of rolling Nash and LQR for Pareto fronts of Table 2 metrics
    /// (docs/tuning.md).
    Tune(tune::Args),
    /// The standard figures of one or more runs (SVG and PNG), several runs overlaid.
    Plot(plot::Args),
    /// A GIF of one run's flight (two runs side by side), or one frame as PNG.
    Animate(animate::Args),
}

/// Exit statuses of every subcommand (README, "Errors and exit statuses").
pub mod status {
    /// The command did what it was asked and every run it made is clean.
    pub const OK: u8 = 0;
    /// An error: bad input, an unusable output directory, an IO failure. Nothing was run, or
    /// nothing of the failed step was written.
    pub const ERROR: u8 = 1;
    /// A command-line usage error (clap's status: unknown flag, missing or malformed argument).
    pub const USAGE: u8 = 2;
    /// The command ran and wrote all its files, but a run ended flagged (diverged, a slack cable,
    /// the controller failed) or a check it reports failed; stderr says which in one line.
    pub const FLAGGED: u8 = 3;
}

/// The `--mode` value parser: the names of `rollnash_rhc::SolveMode` (listed in `--help` and in
/// the usage error of a wrong name).
fn solve_mode_parser() -> impl clap::builder::TypedValueParser<Value = rollnash_rhc::SolveMode> {
    clap::builder::PossibleValuesParser::new(rollnash_rhc::SolveMode::NAMES)
        .try_map(|name| name.parse::<rollnash_rhc::SolveMode>())
}

/// The `--equilibrium` flag's parser (`open-loop` or `feedback`, the one type
/// [`rollnash_rhc::InformationStructure`]), shared by every subcommand that takes it.
fn equilibrium_parser()
-> impl clap::builder::TypedValueParser<Value = rollnash_rhc::InformationStructure> {
    clap::builder::PossibleValuesParser::new(rollnash_rhc::InformationStructure::NAMES)
        .try_map(|name| name.parse::<rollnash_rhc::InformationStructure>())
}

/// `rel` inside the repository (xtask lives one level below its root): where the default specs,
/// scenarios and golden files are, whatever directory the command runs in.
fn repo_path(rel: &str) -> std::path::PathBuf {
    let xtask = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    xtask.parent().unwrap_or(xtask).join(rel)
}

/// A usage error that the argument parser cannot see (a malformed value of a flag parsed by the
/// subcommand, such as `--rho-w 1=`, or a combination of flags that does not apply): the process
/// exits with [`status::USAGE`], as for clap's own usage errors.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

/// A library error as a [`Usage`] error (exit status 2) when it is a malformed flag value
/// (`usage`, the error's `is_usage()`), else as an ordinary error.
pub fn usage_or_error<E>(usage: bool, e: E) -> anyhow::Error
where
    E: std::error::Error + Send + Sync + 'static,
{
    if usage {
        anyhow::Error::new(Usage(e.to_string()))
    } else {
        anyhow::Error::new(e)
    }
}

/// A command that completed and wrote its outputs, but whose result is flagged: the process exits
/// with [`status::FLAGGED`] and prints this one-line summary on stderr.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Flagged(pub String);

/// `Ok` for a clean result, else a [`Flagged`] error with the flag's line.
fn flagged(flag: Option<String>) -> anyhow::Result<()> {
    flag.map_or(Ok(()), |f| Err(Flagged(f).into()))
}

fn main() -> ExitCode {
    // Writing to a closed pipe (`cargo xtask linearize | head -1`) ends the process quietly by
    // SIGPIPE, as it does for cat or grep, instead of a panic in println!.
    sigpipe::reset();
    interrupt::install();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::ReproducePaper(a) => reproduce::run(a),
        Command::Linearize(a) => linearize::run(a),
        Command::SolveGame(a) => solve_game::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Gains(a) => gains::run(a),
        Command::MultiDrone(a) => multi_drone::run(a),
        Command::TimeVarying(a) => time_varying::run(a),
        Command::Robustness(a) => robustness::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Animate(a) => animate::run(a),
    };
    match result {
        Ok(()) => ExitCode::from(status::OK),
        Err(e) => {
            if let Some(flagged) = e.downcast_ref::<Flagged>() {
                eprintln!("flagged: {flagged}");
                return ExitCode::from(status::FLAGGED);
            }
            if let Some(usage) = e.downcast_ref::<Usage>() {
                eprintln!("error: {usage}\n\nFor more information, try '--help'.");
                return ExitCode::from(status::USAGE);
            }
            // The error chain, one cause a line; never the backtrace anyhow may have captured
            // (RUST_BACKTRACE is for bugs, which panic and keep theirs).
            eprintln!("error: {e}");
            let mut last = e.to_string();
            for cause in e.chain().skip(1) {
                let text = cause.to_string();
                // Many messages already end with their source's text: print each only once.
                if !last.contains(&text) {
                    eprintln!("  caused by: {text}");
                }
                last = text;
            }
            ExitCode::from(status::ERROR)
        }
    }
}
