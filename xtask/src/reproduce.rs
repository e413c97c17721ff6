//! `cargo xtask reproduce-paper`: both paper scenarios with rolling Nash and the LQR on the
//! nonlinear plant; Table 2 beside the paper's values, the runs' files, Figures 3-6 and the report
//! (README, "Table 2"; `--bless` rewrites the golden file after an intended change). The runs are
//! `rollnash_scenarios::paper`'s, the files and the golden check `rollnash_viz::paper_set`'s; this
//! module checks the flags, draws the progress bar, prints and commits.

use crate::outdir;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::paper::{DesignSet, run_table2_with};
use rollnash_validate::paper;
use rollnash_viz::paper_set;
use rollnash_viz::report::{INDEX, STAR_ANIMATION};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    let designs = DesignSet::from_flag(&args.design, &workspace_root().join("scenarios"))?;
    let golden = paper_set::golden_file(&args.design);
    if args.bless && golden.is_none() {
        anyhow::bail!(
            "--bless: --design {} has no golden file (only paper and tuned have one)",
            args.design
        );
    }
    let golden_rel = golden.unwrap_or(paper_set::GOLDEN);
    let mut planned = paper::output_files(!args.no_figures, args.equilibrium);
    planned.extend([INDEX, STAR_ANIMATION].map(String::from));
    let golden_path = workspace_root().join(golden_rel);
    let mut inputs: Vec<&Path> = vec![golden_path.as_path()];
    inputs.extend(designs.files.iter().map(PathBuf::as_path));
    // Checked before any run: a bad --out fails at once, not after the simulations.
    let mut out = outdir::prepare(&args.out, &inputs, &planned)?;
    if let Some(line) = paper_set::design_line(&designs) {
        println!("{line}");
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
    } else if let Some(check) = paper_set::golden_check(&table, &golden_path, golden_rel)? {
        for d in &check.mismatches {
            eprintln!("golden mismatch: {d}");
        }
        match check.problem() {
            Some(p) => problems.push(p),
            None => println!("{}", check.agreed()),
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
