//! `cargo xtask solve-game FILE.json [--repeat K] [--json] [--all-stages] [--no-decouple]`: solve an
//! N-player open-loop LQ game read from JSON (schema in docs/dgame.md) and print the solution.
//!
//! Every solve ends with a verdict line, `Nash equilibrium: verified (gap G <= tol T)` or
//! `Nash equilibrium: NOT verified (...)` with the reason, and `--json` has `certificate.verified`
//! (and `certificate.tolerance`, `certificate.gap`). The gap is the certificate's largest relative
//! gap over the players: open-loop max(input_gap_rel, |cost_improvement_rel|), feedback
//! max(gain_gap_rel, feedforward_gap_rel). Players are numbered 1..P in the text and in the JSON.
//!
//! Exit statuses (docs/dgame.md, "Errors and limits"): 0 solved and verified; 1 a bad game file, a
//! size over a limit, no equilibrium (singular stage) or a non-finite equilibrium; 2 a usage error
//! (e.g. `--all-stages` without `--json`, `--repeat 0`); 3 solved and printed, but not verified: the
//! certificate's gap is over `--certificate-tol` or the certificate is unavailable (a non-convex
//! game, e.g. a negative R_ii: the "equilibrium" solves the first-order conditions but need not be
//! anyone's minimum).
//!
//! Reading the file and the solve are dgame's ([`dgame::json::read_game_text`]); the verdict, the
//! texts, the JSON objects and the timing are [`rollnash_viz::game`]'s; this module checks the
//! flags and prints.

use std::path::PathBuf;

use anyhow::Context;
use dgame::json::GameFile;
use dgame::{Solver, SolverSettings, solve_flops};
use rollnash_viz::game::{self as view, SolveReport, Verdict};

/// Largest `--repeat K`.
pub const MAX_REPEAT: u64 = 100_000;

/// Largest total work of `--repeat K`: K times the flops of one solve ([`dgame::solve_flops`]),
/// about ten minutes on the project's machine.
pub const MAX_REPEAT_FLOPS: f64 = 1e13;

/// Arguments of `solve-game`.
#[derive(clap::Args)]
pub struct Args {
    /// Game file (JSON; see docs/dgame.md, e.g. docs/examples/two_player_game.json).
    pub file: PathBuf,
    /// Solve K times (1..=100000, and K times the flops of one solve at most 1e13) and report the
    /// median wall time of one solve (gains and feedforward).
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
    // Default 1e-8: round-off gaps are about 1e-15 for the shipped example and 4e-12 for its
    // stationary iteration (docs/dgame.md), so 1e-8 leaves four orders of magnitude for
    // ill-conditioned games and is far below the gap of anything that is not an equilibrium.
    // Given as text: clap would print the f64 as 0.00000001.
    #[arg(long, value_name = "TOL", default_value = "1e-8", value_parser = parse_tol)]
    pub certificate_tol: f64,
    /// Solve the full recursion even when the game splits into independent sub-games
    /// (docs/dgame.md, "Decoupled games"); for comparing the two. Open-loop and finite-horizon
    /// feedback (the stationary solve is never split).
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

/// `--equilibrium`: open-loop Nash (dgame::Solver) or feedback Nash (dgame::FeedbackSolver,
/// dgame::stationary_feedback_nash).
use rollnash_rhc::InformationStructure as Equilibrium;

fn parse_tol(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} is not a finite number >= 0"))
    }
}

