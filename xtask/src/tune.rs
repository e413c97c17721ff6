//! `cargo xtask tune`: the weight search of rollnash-tune for each controller of a spec
//! (docs/tuning.md: NSGA-II, then Bayesian optimization; the checkpoint, resuming and merging
//! shards with `--from`). The work is rollnash-tune's ([`rollnash_tune::run::search_all`],
//! [`rollnash_tune::records`], [`rollnash_tune::run::Searches::stage`]); this module checks the
//! flags, draws the progress bar, prints and commits.

use crate::outdir;
use rollnash_tune::records::{self, Checkpoint};
use rollnash_tune::run as tune_run;
use rollnash_tune::spec::TuneSpec;
use rollnash_validate::Shard;
use std::path::{Path, PathBuf};

/// `cargo xtask tune`.
#[derive(clap::Args)]
pub struct Args {
    /// The tuning spec (TOML), e.g. tuning/paper-scenario2.toml.
    spec: PathBuf,
    /// Use the spec's `[quick]` budget (what CI runs).
    #[arg(long)]
    quick: bool,
    /// Output directory.
    #[arg(long, default_value = "results/tune")]
    out: PathBuf,
    /// Worker threads, 1 to 1024 (default: all cores or RAYON_NUM_THREADS).
    #[arg(long)]
    threads: Option<usize>,
    /// Search only the controllers of shard K of N (controller i of the spec's list belongs to
    /// shard (i mod N) + 1); re-run the whole spec with `--from` each shard's DIR to merge.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Preload the records (evaluations.jsonl, checkpoint.jsonl) of another output directory of
    /// the same spec and budget (repeatable). Checked before any output is written: a missing
    /// path, a file, a directory without records and records of another spec or budget are
    /// refused.
    #[arg(long)]
    from: Vec<PathBuf>,
}

/// The progress bar of a controller's searches.
const BAR: &str = "{msg:>11} [{elapsed_precise}] {wide_bar} {pos}/{len} designs (ETA {eta})";

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let spec = TuneSpec::from_path(&a.spec)?;
    rollnash_validate::limits::check_threads(a.threads)?;
    if let Some(t) = a.threads {
        // A pool built already (a second call) keeps its size: the error is ignored on purpose.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let budget_spec = if a.quick { spec.quick } else { spec.search };
    let fingerprint = tune_run::fingerprint(&spec, a.quick);
    let shard = a.shard.unwrap_or(Shard::ALL);
    let mine = tune_run::controllers_of(&spec, |i| shard.contains(i));
    let whole = mine.len() == spec.controllers.len();
    let planned = tune_run::planned_files(&spec, &mine, whole, a.quick);
    let mut inputs: Vec<&Path> = vec![a.spec.as_path()];
    inputs.extend(spec.scenarios.iter().map(|(p, _)| p.as_path()));
    // Every input is checked before the output directory is touched.
    let pre = records::preload(&a.out, &a.from, &fingerprint)?;
    let mut dir = outdir::prepare(&a.out, &inputs, &planned)?;
    eprintln!(
        "{}",
        tune_run::header_line(&spec, &a.spec, a.quick, &budget_spec, &mine, pre.len())
    );
    let mut checkpoint = Checkpoint::open(&a.out, &fingerprint)?;
    // egobox installs a Ctrl-C handler that only asks its optimizer to stop; ours comes first,
    // so Ctrl-C ends the whole command at any point, as before (the checkpoint keeps the
    // records: a cut last line is dropped on resume).
    crate::interrupt::on_interrupt(format!(
        "tune: interrupted; the records so far are in {}: run the same command to resume",
        checkpoint.path().display()
    ));
    let bar = crate::progress::Bar::new(BAR);
    let searches = tune_run::search_all(
        &spec,
        &a.spec,
        &mine,
        &budget_spec,
        &pre,
        &mut checkpoint,
        &bar,
    )?;
    let wall_s = started.elapsed().as_secs_f64();
    let shard_name = shard.to_string();
    let mut extra = tune_run::manifest_fields(&spec, a.quick, &fingerprint, &shard_name, wall_s);
    let staged = searches.stage(&spec, &fingerprint, whole, &mut dir, &a.out, a.quick)?;
    let flagged = staged.and_then(|(json, flag)| {
        extra["summary"] = json;
        flag
    });
    outdir::commit(dir, extra)?;
    // The committed evaluations.jsonl holds every record of the checkpoint.
    let _ = std::fs::remove_file(checkpoint.path());
    eprintln!(
        "tune: written to {} in {:.1} s",
        a.out.display(),
        started.elapsed().as_secs_f64()
    );
    crate::flagged(flagged)
}
