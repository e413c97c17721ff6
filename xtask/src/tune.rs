//! `cargo xtask tune SPEC.toml [--quick] [--out DIR] [--threads N] [--shard K/N] [--from DIR]...`:
//! the weight search of rollnash-tune for each controller of the spec (docs/tuning.md): NSGA-II,
//! then, with a `[bayes]` table, Bayesian optimization of its scalarization (with
//! `scale = "base-lqr"`, the base LQR is evaluated first and recorded as the `baseline`).
//!
//! Records: every new evaluation is appended to `DIR/checkpoint.jsonl` as soon as its batch is
//! done; a later run with the same spec and budget into the same DIR (or with `--from` naming
//! other directories, e.g. the shards of one search) preloads those records and evaluates only
//! what they lack, so an interrupted search resumes and shards merge by re-running the whole
//! spec. The outputs are staged and committed as a set with manifest.json (rollnash-outdir).

use crate::outdir;
use anyhow::{Context as _, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rollnash_scenarios::config::ControllerKind;
use rollnash_tune::bayes::{Scalarizer, bayes};
use rollnash_tune::eval::{TABLE2, WeightProblem};
use rollnash_tune::plots::Series;
use rollnash_tune::report::Method;
use rollnash_tune::report::{self, Record};
use rollnash_tune::search::{Archive, Evaluated, Problem as _, SearchError, nsga2};
use rollnash_tune::spec::{Scale, TuneSpec};
use rollnash_validate::Shard;
use rollnash_validate::limits::MAX_THREADS;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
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

const RECORDS: &str = "evaluations.jsonl";
const CHECKPOINT: &str = "checkpoint.jsonl";

fn kind_name(k: ControllerKind) -> &'static str {
    match k {
        ControllerKind::Nash => "nash",
        ControllerKind::Lqr => "lqr",
    }
}

fn show_bar() -> bool {
    std::io::stderr().is_terminal()
        && std::env::var("CI")
            .map(|v| v != "true" && v != "1")
            .unwrap_or(true)
}

/// Reads the records of `dir` (both files, when present) for this fingerprint.
fn read_dir_records(dir: &Path, fingerprint: &str) -> anyhow::Result<Vec<Record>> {
    let mut out = Vec::new();
    for name in [RECORDS, CHECKPOINT] {
        let f = dir.join(name);
        if !f.exists() {
            continue;
        }
        let text = rollnash_infile::read_text_lines(&f, rollnash_infile::DATA_LIMIT)?;
        for r in report::parse_records(&text, &f.display().to_string())? {
            if r.fingerprint != fingerprint {
                bail!(
                    "{}: records of another spec or budget (fingerprint {}, this run {fingerprint}); use another --out or remove the file",
                    f.display(),
                    r.fingerprint
                );
            }
            out.push(r);
        }
    }
    Ok(out)
}

/// Why records of `theirs` (a record's fingerprint) cannot be used by this run (`ours`): another
/// budget of this spec (the fingerprints differ only in their `-quick` / `-full` ending), or
/// another spec (or this spec over edited scenario files).
fn foreign_records(flag: &str, dir: &Path, file: &Path, theirs: &str, ours: &str) -> String {
    let (their_spec, their_budget) = theirs.rsplit_once('-').unwrap_or((theirs, ""));
    let (our_spec, our_budget) = ours.rsplit_once('-').unwrap_or((ours, ""));
    if their_spec == our_spec && their_budget != our_budget {
        let hint = if their_budget == "quick" {
            "run with --quick to use them"
        } else {
            "run without --quick to use them"
        };
        format!(
            "{flag} {}: {} holds records of this spec's {their_budget} budget, and this run is of its {our_budget} budget (fingerprint {theirs}, this run {ours}): {hint}, or give another {flag}",
            dir.display(),
            file.display()
        )
    } else {
        format!(
            "{flag} {}: {} holds records of another spec, or of this spec over edited scenario files (fingerprint {theirs}, this run {ours}): give the --out directory of a run of this spec",
            dir.display(),
            file.display()
        )
    }
}

/// The fingerprint in `dir/manifest.json` when it is the manifest of a `tune` run.
fn manifest_fingerprint(dir: &Path) -> Option<String> {
    let text = rollnash_infile::read_text(&dir.join(outdir::MANIFEST), rollnash_infile::TEXT_LIMIT)
        .ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    if v["kind"].as_str() != Some("tune") {
        return None;
    }
    v["fingerprint"].as_str().map(str::to_string)
}

