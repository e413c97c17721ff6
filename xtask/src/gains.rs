//! `cargo xtask gains [--rho-w1 X] [--rho-w2 Y] [--alpha-f DEG] [--json] [--export-game FILE]`: the
//! rolling-Nash first-stage gains H_u1[0], H_u2[0] and the centralized LQR gain K at the paper's design
//! point, with the spectral radius of each discrete closed loop. Signs are the paper's:
//! u - u_eq = -H x_delta and -K x_delta. `--export-game` also writes the rolling-Nash game as a dgame
//! JSON game file.

use rollnash_scenarios::builtin::paper_scenario1;
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::controllers::Design;
use serde_json::json;

/// Arguments of `cargo xtask gains`.
#[derive(clap::Args)]
pub struct Args {
    /// rho_w1 (R_11 = rho_w1 diag(20, 100, 100, 100)), finite and > 0.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    rho_w1: f64,
    /// rho_w2 (R_22 = rho_w2 I_4), finite and > 0.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    rho_w2: f64,
    /// Formation angle alpha_F (degrees), finite.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    alpha_f: f64,
    /// Print one JSON object {"nash": {"H_u1", "H_u2", "spectral_radius"}, "lqr": {"K", "spectral_radius"}}.
    #[arg(long)]
    json: bool,
    /// Also write the rolling-Nash regulation game at this design point (A_d, B_u1, B_u2, Q_i = S_i,
    /// R_ii, N, no x0) as a dgame game file, for `cargo xtask solve-game` or any dgame user.
    #[arg(long, value_name = "FILE")]
    export_game: Option<std::path::PathBuf>,
}

fn rows(g: &[[f64; 26]], r: std::ops::Range<usize>) -> Vec<Vec<f64>> {
    g[r].iter().map(|row| row.to_vec()).collect()
}

/// Checks a weight given on the command line (`--rho-w1`, `--rho-w2`, also used by `simulate`):
/// the error names the flag, not the scenario field it overrides.
pub(crate) fn check_rho(flag: &str, v: f64) -> anyhow::Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        anyhow::bail!(
            "{flag} = {}: must be finite and > 0 (it scales a control weight R_ii)",
            rollnash_model::fmt_num(v)
        )
    }
}

/// Checks an angle given on the command line (degrees): finite.
pub(crate) fn check_finite_flag(flag: &str, v: f64) -> anyhow::Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        anyhow::bail!("{flag} = {}: must be finite", rollnash_model::fmt_num(v))
    }
}

/// Runs `cargo xtask gains`.
pub fn run(args: Args) -> anyhow::Result<()> {
    check_rho("--rho-w1", args.rho_w1)?;
    check_rho("--rho-w2", args.rho_w2)?;
    check_finite_flag("--alpha-f", args.alpha_f)?;
    if let Some(path) = &args.export_game {
        crate::outdir::check_file("--export-game", path)?;
    }
    let mut s = paper_scenario1();
    s.alpha_f_deg = args.alpha_f;
    s.controller.rho_w1 = args.rho_w1;
    s.controller.rho_w2 = args.rho_w2;
    s.controller.mode = ControllerMode::Cached;
    s.validate()?;
    s.controller.kind = ControllerKind::Nash;
    let nash = Design::for_scenario(&s)?;
    s.controller.kind = ControllerKind::Lqr;
    let lqr = Design::for_scenario(&s)?;
    if let Some(path) = &args.export_game {
        let controller = nash
            .rolling_nash()
            .ok_or(rollnash_scenarios::controllers::DesignError::NoController)?;
        let mut file = dgame::json::GameFile::from_game(controller.solver().game(), None);
        file.comment = Some(format!(
            "The paper's rolling-Nash regulation game: Table 1 parameters, alpha_F = {} deg, beta = 45 deg, \
             f_s = {} Hz, N = {}, rho_w1 = {}, rho_w2 = {}; written by `cargo xtask gains --export-game`. \
             State order: {}. Inputs: Drone 1 (Fz, Mx, My, Mz), Drone 2 (same).",
            args.alpha_f,
            s.design.f_s,
            s.controller.horizon_steps,
            args.rho_w1,
            args.rho_w2,
            rollnash_model::index::STATE_NAMES.join(", ")
        ));
        let text = serde_json::to_string(&file)?;
        crate::outdir::write_file(path, text + "\n")?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        let out = json!({
            "nash": {
                "H_u1": rows(&nash.gain[..], 0..4),
                "H_u2": rows(&nash.gain[..], 4..8),
                "spectral_radius": nash.spectral_radius,
            },
            "lqr": {
                "K": rows(&lqr.gain[..], 0..8),
                "spectral_radius": lqr.spectral_radius,
            },
        });
        println!("{}", serde_json::to_string(&out)?);
        return Ok(());
    }
    println!(
        "design: Table 1 parameters, alpha_F = {} deg, beta = 45 deg, f_s = {} Hz, N = {}, rho_w1 = {}, rho_w2 = {}",
        args.alpha_f, s.design.f_s, s.controller.horizon_steps, args.rho_w1, args.rho_w2
    );
    println!(
        "rolling Nash: closed-loop spectral radius {:.9}",
        nash.spectral_radius
    );
    println!(
        "LQR:          closed-loop spectral radius {:.9}",
        lqr.spectral_radius
    );
    let names = rollnash_model::index::STATE_NAMES;
    let inputs = rollnash_model::index::INPUT_NAMES;
    for (title, g) in [("H[0] (Nash)", &nash.gain), ("K (LQR)", &lqr.gain)] {
        println!("\n{title}: largest |entry| per input");
        for (r, row) in g.iter().enumerate() {
            let (c, v) = row
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(c, v)| (c, *v))
                .unwrap_or((0, 0.0));
            println!("  {:>4}: {:>12.5} on {}", inputs[r], v, names[c]);
        }
    }
    println!("\n(--json prints the full matrices)");
    Ok(())
}
