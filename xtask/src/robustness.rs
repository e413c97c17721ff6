//! `cargo xtask robustness [--gust FILE.toml] [--max-delay D] [--gust-delay D] [--out DIR]`: the
//! linear delay margins of docs/robustness.md (rolling Nash and the LQR, each executed
//! distributed, on drone 1 and on the ground, with 2 and 3 drones; the design is the paper's,
//! the same for both paper scenarios) and the gust response figure. The work is
//! `rollnash_scenarios::robustness`'s; the nonlinear margins come from
//! `cargo xtask validate validation/robustness.toml`.

use anyhow::Context;
use rollnash_scenarios::Scenario;
use rollnash_scenarios::delay_margin::MAX_MARGIN_DELAY;
use rollnash_scenarios::robustness::{gust_runs, linear_margins, linear_margins_markdown};
use rollnash_validate::figures::{GUST_FIGURE_FILES, gust_response};
use std::path::{Path, PathBuf};

/// Arguments of `cargo xtask robustness`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario with a `[wind.gust]` for the gust figure.
    #[arg(
        long,
        default_value = "scenarios/gust-hover.toml",
        value_name = "FILE.toml"
    )]
    gust: PathBuf,
    /// Largest delay (samples) of the linear margins, at most 100.
    #[arg(long, default_value_t = 20, value_name = "D")]
    max_delay: usize,
    /// The delay (samples) of the dashed gust runs (the solid ones have none).
    #[arg(long, default_value_t = 3, value_name = "D")]
    gust_delay: usize,
    /// Also write margins.md, margins.json and fig_gust (.svg, .png) into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// The delays at which the table shows the spectral radius.
const SHOWN: [usize; 4] = [0, 1, 5, 10];

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.max_delay > MAX_MARGIN_DELAY {
        anyhow::bail!(
            "--max-delay {}: at most {MAX_MARGIN_DELAY} (rollnash_scenarios::delay_margin::MAX_MARGIN_DELAY)",
            args.max_delay
        );
    }
    let limit = rollnash_scenarios::practical::MAX_DELAY_SAMPLES;
    if args.gust_delay > limit {
        anyhow::bail!(
            "--gust-delay {}: at most {limit} (MAX_DELAY_SAMPLES)",
            args.gust_delay
        );
    }
    let file = &args.gust;
    let gust = Scenario::from_path(file).with_context(|| format!("loading {}", file.display()))?;
    if gust.wind.as_ref().and_then(|w| w.gust.as_ref()).is_none() {
        anyhow::bail!(
            "{}: no [wind.gust] table: not a gust scenario",
            file.display()
        );
    }
    gust.check_files()
        .with_context(|| format!("loading {}", file.display()))?;
    const TABLE: &str = "margins.md";
    const ROWS: &str = "margins.json";
    let mut planned = vec![TABLE, ROWS];
    planned.extend(GUST_FIGURE_FILES);
    let inputs: Vec<&Path> = vec![file.as_path()];
    let mut out = match &args.out {
        Some(dir) => Some(crate::outdir::prepare(dir, &inputs, &planned)?),
        None => None,
    };
    let paper = rollnash_scenarios::paper_scenario1();
    let mut rows = linear_margins(&paper, 2, args.max_delay)?;
    rows.extend(linear_margins(&paper, 3, args.max_delay)?);
    let shown: Vec<usize> = SHOWN.into_iter().filter(|&d| d <= args.max_delay).collect();
    let table = linear_margins_markdown(&rows, &shown);
    let runs = gust_runs(&gust, &[0, args.gust_delay])?;
    if let (Some(o), Some(dir)) = (out.as_mut(), &args.out) {
        o.write(TABLE, table.clone())?;
        o.write(ROWS, serde_json::to_string_pretty(&rows)? + "\n")?;
        crate::outdir::stage_figures(o, dir, |tmp| gust_response(tmp, &runs))?;
    }
    if let Some(o) = out {
        crate::outdir::commit(
            o,
            serde_json::json!({"table": "robustness", "gust": file.display().to_string()}),
        )?;
    }
    println!("Linear delay margins (design of {}):\n", paper.name);
    print!("{table}");
    println!("\nGust response ({}):", gust.name);
    for r in &runs {
        let m = &r.result.run.metrics;
        let flags =
            rollnash_scenarios::fleet_scenario::flags_text(&m.flags).unwrap_or_else(|| "ok".into());
        println!(
            "  {:<32} pos_rmse_m {:.4}  swing_rmse_deg {:.3}  formation_rmse_m {:.4}  min tension {:.3} N  {flags}",
            r.label, m.pos_rmse_m, m.swing_rmse_deg, m.formation_rmse_m, m.min_tension_n
        );
    }
    Ok(())
}