/// The records of `--from DIR`, checked before any output is written: DIR must be a directory
/// holding records of this spec and budget (evaluations.jsonl, checkpoint.jsonl), or the output
/// of a shard of this spec that searched no controller (empty evaluations.jsonl, a manifest of this
/// fingerprint). A missing path, a file, a directory without records and records of another spec
/// or budget are refused, each with its own message naming `--from` and the path.
fn read_from_records(dir: &Path, fingerprint: &str) -> anyhow::Result<Vec<Record>> {
    let shown = dir.display();
    let wanted = format!(
        "give the --out directory of an earlier run of this spec (it holds {RECORDS} or {CHECKPOINT})"
    );
    let meta = match std::fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            bail!("--from {shown}: no such file or directory: {wanted}")
        }
        Err(e) => bail!("--from {shown}: cannot read it ({e}): {wanted}"),
    };
    if !meta.is_dir() {
        let what = if meta.is_file() {
            "a file"
        } else {
            "a special file"
        };
        let records_file = dir
            .file_name()
            .is_some_and(|n| n == RECORDS || n == CHECKPOINT);
        let hint = match dir.parent() {
            Some(p) if records_file => format!(
                ": give the directory that holds it, --from {}",
                if p.as_os_str().is_empty() {
                    Path::new(".").display()
                } else {
                    p.display()
                }
            ),
            _ => format!(": {wanted}"),
        };
        bail!("--from {shown}: is {what}, not a directory{hint}");
    }
    let mut out = Vec::new();
    let mut found: Vec<&str> = Vec::new();
    for name in [RECORDS, CHECKPOINT] {
        let f = dir.join(name);
        if !f.exists() {
            continue;
        }
        found.push(name);
        let text = rollnash_infile::read_text_lines(&f, rollnash_infile::DATA_LIMIT)
            .with_context(|| format!("--from {shown}"))?;
        let records = report::parse_records(&text, &f.display().to_string())
            .with_context(|| format!("--from {shown}"))?;
        for r in records {
            if r.fingerprint != fingerprint {
                bail!(foreign_records(
                    "--from",
                    dir,
                    &f,
                    &r.fingerprint,
                    fingerprint
                ));
            }
            out.push(r);
        }
    }
    if !out.is_empty() {
        return Ok(out);
    }
    match manifest_fingerprint(dir) {
        // A shard that searched no controller (more shards than controllers): nothing to merge.
        Some(fp) if fp == fingerprint && found.contains(&RECORDS) => return Ok(out),
        Some(fp) if fp != fingerprint => bail!(foreign_records(
            "--from",
            dir,
            &dir.join(outdir::MANIFEST),
            &fp,
            fingerprint
        )),
        _ => {}
    }
    if found.is_empty() {
        bail!("--from {shown}: holds no records (neither {RECORDS} nor {CHECKPOINT}): {wanted}");
    }
    bail!(
        "--from {shown}: holds no records ({} empty): {wanted}",
        found
            .iter()
            .map(|n| format!("{n} is"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// Appends records to the checkpoint as their batch is done.
struct Appender<'a> {
    file: &'a mut std::fs::File,
    path: &'a Path,
    fingerprint: &'a str,
}

impl Appender<'_> {
    /// A search's sink: appends each batch as the records of (`controller`, `search`) from index
    /// `next` on, and advances `bar`.
    fn sink<'s>(
        &'s mut self,
        controller: &'s str,
        search: Method,
        mut next: usize,
        bar: &'s ProgressBar,
    ) -> impl FnMut(&[Evaluated]) -> Result<(), String> + Send + 's {
        move |batch| {
            self.append(controller, search, next, batch)
                .map_err(|e| e.to_string())?;
            next += batch.len();
            bar.inc(batch.len() as u64);
            Ok(())
        }
    }

    fn append(
        &mut self,
        controller: &str,
        search: Method,
        first_index: usize,
        batch: &[Evaluated],
    ) -> anyhow::Result<()> {
        let mut text = String::new();
        for (k, e) in batch.iter().enumerate() {
            let r = Record {
                fingerprint: self.fingerprint.to_string(),
                controller: controller.to_string(),
                search,
                index: first_index + k,
                evaluated: e.clone(),
            };
            let _ = writeln!(text, "{}", serde_json::to_string(&r)?);
        }
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.flush())
            .with_context(|| format!("cannot append to {}", self.path.display()))
    }
}

/// One controller's Bayesian optimization.
struct BayesRun {
    archive: Archive,
    /// Why egobox stopped early, if it did.
    error: Option<String>,
}

