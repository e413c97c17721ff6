//! `cargo xtask reproduce-paper [--out DIR] [--mode resolve|cached]
//! [--equilibrium open-loop|feedback] [--design paper|tuned|DIR|DIR/PREFIX] [--bless]`: both
//! paper scenarios (with the paper's weights, or tuned ones) with the rolling Nash
//! controller (open-loop, the paper's, by default; or feedback Nash) and the LQR baseline on the nonlinear plant; prints Table 2 with
//! the paper's values beside ours and the Nash/LQR ratios, writes DIR/table2.json, DIR/table2.md,
//! each run's trajectory.csv and metrics.json, Figures 3-6 (SVG and PNG) under DIR/figures, and the
//! report DIR/index.html with the star flight's animation DIR/star.gif (`rollnash_viz::report`).
//!
//! `--bless` also rewrites the golden file tests/golden/table2.json (or, with `--design tuned`,
//! tests/golden/table2-tuned.json) that the test suite compares against (use it only for an
//! intended change of the numbers, and say why in the commit).

use crate::outdir;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::paper::{
    DesignSet, PAPER_DESIGN, Table2, compare_with_golden, run_table2_with,
};
use rollnash_validate::paper;
use rollnash_viz::paper_set;
use rollnash_viz::report::{INDEX, STAR_ANIMATION};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the golden Table 2 lives, relative to the workspace root.
pub const GOLDEN: &str = "tests/golden/table2.json";

/// The golden Table 2 of `--design tuned`, relative to the workspace root.
pub const GOLDEN_TUNED: &str = "tests/golden/table2-tuned.json";

/// Relative tolerance of the golden comparison.
pub const GOLDEN_REL_TOL: f64 = 1e-6;

/// Arguments of `cargo xtask reproduce-paper`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory. Default `results`, relative to the directory the command runs in: with
    /// `cargo xtask` from the repository that is `results/` inside the repository (ignored by git);
    /// give `--out DIR` to write elsewhere.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Nash solve mode: `resolve` (the paper's algorithm, default) or `cached`.
    #[arg(long, value_parser = crate::solve_mode_parser(), default_value = "resolve")]
    mode: ControllerMode,
    /// The rolling Nash controller's equilibrium: `open-loop` (default, the paper's: Table 2 and
    /// the golden check) or `feedback` (the same runs with feedback Nash; the golden file, which
    /// holds the open-loop table, is then not compared).
    #[arg(long, value_parser = crate::equilibrium_parser(), default_value = "open-loop")]
    equilibrium: rollnash_rhc::InformationStructure,
    /// The weights of the four runs: `paper` (default, the paper's; golden file
    /// tests/golden/table2.json), `tuned` (the weightings found by `cargo xtask tune`,
    /// scenarios/tuned-{nash,lqr}-paper-scenario{1,2}.toml, docs/tuning.md; golden file
    /// tests/golden/table2-tuned.json), a directory holding such `tuned-*` files (a `tune`
    /// output), or DIR/PREFIX for the files DIR/PREFIX-{nash,lqr}-paper-scenario{1,2}.toml
    /// (e.g. results/tune/bayes). Each file may change only the weights of the paper scenario;
    /// its `mode` is not used (`--mode` sets it). A directory named `paper` or `tuned` is
    /// given as `./paper` or `./tuned`.
    #[arg(
        long,
        default_value = "paper",
        value_name = "paper|tuned|DIR|DIR/PREFIX"
    )]
    design: String,
    /// Rewrite the design's golden file (tests/golden/table2.json, or table2-tuned.json with
    /// `--design tuned`) with the computed metrics (open-loop only).
    #[arg(long)]
    bless: bool,
    /// Skip the figures (the table and the runs' files are still written).
    #[arg(long)]
    no_figures: bool,
}

