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
pub mod limits;
mod plots;
#[cfg(test)]
mod proptests;
mod spec;
mod summary;

use crate::outdir::{MANIFEST, OutDir};
use anyhow::{Context, bail};
use exec::Record;
use limits::{MAX_SPEC_BYTES, MAX_THREADS};
use serde::{Deserialize, Serialize};
use spec::{PlannedRun, Shard, Spec, SpecError};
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

/// A file of the set, as [`OutDir::commit`] lists it in manifest.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WrittenFile {
    /// Name relative to the directory.
    pub name: String,
    /// Size in bytes when written.
    pub bytes: u64,
}

/// What a run directory holds besides the records: enough to merge and summarize it. Written as
/// the extra fields of the directory's one manifest.json ([`OutDir::commit`] adds `files`,
/// `written_at_unix_s` and `command`, which are read back here and never written from here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// The files of the set with their sizes (added by [`OutDir::commit`]).
    #[serde(default, skip_serializing)]
    pub files: Vec<WrittenFile>,
    /// When the set was written (added by [`OutDir::commit`]).
    #[serde(default, skip_serializing)]
    pub written_at_unix_s: Option<u64>,
    /// The command line that wrote the set (added by [`OutDir::commit`]).
    #[serde(default, skip_serializing)]
    pub command: Vec<String>,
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
    let text = read_spec(&path)?;
    let opts = RunOptions {
        shard: a.shard.unwrap_or(Shard::ALL),
        threads: a.threads,
        dry_run: a.dry_run,
        plots: !a.no_plots,
        progress: true,
    };
    run_spec(&text, &path, &a.out, &opts)
}

/// Reads a spec file of at most [`MAX_SPEC_BYTES`].
fn read_spec(path: &Path) -> Result<String, SpecError> {
    let io = |source| SpecError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = std::fs::metadata(path).map_err(io)?.len();
    if bytes > MAX_SPEC_BYTES {
        return Err(SpecError::TooLarge {
            path: path.to_path_buf(),
            bytes,
            limit: MAX_SPEC_BYTES,
        });
    }
    std::fs::read_to_string(path).map_err(io)
}

/// Checks `--threads` against [`MAX_THREADS`].
fn check_threads(threads: Option<usize>) -> anyhow::Result<()> {
    match threads {
        Some(0) => bail!(
            "--threads 0: at least 1 worker thread (omit --threads for all cores or RAYON_NUM_THREADS)"
        ),
        Some(t) if t > MAX_THREADS => bail!(
            "--threads {t}: more than the limit of {MAX_THREADS} worker threads (MAX_THREADS)"
        ),
        _ => Ok(()),
    }
}

/// The files a run directory gets: runs.jsonl and manifest.json, and for the whole matrix the
/// summaries and (with `plots`) the plots the spec can give.
fn planned_files(spec: &Spec, whole: bool, plots: bool) -> Vec<String> {
    let mut v: Vec<String> = vec!["runs.jsonl".into(), MANIFEST.into()];
    if whole {
        v.push("summary.md".into());
        v.push("summary.csv".into());
        if plots {
            v.extend(plots::file_names(spec));
        }
    }
    v
}

/// How [`run_spec`] runs.
struct RunOptions {
    shard: Shard,
    threads: Option<usize>,
    dry_run: bool,
    plots: bool,
    progress: bool,
}