/// What the report needs of the Bayesian optimizations.
struct BayesContext<'a> {
    scalarizer: &'a Scalarizer,
    runs: &'a BTreeMap<&'static str, BayesRun>,
    baseline: Option<&'a Evaluated>,
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let spec = TuneSpec::from_path(&a.spec)?;
    if let Some(t) = a.threads {
        if t == 0 || t > MAX_THREADS {
            bail!("--threads {t}: must be 1..={MAX_THREADS}");
        }
        // A pool built already (a second call) keeps its size: the error is ignored on purpose.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let budget_spec = if a.quick { spec.quick } else { spec.search };
    let budget = budget_spec.budget();
    let fingerprint = format!(
        "{}-{}",
        spec.fingerprint(),
        if a.quick { "quick" } else { "full" }
    );
    let shard = a.shard.unwrap_or(Shard::ALL);
    let mine: Vec<ControllerKind> = spec
        .controllers
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.contains(*i))
        .map(|(_, c)| *c)
        .collect();
    let whole = mine.len() == spec.controllers.len();
    let mut planned: Vec<String> = vec![RECORDS.into()];
    if whole {
        planned.extend(
            [
                "summary.md",
                "summary.json",
                "fronts_pairs.svg",
                "fronts_pairs.png",
                "fronts_parallel.svg",
                "fronts_parallel.png",
            ]
            .map(String::from),
        );
        if spec.bayes.is_some() {
            planned.extend(["bayes_convergence.svg", "bayes_convergence.png"].map(String::from));
        }
        for c in &mine {
            planned.push(format!("front_{}.csv", kind_name(*c)));
            for (_, s) in &spec.scenarios {
                planned.push(format!("tuned-{}-{}.toml", kind_name(*c), s.name));
                if spec.bayes.is_some() {
                    planned.push(format!("bayes-{}-{}.toml", kind_name(*c), s.name));
                }
            }
            if spec.bayes.is_some() {
                planned.push(format!("bayes_{}.csv", kind_name(*c)));
            }
        }
    }
    let planned_refs: Vec<&str> = planned.iter().map(String::as_str).collect();
    let mut inputs: Vec<&Path> = vec![a.spec.as_path()];
    inputs.extend(spec.scenarios.iter().map(|(p, _)| p.as_path()));
    // Every input is checked before the output directory is touched: the records of --out (when
    // it is a directory already; anything else is for prepare to judge), then those of --from.
    let mut pre: Vec<Record> = if std::fs::symlink_metadata(&a.out).is_ok_and(|m| m.is_dir()) {
        read_dir_records(&a.out, &fingerprint)?
    } else {
        Vec::new()
    };
    for d in &a.from {
        pre.extend(read_from_records(d, &fingerprint)?);
    }
    let mut dir = outdir::prepare(&a.out, &inputs, &planned_refs)?;
    eprintln!(
        "tune: spec `{}` ({}), {} budget: NSGA-II population {}, {} generations (at most {} designs per controller){}, {} scenario(s) x {} seed(s), controllers {}, {} records preloaded",
        spec.name,
        a.spec.display(),
        if a.quick { "quick" } else { "full" },
        budget.population,
        budget.generations,
        budget.max_evaluations(),
        match (&spec.bayes, budget_spec.bayes) {
            (Some(b), Some(bb)) => format!(
                "; Bayesian optimization of the {} scalarization: {} designs ({} initial, {} per iteration)",
                b.scalarization.name(),
                bb.max_evaluations(),
                bb.initial,
                bb.batch
            ),
            _ => String::new(),
        },
        spec.scenarios.len(),
        spec.noise_seeds.len(),
        mine.iter()
            .map(|c| kind_name(*c))
            .collect::<Vec<_>>()
            .join(", "),
        pre.len()
    );
    let ck_path = a.out.join(CHECKPOINT);
    // The checkpoint is appended in place, not staged: never through a link or a special file.
    outdir::check_file("--out", &ck_path)?;
    // A run killed mid-write leaves a cut last line: cut it off before appending, so that the
    // next record starts a line of its own (the reader forgives only a bad last line).
    let mut bytes = Vec::new();
    let read = rollnash_infile::open_lines(&ck_path, rollnash_infile::DATA_LIMIT)
        .map(|mut r| std::io::Read::read_to_end(&mut r, &mut bytes).is_ok());
    if read.unwrap_or(false) {
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        if keep < bytes.len() {
            std::fs::OpenOptions::new()
                .write(true)
                .open(&ck_path)
                .and_then(|f| f.set_len(keep as u64))
                .with_context(|| {
                    format!("cannot cut the partial last line of {}", ck_path.display())
                })?;
        }
    }
    let mut ck = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&ck_path)
        .with_context(|| format!("cannot open {}", ck_path.display()))?;

    // egobox installs a Ctrl-C handler that only asks its optimizer to stop; ours comes first,
    // so Ctrl-C ends the whole command at any point, as before (the checkpoint keeps the
    // records: a cut last line is dropped on resume).
    let ck_shown = ck_path.display().to_string();
    crate::interrupt::on_interrupt(format!(
        "tune: interrupted; the records so far are in {ck_shown}: run the same command to resume"
    ));
    let mut appender = Appender {
        file: &mut ck,
        path: &ck_path,
        fingerprint: &fingerprint,
    };

    // The Bayesian optimization's scale, when it is the base LQR's objectives: evaluated first
    // (a handful of runs), so that a baseline that fails stops the command before the searches.
    let baseline = match &spec.bayes {
        // A shard with no controller has nothing to scale.
        Some(b) if b.scale == Scale::BaseLqr && !mine.is_empty() => {
            let found = pre
                .iter()
                .find(|r| r.search == Method::Baseline && r.controller == "lqr")
                .map(|r| r.evaluated.clone());
            let e = match found {
                Some(e) => e,
                None => {
                    let mut p =
                        WeightProblem::new(&spec, ControllerKind::Lqr, budget_spec.max_duration_s);
                    p.parameters.clear();
                    let e = Evaluated {
                        x: Vec::new(),
                        outcome: p.evaluate(&[]),
                    };
                    appender.append("lqr", Method::Baseline, 0, std::slice::from_ref(&e))?;
                    e
                }
            };
            if !e.outcome.feasible {
                bail!(
                    "{}: bayes.scale = \"base-lqr\": the LQR with the base scenarios' own weights is infeasible ({}); give bayes.scale one value per objective",
                    a.spec.display(),
                    e.outcome.reason.clone().unwrap_or_default()
                );
            }
            for (m, v) in spec.objectives.iter().zip(&e.outcome.objectives) {
                if !v.is_some_and(|v| v.is_finite() && v > 0.0) {
                    bail!(
                        "{}: bayes.scale = \"base-lqr\": the LQR with the base scenarios' own weights has {} = {}, and a scale must be finite and > 0; give bayes.scale one value per objective",
                        a.spec.display(),
                        m.name(),
                        v.map_or("none".to_string(), |v| v.to_string())
                    );
                }
            }
            Some(e)
        }
        _ => None,
    };
    let scalarizer = match (&spec.bayes, &baseline) {
        (Some(b), Some(base)) => Some(Scalarizer {
            kind: b.scalarization,
            weights: b.weights.clone(),
            scale: base
                .outcome
                .objectives
                .iter()
                .map(|v| v.unwrap_or(f64::NAN))
                .collect(),
        }),
        (Some(b), None) => match &b.scale {
            Scale::Values(v) => Some(Scalarizer {
                kind: b.scalarization,
                weights: b.weights.clone(),
                scale: v.clone(),
            }),
            Scale::BaseLqr => None,
        },
        _ => None,
    };
    let bayes_budget = budget_spec.bayes.filter(|_| scalarizer.is_some());

    let mut archives: BTreeMap<&'static str, Archive> = BTreeMap::new();
    let mut bayes_runs: BTreeMap<&'static str, BayesRun> = BTreeMap::new();
    for &c in &mine {
        let name = kind_name(c);
        let preloaded = |method: Method| -> Archive {
            let mut mine_pre: Vec<&Record> = pre
                .iter()
                .filter(|r| r.controller == name && r.search == method)
                .collect();
            mine_pre.sort_by_key(|r| r.index);
            Archive::preloaded(mine_pre.iter().map(|r| r.evaluated.clone()).collect())
        };
        let mut archive = preloaded(Method::Nsga2);
        let mut bayes_archive = preloaded(Method::Bayes);
        let problem = WeightProblem::new(&spec, c, budget_spec.max_duration_s);
        let total = budget.max_evaluations() + bayes_budget.map_or(0, |b| b.max_evaluations());
        let bar = if show_bar() {
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) = ProgressStyle::with_template(
            "{msg:>11} [{elapsed_precise}] {wide_bar} {pos}/{len} designs (ETA {eta})",
        ) {
            bar.set_style(style);
        }
        bar.set_message(format!("{name} nsga2"));
        bar.set_position((archive.items().len() + bayes_archive.items().len()) as u64);
        let t0 = std::time::Instant::now();
        {
            let next = archive.items().len();
            let mut sink = appender.sink(name, Method::Nsga2, next, &bar);
            nsga2(&problem, &budget, spec.seed, &mut archive, &mut sink)?;
        }
        let feasible = archive
            .items()
            .iter()
            .filter(|e| e.outcome.feasible)
            .count();
        bar.suspend(|| {
            eprintln!(
                "tune: {name}: NSGA-II: {} designs ({} preloaded, {} infeasible), front of {}, {:.1} s",
                archive.items().len(),
                archive.preloaded_count(),
                archive.items().len() - feasible,
                archive.front().len(),
                t0.elapsed().as_secs_f64()
            );
        });
        if let (Some(sc), Some(bb)) = (&scalarizer, &bayes_budget) {
            bar.set_message(format!("{name} bayes"));
            let t1 = std::time::Instant::now();
            let next = bayes_archive.items().len();
            let mut sink = appender.sink(name, Method::Bayes, next, &bar);
            let error = match bayes(&problem, sc, bb, spec.seed, &mut bayes_archive, &mut sink) {
                Ok(()) => None,
                // A failing sink (the checkpoint) stops the command; egobox's own stop is
                // reported with the records it left.
                Err(e @ SearchError::Sink(_)) => return Err(e.into()),
                Err(e) => Some(e.to_string()),
            };
            let best = rollnash_tune::bayes::best(&bayes_archive, sc);
            bar.suspend(|| {
                eprintln!(
                    "tune: {name}: Bayesian optimization: {} designs ({} preloaded), best J {}, {:.1} s{}",
                    bayes_archive.items().len(),
                    bayes_archive.preloaded_count(),
                    best.map_or("none".to_string(), |(i, j)| format!("{j:.4} (#{i})")),
                    t1.elapsed().as_secs_f64(),
                    error.as_ref().map(|e| format!("; stopped: {e}")).unwrap_or_default()
                );
            });
            bayes_runs.insert(
                name,
                BayesRun {
                    archive: bayes_archive,
                    error,
                },
            );
        }
        bar.finish_and_clear();
        archives.insert(name, archive);
    }

    let mut lines = String::new();
    let mut all: Vec<(&str, Method, &Archive)> = Vec::new();
    for (name, arch) in &archives {
        all.push((name, Method::Nsga2, arch));
        if let Some(b) = bayes_runs.get(name) {
            all.push((name, Method::Bayes, &b.archive));
        }
    }
    let base_archive = baseline.clone().map(|e| Archive::preloaded(vec![e]));
    if let Some(b) = &base_archive {
        all.push(("lqr", Method::Baseline, b));
    }
    for (name, method, arch) in all {
        for (index, e) in arch.items().iter().enumerate() {
            let r = Record {
                fingerprint: fingerprint.clone(),
                controller: name.to_string(),
                search: method,
                index,
                evaluated: e.clone(),
            };
            let _ = writeln!(lines, "{}", serde_json::to_string(&r)?);
        }
    }
    dir.write(RECORDS, &lines)?;
    let mut extra = serde_json::json!({
        "kind": "tune",
        "spec": spec.name,
        "budget": if a.quick { "quick" } else { "full" },
        "fingerprint": fingerprint,
        "shard": shard.to_string(),
        "wall_s": started.elapsed().as_secs_f64(),
    });
    let mut flagged = None;
    if whole {
        let bayes_ctx = scalarizer.as_ref().map(|sc| BayesContext {
            scalarizer: sc,
            runs: &bayes_runs,
            baseline: baseline.as_ref(),
        });
        let (summary, json, flag) =
            write_report(&spec, &archives, bayes_ctx.as_ref(), &mut dir, &a.out)?;
        dir.write("summary.md", &summary)?;
        dir.write("summary.json", serde_json::to_string_pretty(&json)?)?;
        extra["summary"] = json;
        flagged = flag;
    }
    outdir::commit(dir, extra)?;
    // The committed evaluations.jsonl holds every record of the checkpoint.
    let _ = std::fs::remove_file(&ck_path);
    eprintln!(
        "tune: written to {} in {:.1} s",
        a.out.display(),
        started.elapsed().as_secs_f64()
    );
    if let Some(f) = flagged {
        return Err(crate::Flagged(f).into());
    }
    Ok(())
}