fn workspace_root() -> PathBuf {
    // xtask lives one level below the workspace root.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn progress(len: u64) -> ProgressBar {
    let hidden = std::env::var_os("CI").is_some() || !std::io::stderr().is_terminal();
    let bar = ProgressBar::with_draw_target(
        Some(len),
        if hidden {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}: {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// The design set of `--design` and its golden file (paper and tuned only).
fn resolve_design(value: &str) -> anyhow::Result<(DesignSet, Option<&'static str>)> {
    let golden = match value {
        PAPER_DESIGN => Some(GOLDEN),
        "tuned" => Some(GOLDEN_TUNED),
        _ => None,
    };
    Ok((
        DesignSet::from_flag(value, &workspace_root().join("scenarios"))?,
        golden,
    ))
}

/// Runs `cargo xtask reproduce-paper`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let mode = args.mode;
    let feedback = args.equilibrium == rollnash_rhc::InformationStructure::Feedback;
    if feedback && args.bless {
        anyhow::bail!(
            "--bless rewrites the golden open-loop Table 2: not with --equilibrium feedback"
        );
    }
    // Checked before any run: a design that is not the paper's scenarios with other weights.
    let (designs, golden) = resolve_design(&args.design)?;
    if args.bless && golden.is_none() {
        anyhow::bail!(
            "--bless: --design {} has no golden file (only paper and tuned have one)",
            args.design
        );
    }
    let golden_rel = golden.unwrap_or(GOLDEN);
    let mut planned = paper::output_files(!args.no_figures, args.equilibrium);
    planned.extend([INDEX, STAR_ANIMATION].map(String::from));
    let planned_refs: Vec<&str> = planned.iter().map(String::as_str).collect();
    let golden_path = workspace_root().join(golden_rel);
    let mut inputs: Vec<&Path> = vec![golden_path.as_path()];
    inputs.extend(designs.files.iter().map(PathBuf::as_path));
    // Checked before any run: a bad --out fails at once, not after the simulations.
    let mut out = outdir::prepare(&args.out, &inputs, &planned_refs)?;
    if designs.name != PAPER_DESIGN {
        println!(
            "design {}: {}",
            designs.name,
            designs
                .files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let bar = progress(4);
    let (table, results) = run_table2_with(&designs, mode, args.equilibrium, |label| {
        bar.set_message(label.to_string());
        bar.inc(1);
    })
    .context("running the paper's scenarios")?;
    bar.finish_and_clear();
    let compute_s = start.elapsed().as_secs_f64();

    let staged_runs = paper_set::stage_runs(&mut out, &table, &results)?;
    print!("{}", paper::console(&table));
    let (note, figures) = (&mut |line: &str| println!("{line}"), !args.no_figures);
    let runs = &staged_runs;
    paper_set::stage_figures_and_report(
        &mut out, &args.out, &table, &results, runs, figures, note,
    )?;
    let fields = serde_json::json!({
        "table": "paper Table 2",
        "mode": format!("{mode:?}"),
        "equilibrium": args.equilibrium.name(),
        "design": designs.name,
    });
    outdir::commit(out, fields)?;
    let mut problems = paper::flagged_runs(&results);

    if args.bless {
        outdir::check_file("--bless", &golden_path)?;
        outdir::write_file(
            &golden_path,
            serde_json::to_string_pretty(&table.without_timing())? + "\n",
        )?;
        println!("blessed {}", golden_path.display());
    } else if feedback {
        println!("golden check: not run ({golden_rel} holds the open-loop table)");
    } else if golden.is_none() {
        println!(
            "golden check: not run (no golden file for --design {})",
            args.design
        );
    } else if let Ok(text) = rollnash_infile::read_text(&golden_path, rollnash_infile::TEXT_LIMIT) {
        let golden: Table2 = serde_json::from_str(&text)
            .with_context(|| format!("parsing {}", golden_path.display()))?;
        let diffs = compare_with_golden(&table, &golden, GOLDEN_REL_TOL);
        if diffs.is_empty() {
            println!(
                "golden check: all metrics within {GOLDEN_REL_TOL:e} relative of {golden_rel}"
            );
        } else {
            for d in &diffs {
                eprintln!("golden mismatch: {d}");
            }
            problems.push(format!(
                "{} metric(s) differ from {golden_rel}; if the change is intended, rerun with --bless",
                diffs.len()
            ));
        }
    }
    println!(
        "wrote {} (table2.json, table2.md, runs, figures) in {:.2} s (runs {:.2} s)",
        args.out.display(),
        start.elapsed().as_secs_f64(),
        compute_s
    );
    if problems.is_empty() {
        Ok(())
    } else {
        Err(crate::Flagged(problems.join("; ")).into())
    }
}
