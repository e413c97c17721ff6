//! `cargo xtask validate`: the command line of the validation matrix and of the merge of its
//! shards (docs/validate.md). The library `rollnash-validate` runs the matrix and
//! [`rollnash_viz::validate_set`] stages the summaries, plots and report; this module reads the
//! arguments, checks `--out` first, draws the progress bars, commits the set and prints.

use crate::outdir::{self, MANIFEST, OutDir};
use rollnash_validate::exec;
use rollnash_validate::manifest::{self, Manifest, RUNS_FILE, SUMMARY_FILES};
use rollnash_validate::outputs::MatrixPlan;
use rollnash_validate::{Shard, Spec, outputs};
use rollnash_viz::validate_set;
use std::path::{Path, PathBuf};

/// `cargo xtask validate`: run the matrix (or a shard of it), or merge shards.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Subcommand)]
enum Cmd {
    /// Merge the runs.jsonl of shards (same spec) and write the summary of the whole matrix.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    /// The matrix spec (TOML). Default: validation/default.toml of the repository.
    #[arg(conflicts_with = "quick")]
    spec: Option<PathBuf>,
    /// Run the small smoke subset validation/quick.toml (what CI runs).
    #[arg(long)]
    quick: bool,
    /// Run only shard K of N (run id i belongs to shard (i mod N) + 1); merge the shards with
    /// `cargo xtask validate merge`.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Output directory.
    #[arg(long, default_value = "results/validate")]
    out: PathBuf,
    /// Worker threads, 1 to 1024 (default: rayon's default, all cores or RAYON_NUM_THREADS).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the run list size, designs and shard sizes, and exit without running.
    #[arg(long)]
    dry_run: bool,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Shard output directories (each with runs.jsonl and manifest.json).
    #[arg(required = true, num_args = 1..)]
    dirs: Vec<PathBuf>,
    /// Output directory of the merged matrix.
    #[arg(long, required = true)]
    out: PathBuf,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.cmd {
        Some(Cmd::Merge(m)) => merge_to(&m.dirs, &m.out, !m.no_plots),
        None => run_cmd(args.run),
    }
}

/// The progress bar of the designs and the runs.
const BAR: &str = "{msg:>8} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, ETA {eta})";

fn run_cmd(a: RunArgs) -> anyhow::Result<()> {
    let path = match (&a.spec, a.quick) {
        (Some(p), _) => p.clone(),
        (None, true) => crate::repo_path("validation/quick.toml"),
        (None, false) => crate::repo_path("validation/default.toml"),
    };
    let plan = MatrixPlan::read(&path, a.shard.unwrap_or(Shard::ALL))?;
    let (spec, origin) = (&plan.spec, plan.origin());
    rollnash_validate::limits::check_threads(a.threads)?;
    eprintln!("{}", plan.header_line());
    // Every [scenarios] entry loads (used or not), and every block's drone counts, coalitions,
    // adaptations and schedule values fit its scenarios, before anything else happens.
    outputs::check_scenarios(spec, &origin)?;
    if a.dry_run {
        plan.dry_run_lines().for_each(|line| println!("{line}"));
        return Ok(());
    }
    let inputs = outputs::run_inputs(&path, spec);
    let mut planned = manifest::output_files(spec, plan.whole(), !a.no_plots);
    planned.insert(1, MANIFEST.into());
    planned.push(rollnash_viz::report::INDEX.into());
    let mut dir = outdir::prepare(&a.out, &inputs, &planned)?;
    let bar = crate::progress::Bar::new(BAR);
    let done = exec::execute_on(spec, &plan.runs, a.threads, &origin, &bar)?;
    done.report
        .iter()
        .for_each(|line| eprintln!("validate: {line}"));
    let m = plan.manifest(done.lines.len());
    dir.write(RUNS_FILE, manifest::jsonl(&done.lines))?;
    if !plan.whole() {
        outdir::commit(dir, m.to_json())?;
        eprintln!("{}", plan.shard_written_line(&a.out));
        return Ok(());
    }
    finish(spec, &done.lines, dir, &a.out, &m, !a.no_plots)
}

/// Stages the summaries, plots and report of a complete run list
/// ([`validate_set::stage_summary`]), commits the set with `manifest` and then judges the criteria:
/// failed criteria give a [`crate::Flagged`] error (exit status 3) with every file written.
fn finish(
    spec: &Spec,
    lines: &[String],
    mut dir: OutDir,
    out: &Path,
    manifest: &Manifest,
    plots: bool,
) -> anyhow::Result<()> {
    let note = &mut |line: &str| eprintln!("{line}");
    let done = validate_set::stage_summary(spec, lines, &mut dir, out, plots, note)?;
    outdir::commit(dir, manifest.to_json())?;
    println!("{}", done.criteria_report());
    let summary_md = out.join(SUMMARY_FILES[0]);
    eprintln!("validate: summary in {}", summary_md.display());
    crate::flagged(done.criteria_flag(&summary_md))
}

/// Merges shard directories into `out` and writes the summary (a [`crate::Flagged`] error after
/// every file is written when a criterion fails). `out` is checked first: it may not be one of
/// the shard directories, nor hold one of their files.
fn merge_to(dirs: &[PathBuf], out: &Path, plots: bool) -> anyhow::Result<()> {
    let inputs = outputs::merge_inputs(dirs);
    let mut dir = outdir::prepare(out, &inputs, &outputs::MERGE_BASE_FILES)?;
    let (merged, m) = validate_set::stage_merge(dirs, &mut dir, plots)?;
    eprintln!(
        "validate merge: {} runs from {} directories",
        merged.lines.len(),
        dirs.len()
    );
    finish(&merged.spec, &merged.lines, dir, out, &m, plots)
}

#[cfg(test)]
mod tests;
