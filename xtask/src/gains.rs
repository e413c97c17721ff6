//! `cargo xtask gains [--drones N] [--params FILE] [--rho-w1 X] [--rho-w2 Y] [--rho-w J=X ...]
//! [--coalition 1,2 ...] [--alpha-f DEG] [--equilibrium open-loop|feedback] [--json]
//! [--export-game FILE]`: the rolling-Nash first-stage gains (of the open-loop or feedback Nash
//! equilibrium) and the centralized LQR gain K at the paper's design point, with the spectral radius of each
//! discrete closed loop. Signs are the paper's: u - u_eq = -H x_delta and -K x_delta. `--export-game`
//! also writes the two-drone rolling-Nash game as a dgame JSON game file. With `--drones N` (N >= 3),
//! `--coalition` or a `--params` file with a `drones` array, the N-drone design of
//! `rollnash_scenarios::fleet_design`. The designs and their text and JSON are
//! `rollnash_scenarios::gains_report`'s; this module checks the flags and prints.

use rollnash_model::{FleetParams, ModelParams};
use rollnash_scenarios::builtin::paper_scenario1;
use rollnash_scenarios::gains_report::{fleet_gains_json, fleet_gains_text, paper_gains};

/// Arguments of `cargo xtask gains`.
#[derive(clap::Args)]
pub struct Args {
    /// rho_w1 (R_11 = rho_w1 diag(20, 100, 100, 100)), in [1e-6, 1e6]; default 1. Same as --rho-w 1=X.
    #[arg(long, allow_negative_numbers = true)]
    rho_w1: Option<f64>,
    /// rho_w2 (R_22 = rho_w2 I_4) of Drone 2 only, in [1e-6, 1e6]; default 1. Same as --rho-w 2=X.
    #[arg(long, allow_negative_numbers = true)]
    rho_w2: Option<f64>,
    /// Formation angle alpha_F (degrees), finite.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    alpha_f: f64,
    /// Print one JSON object {"players", "nash": {"H", "H_u1", "H_u2", "spectral_radius"}, "lqr":
    /// {"K", "spectral_radius"}}; with --drones N > 2 or --coalition: {"drones", "players", "nash":
    /// {"H", "spectral_radius"}, "lqr": {"K", "spectral_radius"}} (H: one gain per player).
    #[arg(long)]
    json: bool,
    /// Also write the rolling-Nash regulation game at this design point (A_d, B_u1, B_u2, Q_i = S_i,
    /// R_ii, N, no x0) as a dgame game file, for `cargo xtask solve-game` or any dgame user (two
    /// drones without coalitions).
    #[arg(long, value_name = "FILE")]
    export_game: Option<std::path::PathBuf>,
    /// Number of drones N (2..=16). With two-drone parameters, N >= 3 is the N-drone model in a
    /// regular formation; with a `drones` array in --params, N is its length (this flag may be left
    /// out; if given it must agree). Default 2.
    #[arg(long, allow_negative_numbers = true)]
    drones: Option<usize>,
    /// Design parameter file (.toml or .json; missing fields take the Table 1 values): the
    /// two-drone keys, or m_p, g, f_s and a `drones` array of {m_q, inertia_q, l_r, azimuth_deg}.
    /// Default: Table 1.
    #[arg(long, value_name = "FILE")]
    params: Option<std::path::PathBuf>,
    /// rho_wJ = X for drone J (R_JJ = X diag(...)), repeatable; --rho-w1/--rho-w2 are J = 1, 2.
    #[arg(long = "rho-w", value_name = "J=X")]
    rho_w: Vec<String>,
    /// A coalition of drones (comma-separated, 1-based), repeatable; drones in no coalition play
    /// alone. The players are ordered by their smallest drone.
    #[arg(long, value_name = "J,K,...")]
    coalition: Vec<String>,
    /// The rolling Nash controller's equilibrium: `open-loop` (default, the paper) or `feedback`
    /// (the first stage of the feedback Nash equilibrium of the same game). The LQR and the
    /// exported game do not depend on it.
    #[arg(long, value_parser = crate::equilibrium_parser(), default_value = "open-loop")]
    equilibrium: rollnash_rhc::InformationStructure,
}

