//! `cargo xtask plot RUN_DIR... [--out DIR]`: the standard figures of one to three runs
//! (`rollnash_viz::plot`), SVG and PNG, several runs overlaid with a legend. The files go to DIR
//! (default: the first run's directory, under `plots/`) as one set with manifest.json.

use crate::outdir;
use rollnash_viz::Run;
use rollnash_viz::plot::{Figure, write_all};
use std::path::{Path, PathBuf};

/// Arguments of `cargo xtask plot`.
#[derive(clap::Args)]
pub struct Args {
    /// Run directories (each with trajectory.csv and metrics.json from `cargo xtask simulate`).
    #[arg(required = true, num_args = 1..=rollnash_viz::plot::MAX_RUNS)]
    runs: Vec<PathBuf>,
    /// Output directory (default: RUN_DIR/plots of the first run).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `cargo xtask plot`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    // Every run is read (and checked) before the output directory is touched.
    let runs = args
        .runs
        .iter()
        .map(|d| Run::load(d))
        .collect::<Result<Vec<_>, _>>()?;
    let out = args.out.unwrap_or_else(|| args.runs[0].join("plots"));
    let mut inputs: Vec<&Path> = args.runs.iter().map(PathBuf::as_path).collect();
    let files: Vec<PathBuf> = args
        .runs
        .iter()
        .flat_map(|d| [d.join("trajectory.csv"), d.join("metrics.json")])
        .collect();
    inputs.extend(files.iter().map(PathBuf::as_path));
    let names = rollnash_viz::plot::output_files();
    let mut dir = outdir::prepare(&out, &inputs, &names)?;
    rollnash_viz::staging::stage_figures(&mut dir, &out, "", |tmp| write_all(&runs, tmp))?;
    let labels: Vec<String> = runs.iter().map(Run::label).collect();
    outdir::commit(dir, serde_json::json!({"plots": labels}))?;
    println!(
        "plot: {} figures (SVG and PNG) of {} in {} ({:.2} s)",
        Figure::ALL.len(),
        labels.join(", "),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
