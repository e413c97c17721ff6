//! `cargo xtask validate`: the validation matrix (every controller on every scenario across weights,
//! formation angles, disturbance strengths, noise seeds and plant mismatch), run in parallel on all
//! cores or as one shard of a batch job, with a summary, plots and named pass/fail criteria.
//!
//! ```text
//! cargo xtask validate [SPEC.toml] [--quick] [--shard K/N] [--out DIR] [--threads N] [--dry-run]
//! cargo xtask validate merge DIR... --out DIR
//! ```
//!
//! - [`spec`]: the TOML spec, its validation and its expansion into an ordered run list;
//! - [`backend`]: a run's scenario from its configuration, designs and one closed-loop run;
//! - [`exec`]: designs once per distinct design, runs on rayon, records in run order;
//! - [`summary`]: statistics, ratios with bootstrap intervals, criteria, summary.md / summary.csv;
//! - [`plots`]: the heat map of the ratio over the rho grid and box plots over seeds.
//!
//! docs/validate.md describes the spec format, the criteria and the outputs.

mod backend;
mod exec;
mod plots;
mod spec;
mod summary;

use anyhow::{Context, bail};
use exec::Record;
use serde::{Deserialize, Serialize};
use spec::{Shard, Spec};
use std::io::Write;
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
    /// Worker threads (default: rayon's default, all cores or RAYON_NUM_THREADS).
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

/// What a run directory holds besides the records: enough to merge and summarize it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version of runs.jsonl / manifest.json.
    pub format: u32,
    /// The spec's name.
    pub spec_name: String,
    /// [`Spec::fingerprint`].
    pub spec_fingerprint: String,
    /// The spec's TOML text, verbatim (merge re-parses it).
    pub spec_toml: String,
    /// Runs in the whole matrix.
    pub total_runs: usize,
    /// The shard this directory holds (1/1: all; a merge writes 1/1).
    pub shard: Shard,
    /// Runs in this directory.
    pub runs: usize,
    /// For a merge: the merged directories.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<String>,
}

const FORMAT: u32 = 1;

fn repo_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.cmd {
        Some(Cmd::Merge(m)) => merge_cmd(m),
        None => run_cmd(args.run),
    }
}

fn run_cmd(a: RunArgs) -> anyhow::Result<()> {
    let path = match (&a.spec, a.quick) {
        (Some(p), _) => p.clone(),
        (None, true) => repo_path("validation/quick.toml"),
        (None, false) => repo_path("validation/default.toml"),
    };
    let text = std::fs::read_to_string(&path).map_err(|source| spec::SpecError::Io {
        path: path.clone(),
        source,
    })?;
    let opts = RunOptions {
        shard: a.shard.unwrap_or(Shard::ALL),
        threads: a.threads,
        dry_run: a.dry_run,
        plots: !a.no_plots,
        progress: true,
    };
    run_spec(&text, &path, &a.out, &opts)
}

/// How [`run_spec`] runs.
struct RunOptions {
    shard: Shard,
    threads: Option<usize>,
    dry_run: bool,
    plots: bool,
    progress: bool,
}

