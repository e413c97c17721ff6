//! `cargo xtask multi-drone`: the paper's two scenarios flown by N drones (rolling Nash and LQR)
//! and, with three drones, every coalition structure; the table of docs/multi-drone.md. The work
//! is `rollnash_scenarios::fleet_scenario::multi_drone_table`'s.

use rollnash_scenarios::fleet_scenario::{
    multi_drone_flag, multi_drone_markdown, multi_drone_star_runs, multi_drone_table,
};
use rollnash_viz::figures::{MULTI_DRONE_FIGURE_FILES, multi_drone_star};
use rollnash_viz::staging::stage_study;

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
    const TABLE: &str = "table.md";
    const ROWS: &str = "rows.json";
    let mut planned = vec![TABLE, ROWS];
    planned.extend(MULTI_DRONE_FIGURE_FILES);
    // --out is checked before any run.
    let no_inputs: [&std::path::Path; 0] = [];
    let out = (args.out.as_ref())
        .map(|dir| crate::outdir::prepare(dir, &no_inputs, &planned))
        .transpose()?;
    let rows = multi_drone_table(&drones)?;
    if let (Some(mut o), Some(dir)) = (out, &args.out) {
        let (md, json) = (
            multi_drone_markdown(&rows),
            serde_json::to_string_pretty(&rows)? + "\n",
        );
        let star = multi_drone_star_runs(&rows);
        stage_study(&mut o, dir, [TABLE, ROWS], &md, &json, |t| {
            multi_drone_star(t, &star)
        })?;
        let fields = serde_json::json!({"table": "multi-drone", "drones": drones});
        crate::outdir::commit(o, fields)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", multi_drone_markdown(&rows));
    }
    // A slack cable or a diverged run is a result, printed in the table, and flagged (status 3).
    match multi_drone_flag(&rows) {
        Some(f) => Err(crate::Flagged(f).into()),
        None => Ok(()),
    }
}
