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
//! Reading the file, the solve, its timing and the summary text are dgame's
//! ([`dgame::json::read_game_text`], [`dgame::report`]); this module checks the flags and prints.

use std::path::PathBuf;

use anyhow::Context;
use dgame::json::{CertificateJson, GameFile, SolutionFile};
use dgame::{SolveReport, Solver, SolverSettings, solve_flops};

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

/// The certificate's verdict: the largest relative gap checked against the tolerance, or why
/// there is no certificate.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// gap <= tol.
    Verified {
        /// The largest relative gap.
        gap: f64,
        /// `--certificate-tol`.
        tol: f64,
    },
    /// gap > tol (or NaN).
    GapTooLarge {
        /// The largest relative gap.
        gap: f64,
        /// `--certificate-tol`.
        tol: f64,
    },
    /// No certificate (a non-convex game, an overflowing best response).
    Unavailable(String),
}

impl Verdict {
    /// The verdict of a certificate with largest relative gap `gap`, or of its error.
    pub fn of(gap: Result<f64, String>, tol: f64) -> Self {
        match gap {
            Ok(gap) if gap <= tol => Verdict::Verified { gap, tol },
            Ok(gap) => Verdict::GapTooLarge { gap, tol },
            Err(e) => Verdict::Unavailable(e),
        }
    }

    /// Whether the equilibrium is verified.
    pub fn verified(&self) -> bool {
        matches!(self, Verdict::Verified { .. })
    }

    /// The verdict line of the text output.
    pub fn line(&self) -> String {
        match self {
            Verdict::Verified { gap, tol } => {
                format!("Nash equilibrium: verified (gap {gap:.3e} <= tol {tol:e})")
            }
            Verdict::GapTooLarge { gap, tol } => format!(
                "Nash equilibrium: NOT verified (certificate gap {gap:.3e} > tol {tol:e}; a player's \
                 best response differs from its equilibrium strategy)"
            ),
            Verdict::Unavailable(e) => format!(
                "Nash equilibrium: NOT verified (certificate unavailable: {e}; the printed \
                 solution solves the first-order conditions but need not be an equilibrium)"
            ),
        }
    }

    /// `Ok` when verified; otherwise the [`crate::Flagged`] error of exit status 3.
    fn result(&self, name: &str) -> anyhow::Result<()> {
        if self.verified() {
            Ok(())
        } else {
            Err(crate::Flagged(format!("{name}: {}", self.line())).into())
        }
    }

    /// Adds `verified`, `tolerance` and `gap` to a JSON `certificate` object and numbers its
    /// `players[].player` 1..P (the text's numbering).
    fn annotate(&self, cert: &mut serde_json::Value, tol: f64) {
        let Some(map) = cert.as_object_mut() else {
            return;
        };
        map.insert("verified".into(), serde_json::json!(self.verified()));
        map.insert("tolerance".into(), serde_json::json!(tol));
        if let Verdict::Verified { gap, .. } | Verdict::GapTooLarge { gap, .. } = self {
            map.insert("gap".into(), serde_json::json!(gap));
        }
        if let Some(players) = map.get_mut("players").and_then(|p| p.as_array_mut()) {
            for p in players {
                if let Some(n) = p.get("player").and_then(serde_json::Value::as_u64) {
                    p["player"] = serde_json::json!(n + 1);
                }
            }
        }
    }
}