fn fmt(v: f64) -> String {
    format!("{v:.4}")
}

/// A design's parameter values as Markdown cells in the spec's order (4 decimals).
fn param_cells(params: &[String], values: &BTreeMap<String, f64>) -> String {
    params
        .iter()
        .map(|p| values.get(p).map(|v| format!("{v:.4}")).unwrap_or_default())
        .collect::<Vec<_>>()
        .join(" | ")
}

type Report = (String, serde_json::Value, Option<String>);

fn write_report(
    spec: &TuneSpec,
    archives: &BTreeMap<&'static str, Archive>,
    bayes: Option<&BayesContext>,
    dir: &mut outdir::OutDir,
    out: &Path,
) -> anyhow::Result<Report> {
    let names: Vec<String> = spec
        .objectives
        .iter()
        .map(|m| m.name().to_string())
        .collect();
    let params: Vec<String> = spec.parameters.iter().map(|p| p.name.clone()).collect();
    let fronts: Vec<(&str, Vec<Vec<f64>>)> = archives
        .iter()
        .map(|(n, a)| {
            (
                *n,
                report::front_points(a)
                    .into_iter()
                    .map(|(_, p)| p)
                    .collect(),
            )
        })
        .collect();
    let all: Vec<Vec<Vec<f64>>> = fronts.iter().map(|(_, f)| f.clone()).collect();
    let reference = report::reference_point(&all, names.len(), spec.reference.as_deref());
    let mut md = String::new();
    let _ = writeln!(md, "# Weight tuning: `{}`\n", spec.name);
    let _ = writeln!(
        md,
        "Objectives (minimized; each the mean over {} of the median over noise seeds {:?}): {}.\n",
        spec.scenarios
            .iter()
            .map(|(_, s)| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        spec.noise_seeds,
        names.join(", ")
    );
    let _ = writeln!(
        md,
        "Common reference point: [{}].\n",
        reference
            .iter()
            .map(|v| fmt(*v))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        md,
        "| controller | designs | infeasible | front | hypervolume (normalized) |\n|---|---:|---:|---:|---:|"
    );
    let mut json =
        serde_json::json!({"reference": reference, "objectives": names, "controllers": {}});
    let mut flag = None;
    for ((name, a), (_, f)) in archives.iter().zip(&fronts) {
        let hv = report::normalized_hypervolume(f, &reference);
        let infeasible = a.items().iter().filter(|e| !e.outcome.feasible).count();
        let _ = writeln!(
            md,
            "| {name} | {} | {infeasible} | {} | {:.4} |",
            a.items().len(),
            f.len(),
            hv
        );
        json["controllers"][*name] = serde_json::json!({
            "designs": a.items().len(), "infeasible": infeasible, "front": f.len(), "hypervolume": hv,
        });
        if f.is_empty() {
            flag = Some(format!("{name}: no feasible design"));
        }
        dir.write(
            format!("front_{name}.csv"),
            report::front_csv(a, &names, &params),
        )?;
    }
    // Failure reasons, by their kind (the text before the first number).
    let _ = writeln!(md, "\nInfeasible designs by reason (first failure):\n");
    for (name, a) in archives {
        let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
        for e in a.items().iter().filter(|e| !e.outcome.feasible) {
            let r = e.outcome.reason.clone().unwrap_or_default();
            let k: String = r
                .split(|c: char| c.is_ascii_digit() || c == '(')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            *kinds.entry(k).or_default() += 1;
        }
        for (k, n) in kinds {
            let _ = writeln!(md, "- {name}: {n} x `{k}...`");
        }
    }
    if let (Some(n), Some(l)) = (archives.get("nash"), archives.get("lqr"))
        && let Some(ans) = report::answer(n, l)
    {
        let verdict = if ans.gap <= 1.0 {
            "yes".to_string()
        } else {
            format!(
                "no: the closest Nash weighting is {:.1} % worse on {} (its worst objective)",
                100.0 * (ans.gap - 1.0),
                names.get(ans.worst_objective).cloned().unwrap_or_default()
            )
        };
        let _ = writeln!(
            md,
            "\n## Is there a Nash weighting at least as good as the best LQR weighting on every objective?\n\n**{verdict}** (gap max_k N_k / B_k = {:.4}). Nash designs weakly dominate {} of the {} LQR front points.\n",
            ans.gap, ans.lqr_front_covered, ans.lqr_front_len
        );
        let _ = writeln!(
            md,
            "| design | controller | {} | {} |",
            params.join(" | "),
            names.join(" | ")
        );
        let _ = writeln!(
            md,
            "|---|---|{}{}",
            "---:|".repeat(params.len()),
            "---:|".repeat(names.len())
        );
        let mut designs = serde_json::Map::new();
        for (label, ctl, arch, idx, obj) in [
            (
                "best LQR",
                ControllerKind::Lqr,
                l,
                ans.best_lqr,
                &ans.best_lqr_objectives,
            ),
            (
                "closest Nash",
                ControllerKind::Nash,
                n,
                ans.closest_nash,
                &ans.closest_nash_objectives,
            ),
        ] {
            let Some(e) = arch.items().get(idx) else {
                continue;
            };
            let Some(d) = report::detail(e) else { continue };
            let _ = writeln!(
                md,
                "| {label} (#{idx}) | {} | {} | {} |",
                kind_name(ctl),
                param_cells(&params, &d.params),
                obj.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(" | ")
            );
            designs.insert(label.to_string(), serde_json::json!({"controller": kind_name(ctl), "index": idx, "params": d.params, "objectives": obj, "scenarios": d.scenarios}));
            write_design_files(dir, spec, label, ctl, &d.params, "tuned")?;
        }
        let _ = writeln!(md, "\nTable 2 rows of these designs (median over seeds):\n");
        let _ = writeln!(
            md,
            "| design | scenario | {} |",
            TABLE2
                .iter()
                .map(|m| m.name())
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(md, "|---|---|{}", "---:|".repeat(TABLE2.len()));
        for (label, v) in &designs {
            if let Some(sc) = v["scenarios"].as_array() {
                for s in sc {
                    let _ = writeln!(
                        md,
                        "| {label} | {} | {} |",
                        s["scenario"].as_str().unwrap_or(""),
                        TABLE2
                            .iter()
                            .map(|m| s["median"][m.name()].as_f64().map(fmt).unwrap_or_default())
                            .collect::<Vec<_>>()
                            .join(" | ")
                    );
                }
            }
        }
        json["answer"] = serde_json::to_value(&ans)?;
        json["designs"] = serde_json::Value::Object(designs);
    }
    let series: Vec<Series> = archives
        .iter()
        .zip(&fronts)
        .map(|((name, a), (_, f))| Series {
            label: name.to_string(),
            feasible: a
                .items()
                .iter()
                .filter(|e| e.outcome.feasible)
                .filter_map(|e| e.outcome.objectives.iter().copied().collect())
                .collect(),
            front: f.clone(),
        })
        .collect();
    let mut convergence = Vec::new();
    if let Some(b) = bayes {
        let (section, bjson, bflag, conv) = bayes_report(spec, archives, b, dir, &names, &params)?;
        md.push_str(&section);
        json["bayes"] = bjson;
        flag = flag.or(bflag);
        convergence = conv;
    }
    outdir::stage_figures(dir, out, |tmp| {
        let mut files = rollnash_tune::plots::draw_all(tmp, &series, &names, &reference)?;
        if bayes.is_some() {
            let level = bayes
                .and_then(|b| b.baseline)
                .map(|_| rollnash_tune::plots::Level {
                    value: 1.0,
                    label: "J = 1: the LQR with the base weights".into(),
                });
            files.extend(rollnash_tune::plots::draw_convergence(
                tmp,
                &convergence,
                "scalarized objective J",
                level.as_ref(),
            )?);
        }
        Ok::<_, rollnash_tune::plots::PlotError>(files)
    })?;
    Ok((md, json, flag))
}

/// Writes `<prefix>-<controller>-<scenario>.toml` for every scenario of the spec: the scenario
/// (full duration) with the design's weights.
fn write_design_files(
    dir: &mut outdir::OutDir,
    spec: &TuneSpec,
    label: &str,
    ctl: ControllerKind,
    params: &BTreeMap<String, f64>,
    prefix: &str,
) -> anyhow::Result<()> {
    for (_, base) in &spec.scenarios {
        let mut s = base.clone();
        s.controller.kind = ctl;
        WeightProblem::apply(params, &mut s);
        s.name = format!("{prefix}-{}-{}", kind_name(ctl), base.name);
        s.validate()?;
        let text = format!(
            "# {label} weighting of `cargo xtask tune {}` (docs/tuning.md), on {}.\n{}",
            spec.path.display(),
            base.name,
            s.to_toml_string()?
        );
        dir.write(format!("{}.toml", s.name), text)?;
    }
    Ok(())
}

type BayesReport = (
    String,
    serde_json::Value,
    Option<String>,
    Vec<rollnash_tune::plots::Convergence>,
);

/// The Bayesian optimization's section of summary.md, its JSON, its flag (a controller whose
/// search stopped early or found nothing feasible), the convergence series; writes
/// `bayes_<controller>.csv` and the best designs' scenario files.
fn bayes_report(
    spec: &TuneSpec,
    archives: &BTreeMap<&'static str, Archive>,
    b: &BayesContext,
    dir: &mut outdir::OutDir,
    names: &[String],
    params: &[String],
) -> anyhow::Result<BayesReport> {
    use rollnash_tune::bayes::Scalarization;
    use rollnash_tune::bayes::{best_of, best_so_far};
    let sc = b.scalarizer;
    let mut md = String::new();
    let formula = match sc.kind {
        Scalarization::Chebyshev => "J = max_k w_k f_k / s_k (Chebyshev)",
        Scalarization::WeightedSum => "J = (sum_k w_k f_k / s_k) / (sum_k w_k) (weighted sum)",
    };
    let scale_from = if b.baseline.is_some() {
        "the objectives of the LQR with the base scenarios' own weights"
    } else {
        "the spec's `bayes.scale`"
    };
    let _ = writeln!(
        md,
        "\n## Bayesian optimization of one scalarized objective\n\n{formula} over the objectives f = ({}), weights w = ({}), scales s = ({}): {scale_from}. Search seed {}.\n",
        names.join(", "),
        sc.weights
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", "),
        sc.scale
            .iter()
            .map(|v| fmt(*v))
            .collect::<Vec<_>>()
            .join(", "),
        spec.seed
    );
    let _ = writeln!(
        md,
        "| controller | evaluations | infeasible | best J (design) | NSGA-II best J, its first designs (as many) | NSGA-II best J, all evaluations |\n|---|---:|---:|---:|---:|---:|"
    );
    let mut json = serde_json::json!({
        "scalarization": sc.kind.name(), "weights": sc.weights, "scale": sc.scale,
        "scale_from": if b.baseline.is_some() { "base-lqr" } else { "spec" },
        "controllers": {},
    });
    let mut flag = None;
    let mut conv = Vec::new();
    let mut best_designs = Vec::new();
    for (name, run) in b.runs {
        let items = run.archive.items();
        let best = best_of(items, sc);
        let nsga = archives.get(name).map(|a| a.items()).unwrap_or(&[]);
        let first = items.len().min(nsga.len());
        let same = best_of(&nsga[..first], sc).map(|(_, j)| j);
        let all_nsga = best_of(nsga, sc);
        let infeasible = items.iter().filter(|e| !e.outcome.feasible).count();
        let show = |v: Option<f64>| v.map(fmt).unwrap_or_else(|| "none".into());
        let _ = writeln!(
            md,
            "| {name} | {} | {infeasible} | {} | {} ({first}) | {} |",
            items.len(),
            best.map(|(i, j)| format!("{} (#{i})", fmt(j)))
                .unwrap_or_else(|| "none".into()),
            show(same),
            all_nsga
                .map(|(i, j)| format!("{} (#{i} of {})", fmt(j), nsga.len()))
                .unwrap_or_else(|| "none".into())
        );
        json["controllers"][*name] = serde_json::json!({
            "evaluations": items.len(), "infeasible": infeasible,
            "best": best.map(|(i, j)| serde_json::json!({"index": i, "j": j})),
            "nsga2_same_budget_j": same, "nsga2_same_budget_designs": first,
            "nsga2_all": all_nsga.map(|(i, j)| serde_json::json!({"index": i, "j": j, "evaluations": nsga.len()})),
            "stopped": run.error,
        });
        if let Some(e) = &run.error {
            flag = Some(format!("{name}: Bayesian optimization stopped: {e}"));
        } else if best.is_none() {
            flag = Some(format!(
                "{name}: Bayesian optimization found no feasible design"
            ));
        }
        // The records as CSV: J, the best so far, the parameters and objectives.
        let bsf = best_so_far(items, sc);
        let mut csv = format!(
            "index,feasible,j,best_so_far,{},{},reason\n",
            params.join(","),
            names.join(",")
        );
        for (i, e) in items.iter().enumerate() {
            let d = report::detail(e);
            let p: Vec<String> = params
                .iter()
                .map(|p| {
                    d.as_ref()
                        .and_then(|d| d.params.get(p))
                        .map(|v| format!("{v:.6e}"))
                        .unwrap_or_default()
                })
                .collect();
            let o: Vec<String> = e
                .outcome
                .objectives
                .iter()
                .map(|v| v.map(|v| format!("{v:.9e}")).unwrap_or_default())
                .collect();
            let reason = e
                .outcome
                .reason
                .clone()
                .unwrap_or_default()
                .replace('"', "'");
            let _ = writeln!(
                csv,
                "{i},{},{},{},{},{},\"{reason}\"",
                e.outcome.feasible,
                sc.of(&e.outcome)
                    .map(|v| format!("{v:.9e}"))
                    .unwrap_or_default(),
                bsf[i].map(|v| format!("{v:.9e}")).unwrap_or_default(),
                p.join(","),
                o.join(",")
            );
        }
        dir.write(format!("bayes_{name}.csv"), csv)?;
        conv.push(rollnash_tune::plots::Convergence {
            label: name.to_string(),
            values: items.iter().map(|e| sc.of(&e.outcome)).collect(),
            nsga2_same_budget: same.map(|j| (j, first)),
        });
        if let Some((i, j)) = best
            && let Some(e) = items.get(i)
            && let Some(d) = report::detail(e)
        {
            best_designs.push((*name, i, j, e.clone(), d));
        }
    }
    if sc.kind == Scalarization::Chebyshev
        && b.baseline.is_some()
        && sc.weights.iter().all(|w| *w == 1.0)
    {
        let _ = writeln!(
            md,
            "\nWith these scales and unit weights, J < 1 means better than the LQR with the base weights on every objective at once, and J - 1 is how much worse the design is on its worst objective otherwise.\n"
        );
        for (name, i, j, _, _) in &best_designs {
            let verdict = if *j < 1.0 {
                format!(
                    "beats it on every objective, by {:.1} % on the tightest",
                    100.0 * (1.0 - j)
                )
            } else {
                format!(
                    "does not beat it on every objective: {:.1} % worse on its worst",
                    100.0 * (j - 1.0)
                )
            };
            let _ = writeln!(
                md,
                "- {name}: the best design (#{i}, J = {}) {verdict}.",
                fmt(*j)
            );
        }
    }
    if let Some(base) = b.baseline {
        let o: Vec<String> = base
            .outcome
            .objectives
            .iter()
            .map(|v| v.map(fmt).unwrap_or_default())
            .collect();
        let _ = writeln!(
            md,
            "\nThe base LQR (every factor 1): {}.\n",
            names
                .iter()
                .zip(&o)
                .map(|(n, v)| format!("{n} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !best_designs.is_empty() {
        let _ = writeln!(
            md,
            "\n| best design | J | {} | {} |\n|---|---:|{}{}",
            params.join(" | "),
            names.join(" | "),
            "---:|".repeat(params.len()),
            "---:|".repeat(names.len())
        );
        for (name, i, j, e, d) in &best_designs {
            let _ = writeln!(
                md,
                "| {name} (#{i}) | {} | {} | {} |",
                fmt(*j),
                param_cells(params, &d.params),
                e.outcome
                    .objectives
                    .iter()
                    .map(|v| v.map(fmt).unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(" | ")
            );
        }
        let _ = writeln!(md, "\nTheir Table 2 rows (median over seeds):\n");
        let _ = writeln!(
            md,
            "| best design | scenario | {} |\n|---|---|{}",
            TABLE2
                .iter()
                .map(|m| m.name())
                .collect::<Vec<_>>()
                .join(" | "),
            "---:|".repeat(TABLE2.len())
        );
        for (name, i, _, _, d) in &best_designs {
            for s in &d.scenarios {
                let _ = writeln!(
                    md,
                    "| {name} (#{i}) | {} | {} |",
                    s.scenario,
                    TABLE2
                        .iter()
                        .map(|m| s.median.get(m.name()).map(|v| fmt(*v)).unwrap_or_default())
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
            }
            let ctl = if *name == "nash" {
                ControllerKind::Nash
            } else {
                ControllerKind::Lqr
            };
            write_design_files(
                dir,
                spec,
                "Bayesian optimization's best",
                ctl,
                &d.params,
                "bayes",
            )?;
            json["controllers"][*name]["params"] = serde_json::to_value(&d.params)?;
            json["controllers"][*name]["scenarios"] = serde_json::to_value(&d.scenarios)?;
        }
    }
    let _ = writeln!(md, "\n![Convergence](bayes_convergence.svg)");
    Ok((md, json, flag, conv))
}
