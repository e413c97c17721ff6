//! The records of a search (one JSONL line per evaluated design), the non-dominated set of each
//! controller (CSV), the hypervolumes against a common reference point, the answer to "is
//! there a Nash weighting at least as good as the best LQR weighting on every objective?", and
//! the report of a whole search that puts them together ([`write_report`]: summary.md,
//! summary.json, the fronts, the design files, the Bayesian optimization's section and files, the
//! figures).
//!
//! Definitions (all objectives minimized):
//! - common reference point `r`: the spec's, else 1.1 x the component-wise worst value over the
//!   union of both fronts; hypervolumes are of the fronts scaled by `1/r` (so each is the fraction
//!   of the box `[0, r]` the front dominates, comparable across controllers);
//! - the LQR ideal `L*`: the component-wise best of the LQR front; the **best LQR weighting** is
//!   the LQR front point minimizing `max_k L_k / L*_k` (the most balanced one);
//! - the **closest Nash weighting** is the feasible Nash design minimizing
//!   `gap = max_k N_k / B_k` against that best LQR point `B`; `gap <= 1` means it is at least as
//!   good on every objective at once, and `gap - 1` is how far it falls short otherwise.

use crate::bayes::Scalarizer;
use crate::eval::{Detail, TABLE2, WeightProblem};
use crate::plots::Series;
use crate::search::{Archive, Evaluated};
use crate::spec::TuneSpec;
use rollnash_outdir::OutDir;
use rollnash_scenarios::config::ControllerKind;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Which search evaluated a record.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// NSGA-II ([`crate::search::nsga2`]).
    #[default]
    Nsga2,
    /// Bayesian optimization ([`crate::bayes::bayes`]).
    Bayes,
    /// The baseline that scales the Bayesian optimization's objective (`scale = "base-lqr"`).
    Baseline,
}

impl Method {
    /// The name in records and file names.
    pub fn name(self) -> &'static str {
        match self {
            Method::Nsga2 => "nsga2",
            Method::Bayes => "bayes",
            Method::Baseline => "baseline",
        }
    }
}

/// One line of evaluations.jsonl.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The spec's fingerprint ([`crate::spec::TuneSpec::fingerprint`]) and budget (`full` or
    /// `quick`): records of another spec or budget are refused on resume.
    pub fingerprint: String,
    /// `nash` or `lqr`.
    pub controller: String,
    /// The search that evaluated it (absent: `nsga2`); `index` counts within a controller's
    /// search.
    #[serde(default)]
    pub search: Method,
    /// Position in the evaluation order of the controller's search (`search`), 0-based: each
    /// (controller, search) pair counts on its own.
    pub index: usize,
    /// The design and what it gave.
    #[serde(flatten)]
    pub evaluated: Evaluated,
}

/// Why records could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("{file}, line {line}: {message}")]
pub struct RecordError {
    /// The file.
    pub file: String,
    /// The 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Parses evaluations.jsonl text. A last line without its newline (an interrupted write) is
/// skipped; any other bad line is an error.
///
/// # Errors
/// [`RecordError`] naming the file and line.
pub fn parse_records(text: &str, file: &str) -> Result<Vec<Record>, RecordError> {
    let complete = text.ends_with('\n');
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Record>(l) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !complete => break,
            Err(e) => {
                return Err(RecordError {
                    file: file.to_string(),
                    line: i + 1,
                    message: e.to_string(),
                });
            }
        }
    }
    Ok(out)
}

/// The front points (objective vectors) of an archive, in front order.
pub fn front_points(a: &Archive) -> Vec<(usize, Vec<f64>)> {
    a.front()
        .into_iter()
        .filter_map(|i| {
            let e = a.items().get(i)?;
            let v: Option<Vec<f64>> = e.outcome.objectives.iter().copied().collect();
            v.map(|v| (i, v))
        })
        .collect()
}

