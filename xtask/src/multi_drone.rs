//! `cargo xtask multi-drone`: the paper's two scenarios flown by N drones (rolling Nash and LQR)
//! and, with three drones, every coalition structure; the table of docs/multi-drone.md. The work
//! is `rollnash_scenarios::fleet_scenario::multi_drone_table`'s.

use rollnash_scenarios::fleet_scenario::{
    multi_drone_flag, multi_drone_markdown, multi_drone_star_runs, multi_drone_table,
};
use rollnash_viz::figures::{MULTI_DRONE_FIGURE_FILES, multi_drone_star};
use rollnash_viz::staging::StudySet;

/// Arguments of `cargo xtask multi-drone`.
#[derive(clap::Args)]
pub struct Args {
    /// Drone counts, comma-separated (each in 2..=16, rollnash_model::MAX_DRONES).
    #[arg(long, default_value = "2,3,4")]
    drones: String,
    /// Print the rows as one JSON array instead of the Markdown table.
    #[arg(long)]
    json: bool,
    /// Also write table.md, rows.json and the figure fig_multi_drone_star (.svg, .png: paper
    /// scenario 2, rolling Nash over LQR, one column per drone count) into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<std::path::PathBuf>,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let drones = rollnash_scenarios::limits::parse_drone_counts(&args.drones)
        .map_err(|e| crate::usage_or_error(e.is_usage(), e))?;
    // --out is checked before any run.
    let names = ["table.md", "rows.json"];
    let out = (args.out.as_deref())
        .map(|dir| StudySet::prepare(dir, &[], names, &MULTI_DRONE_FIGURE_FILES))
        .transpose()?;
    let rows = multi_drone_table(&drones)?;
    if let Some(set) = out {
        let star = multi_drone_star_runs(&rows);
        let o = set.stage(&multi_drone_markdown(&rows), &rows, |t| {
            multi_drone_star(t, &star)
        })?;
        crate::outdir::commit(
            o,
            serde_json::json!({"table": "multi-drone", "drones": drones}),
        )?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", multi_drone_markdown(&rows));
    }
    // A slack cable or a diverged run is a result, printed in the table, and flagged (status 3).
    crate::flagged(multi_drone_flag(&rows))
}