/// rho_wj for each of the `n` drones from --rho-w1, --rho-w2 and --rho-w J=X (each drone at most
/// once).
fn rho_list(args: &Args, n: usize) -> anyhow::Result<Vec<f64>> {
    let mut rho: Vec<Option<(f64, String)>> = vec![None; n];
    let mut set = |j: usize, x: f64, flag: String| -> anyhow::Result<()> {
        if j == 0 || j > n {
            anyhow::bail!("{flag}: drone {j} does not exist (the drones are 1..{n})");
        }
        if flag.starts_with("--rho-w ") {
            crate::flags::check_rho(&format!("rho_w{j} ({flag})"), x)?;
        }
        if let Some((_, first)) = &rho[j - 1] {
            anyhow::bail!("{flag}: rho_w{j} is already given by {first}");
        }
        rho[j - 1] = Some((x, flag));
        Ok(())
    };
    // --rho-w1/--rho-w2 (checked above) when given.
    if let Some(x) = args.rho_w1 {
        set(1, x, "--rho-w1".into())?;
    }
    if let Some(x) = args.rho_w2 {
        set(2, x, "--rho-w2".into())?;
    }
    for v in &args.rho_w {
        let flag = format!("--rho-w {v}");
        let Some((j, x)) = v.split_once('=') else {
            crate::usage!("{flag}: expected J=X, e.g. --rho-w 3=2.5");
        };
        let Ok(j) = j.trim().parse::<usize>() else {
            crate::usage!("{flag}: J = `{j}` is not a drone number");
        };
        let Ok(x) = x.trim().parse::<f64>() else {
            crate::usage!("{flag}: X = `{x}` is not a number");
        };
        set(j, x, flag)?;
    }
    Ok(rho.into_iter().map(|r| r.map_or(1.0, |(x, _)| x)).collect())
}

/// The coalitions of --coalition (1-based drone lists).
fn coalitions(args: &Args) -> anyhow::Result<Vec<Vec<usize>>> {
    args.coalition
        .iter()
        .map(|c| {
            c.split(',')
                .map(|d| {
                    d.trim().parse::<usize>().map_err(|_| {
                        anyhow::Error::new(crate::Usage(format!(
                            "--coalition {c}: `{d}` is not a drone number (1-based)"
                        )))
                    })
                })
                .collect()
        })
        .collect()
}

/// Runs `cargo xtask gains`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(x) = args.rho_w1 {
        crate::flags::check_rho("--rho-w1", x)?;
    }
    if let Some(x) = args.rho_w2 {
        crate::flags::check_rho("--rho-w2", x)?;
    }
    crate::flags::check_finite_flag("--alpha-f", args.alpha_f)?;
    if let Some(n) = args.drones {
        crate::flags::check_drones(n)?;
    }
    let params = match &args.params {
        Some(p) => crate::flags::read_params(p)?,
        None => ModelParams::default(),
    };
    let n = args.drones.unwrap_or(params.drones());
    // A `drones` file and --drones must agree; checked before the weights, which are per drone.
    let fleet_params = crate::flags::fleet_params(&params, Some(n), args.params.as_deref())?;
    let rho = rho_list(&args, n)?;
    let coalitions = coalitions(&args)?;
    let file = args.params.as_ref().map(|p| p.display().to_string());
    let label = file.as_ref().map_or_else(
        || "Table 1 parameters".to_string(),
        |f| format!("parameters from {f}"),
    );
    let two_drone = match params {
        ModelParams::TwoDrone(p) if n == 2 && coalitions.is_empty() => p,
        params => {
            if args.export_game.is_some() {
                anyhow::bail!(
                    "--export-game writes the two-drone game: not with --drones N > 2, --coalition \
                     or a --params file with `drones`"
                );
            }
            let label = match (&params, &file) {
                (ModelParams::Fleet(_), Some(f)) => format!("{n} drones from {f}"),
                _ => format!("{n} drones in a regular formation ({label})"),
            };
            return fleet(&args, &fleet_params, &label, rho, coalitions);
        }
    };
    if let Some(path) = &args.export_game {
        crate::outdir::check_file("--export-game", path)?;
    }
    let params = args.params.is_some().then_some(two_drone);
    let g = paper_gains(params, args.alpha_f, rho[0], rho[1], args.equilibrium)?;
    if let Some(path) = &args.export_game {
        let text = serde_json::to_string(&g.game_file(&label)?)?;
        crate::outdir::write_file(path, text + "\n")?;
        eprintln!("wrote {}", path.display());
    }
    if args.json {
        println!("{}", serde_json::to_string(&g.json())?);
    } else {
        print!("{}", g.text(&label));
    }
    Ok(())
}

/// The N-drone design of `params` (`--drones N` with N >= 3, `--coalition`, or a `drones` file);
/// `label` says where the drones came from.
fn fleet(
    args: &Args,
    params: &FleetParams,
    label: &str,
    rho_w: Vec<f64>,
    coalitions: Vec<Vec<usize>>,
) -> anyhow::Result<()> {
    use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
    let spec = FleetDesignSpec {
        alpha_f_deg: args.alpha_f,
        beta_deg: 45.0,
        horizon: paper_scenario1().controller.horizon_steps,
        rho_w,
        q_scaling: Default::default(),
        coalitions,
        reference_preview: false,
        equilibrium: args.equilibrium,
    };
    let g = fleet_gains(params, &spec)?;
    if args.json {
        let out = fleet_gains_json(params, &g, args.equilibrium);
        println!("{}", serde_json::to_string(&out)?);
    } else {
        print!("{}", fleet_gains_text(label, params, &spec, &g));
    }
    Ok(())
}
