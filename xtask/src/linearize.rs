//! `cargo xtask linearize`: trim the model, linearize it exactly (automatic differentiation) and
//! discretize it by zero-order hold; print a readable summary, or with `--json` the whole linear model
//! as one JSON object (matrices as arrays of rows, f64 printed shortest-round-trip).
//!
//! The work and the text are [`rollnash_linearize::report`]'s; this module checks the flags.

use rollnash_linearize::report::{FleetReport, Report};
use rollnash_model::ModelParams;
use rollnash_scenarios::limits::{check_beta_flag, check_finite_flag, check_fs_flag};
use std::path::PathBuf;

/// Arguments of `cargo xtask linearize`.
#[derive(clap::Args)]
pub struct Args {
    /// Formation angle alpha_F (degrees).
    #[arg(long = "alpha-f", default_value_t = 0.0, allow_negative_numbers = true)]
    pub alpha_f: f64,
    /// Cable elevation beta at the trim (degrees, in (0, 90)).
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    pub beta: f64,
    /// Parameter file (.toml or .json; missing fields take the Table 1 values): the two-drone keys,
    /// or m_p, g, f_s and a `drones` array of {m_q, inertia_q, l_r, azimuth_deg} (N = its length).
    /// Default: Table 1.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Sampling frequency of the zero-order hold (Hz). Default: the parameters' f_s (50 Hz).
    #[arg(long, allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Number of drones N (2..=16). With two-drone parameters, N >= 3 linearizes the N-drone model
    /// in a regular formation (gamma_j = 360 deg (j - 1)/N; Drone 1 with m_q1, inertia_q1, the
    /// others with m_q2, inertia_q2). With a `drones` array in --params, N is its length (this flag
    /// may be left out; if given it must agree). Default 2, the paper's model.
    #[arg(long, allow_negative_numbers = true)]
    pub drones: Option<usize>,
    /// Print one JSON object {"params", "state_names", "input_names", "trim": {"x", "u"},
    /// "tensions", "A", "B_u", "B_w", "A_d", "B_ud", "B_wd"} (for the N-drone model, N >= 3 or a
    /// `drones` file, also "drones") instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Flags first, each named as given (not as the parameter it sets).
    check_finite_flag("--alpha-f", args.alpha_f)?;
    check_beta_flag(args.beta)?;
    if let Some(fs) = args.fs {
        check_fs_flag(fs)?;
    }
    let mut params = crate::flags::model_params(args.drones, args.params.as_deref())?;
    if let Some(fs) = args.fs {
        params.set_f_s(fs);
    }
    let source = args.params.as_ref().map_or_else(
        || "Table 1 defaults".to_string(),
        |p| p.display().to_string(),
    );
    match params {
        ModelParams::TwoDrone(p) if args.drones.unwrap_or(2) == 2 => {
            let report = Report::compute(p, args.alpha_f, args.beta)?;
            if args.json {
                println!("{}", serde_json::to_string(&report.to_json())?);
                return Ok(());
            }
            print!("{}", report.summary(&source)?);
        }
        params => {
            let how = match params {
                ModelParams::TwoDrone(_) => "regular formation",
                ModelParams::Fleet(_) => "its `drones` array",
            };
            let fleet = crate::flags::fleet_params(&params, args.drones, args.params.as_deref())?;
            let report = FleetReport::compute(fleet, args.alpha_f, args.beta)?;
            if args.json {
                println!("{}", serde_json::to_string(&report.to_json())?);
            } else {
                print!("{}", report.summary(&format!("{source} ({how})"))?);
            }
        }
    }
    Ok(())
}