/// The common reference point: `given`, else 1.1 x the worst value of each objective over the
/// union of the fronts (1 where there is no point at all).
pub fn reference_point(fronts: &[Vec<Vec<f64>>], n_obj: usize, given: Option<&[f64]>) -> Vec<f64> {
    if let Some(g) = given {
        return g.to_vec();
    }
    (0..n_obj)
        .map(|k| {
            let worst = fronts
                .iter()
                .flatten()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max);
            if worst.is_finite() { 1.1 * worst } else { 1.0 }
        })
        .collect()
}

/// The hypervolume of `front` scaled by `1 / reference` against the unit point.
pub fn normalized_hypervolume(front: &[Vec<f64>], reference: &[f64]) -> f64 {
    let scaled: Vec<Vec<f64>> = front
        .iter()
        .map(|p| p.iter().zip(reference).map(|(x, r)| x / r).collect())
        .collect();
    crate::pareto::hypervolume(&scaled, &vec![1.0; reference.len()])
}

/// The answer to the Nash-versus-LQR question (module docs give the definitions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Answer {
    /// Archive index of the best LQR weighting.
    pub best_lqr: usize,
    /// Its objectives.
    pub best_lqr_objectives: Vec<f64>,
    /// Archive index of the closest Nash weighting.
    pub closest_nash: usize,
    /// Its objectives.
    pub closest_nash_objectives: Vec<f64>,
    /// `max_k N_k / B_k` (<= 1: at least as good everywhere).
    pub gap: f64,
    /// The objective where the gap is largest.
    pub worst_objective: usize,
    /// LQR front points that some feasible Nash design weakly dominates.
    pub lqr_front_covered: usize,
    /// Size of the LQR front.
    pub lqr_front_len: usize,
}