/// Parses spec `text` (read from `path`, which locates its scenario files), runs the shard and
/// writes `out`; for the whole matrix also the summary, with an error when a criterion fails.
fn run_spec(text: &str, path: &Path, out: &Path, o: &RunOptions) -> anyhow::Result<()> {
    let mut spec = Spec::from_toml_str(text, &path.display().to_string())?;
    spec.base_dir = path.parent().map(Path::to_path_buf);
    let shard = o.shard;
    let all = spec.expand();
    let runs: Vec<_> = all
        .iter()
        .filter(|r| shard.contains(r.id))
        .cloned()
        .collect();
    eprintln!(
        "validate: spec `{}` ({}), {} runs in the matrix, {} in shard {shard}",
        spec.name,
        path.display(),
        all.len(),
        runs.len()
    );
    if o.dry_run {
        // Set-up errors (scenario files) are reported here too.
        backend::load_scenarios(&spec)?;
        for p in &runs {
            println!("{}\t{}\t{}", p.id, p.blocks.join("+"), p.key);
        }
        return Ok(());
    }
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = o.threads {
            b = b.num_threads(t);
        }
        b.build().context("cannot start the thread pool")?
    };
    let threads = pool.current_num_threads();
    let (records, stats) = pool.install(|| exec::execute(&spec, &runs, o.progress))?;
    let rate = if stats.run_s > 0.0 {
        records.len() as f64 / stats.run_s * 60.0
    } else {
        f64::INFINITY
    };
    eprintln!(
        "validate: {} designs in {:.2} s, {} runs in {:.2} s ({rate:.0} runs/min) on {threads} threads",
        stats.designs,
        stats.design_s,
        records.len(),
        stats.run_s
    );
    let cpu = &stats.worker_cpu_s;
    let (sum, max) = (
        cpu.iter().sum::<f64>(),
        cpu.iter().copied().fold(0.0, f64::max),
    );
    if !cpu.is_empty() && max > 0.0 {
        eprintln!(
            "validate: run phase CPU {sum:.2} s ({:.1} ms per run), per thread [{}] s: ideal speed-up {:.2}x (CPU sum / busiest thread: what idle cores would give; the wall time above also reflects other load)",
            1e3 * sum / records.len().max(1) as f64,
            cpu.iter()
                .map(|c| format!("{c:.2}"))
                .collect::<Vec<_>>()
                .join(", "),
            sum / max
        );
    }
    let lines: Vec<String> = records.iter().map(Record::to_line).collect();
    let manifest = Manifest {
        format: FORMAT,
        spec_name: spec.name.clone(),
        spec_fingerprint: spec.fingerprint(),
        spec_toml: text.to_string(),
        total_runs: all.len(),
        shard,
        runs: lines.len(),
        merged_from: Vec::new(),
    };
    write_run_dir(out, &manifest, &lines)?;
    if shard != Shard::ALL {
        eprintln!(
            "validate: shard {shard} written to {}; merge all {} shards with `cargo xtask validate merge DIR... --out DIR` for the summary and the criteria",
            out.display(),
            shard.n
        );
        return Ok(());
    }
    finish(&spec, &lines, out, o.plots)
}

fn write_run_dir(out: &Path, manifest: &Manifest, lines: &[String]) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let p = out.join("runs.jsonl");
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&p).with_context(|| format!("cannot write {}", p.display()))?,
    );
    for l in lines {
        writeln!(f, "{l}").with_context(|| format!("cannot write {}", p.display()))?;
    }
    f.flush()
        .with_context(|| format!("cannot write {}", p.display()))?;
    let p = out.join("manifest.json");
    std::fs::write(&p, serde_json::to_string_pretty(manifest)?)
        .with_context(|| format!("cannot write {}", p.display()))?;
    Ok(())
}

/// Summary, plots and criteria of a complete run list, from the records' JSON lines (so an
/// unsharded run and a merge of shards, which hold the same lines, give the same summary).
fn finish(spec: &Spec, lines: &[String], out: &Path, plots: bool) -> anyhow::Result<()> {
    let records = parse_lines(lines, &out.join("runs.jsonl"))?;
    let s = summary::summarize(spec, &records);
    summary::write(&s, spec, out)?;
    if plots {
        match plots::draw_all(&s, spec, out) {
            Ok(files) => eprintln!("validate: {} plot files in {}", files.len(), out.display()),
            Err(e) => eprintln!("validate: plots not drawn: {e:#}"),
        }
    }
    println!("{}", summary::criteria_report(&s));
    eprintln!("validate: summary in {}", out.join("summary.md").display());
    let failed: Vec<&str> = s
        .criteria
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name.as_str())
        .collect();
    if !failed.is_empty() {
        bail!("validation criteria failed: {}", failed.join(", "));
    }
    Ok(())
}

fn parse_lines(lines: &[String], origin: &Path) -> anyhow::Result<Vec<Record>> {
    lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l)
                .with_context(|| format!("{} line {}: not a run record", origin.display(), i + 1))
        })
        .collect()
}

#[cfg(test)]
/// The part of a runs.jsonl line that must not depend on the machine: everything before the
/// wall-clock `timing` field (the last one of a record).
pub fn deterministic_part(line: &str) -> &str {
    match line.rfind(",\"timing\":") {
        Some(i) => &line[..i],
        None => line,
    }
}

#[derive(Deserialize)]
struct IdKey {
    id: usize,
    key: String,
}

