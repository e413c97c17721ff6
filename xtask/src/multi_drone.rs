//! `cargo xtask multi-drone [--drones 2,3,4] [--json]`: the paper's two scenarios flown by N drones
//! (rolling Nash and LQR) and, with three drones, every coalition structure; the table of
//! docs/multi-drone.md. The work is `rollnash_scenarios::fleet_sim::multi_drone_table`'s.

use rollnash_scenarios::fleet_sim::{multi_drone_markdown, multi_drone_table};

/// Arguments of `cargo xtask multi-drone`.
#[derive(clap::Args)]
pub struct Args {
    /// Drone counts, comma-separated (each in 2..=64).
    #[arg(long, default_value = "2,3,4")]
    drones: String,
    /// Print the rows as one JSON array instead of the Markdown table.
    #[arg(long)]
    json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    let drones = args
        .drones
        .split(',')
        .map(|d| {
            let n: usize = d.trim().parse().map_err(|_| {
                anyhow::anyhow!("--drones {}: `{d}` is not a drone count", args.drones)
            })?;
            if !(2..=rollnash_model::MAX_DRONES).contains(&n) {
                anyhow::bail!(
                    "--drones {}: {n} must be in 2..={} (rollnash_model::MAX_DRONES)",
                    args.drones,
                    rollnash_model::MAX_DRONES
                );
            }
            Ok(n)
        })
        .collect::<anyhow::Result<Vec<usize>>>()?;
    let rows = multi_drone_table(&drones)?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", multi_drone_markdown(&rows));
    }
    // A slack cable or a diverged run is a result, printed in the table, and flagged (status 3).
    let flagged: Vec<String> = rows
        .iter()
        .filter(|r| r.run.first_slack.is_some() || r.run.diverged.is_some())
        .map(|r| format!("{} with {} drones ({})", r.scenario, r.drones, r.controller))
        .collect();
    if flagged.is_empty() {
        Ok(())
    } else {
        Err(crate::Flagged(format!(
            "{} of {} runs went slack or diverged: {}",
            flagged.len(),
            rows.len(),
            flagged.join(", ")
        ))
        .into())
    }
}
