//! `cargo xtask reproduce-paper`: both paper scenarios with rolling Nash and the LQR on the
//! nonlinear plant; Table 2 beside the paper's values, the runs' files, Figures 3-6 and the report
//! (README, "Table 2"; `--bless` rewrites the golden file after an intended change). The runs are
//! `rollnash_scenarios::paper`'s, the files and the golden check `rollnash_viz::paper_set`'s; this
//! module checks the flags, draws the progress bar, prints and commits.

use crate::outdir;
use anyhow::Context;
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::paper::{DesignSet, run_table2_with};
use rollnash_validate::paper;
use rollnash_viz::paper_set::{self, GoldenPlan};
use rollnash_viz::report::{INDEX, STAR_ANIMATION};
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

/// The progress bar of the four runs.
const BAR: &str = "{bar:30} {pos}/{len} runs, {elapsed} elapsed, ETA {eta}: {msg}";

/// Runs `cargo xtask reproduce-paper`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let mode = args.mode;
    let feedback = args.equilibrium == rollnash_rhc::InformationStructure::Feedback;
    let root = crate::repo_path("");
    // Checked before any run: --bless where it cannot apply, a design that is not the paper's
    // scenarios with other weights.
    let golden = GoldenPlan::new(&args.design, feedback, args.bless, &root)?;
    let designs = DesignSet::from_flag(&args.design, &root.join("scenarios"))?;
    let mut planned = paper::output_files(!args.no_figures, args.equilibrium);
    planned.extend([INDEX, STAR_ANIMATION].map(String::from));
    let mut inputs: Vec<&Path> = vec![golden.path.as_path()];
    inputs.extend(designs.files.iter().map(PathBuf::as_path));
    // Checked before any run: a bad --out fails at once, not after the simulations.
    let mut out = outdir::prepare(&args.out, &inputs, &planned)?;
    if let Some(line) = paper_set::design_line(&designs) {
        println!("{line}");
    }
    let bar = crate::progress::Bar::new(BAR);
    bar.restart(4, 0, String::new());
    let (table, results) = run_table2_with(&designs, mode, args.equilibrium, |label| {
        bar.with(|b| {
            b.set_message(label.to_string());
            b.inc(1);
        });
    })
    .context("running the paper's scenarios")?;
    bar.with(|b| b.finish_and_clear());
    let compute_s = start.elapsed().as_secs_f64();

    let staged_runs = paper_set::stage_runs(&mut out, &table, &results)?;
    print!("{}", paper::console(&table));
    let (note, figures) = (&mut |line: &str| println!("{line}"), !args.no_figures);
    let runs = &staged_runs;
    paper_set::stage_figures_and_report(
        &mut out, &args.out, &table, &results, runs, figures, note,
    )?;
    let fields = paper_set::manifest_fields(mode, args.equilibrium, &designs.name);
    outdir::commit(out, fields)?;
    let mut problems = paper::flagged_runs(&results);

    let step = golden.finish(&table)?;
    step.stderr.iter().for_each(|line| eprintln!("{line}"));
    step.stdout.iter().for_each(|line| println!("{line}"));
    problems.extend(step.problem);
    println!(
        "wrote {} (table2.json, table2.md, runs, figures) in {:.2} s (runs {:.2} s)",
        args.out.display(),
        start.elapsed().as_secs_f64(),
        compute_s
    );
    crate::flagged((!problems.is_empty()).then(|| problems.join("; ")))
}
