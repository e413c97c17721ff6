//! `cargo xtask robustness`: the linear delay margins and the gust response figure of
//! docs/robustness.md. The work is `rollnash_scenarios::robustness_study`'s (the nonlinear margins
//! come from `cargo xtask validate validation/robustness.toml`). Before the work it says on stderr
//! how much it will do, then prints one stderr line per finished step; stdout and the files are
//! the results only. The delay flags are checked first (`rollnash_scenarios::limits`): a value
//! that is not a whole number is a usage error (exit 2), one over its limit an error (exit 1).

use rollnash_scenarios::robustness::gust_response_text;
use rollnash_scenarios::robustness_study::{
    StudyPlan, StudyProgress, load_gust_scenario, run_study,
};
use rollnash_viz::figures::{GUST_FIGURE_FILES, gust_response};
use rollnash_viz::staging::StudySet;
use serde_json::json;
use std::path::PathBuf;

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
    /// Largest delay (samples) of the linear margins, 0 to 100 (MAX_MARGIN_DELAY).
    // Text, checked by the subcommand: a malformed value is a usage error (exit 2) and one over
    // the limit, also one too large for an integer, an error naming the limit (exit 1).
    #[arg(long, default_value = "20", value_name = "D")]
    max_delay: String,
    /// The delay (samples) of the dashed gust runs (the solid ones have none), 0 to 500
    /// (MAX_DELAY_SAMPLES).
    #[arg(long, default_value = "3", value_name = "D")]
    gust_delay: String,
    /// Also write margins.md, margins.json and fig_gust (.svg, .png) into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let plan = StudyPlan::from_flags(&args.max_delay, &args.gust_delay)
        .map_err(|e| crate::usage_or_error(e.is_usage(), e))?;
    let file = &args.gust;
    let gust = load_gust_scenario(file)?;
    let names = ["margins.md", "margins.json"];
    let out = (args.out.as_deref())
        .map(|dir| StudySet::prepare(dir, &[file.as_path()], names, &GUST_FIGURE_FILES))
        .transpose()?;
    let paper = rollnash_scenarios::paper_scenario1();
    // The work, said before it starts.
    eprintln!("{}", plan.line(&gust));
    let mut progress = StudyProgress::new(&plan);
    let study = run_study(plan, &paper, &gust, &mut |what| {
        eprintln!("{}", progress.step(what))
    })?;
    let (rows, table, runs) = (&study.rows, &study.table, &study.runs);
    if let Some(set) = out {
        let o = set.stage(table, rows, |t| gust_response(t, runs))?;
        let fields = json!({"table": "robustness", "gust": file.display().to_string()});
        crate::outdir::commit(o, fields)?;
    }
    println!("Linear delay margins (design of {}):\n", paper.name);
    print!("{table}");
    println!("\nGust response ({}):", gust.name);
    print!("{}", gust_response_text(runs));
    Ok(())
}