/// Parses spec `text` (read from `path`, which locates its scenario files), checks the scenarios
/// and `out`, runs the shard and writes `out` as one set; for the whole matrix also the summary,
/// with a [`crate::Flagged`] error (after every file is written) when a criterion fails.
fn run_spec(text: &str, path: &Path, out: &Path, o: &RunOptions) -> anyhow::Result<()> {
    let origin = path.display().to_string();
    let mut spec = Spec::from_toml_str(text, &origin)?;
    spec.base_dir = path.parent().map(Path::to_path_buf);
    check_threads(o.threads)?;
    let shard = o.shard;
    // Bounded: validation limited the run count to MAX_RUNS.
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
    // Every [scenarios] entry loads (used or not) before anything else happens.
    backend::load_scenarios(&spec).map_err(|e| e.in_origin(&origin))?;
    if o.dry_run {
        for p in &runs {
            println!("{}\t{}\t{}", p.id, p.blocks.join("+"), p.key);
        }
        return Ok(());
    }
    let whole = shard == Shard::ALL;
    let mut inputs: Vec<PathBuf> = vec![path.to_path_buf()];
    inputs.extend(spec.scenarios.keys().filter_map(|n| spec.scenario_path(n)));
    let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let planned = planned_files(&spec, whole, o.plots);
    let planned_refs: Vec<&str> = planned.iter().map(String::as_str).collect();
    let mut dir = OutDir::prepare(out, &input_refs, &planned_refs)?;
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = o.threads {
            b = b.num_threads(t);
        }
        b.build().context("cannot start the thread pool")?
    };
    let threads = pool.current_num_threads();
    let (records, stats) = pool
        .install(|| exec::execute(&spec, &runs, o.progress))
        .map_err(|e| e.in_origin(&origin))?;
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
        files: Vec::new(),
        written_at_unix_s: None,
        command: Vec::new(),
    };
    dir.write("runs.jsonl", jsonl(&lines))?;
    if !whole {
        dir.commit(serde_json::to_value(&manifest)?)?;
        eprintln!(
            "validate: shard {shard} written to {}; merge all {} shards with `cargo xtask validate merge DIR... --out DIR` for the summary and the criteria",
            out.display(),
            shard.n
        );
        return Ok(());
    }
    finish(&spec, &lines, dir, out, &manifest, o.plots)
}

fn jsonl(lines: &[String]) -> String {
    let mut s = String::with_capacity(lines.iter().map(|l| l.len() + 1).sum());
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    s
}

