//! `cargo xtask solve-game`: solve an N-player LQ game read from JSON (schema, verdict and exit
//! statuses in docs/dgame.md). The reading, the checks of the flags' combinations, the solve and
//! the rendering are [`rollnash_viz::solve_game`]'s; this module parses the flags and prints.

use std::path::PathBuf;

use dgame::SolverSettings;
use rollnash_viz::solve_game::{SolveOptions, parse_certificate_tol, solve_game_file};

/// Largest `--repeat K`.
pub const MAX_REPEAT: u64 = 100_000;

/// Arguments of `solve-game`.
#[derive(clap::Args)]
pub struct Args {
    /// Game file (JSON; see docs/dgame.md, e.g. docs/examples/two_player_game.json).
    pub file: PathBuf,
    /// Solve K times (1..=100000; K times one solve's flops, with --stationary its iteration cap's,
    /// at most 1e13) and report the median wall time of one solve.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..=MAX_REPEAT))]
    pub repeat: Option<u64>,
    /// Print one JSON object (H0, u, x, costs, diagnostics, ...) instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// With --json, also print H_i[k], h_i[k] and P_i[k] for every stage.
    #[arg(long, requires = "json")]
    pub all_stages: bool,
    /// Reject a stage system whose reciprocal 1-norm condition number is at or below this.
    #[arg(long, default_value_t = SolverSettings::default().rcond_tolerance)]
    pub rcond_tolerance: f64,
    /// Largest relative certificate gap for the verdict "verified" (finite, >= 0). A gap over it,
    /// or an unavailable certificate, exits with status 3 after printing everything.
    // Default dgame::DEFAULT_CERTIFICATE_TOLERANCE (1e-8; its doc says why), far below the gap
    // of anything that is not an equilibrium. Given as text: clap would print the f64 as
    // 0.00000001; tests/solve_game_verdict.rs pins the two together.
    #[arg(long, value_name = "TOL", default_value = "1e-8", value_parser = parse_certificate_tol)]
    pub certificate_tol: f64,
    /// Solve the full recursion even when the game splits into independent sub-games
    /// (docs/dgame.md, "Decoupled games"); for comparing the two. Every solve, the stationary
    /// one included.
    #[arg(long)]
    pub no_decouple: bool,
    /// The information structure: `open-loop` (default; every player knows x0 only) or
    /// `feedback` (stagewise, Markov-perfect: each player's law reacts to the state; docs/dgame.md,
    /// "Feedback Nash equilibria").
    #[arg(long, value_parser = crate::equilibrium_parser(), default_value = "open-loop")]
    pub equilibrium: Equilibrium,
    /// With `--equilibrium feedback`: the stationary (infinite-horizon) equilibrium of a
    /// time-invariant game instead of the finite-horizon one.
    #[arg(long)]
    pub stationary: bool,
}

/// `--equilibrium`: open-loop Nash (dgame::Solver) or feedback Nash (dgame::Solver,
/// dgame::stationary_feedback_nash).
use rollnash_rhc::InformationStructure as Equilibrium;

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let opts = SolveOptions {
        file: &args.file,
        repeat: args.repeat,
        json: args.json,
        all_stages: args.all_stages,
        rcond_tolerance: args.rcond_tolerance,
        certificate_tol: args.certificate_tol,
        no_decouple: args.no_decouple,
        feedback: args.equilibrium == Equilibrium::Feedback,
        stationary: args.stationary,
    };
    opts.check().map_err(|e| crate::Usage(e.to_string()))?;
    let solved = solve_game_file(&opts, &mut |line| eprintln!("{line}"))?;
    print!("{}", solved.stdout);
    crate::flagged(solved.flag())
}