/// The open-loop certificate's largest relative gap.
fn open_loop_gap(c: &dgame::NashCertificate) -> f64 {
    c.max_input_gap_rel().max(c.max_cost_improvement_rel())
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
        Some(k) => Some((k, dgame::report::median_solve_seconds(&mut solver, k)?)),
        None => None,
    };
    let eq = solver
        .equilibrium(&x0)
        .with_context(|| format!("the equilibrium of {} for its x0", args.file.display()))?
        .clone();
    let certificate = solver.certificate(&x0);
    let verdict = Verdict::of(
        certificate
            .as_ref()
            .map(open_loop_gap)
            .map_err(|e| e.to_string()),
        args.certificate_tol,
    );
    let name = args.file.display().to_string();
    let sol = solver.solution().context("solution missing after solve")?;
    if args.json {
        let mut out = SolutionFile::new(sol, Some(&eq), certificate.as_ref().ok(), args.all_stages);
        if let Err(e) = &certificate {
            out.diagnostics.certificate = CertificateJson::unavailable(e.to_string());
        }
        let mut value = serde_json::to_value(&out)?;
        verdict.annotate(
            &mut value["diagnostics"]["certificate"],
            args.certificate_tol,
        );
        if let serde_json::Value::Object(map) = &mut value {
            map.insert("x0".into(), serde_json::json!(x0));
            let blocks: Vec<_> = solver
                .blocks()
                .iter()
                .map(|b| serde_json::json!({"states": b.states(), "inputs": b.inputs()}))
                .collect();
            map.insert("blocks".into(), serde_json::json!(blocks));
            if let Err(e) = &certificate {
                map.insert("certificate_error".into(), serde_json::json!(e.to_string()));
            }
            if let Some((k, med)) = timing {
                map.insert(
                    "timing".into(),
                    serde_json::json!({"repeat": k, "median_solve_seconds": med}),
                );
            }
        }
        println!("{}", serde_json::to_string(&value)?);
        return verdict.result(&name);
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
        println!(
            "median wall time of one solve over {k} solves: {:.1} us",
            med * 1e6
        );
    }
    verdict.result(&name)
}

