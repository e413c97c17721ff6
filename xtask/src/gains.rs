//! `cargo xtask gains`: the rolling-Nash first-stage gains and the LQR gain at the paper's design
//! point, or of N drones and coalitions, with `--export-game` the two-drone game as a dgame game
//! file (README, "What else you can run"). The designs, the weight and coalition syntaxes and the
//! text and JSON are `rollnash_scenarios::gains_report`'s; this module checks the flags and prints.

use rollnash_scenarios::gains_report::GainsRequest;
use rollnash_scenarios::limits::{check_finite_flag, check_weight_flag};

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

/// Runs `cargo xtask gains`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(x) = args.rho_w1 {
        check_weight_flag("--rho-w1", x)?;
    }
    if let Some(x) = args.rho_w2 {
        check_weight_flag("--rho-w2", x)?;
    }
    check_finite_flag("--alpha-f", args.alpha_f)?;
    let params = crate::flags::model_params(args.drones, args.params.as_deref())?;
    let n = args.drones.unwrap_or(params.drones());
    // A `drones` file and --drones must agree; checked before the weights, which are per drone.
    let fleet_params = crate::flags::fleet_params(&params, Some(n), args.params.as_deref())?;
    let request = GainsRequest {
        rho_w1: args.rho_w1,
        rho_w2: args.rho_w2,
        rho_w: &args.rho_w,
        coalition: &args.coalition,
        alpha_f_deg: args.alpha_f,
        equilibrium: args.equilibrium,
        json: args.json,
        export_game: args.export_game.as_deref(),
    };
    let file = args.params.as_ref().map(|p| p.display().to_string());
    let out = (request.run(&params, &fleet_params, file.as_deref()))
        .map_err(|e| crate::usage_or_error(e.is_usage(), e))?;
    if let Some(path) = out.wrote {
        eprintln!("wrote {}", path.display());
    }
    print!("{}", out.stdout);
    Ok(())
}