/// `Ok` when verified; otherwise the [`crate::Flagged`] error of exit status 3.
fn verdict_result(verdict: &Verdict, name: &str) -> anyhow::Result<()> {
    if verdict.verified() {
        Ok(())
    } else {
        Err(crate::Flagged(format!("{name}: {}", verdict.line())).into())
    }
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.stationary && args.equilibrium != Equilibrium::Feedback {
        crate::usage!("--stationary needs --equilibrium feedback");
    }
    if args.stationary && args.no_decouple {
        crate::usage!(
            "--no-decouple does not apply to --stationary (the stationary feedback solve is never split)"
        );
    }
    if args.stationary && (args.all_stages || args.repeat.is_some()) {
        crate::usage!("--all-stages and --repeat do not apply to --stationary");
    }
    let text = dgame::json::read_game_text(&args.file)?;
    // The error names the element (`A[0][0]`, `x0[1]`) as well as the line and column.
    let file: GameFile =
        serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
            .map_err(|e| {
                let path = e.path().to_string();
                anyhow::anyhow!("field `{path}`: {}", e.into_inner())
            })
            .with_context(|| format!("parsing {} as a game", args.file.display()))?;
    let (game, x0) = file
        .to_game()
        .with_context(|| format!("invalid game in {}", args.file.display()))?;
    let n = game.state_dim();
    let x0_given = x0.is_some();
    let x0 = x0.unwrap_or_else(|| vec![0.0; n]);
    let settings = SolverSettings::default()
        .with_rcond_tolerance(args.rcond_tolerance)
        .with_decouple(!args.no_decouple);
    if let Some(k) = args.repeat {
        let work = k as f64 * solve_flops(n, game.total_inputs(), game.players(), game.horizon());
        if work > MAX_REPEAT_FLOPS {
            anyhow::bail!(
                "--repeat {k} would take {} flops for this game ({} per solve), over the limit {} \
                 (about ten minutes); use a smaller K",
                dgame::Num(work),
                dgame::Num(work / k as f64),
                dgame::Num(MAX_REPEAT_FLOPS)
            );
        }
    }
    if args.equilibrium == Equilibrium::Feedback {
        return feedback(&args, game, &x0);
    }
    let mut solver = Solver::new(game, settings)
        .with_context(|| format!("setting up the solver for {}", args.file.display()))?;
    solver.solve().context("solving the game")?;
    let timing = match args.repeat {
        Some(k) => Some((k, view::median_solve_seconds(&mut solver, k)?)),
        None => None,
    };
    let eq = solver
        .equilibrium(&x0)
        .with_context(|| format!("the equilibrium of {} for its x0", args.file.display()))?
        .clone();
    let certificate = solver.certificate(&x0);
    let tol = args.certificate_tol;
    let verdict = view::open_loop_verdict(&certificate, tol);
    let name = args.file.display().to_string();
    let sol = solver.solution().context("solution missing after solve")?;
    if args.json {
        let value = view::open_loop_json(
            &solver,
            sol,
            &eq,
            &certificate,
            &verdict,
            tol,
            &x0,
            args.all_stages,
            timing,
        )?;
        println!("{}", serde_json::to_string(&value)?);
        return verdict_result(&verdict, &name);
    }
    let report = SolveReport {
        name: &name,
        game: solver.game(),
        blocks: solver.blocks(),
        solution: sol,
        equilibrium: &eq,
        certificate: &certificate,
        x0_given,
    };
    print!("{report}");
    println!("{}", verdict.line());
    if let Some((k, med)) = timing {
        println!("{}", view::timing_line(k, med));
    }
    verdict_result(&verdict, &name)
}

/// `--equilibrium feedback` (finite horizon, or `--stationary`).
fn feedback(args: &Args, game: dgame::Game, x0: &[f64]) -> anyhow::Result<()> {
    use dgame::{FeedbackSettings, FeedbackSolver, certify_stationary, stationary_feedback_nash};
    let name = args.file.display().to_string();
    let tol = args.certificate_tol;
    let settings = FeedbackSettings::default()
        .with_rcond_tolerance(args.rcond_tolerance)
        .with_decouple(!args.no_decouple);
    if args.stationary {
        // The iteration count is capped so the solve and its certificate fit the work limit:
        // a large game that converges in a few hundred steps still solves, and one that does
        // not converge stops within seconds ("did not converge after K iterations").
        use dgame::feedback::{stationary_iteration_cap, stationary_worst_iteration_flops};
        let (n, m, p) = (game.state_dim(), game.total_inputs(), game.players());
        let cap = stationary_iteration_cap(n, m, p, settings.max_iterations);
        let settings = match cap {
            Some(k) => {
                let per = stationary_worst_iteration_flops(n, m, p);
                eprintln!(
                    "{}",
                    view::stationary_cap_line(k, settings.max_iterations, per)
                );
                settings.with_max_iterations(k)
            }
            None => settings,
        };
        let st = stationary_feedback_nash(&game, settings).with_context(|| {
            let cap = match cap {
                Some(k) => format!(" (iterations capped at {k} by the work limit)"),
                None => String::new(),
            };
            format!("the stationary feedback Nash equilibrium of {name}{cap}")
        })?;
        let cert = certify_stationary(&game, &st, settings);
        let verdict = view::feedback_verdict(cert.as_ref(), tol);
        if args.json {
            let value = view::stationary_json(&st, cert.as_ref(), &verdict, tol)?;
            println!("{}", serde_json::to_string(&value)?);
        } else {
            print!(
                "{}",
                view::stationary_text(&name, &game, &st, cert.as_ref(), &verdict)
            );
        }
        return verdict_result(&verdict, &name);
    }
    let mut solver = FeedbackSolver::new(game, settings)
        .with_context(|| format!("setting up the feedback solver for {name}"))?;
    solver.solve().context("solving the feedback game")?;
    let timing = match args.repeat {
        Some(k) => Some((
            k,
            view::median_feedback_solve_seconds(&mut solver, k)
                .context("solving the feedback game")?,
        )),
        None => None,
    };
    let eq = solver
        .equilibrium(x0)
        .with_context(|| format!("the feedback equilibrium of {name} for its x0"))?
        .clone();
    let cert = solver.certificate();
    let verdict = view::feedback_verdict(cert.as_ref(), tol);
    let sol = solver.solution().context("solution missing after solve")?;
    if args.json {
        let value = view::feedback_json(
            sol,
            &eq,
            cert.as_ref(),
            &verdict,
            tol,
            x0,
            args.all_stages,
            timing,
        )?;
        println!("{}", serde_json::to_string(&value)?);
    } else {
        print!(
            "{}",
            view::feedback_text(&name, &solver, &eq, cert.as_ref(), &verdict, timing)
        );
    }
    verdict_result(&verdict, &name)
}