/// `--equilibrium feedback` (finite horizon, or `--stationary`).
fn feedback(args: &Args, game: dgame::Game, x0: &[f64]) -> anyhow::Result<()> {
    use dgame::feedback::{FeedbackCertificateJson, FeedbackFile, StationaryFile};
    use dgame::{FeedbackSettings, FeedbackSolver, certify_stationary, stationary_feedback_nash};
    let name = args.file.display().to_string();
    let settings = FeedbackSettings::default()
        .with_rcond_tolerance(args.rcond_tolerance)
        .with_decouple(!args.no_decouple);
    if args.stationary {
        // The iteration count is capped so the solve and its certificate fit the work limit:
        // a large game that converges in a few hundred steps still solves, and one that does
        // not converge stops within seconds ("did not converge after K iterations").
        use dgame::feedback::{
            MAX_STATIONARY_FLOPS, stationary_certificate_iteration_flops,
            stationary_iteration_flops,
        };
        let (n, m, p) = (game.state_dim(), game.total_inputs(), game.players());
        let per = stationary_iteration_flops(n, m, p)
            .max(stationary_certificate_iteration_flops(n, m, p));
        let fits = (MAX_STATIONARY_FLOPS / per).floor();
        let capped = fits >= 1.0 && fits < settings.max_iterations as f64;
        let settings = if capped {
            let k = fits as usize;
            eprintln!(
                "solve-game: at most {k} iterations (not {}): {k} iterations of {:.3e} flops fit the work limit {:.0e} flops (dgame::feedback::MAX_STATIONARY_FLOPS)",
                settings.max_iterations, per, MAX_STATIONARY_FLOPS
            );
            settings.with_max_iterations(k)
        } else {
            settings
        };
        let st = stationary_feedback_nash(&game, settings).with_context(|| {
            let cap = if capped {
                format!(
                    " (iterations capped at {} by the work limit)",
                    settings.max_iterations
                )
            } else {
                String::new()
            };
            format!("the stationary feedback Nash equilibrium of {name}{cap}")
        })?;
        let cert = certify_stationary(&game, &st, settings);
        let verdict = feedback_verdict(cert.as_ref(), args.certificate_tol);
        if args.json {
            let mut out = StationaryFile::new(&st, cert.as_ref().ok());
            if let Err(e) = &cert {
                out.certificate = FeedbackCertificateJson::unavailable(e.to_string());
            }
            let mut value = serde_json::to_value(&out)?;
            verdict.annotate(&mut value["certificate"], args.certificate_tol);
            println!("{}", serde_json::to_string(&value)?);
            return verdict.result(&name);
        }
        println!(
            "{name}: stationary feedback Nash equilibrium of {} players, n = {}",
            game.players(),
            game.state_dim()
        );
        println!(
            "coupled Riccati iteration: {} steps, relative residual {:.3e}, closed-loop spectral radius {:.6}",
            st.iterations, st.residual, st.spectral_radius
        );
        for (i, h) in st.gains.iter().enumerate() {
            println!(
                "player {}: H_{} is {}x{}, max |entry| {:.6e}",
                i + 1,
                i + 1,
                h.nrows(),
                h.ncols(),
                h.col_iter()
                    .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
                    .fold(0.0_f64, |m, v| m.max(v.abs()))
            );
        }
        print_certificate(cert.as_ref().map_err(|e| e.to_string()));
        println!("{}", verdict.line());
        return verdict.result(&name);
    }
    let mut solver = FeedbackSolver::new(game, settings)
        .with_context(|| format!("setting up the feedback solver for {name}"))?;
    solver.solve().context("solving the feedback game")?;
    let timing = match args.repeat {
        Some(k) => {
            let mut times = Vec::with_capacity(k as usize);
            for _ in 0..k {
                let t = std::time::Instant::now();
                solver.solve().context("solving the feedback game")?;
                times.push(t.elapsed().as_secs_f64());
            }
            times.sort_unstable_by(f64::total_cmp);
            Some((k, times[times.len() / 2]))
        }
        None => None,
    };
    let eq = solver
        .equilibrium(x0)
        .with_context(|| format!("the feedback equilibrium of {name} for its x0"))?
        .clone();
    let cert = solver.certificate();
    let verdict = feedback_verdict(cert.as_ref(), args.certificate_tol);
    let sol = solver.solution().context("solution missing after solve")?;
    if args.json {
        let mut out = FeedbackFile::new(sol, Some(&eq), cert.as_ref().ok(), args.all_stages);
        if let Err(e) = &cert {
            out.certificate = FeedbackCertificateJson::unavailable(e.to_string());
        }
        let mut value = serde_json::to_value(&out)?;
        verdict.annotate(&mut value["certificate"], args.certificate_tol);
        if let serde_json::Value::Object(map) = &mut value {
            map.insert("x0".into(), serde_json::json!(x0));
            if let Some((k, med)) = timing {
                map.insert(
                    "timing".into(),
                    serde_json::json!({"repeat": k, "median_solve_seconds": med}),
                );
            }
        }
        println!("{}", serde_json::to_string(&value)?);
        return verdict.result(&name);
    }
    let g = solver.game();
    println!(
        "{name}: feedback Nash equilibrium of {} players, n = {}, horizon {}",
        g.players(),
        g.state_dim(),
        g.horizon()
    );
    let blocks = solver.blocks();
    if blocks.len() > 1 {
        let sizes: Vec<String> = blocks
            .iter()
            .map(|b| format!("{} states + {} inputs", b.states().len(), b.inputs().len()))
            .collect();
        println!(
            "  decouples into {} independent sub-games: {}",
            blocks.len(),
            sizes.join(", ")
        );
    }
    for (i, c) in eq.costs().iter().enumerate() {
        println!("player {}: cost Gamma_{} = {c:.9e}", i + 1, i + 1);
    }
    print_certificate(cert.as_ref().map_err(|e| e.to_string()));
    println!("{}", verdict.line());
    if let Some((k, med)) = timing {
        println!(
            "median wall time of one solve over {k} solves: {:.1} us",
            med * 1e6
        );
    }
    verdict.result(&name)
}

/// The verdict of a feedback certificate (largest relative gain or feedforward gap).
fn feedback_verdict(
    cert: Result<&dgame::FeedbackCertificate, &dgame::DgameError>,
    tol: f64,
) -> Verdict {
    Verdict::of(
        cert.map(dgame::FeedbackCertificate::max_gap_rel)
            .map_err(|e| e.to_string()),
        tol,
    )
}

/// The certificate's line of the text output.
fn print_certificate(cert: Result<&dgame::FeedbackCertificate, String>) {
    match cert {
        Ok(c) => println!(
            "certificate: largest relative gap of a player's best response to the others' laws: gain {:.3e}, feedforward {:.3e}",
            c.max_gain_gap_rel(),
            c.max_feedforward_gap_rel()
        ),
        Err(e) => println!("certificate unavailable: {e}"),
    }
}
