//! `cargo xtask solve-game FILE.json [--repeat K] [--json] [--all-stages] [--no-decouple]`: solve an
//! N-player open-loop LQ game read from JSON (schema in docs/dgame.md) and print the solution.
//!
//! Exit statuses (docs/dgame.md, "Errors and limits"): 0 solved (also when the certificate is
//! unavailable, e.g. for a non-convex game: the JSON's `certificate` then says
//! `{"available": false, "reason": ...}`); 1 a bad game file, a size over a limit, no equilibrium
//! (singular stage) or a non-finite equilibrium; 2 a usage error (e.g. `--all-stages` without
//! `--json`, `--repeat 0`).

use std::io::Read;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use dgame::json::{CertificateJson, GameFile, SolutionFile};
use dgame::{Solver, SolverSettings, solve_flops};

/// Largest `--repeat K`.
pub const MAX_REPEAT: u64 = 100_000;

/// Largest total work of `--repeat K`: K times the flops of one solve ([`dgame::solve_flops`]),
/// about ten minutes on the project's machine.
pub const MAX_REPEAT_FLOPS: f64 = 1e13;

/// Largest game file read (bytes): a JSON text this long already parses into gigabytes.
pub const MAX_GAME_FILE_BYTES: u64 = 256 << 20;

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
    /// Solve the full recursion even when the game splits into independent sub-games
    /// (docs/dgame.md, "Decoupled games"); for comparing the two.
    #[arg(long)]
    pub no_decouple: bool,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The game file's text, refused above [`MAX_GAME_FILE_BYTES`] (also for endless files such as
/// /dev/zero, read only up to the limit).
fn read_limited(path: &std::path::Path) -> anyhow::Result<String> {
    let reading = || format!("reading {}", path.display());
    let file = std::fs::File::open(path).with_context(reading)?;
    let mut bytes = Vec::new();
    file.take(MAX_GAME_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .with_context(reading)?;
    if bytes.len() as u64 > MAX_GAME_FILE_BYTES {
        anyhow::bail!(
            "{} is larger than the limit of {} bytes (256 MiB) for a game file",
            path.display(),
            MAX_GAME_FILE_BYTES
        );
    }
    String::from_utf8(bytes).with_context(|| format!("{} is not UTF-8 text", path.display()))
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let text = read_limited(&args.file)?;
    let file: GameFile = serde_json::from_str(&text)
        .with_context(|| format!("parsing {} as a game", args.file.display()))?;
    let (game, x0) = file
        .to_game()
        .with_context(|| format!("invalid game in {}", args.file.display()))?;
    let n = game.state_dim();
    let x0_given = x0.is_some();
    let x0 = x0.unwrap_or_else(|| vec![0.0; n]);
    let (np, nh, dims) = (game.players(), game.horizon(), game.input_dims().to_vec());
    let (ti, affine) = (game.is_time_invariant(), game.is_affine());
    let settings = SolverSettings::default()
        .with_rcond_tolerance(args.rcond_tolerance)
        .with_decouple(!args.no_decouple);
    if let Some(k) = args.repeat {
        let work = k as f64 * solve_flops(n, game.total_inputs(), np, nh);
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
    let mut solver = Solver::new(game, settings)
        .with_context(|| format!("setting up the solver for {}", args.file.display()))?;
    solver.solve().context("solving the game")?;
    let timing = match args.repeat {
        Some(k) => {
            let mut times = Vec::with_capacity(usize::try_from(k)?);
            for _ in 0..k {
                let t = Instant::now();
                solver.solve()?;
                times.push(t.elapsed().as_secs_f64());
            }
            Some((k, median(times)))
        }
        None => None,
    };
    let eq = solver
        .equilibrium(&x0)
        .with_context(|| format!("the equilibrium of {} for its x0", args.file.display()))?
        .clone();
    let certificate = solver.certificate(&x0);
    let sol = solver.solution().context("solution missing after solve")?;
    if args.json {
        let mut out = SolutionFile::new(sol, Some(&eq), certificate.as_ref().ok(), args.all_stages);
        if let Err(e) = &certificate {
            out.diagnostics.certificate = CertificateJson::unavailable(e.to_string());
        }
        let mut value = serde_json::to_value(&out)?;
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
        return Ok(());
    }
    println!(
        "game: {} ({} players, n = {n}, m = {dims:?}, N = {nh})",
        args.file.display(),
        np
    );
    println!(
        "  {}, {}",
        if ti { "time-invariant" } else { "time-varying" },
        if affine {
            "with affine terms (drift and/or references)"
        } else {
            "no affine terms"
        }
    );
    if !x0_given {
        println!("  (no x0 in the file: using x0 = 0)");
    }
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
    let d = sol.diagnostics();
    println!(
        "stage systems: min |pivot| ratio {:.3e} (stage {}), min rcond {:.3e} (stage {})",
        d.min_pivot_ratio, d.min_pivot_stage, d.min_rcond, d.min_rcond_stage
    );
    for i in 0..np {
        let h = sol.gain(i, 0);
        println!("H_{}[0] ({} x {}):", i + 1, h.nrows(), h.ncols());
        for r in 0..h.nrows() {
            let row: Vec<String> = (0..h.ncols())
                .map(|c| format!("{:+.5e}", h[(r, c)]))
                .collect();
            println!("  [{}]", row.join(", "));
        }
        let f = sol.feedforward(i, 0);
        let fr: Vec<String> = (0..f.nrows()).map(|r| format!("{:+.5e}", f[r])).collect();
        println!("h_{}[0] = [{}]", i + 1, fr.join(", "));
    }
    for i in 0..np {
        let u = eq.input(i);
        let u0: Vec<String> = (0..u.nrows())
            .map(|r| format!("{:+.5e}", u[(r, 0)]))
            .collect();
        println!(
            "u_{}[0] = [{}]   Gamma_{} = {:.9e}",
            i + 1,
            u0.join(", "),
            i + 1,
            eq.costs()[i]
        );
    }
    let xn = eq.states().col(nh);
    let xs: Vec<String> = (0..n).map(|r| format!("{:+.4e}", xn[r])).collect();
    println!("x[N] = [{}]", xs.join(", "));
    match &certificate {
        Ok(c) => {
            for p in &c.players {
                println!(
                    "certificate player {}: input gap {:.3e} (rel {:.3e}), cost improvement {:.3e} (rel {:.3e})",
                    p.player + 1,
                    p.input_gap,
                    p.input_gap_rel,
                    p.cost_improvement,
                    p.cost_improvement_rel
                );
            }
        }
        Err(e) => println!("certificate unavailable: {e}"),
    }
    if let Some((k, med)) = timing {
        println!(
            "median wall time of one solve over {k} solves: {:.1} us",
            med * 1e6
        );
    }
    Ok(())
}