/// Summary, plots and criteria of a complete run list, from the records' JSON lines (so an
/// unsharded run and a merge of shards, which hold the same lines, give the same summary). Every
/// file is staged in `dir` and the set committed with `manifest` before the criteria are judged:
/// failed criteria give a [`crate::Flagged`] error (exit status 3) with every file written.
fn finish(
    spec: &Spec,
    lines: &[String],
    mut dir: OutDir,
    out: &Path,
    manifest: &Manifest,
    plots: bool,
) -> anyhow::Result<()> {
    let records = parse_lines(lines, &out.join("runs.jsonl"))?;
    let s = summary::summarize(spec, &records);
    summary::write(&s, spec, &mut dir)?;
    if plots {
        // Drawn into a scratch directory first: a plot that fails leaves no half-drawn file in
        // the set (the plots are then left out, with a warning).
        let drawn = tempfile::tempdir()
            .context("cannot create a scratch directory for the plots")
            .and_then(|tmp| {
                let files = plots::draw_all(&s, spec, tmp.path())?;
                files
                    .iter()
                    .map(|f| {
                        let name = f.strip_prefix(tmp.path()).unwrap_or(f).to_path_buf();
                        let bytes = std::fs::read(f)
                            .with_context(|| format!("cannot read {}", f.display()))?;
                        Ok((name, bytes))
                    })
                    .collect::<anyhow::Result<Vec<_>>>()
            });
        match drawn {
            Ok(files) => {
                let n = files.len();
                for (name, bytes) in files {
                    dir.write(name, bytes)?;
                }
                eprintln!("validate: {n} plot files in {}", out.display());
            }
            Err(e) => eprintln!("validate: plots not drawn: {e:#}"),
        }
    }
    dir.commit(serde_json::to_value(manifest)?)?;
    println!("{}", summary::criteria_report(&s));
    eprintln!("validate: summary in {}", out.join("summary.md").display());
    let failed: Vec<&str> = s
        .criteria
        .iter()
        .filter(|c| !c.passed())
        .map(|c| c.name.as_str())
        .collect();
    if !failed.is_empty() {
        return Err(crate::Flagged(format!(
            "validation criteria failed: {} (every file written; failing runs in {})",
            failed.join(", "),
            out.join("summary.md").display()
        ))
        .into());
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

/// Reads shard directories, checks them against one spec and returns the spec, its text and the
/// record lines in run order. Every record is checked: its id is in the spec, its stored `key`
/// is the one its `config` gives and the one the spec gives for its id, its blocks are the spec's,
/// and its content is possible ([`Record::check`]); the error names the file, the line and the
/// field.
fn merge_dirs(dirs: &[PathBuf]) -> anyhow::Result<(Spec, String, Vec<String>)> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut slots: Vec<Option<(String, usize)>> = Vec::new();
    let mut expected: Vec<PlannedRun> = Vec::new();
    let mut spec: Option<Spec> = None;
    for (di, dir) in dirs.iter().enumerate() {
        let mp = dir.join(MANIFEST);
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
                expected = s.expand();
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
        if let Some(f) = m.files.iter().find(|f| f.name == "runs.jsonl")
            && f.bytes != text.len() as u64
        {
            bail!(
                "{}: {} bytes, its manifest {} says {} (changed after it was written?)",
                rp.display(),
                text.len(),
                mp.display(),
                f.bytes
            );
        }
        let mut n = 0;
        for (li, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            n += 1;
            let at = format!("{} line {}", rp.display(), li + 1);
            let r: Record =
                serde_json::from_str(line).with_context(|| format!("{at}: not a run record"))?;
            let Some(want) = expected.get(r.id) else {
                bail!(
                    "{at}: field `id`: run id {} is outside the spec's {} runs",
                    r.id,
                    expected.len()
                );
            };
            let derived = r.config.key();
            if derived != r.key {
                bail!(
                    "{at}: field `key`: `{}` is not the key of the record's `config`, which is `{derived}` (an edited record?)",
                    r.key
                );
            }
            if want.key != r.key {
                bail!(
                    "{at}: field `config`: run {} has configuration `{}`, the spec says `{}`",
                    r.id,
                    r.key,
                    want.key
                );
            }
            if want.blocks != r.blocks {
                bail!(
                    "{at}: field `blocks`: run {} lists blocks {:?}, the spec gives {:?}",
                    r.id,
                    r.blocks,
                    want.blocks
                );
            }
            r.check().map_err(|(field, why)| {
                anyhow::anyhow!("{at}: field `{field}`: {why}; refusing an impossible record")
            })?;
            let Some(slot) = slots.get_mut(r.id) else {
                bail!("{at}: run id {} out of range", r.id);
            };
            if let Some((_, d)) = slot {
                bail!(
                    "duplicate run id {} ({}): in {} and in {}",
                    r.id,
                    r.key,
                    dirs.get(*d)
                        .map(|p| p.display().to_string())
                        .unwrap_or_default(),
                    dir.display()
                );
            }
            *slot = Some((line.to_string(), di));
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

/// Merges shard directories into `out` and writes the summary (a [`crate::Flagged`] error after
/// every file is written when a criterion fails). `out` is checked first: it may not be one of
/// the shard directories, nor hold one of their files.
fn merge_to(dirs: &[PathBuf], out: &Path, plots: bool) -> anyhow::Result<()> {
    let mut inputs: Vec<PathBuf> = Vec::new();
    for d in dirs {
        inputs.push(d.clone());
        inputs.push(d.join("runs.jsonl"));
        inputs.push(d.join(MANIFEST));
    }
    let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let base = ["runs.jsonl", MANIFEST, "summary.md", "summary.csv"];
    let dir = OutDir::prepare(out, &input_refs, &base)?;
    let (spec, text, lines) = merge_dirs(dirs)?;
    let mut dir = dir;
    for name in planned_files(&spec, true, plots) {
        if !base.contains(&name.as_str()) {
            // The plots' names are known once the spec is: none may be a directory either.
            let target = out.join(&name);
            if target.is_dir() {
                bail!(
                    "--out {}: {} is a directory, where this command writes a file; remove or rename it",
                    out.display(),
                    target.display()
                );
            }
        }
    }
    let manifest = Manifest {
        format: FORMAT,
        spec_name: spec.name.clone(),
        spec_fingerprint: spec.fingerprint(),
        spec_toml: text,
        total_runs: lines.len(),
        shard: Shard::ALL,
        runs: lines.len(),
        merged_from: dirs.iter().map(|d| d.display().to_string()).collect(),
        files: Vec::new(),
        written_at_unix_s: None,
        command: Vec::new(),
    };
    dir.write("runs.jsonl", jsonl(&lines))?;
    eprintln!(
        "validate merge: {} runs from {} directories",
        lines.len(),
        dirs.len()
    );
    finish(&spec, &lines, dir, out, &manifest, plots)
}

#[cfg(test)]
mod tests;