/// The answer, or None when either controller has no feasible design.
pub fn answer(nash: &Archive, lqr: &Archive) -> Option<Answer> {
    let lf = front_points(lqr);
    let nf: Vec<(usize, Vec<f64>)> = nash
        .items()
        .iter()
        .enumerate()
        .filter(|(_, e)| e.outcome.feasible)
        .filter_map(|(i, e)| {
            let v: Option<Vec<f64>> = e.outcome.objectives.iter().copied().collect();
            v.map(|v| (i, v))
        })
        .collect();
    if lf.is_empty() || nf.is_empty() {
        return None;
    }
    let n_obj = lf[0].1.len();
    let ideal: Vec<f64> = (0..n_obj)
        .map(|k| lf.iter().map(|(_, p)| p[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let ratio = |p: &[f64], q: &[f64]| -> (f64, usize) {
        let mut best = (f64::NEG_INFINITY, 0);
        for k in 0..p.len() {
            let r = p[k] / q[k];
            if r > best.0 {
                best = (r, k);
            }
        }
        best
    };
    let (bi, bp) = lf
        .iter()
        .min_by(|a, b| ratio(&a.1, &ideal).0.total_cmp(&ratio(&b.1, &ideal).0))?
        .clone();
    let (ni, np) = nf
        .iter()
        .min_by(|a, b| ratio(&a.1, &bp).0.total_cmp(&ratio(&b.1, &bp).0))?
        .clone();
    let (gap, worst) = ratio(&np, &bp);
    let covered = lf
        .iter()
        .filter(|(_, l)| {
            nf.iter()
                .any(|(_, n)| crate::pareto::weakly_dominates(n, l))
        })
        .count();
    Some(Answer {
        best_lqr: bi,
        best_lqr_objectives: bp,
        closest_nash: ni,
        closest_nash_objectives: np,
        gap,
        worst_objective: worst,
        lqr_front_covered: covered,
        lqr_front_len: lf.len(),
    })
}

/// The detail of a record (parameters and per-scenario Table 2 medians).
pub fn detail(e: &Evaluated) -> Option<Detail> {
    serde_json::from_value(e.outcome.detail.clone()).ok()
}

/// The CSV of a front: archive index, the budget (`quick` or `full`, so that a quick search's
/// front says so in every row), the parameters, the objectives, then every scenario's Table 2
/// medians (`<scenario>.<metric>`).
pub fn front_csv(a: &Archive, objectives: &[String], parameters: &[String], quick: bool) -> String {
    let budget = if quick { "quick" } else { "full" };
    let front = a.front();
    let scen: Vec<String> = front
        .first()
        .and_then(|&i| a.items().get(i))
        .and_then(detail)
        .map(|d| {
            d.scenarios
                .iter()
                .flat_map(|s| s.median.keys().map(move |m| format!("{}.{m}", s.scenario)))
                .collect()
        })
        .unwrap_or_default();
    let mut out = String::new();
    let mut header = vec!["index".to_string(), "budget".to_string()];
    header.extend(parameters.iter().cloned());
    header.extend(objectives.iter().cloned());
    header.extend(scen.iter().cloned());
    let _ = writeln!(out, "{}", header.join(","));
    for i in front {
        let Some(e) = a.items().get(i) else { continue };
        let d = detail(e);
        let mut row = vec![i.to_string(), budget.to_string()];
        for p in parameters {
            row.push(
                d.as_ref()
                    .and_then(|d| d.params.get(p))
                    .map(|v| format!("{v}"))
                    .unwrap_or_default(),
            );
        }
        for o in &e.outcome.objectives {
            row.push(o.map(|v| format!("{v}")).unwrap_or_default());
        }
        if let Some(d) = &d {
            for s in &d.scenarios {
                for v in s.median.values() {
                    row.push(format!("{v}"));
                }
            }
        }
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

/// Why the report of a search could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file of the set could not be staged or written.
    #[error(transparent)]
    OutDir(#[from] rollnash_outdir::OutDirError),
    /// summary.json could not be built.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// A design's scenario file does not validate or cannot be written as TOML.
    #[error(transparent)]
    Scenario(#[from] rollnash_scenarios::ScenarioError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plots::PlotError),
    /// A drawn figure has no file name.
    #[error("figure without a file name")]
    FigureName,
    /// A drawn figure could not be moved into the staged set.
    #[error("cannot move {} to {}", from.display(), to.display())]
    Move {
        /// The drawn file.
        from: PathBuf,
        /// Its staged name.
        to: PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
}

/// One controller's Bayesian optimization.
pub struct BayesRun {
    /// Its evaluations, in order.
    pub archive: Archive,
    /// Why egobox stopped early, if it did.
    pub error: Option<String>,
}

/// What the report needs of the Bayesian optimizations.
pub struct BayesContext<'a> {
    /// The scalarization J.
    pub scalarizer: &'a Scalarizer,
    /// Each controller's run.
    pub runs: &'a BTreeMap<&'static str, BayesRun>,
    /// The base LQR's evaluation, when it scales J (`scale = "base-lqr"`).
    pub baseline: Option<&'a Evaluated>,
}

/// Draws figures with `draw` into a scratch directory beside the outputs in `out` and joins the
/// files it returns to `dir`'s staged set (so that a failed drawing leaves nothing half-written).
fn stage_figures(
    dir: &mut OutDir,
    out: &Path,
    draw: impl FnOnce(&Path) -> Result<Vec<PathBuf>, crate::plots::PlotError>,
) -> Result<(), ReportError> {
    let tmp = rollnash_outdir::scratch_dir(out)?;
    for f in draw(tmp.path())? {
        let name = f.file_name().ok_or(ReportError::FigureName)?;
        let staged = dir.stage(name)?;
        std::fs::rename(&f, &staged).map_err(|source| ReportError::Move {
            from: f.clone(),
            to: staged.clone(),
            source,
        })?;
    }
    Ok(())
}

/// A number of the summary (4 decimals).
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

/// What [`write_report`] returns: summary.md, summary.json and the flag (a controller without a
/// feasible design, a Bayesian optimization that stopped early or found nothing feasible).
pub type Report = (String, serde_json::Value, Option<String>);

/// The report of a whole search (every controller of the spec): returns summary.md's text,
/// summary.json and the flag ([`Report`]), and writes into `dir` `front_<controller>.csv`, the
/// scenario files of the best LQR and the closest Nash designs (`tuned-<controller>-<scenario>.toml`),
/// with `bayes` the Bayesian optimization's files ([`BayesContext`]: `bayes_<controller>.csv`,
/// `bayes-<controller>-<scenario>.toml`), and the figures ([`crate::plots::draw_all`], with
/// `bayes` also [`crate::plots::draw_convergence`]), drawn in a scratch directory of `out` and
/// staged into the set.
///
/// summary.md holds the objectives, the common reference point, per controller the designs, the
/// infeasible ones, the front size and the normalized hypervolume ([`normalized_hypervolume`]),
/// the infeasible designs by reason (the text before the first number), the answer to "is there a
/// Nash weighting at least as good as the best LQR weighting on every objective?" ([`answer`],
/// with the designs' Table 2 rows) and the Bayesian optimization's section.
///
/// # Errors
/// [`ReportError`]: a file that cannot be staged, a design file that does not validate, a figure
/// that cannot be drawn.
pub fn write_report(
    spec: &TuneSpec,
    archives: &BTreeMap<&'static str, Archive>,
    bayes: Option<&BayesContext>,
    dir: &mut OutDir,
    out: &Path,
    quick: bool,
) -> Result<Report, ReportError> {
    let names: Vec<String> = spec
        .objectives
        .iter()
        .map(|m| m.name().to_string())
        .collect();
    let params: Vec<String> = spec.parameters.iter().map(|p| p.name.clone()).collect();
    let fronts: Vec<(&str, Vec<Vec<f64>>)> = archives
        .iter()
        .map(|(n, a)| (*n, front_points(a).into_iter().map(|(_, p)| p).collect()))
        .collect();
    let all: Vec<Vec<Vec<f64>>> = fronts.iter().map(|(_, f)| f.clone()).collect();
    let reference = reference_point(&all, names.len(), spec.reference.as_deref());
    let mut md = String::new();
    let _ = writeln!(md, "# Weight tuning: `{}`\n", spec.name);
    if quick {
        let _ = writeln!(md, "{}\n", quick_note(spec));
    }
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
    let mut json = serde_json::json!({"budget": if quick { "quick" } else { "full" }, "reference": reference, "objectives": names, "controllers": {}});
    if quick {
        json["note"] = quick_note(spec).into();
    }
    let mut flag = None;
    for ((name, a), (_, f)) in archives.iter().zip(&fronts) {
        let hv = normalized_hypervolume(f, &reference);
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
            front_csv(a, &names, &params, quick),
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
    if let (Some(n), Some(l)) = (
        archives.get(ControllerKind::Nash.name()),
        archives.get(ControllerKind::Lqr.name()),
    ) && let Some(ans) = answer(n, l)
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
            let Some(d) = detail(e) else { continue };
            let _ = writeln!(
                md,
                "| {label} (#{idx}) | {} | {} | {} |",
                ctl.name(),
                param_cells(&params, &d.params),
                obj.iter().map(|v| fmt(*v)).collect::<Vec<_>>().join(" | ")
            );
            designs.insert(label.to_string(), serde_json::json!({"controller": ctl.name(), "index": idx, "params": d.params, "objectives": obj, "scenarios": d.scenarios}));
            write_design_files(dir, spec, label, ctl, &d.params, "tuned", quick)?;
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
        let (section, bjson, bflag, conv) =
            bayes_report(spec, archives, b, dir, &names, &params, quick)?;
        md.push_str(&section);
        json["bayes"] = bjson;
        flag = flag.or(bflag);
        convergence = conv;
    }
    stage_figures(dir, out, |tmp| {
        let mut files = crate::plots::draw_all(tmp, &series, &names, &reference)?;
        if bayes.is_some() {
            let level = bayes.and_then(|b| b.baseline).map(|_| crate::plots::Level {
                value: 1.0,
                label: "J = 1: the LQR with the base weights".into(),
            });
            files.extend(crate::plots::draw_convergence(
                tmp,
                &convergence,
                "scalarized objective J",
                level.as_ref(),
            )?);
        }
        Ok(files)
    })?;
    Ok((md, json, flag))
}

/// The prefix of a search's design files: `prefix` (`tuned`, `bayes`), or `quick-` + `prefix` for
/// a `--quick` budget, so that a quick search's designs are never named as tuned ones.
pub fn design_prefix(prefix: &str, quick: bool) -> String {
    if quick {
        format!("quick-{prefix}")
    } else {
        prefix.to_string()
    }
}

/// The sentence every file of a `--quick` search carries: its budget, and that it is a test of
/// the search, not a tuning result.
pub fn quick_note(spec: &TuneSpec) -> String {
    let b = spec.quick.budget();
    format!(
        "QUICK budget (`--quick`): NSGA-II population {}, {} generations (at most {} designs per \
         controller){}; a smoke test of the search, not a tuning result: run without --quick for \
         the spec's [search] budget.",
        b.population,
        b.generations,
        b.max_evaluations(),
        spec.quick
            .max_duration_s
            .map(|d| format!(", every scenario cut to {d} s"))
            .unwrap_or_default()
    )
}

/// Writes `<prefix>-<controller>-<scenario>.toml` for every scenario of the spec: the scenario
/// (full duration) with the design's weights, headed by a comment naming `label` and the spec
/// (and, for a `quick` search, [`quick_note`]; the prefix is then [`design_prefix`]'s).
///
/// # Errors
/// [`ReportError::Scenario`] for a design that does not validate, [`ReportError::OutDir`].
pub fn write_design_files(
    dir: &mut OutDir,
    spec: &TuneSpec,
    label: &str,
    ctl: ControllerKind,
    params: &BTreeMap<String, f64>,
    prefix: &str,
    quick: bool,
) -> Result<(), ReportError> {
    let prefix = design_prefix(prefix, quick);
    for (_, base) in &spec.scenarios {
        let mut s = base.clone();
        s.controller.kind = ctl;
        WeightProblem::apply(params, &mut s);
        s.name = format!("{prefix}-{}-{}", ctl.name(), base.name);
        s.validate()?;
        let quick_line = if quick {
            format!("# {}\n", quick_note(spec))
        } else {
            String::new()
        };
        let text = format!(
            "# {label} weighting of `cargo xtask tune {}` (docs/tuning.md), on {}.\n{quick_line}{}",
            spec.path.display(),
            base.name,
            s.to_toml_string()?
        );
        dir.write(format!("{}.toml", s.name), text)?;
    }
    Ok(())
}

/// The Bayesian optimization's part of the report: its section of summary.md, its JSON, its
/// flag and the convergence series.
type BayesReport = (
    String,
    serde_json::Value,
    Option<String>,
    Vec<crate::plots::Convergence>,
);

/// The Bayesian optimization's section of summary.md, its JSON, its flag (a controller whose
/// search stopped early or found nothing feasible), the convergence series; writes
/// `bayes_<controller>.csv` and the best designs' scenario files.
fn bayes_report(
    spec: &TuneSpec,
    archives: &BTreeMap<&'static str, Archive>,
    b: &BayesContext,
    dir: &mut OutDir,
    names: &[String],
    params: &[String],
    quick: bool,
) -> Result<BayesReport, ReportError> {
    use crate::bayes::Scalarization;
    use crate::bayes::{best_of, best_so_far};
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
            let d = detail(e);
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
        conv.push(crate::plots::Convergence {
            label: name.to_string(),
            values: items.iter().map(|e| sc.of(&e.outcome)).collect(),
            nsga2_same_budget: same.map(|j| (j, first)),
        });
        if let Some((i, j)) = best
            && let Some(e) = items.get(i)
            && let Some(d) = detail(e)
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
            let ctl = if *name == ControllerKind::Nash.name() {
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
                quick,
            )?;
            json["controllers"][*name]["params"] = serde_json::to_value(&d.params)?;
            json["controllers"][*name]["scenarios"] = serde_json::to_value(&d.scenarios)?;
        }
    }
    let _ = writeln!(md, "\n![Convergence](bayes_convergence.svg)");
    Ok((md, json, flag, conv))
}
