//! `cargo xtask time-varying`: a scenario with a plant schedule run with the schedule known and
//! unknown to the design, rolling Nash and LQR, each adaptation; the table and figure of
//! docs/time-varying.md. The work is `rollnash_scenarios::time_varying`'s, the figure
//! `rollnash_viz::figures`'.

use anyhow::Context;
use rollnash_scenarios::time_varying::{
    load_study, schedule_table, time_varying_flag, time_varying_markdown, turns_formation,
};
use rollnash_viz::figures::{time_varying_figure, time_varying_figure_files};
use rollnash_viz::staging::StudySet;
use std::path::{Path, PathBuf};

/// Arguments of `cargo xtask time-varying`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML) with `drones` and a `[schedule.plant]` payload_kg or alpha_f_deg
    /// schedule; its `schedule.design` and `[controller]` kind and adaptation are replaced by each
    /// row's.
    #[arg(
        default_value = "scenarios/payload-pickup.toml",
        value_name = "FILE.toml"
    )]
    scenario: PathBuf,
    /// Print the rows as one JSON array instead of the Markdown table.
    #[arg(long)]
    json: bool,
    /// Also write table.md, rows.json and the figure into this directory (.svg, .png, rolling
    /// Nash above LQR, one line per adaptation): fig_turning_star (the formation error over time,
    /// the turns shaded) when the plant schedules alpha_F, else fig_payload_pickup (Drone 1's
    /// position error over time).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let file = &args.scenario;
    // Every row's scenario and the CSV files are checked before --out is touched and before any
    // run, so that a bad input costs nothing and writes nothing.
    let scenario = load_study(file)?;
    // The turning formation's figure when the plant turns, the pickup's otherwise.
    let turning = turns_formation(&scenario);
    let figures = time_varying_figure_files(turning);
    let mut inputs: Vec<&Path> = vec![file.as_path()];
    inputs.extend(scenario.file_paths());
    let names = ["table.md", "rows.json"];
    let out = (args.out.as_deref())
        .map(|dir| StudySet::prepare(dir, &inputs, names, &figures))
        .transpose()?;
    let rows = schedule_table(&scenario).with_context(|| format!("running {}", file.display()))?;
    if let Some(set) = out {
        let o = set.stage(&time_varying_markdown(&rows), &rows, |tmp| {
            time_varying_figure(tmp, &rows, turning)
        })?;
        let fields = serde_json::json!({
            "table": "time-varying",
            "scenario": scenario.name,
            "file": file.display().to_string(),
        });
        crate::outdir::commit(o, fields)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", time_varying_markdown(&rows));
    }
    // A slack cable or a diverged run is a result, printed in the table, and flagged (status 3).
    crate::flagged(time_varying_flag(&rows, file))
}