/// Reads shard directories, checks them against one spec and returns the spec, its text and the
/// record lines in run order.
fn merge_dirs(dirs: &[PathBuf]) -> anyhow::Result<(Spec, String, Vec<String>)> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut slots: Vec<Option<(String, usize)>> = Vec::new();
    let mut expected: Vec<String> = Vec::new();
    let mut spec: Option<Spec> = None;
    for (di, dir) in dirs.iter().enumerate() {
        let mp = dir.join("manifest.json");
        let m: Manifest = serde_json::from_str(
            &std::fs::read_to_string(&mp)
                .with_context(|| format!("cannot read {}", mp.display()))?,
        )
        .with_context(|| format!("{}: not a validate manifest", mp.display()))?;
        if m.format != FORMAT {
            bail!(
                "{}: format {} (this build reads {FORMAT})",
                mp.display(),
                m.format
            );
        }
        match &first {
            None => {
                let s = Spec::from_toml_str(&m.spec_toml, &mp.display().to_string())?;
                if s.fingerprint() != m.spec_fingerprint {
                    bail!(
                        "{}: the spec text does not match its fingerprint {} (edited manifest?)",
                        mp.display(),
                        m.spec_fingerprint
                    );
                }
                expected = s.expand().into_iter().map(|r| r.key).collect();
                if expected.len() != m.total_runs {
                    bail!(
                        "{}: the spec expands to {} runs, the manifest says {} (another version of the tool?)",
                        mp.display(),
                        expected.len(),
                        m.total_runs
                    );
                }
                slots = vec![None; expected.len()];
                spec = Some(s);
                first = Some((dir.clone(), m.clone()));
            }
            Some((d0, m0)) => {
                if m.spec_fingerprint != m0.spec_fingerprint || m.spec_toml != m0.spec_toml {
                    bail!(
                        "spec mismatch: {} holds spec `{}` ({}), {} holds `{}` ({})",
                        dir.display(),
                        m.spec_name,
                        m.spec_fingerprint,
                        d0.display(),
                        m0.spec_name,
                        m0.spec_fingerprint
                    );
                }
            }
        }
        let rp = dir.join("runs.jsonl");
        let text = std::fs::read_to_string(&rp)
            .with_context(|| format!("cannot read {}", rp.display()))?;
        let mut n = 0;
        for (li, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            n += 1;
            let ik: IdKey = serde_json::from_str(line)
                .with_context(|| format!("{} line {}: not a run record", rp.display(), li + 1))?;
            let Some(want) = expected.get(ik.id) else {
                bail!(
                    "{} line {}: run id {} is outside the spec's {} runs",
                    rp.display(),
                    li + 1,
                    ik.id,
                    expected.len()
                );
            };
            if *want != ik.key {
                bail!(
                    "{} line {}: run {} has configuration `{}`, the spec says `{}`",
                    rp.display(),
                    li + 1,
                    ik.id,
                    ik.key,
                    want
                );
            }
            if let Some((_, d)) = &slots[ik.id] {
                bail!(
                    "duplicate run id {} ({}): in {} and in {}",
                    ik.id,
                    ik.key,
                    dirs[*d].display(),
                    dir.display()
                );
            }
            slots[ik.id] = Some((line.to_string(), di));
        }
        if n != m.runs {
            bail!(
                "{}: {} records, its manifest says {}",
                rp.display(),
                n,
                m.runs
            );
        }
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| i)
        .collect();
    if !missing.is_empty() {
        let show: Vec<String> = missing.iter().take(20).map(|i| i.to_string()).collect();
        bail!(
            "{} of {} runs are missing (ids {}{}); merge every shard",
            missing.len(),
            slots.len(),
            show.join(", "),
            if missing.len() > 20 { ", ..." } else { "" }
        );
    }
    let (Some(spec), Some((_, m0))) = (spec, first) else {
        bail!("nothing to merge");
    };
    let lines = slots.into_iter().flatten().map(|(l, _)| l).collect();
    Ok((spec, m0.spec_toml, lines))
}

fn merge_cmd(a: MergeArgs) -> anyhow::Result<()> {
    merge_to(&a.dirs, &a.out, !a.no_plots)
}

/// Merges shard directories into `out` and writes the summary (error when a criterion fails).
fn merge_to(dirs: &[PathBuf], out: &Path, plots: bool) -> anyhow::Result<()> {
    let (spec, text, lines) = merge_dirs(dirs)?;
    let manifest = Manifest {
        format: FORMAT,
        spec_name: spec.name.clone(),
        spec_fingerprint: spec.fingerprint(),
        spec_toml: text,
        total_runs: lines.len(),
        shard: Shard::ALL,
        runs: lines.len(),
        merged_from: dirs.iter().map(|d| d.display().to_string()).collect(),
    };
    write_run_dir(out, &manifest, &lines)?;
    eprintln!(
        "validate merge: {} runs from {} directories",
        lines.len(),
        dirs.len()
    );
    finish(&spec, &lines, out, plots)
}

#[cfg(test)]
mod tests;
