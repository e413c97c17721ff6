//! `cargo xtask tune SPEC.toml [--quick] [--out DIR] [--threads N] [--shard K/N] [--from DIR]...`:
//! the weight search of rollnash-tune for each controller of the spec (docs/tuning.md).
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
use rollnash_tune::eval::{TABLE2, WeightProblem};
use rollnash_tune::plots::Series;
use rollnash_tune::report::{self, Record};
use rollnash_tune::search::{Archive, Evaluated, nsga2};
use rollnash_tune::spec::TuneSpec;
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
    /// the same spec and budget (repeatable).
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
        let text =
            std::fs::read_to_string(&f).with_context(|| format!("cannot read {}", f.display()))?;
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
        for c in &mine {
            planned.push(format!("front_{}.csv", kind_name(*c)));
            for (_, s) in &spec.scenarios {
                planned.push(format!("tuned-{}-{}.toml", kind_name(*c), s.name));
            }
        }
    }
    let planned_refs: Vec<&str> = planned.iter().map(String::as_str).collect();
    let mut inputs: Vec<&Path> = vec![a.spec.as_path()];
    inputs.extend(spec.scenarios.iter().map(|(p, _)| p.as_path()));
    let mut dir = outdir::prepare(&a.out, &inputs, &planned_refs)?;

    let mut pre: Vec<Record> = read_dir_records(&a.out, &fingerprint)?;
    for d in &a.from {
        pre.extend(read_dir_records(d, &fingerprint)?);
    }
    eprintln!(
        "tune: spec `{}` ({}), {} budget: population {}, {} generations (at most {} designs per controller), {} scenario(s) x {} seed(s), controllers {}, {} records preloaded",
        spec.name,
        a.spec.display(),
        if a.quick { "quick" } else { "full" },
        budget.population,
        budget.generations,
        budget.max_evaluations(),
        spec.scenarios.len(),
        spec.noise_seeds.len(),
        mine.iter()
            .map(|c| kind_name(*c))
            .collect::<Vec<_>>()
            .join(", "),
        pre.len()
    );
    let ck_path = a.out.join(CHECKPOINT);
    // A run killed mid-write leaves a cut last line: cut it off before appending, so that the
    // next record starts a line of its own (the reader forgives only a bad last line).
    if let Ok(bytes) = std::fs::read(&ck_path) {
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

    let mut archives: BTreeMap<&'static str, Archive> = BTreeMap::new();
    for &c in &mine {
        let name = kind_name(c);
        let mut mine_pre: Vec<&Record> = pre.iter().filter(|r| r.controller == name).collect();
        mine_pre.sort_by_key(|r| r.index);
        let mut archive =
            Archive::preloaded(mine_pre.iter().map(|r| r.evaluated.clone()).collect());
        let problem = WeightProblem::new(&spec, c, budget_spec.max_duration_s);
        let bar = if show_bar() {
            ProgressBar::with_draw_target(
                Some(budget.max_evaluations() as u64),
                ProgressDrawTarget::stderr(),
            )
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) = ProgressStyle::with_template(
            "{msg:>5} [{elapsed_precise}] {wide_bar} {pos}/{len} designs (ETA {eta})",
        ) {
            bar.set_style(style);
        }
        bar.set_message(name);
        bar.set_position(archive.items().len() as u64);
        let mut next = archive.items().len();
        let fp = fingerprint.clone();
        let mut sink = |batch: &[Evaluated]| -> Result<(), String> {
            let mut text = String::new();
            for e in batch {
                let r = Record {
                    fingerprint: fp.clone(),
                    controller: name.to_string(),
                    index: next,
                    evaluated: e.clone(),
                };
                next += 1;
                let line = serde_json::to_string(&r).map_err(|e| e.to_string())?;
                let _ = writeln!(text, "{line}");
            }
            ck.write_all(text.as_bytes())
                .and_then(|()| ck.flush())
                .map_err(|e| format!("{}: {e}", ck_path.display()))?;
            bar.inc(batch.len() as u64);
            Ok(())
        };
        let t0 = std::time::Instant::now();
        nsga2(&problem, &budget, spec.seed, &mut archive, &mut sink)?;
        bar.finish_and_clear();
        let feasible = archive
            .items()
            .iter()
            .filter(|e| e.outcome.feasible)
            .count();
        eprintln!(
            "tune: {name}: {} designs ({} preloaded, {} infeasible), front of {}, {:.1} s",
            archive.items().len(),
            archive.preloaded_count(),
            archive.items().len() - feasible,
            archive.front().len(),
            t0.elapsed().as_secs_f64()
        );
        archives.insert(name, archive);
    }

    let mut lines = String::new();
    for (name, arch) in &archives {
        for (index, e) in arch.items().iter().enumerate() {
            let r = Record {
                fingerprint: fingerprint.clone(),
                controller: name.to_string(),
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
        let (summary, json, flag) = write_report(&spec, &archives, &mut dir, &a.out)?;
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

type Report = (String, serde_json::Value, Option<String>);

fn write_report(
    spec: &TuneSpec,
    archives: &BTreeMap<&'static str, Archive>,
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
                params
                    .iter()
                    .map(|p| d
                        .params
                        .get(p)
                        .map(|v| format!("{v:.4}"))
                        .unwrap_or_default())
                    .collect::<Vec<_>>()
                    .join(" | "),
                obj.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(" | ")
            );
            designs.insert(label.to_string(), serde_json::json!({"controller": kind_name(ctl), "index": idx, "params": d.params, "objectives": obj, "scenarios": d.scenarios}));
            // The named design files: the spec's scenarios (full duration) with the weights.
            for (_, base) in &spec.scenarios {
                let mut s = base.clone();
                s.controller.kind = ctl;
                WeightProblem::apply(&d.params, &mut s);
                s.name = format!("tuned-{}-{}", kind_name(ctl), base.name);
                s.validate()?;
                let text = format!(
                    "# {label} weighting of `cargo xtask tune {}` (docs/tuning.md), on {}.\n{}",
                    spec.path.display(),
                    base.name,
                    s.to_toml_string()?
                );
                dir.write(format!("tuned-{}-{}.toml", kind_name(ctl), base.name), text)?;
            }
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
    outdir::stage_figures(dir, out, |tmp| {
        rollnash_tune::plots::draw_all(tmp, &series, &names, &reference)
    })?;
    Ok((md, json, flag))
}
