//! One tune run's steps between the command line and the report (`cargo xtask tune`,
//! docs/tuning.md): the files it plans, the record fingerprint, the base LQR that scales the
//! Bayesian optimization (`scale = "base-lqr"`), the scalarization, and each controller's searches
//! (NSGA-II, then the Bayesian optimization) over the preloaded records, every new evaluation
//! appended to the checkpoint as soon as its batch is done ([`search_all`]), and the files staged
//! from them ([`Searches::stage`]: evaluations.jsonl and the report). Progress goes to a
//! [`Progress`] the caller draws (a bar, log lines); nothing here prints.

use crate::bayes::{Scalarizer, bayes};
use crate::eval::WeightProblem;
use crate::records::{Checkpoint, RECORDS, RecordsError, preloaded};
use crate::report::{BayesContext, BayesRun, Method, Record, ReportError};
use crate::search::{Archive, Evaluated, Problem as _, SearchError, nsga2};
use crate::spec::{BudgetSpec, Scale, TuneSpec};
use rollnash_outdir::OutDir;
use rollnash_scenarios::config::ControllerKind;
use std::collections::BTreeMap;
use std::path::Path;

/// Why a run's searches stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A search could not run, or its sink (the checkpoint) failed.
    #[error(transparent)]
    Search(#[from] SearchError),
    /// The checkpoint could not be appended to.
    #[error(transparent)]
    Records(#[from] RecordsError),
    /// The base LQR that scales the Bayesian optimization is infeasible.
    #[error(
        "{}: bayes.scale = \"base-lqr\": the LQR with the base scenarios' own weights is infeasible ({reason}); give bayes.scale one value per objective",
        spec.display()
    )]
    BaselineInfeasible {
        /// The spec file.
        spec: std::path::PathBuf,
        /// Why.
        reason: String,
    },
    /// An objective of the base LQR cannot be a scale (not finite and > 0).
    #[error(
        "{}: bayes.scale = \"base-lqr\": the LQR with the base scenarios' own weights has {metric} = {value}, and a scale must be finite and > 0; give bayes.scale one value per objective",
        spec.display()
    )]
    BaselineScale {
        /// The spec file.
        spec: std::path::PathBuf,
        /// The objective's name.
        metric: &'static str,
        /// Its value (`none` when it has none).
        value: String,
    },
}

/// The fingerprint of this run's records: the spec's ([`TuneSpec::fingerprint`]) and the budget,
/// `-quick` or `-full`.
pub fn fingerprint(spec: &TuneSpec, quick: bool) -> String {
    format!(
        "{}-{}",
        spec.fingerprint(),
        if quick { "quick" } else { "full" }
    )
}

/// The files a run writes: evaluations.jsonl, and when it searches every controller of the spec
/// (`whole`) the summary, the figures and each controller's front, design files and (with a
/// `[bayes]` table) Bayesian optimization files.
pub fn planned_files(
    spec: &TuneSpec,
    mine: &[ControllerKind],
    whole: bool,
    quick: bool,
) -> Vec<String> {
    let (tuned, bayes) = (
        crate::report::design_prefix("tuned", quick),
        crate::report::design_prefix("bayes", quick),
    );
    let mut planned: Vec<String> = vec![RECORDS.into()];
    if !whole {
        return planned;
    }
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
    for c in mine {
        let name = c.name();
        planned.push(format!("front_{name}.csv"));
        for (_, s) in &spec.scenarios {
            planned.push(format!("{tuned}-{name}-{}.toml", s.name));
            if spec.bayes.is_some() {
                planned.push(format!("{bayes}-{name}-{}.toml", s.name));
            }
        }
        if spec.bayes.is_some() {
            planned.push(format!("bayes_{name}.csv"));
        }
    }
    planned
}

/// The line said before the searches: the spec, the budget, the searches' sizes, the scenarios
/// and seeds, the controllers and how many records were preloaded.
pub fn header_line(
    spec: &TuneSpec,
    path: &Path,
    quick: bool,
    budget_spec: &BudgetSpec,
    mine: &[ControllerKind],
    preloaded: usize,
) -> String {
    let budget = budget_spec.budget();
    format!(
        "tune: spec `{}` ({}), {} budget: NSGA-II population {}, {} generations (at most {} designs per controller){}, {} scenario(s) x {} seed(s), controllers {}, {} records preloaded",
        spec.name,
        path.display(),
        if quick { "quick" } else { "full" },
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
        mine.iter().map(|c| c.name()).collect::<Vec<_>>().join(", "),
        preloaded
    )
}

/// The Bayesian optimization's scale when it is the base LQR's objectives (`scale =
/// "base-lqr"` and a controller to search): the preloaded baseline record, else the base LQR
/// evaluated now (a handful of runs) and appended to the checkpoint, so that a baseline that fails
/// stops the command before the searches. `None` otherwise.
///
/// # Errors
/// [`RunError::BaselineInfeasible`], [`RunError::BaselineScale`] (each naming `spec_path`), and
/// a checkpoint that cannot be appended to.
pub fn baseline(
    spec: &TuneSpec,
    spec_path: &Path,
    searches: bool,
    budget_spec: &BudgetSpec,
    pre: &[Record],
    checkpoint: &mut Checkpoint,
) -> Result<Option<Evaluated>, RunError> {
    match &spec.bayes {
        Some(b) if b.scale == Scale::BaseLqr && searches => {}
        _ => return Ok(None),
    }
    let found = pre
        .iter()
        .find(|r| r.search == Method::Baseline && r.controller == ControllerKind::Lqr.name())
        .map(|r| r.evaluated.clone());
    let e = match found {
        Some(e) => e,
        None => {
            let mut p = WeightProblem::new(spec, ControllerKind::Lqr, budget_spec.max_duration_s);
            p.parameters.clear();
            let e = Evaluated {
                x: Vec::new(),
                outcome: p.evaluate(&[]),
            };
            checkpoint.append(
                ControllerKind::Lqr.name(),
                Method::Baseline,
                0,
                std::slice::from_ref(&e),
            )?;
            e
        }
    };
    if !e.outcome.feasible {
        return Err(RunError::BaselineInfeasible {
            spec: spec_path.to_path_buf(),
            reason: e.outcome.reason.clone().unwrap_or_default(),
        });
    }
    for (m, v) in spec.objectives.iter().zip(&e.outcome.objectives) {
        if !v.is_some_and(|v| v.is_finite() && v > 0.0) {
            return Err(RunError::BaselineScale {
                spec: spec_path.to_path_buf(),
                metric: m.name(),
                value: v.map_or("none".to_string(), |v| v.to_string()),
            });
        }
    }
    Ok(Some(e))
}

/// The Bayesian optimization's scalarization: the spec's kind and weights, scaled by the base
/// LQR's objectives (`baseline`) or by the spec's values. `None` without a `[bayes]` table, or
/// with `scale = "base-lqr"` and no baseline (a shard with no controller).
pub fn scalarizer(spec: &TuneSpec, baseline: Option<&Evaluated>) -> Option<Scalarizer> {
    match (&spec.bayes, baseline) {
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
    }
}

/// Where a controller's searches report their progress (the caller draws it; it must be usable
/// from the search's worker threads).
pub trait Progress: Sync {
    /// A controller's searches start: at most `total` designs, `done` of them preloaded.
    fn start(&self, total: u64, done: u64);
    /// The phase now running (`nash nsga2`, `nash bayes`).
    fn phase(&self, label: String);
    /// `n` more designs evaluated.
    fn inc(&self, n: u64);
    /// A finished search's log line (for stderr, above a bar).
    fn line(&self, text: String);
    /// The controller's searches are done.
    fn finish(&self);
}

/// One controller's searches: NSGA-II over its preloaded records, then, with a `scalarizer` and
/// a Bayesian budget, the Bayesian optimization; every new evaluation is appended to `checkpoint`
/// as its batch is done. Returns the NSGA-II archive and the Bayesian run (egobox's own early
/// stop is recorded in [`BayesRun::error`], with the records it left).
///
/// # Errors
/// A search that cannot run, a checkpoint that cannot be appended to ([`SearchError::Sink`]).
pub fn search_controller(
    spec: &TuneSpec,
    controller: ControllerKind,
    budget_spec: &BudgetSpec,
    scalarizer: Option<&Scalarizer>,
    pre: &[Record],
    checkpoint: &mut Checkpoint,
    progress: &dyn Progress,
) -> Result<(Archive, Option<BayesRun>), RunError> {
    let name = controller.name();
    let budget = budget_spec.budget();
    let bayes_budget = budget_spec.bayes.filter(|_| scalarizer.is_some());
    let mut archive = preloaded(pre, name, Method::Nsga2);
    let mut bayes_archive = preloaded(pre, name, Method::Bayes);
    let problem = WeightProblem::new(spec, controller, budget_spec.max_duration_s);
    let total = budget.max_evaluations() + bayes_budget.map_or(0, |b| b.max_evaluations());
    progress.start(
        total as u64,
        (archive.items().len() + bayes_archive.items().len()) as u64,
    );
    progress.phase(format!("{name} nsga2"));
    let inc = |n: usize| progress.inc(n as u64);
    let t0 = std::time::Instant::now();
    {
        let next = archive.items().len();
        let mut sink = checkpoint.sink(name, Method::Nsga2, next, &inc);
        nsga2(&problem, &budget, spec.seed, &mut archive, &mut sink)?;
    }
    let feasible = archive
        .items()
        .iter()
        .filter(|e| e.outcome.feasible)
        .count();
    progress.line(format!(
        "tune: {name}: NSGA-II: {} designs ({} preloaded, {} infeasible), front of {}, {:.1} s",
        archive.items().len(),
        archive.preloaded_count(),
        archive.items().len() - feasible,
        archive.front().len(),
        t0.elapsed().as_secs_f64()
    ));
    let mut run = None;
    if let (Some(sc), Some(bb)) = (scalarizer, &bayes_budget) {
        progress.phase(format!("{name} bayes"));
        let t1 = std::time::Instant::now();
        let next = bayes_archive.items().len();
        let mut sink = checkpoint.sink(name, Method::Bayes, next, &inc);
        let error = match bayes(&problem, sc, bb, spec.seed, &mut bayes_archive, &mut sink) {
            Ok(()) => None,
            // A failing sink (the checkpoint) stops the command; egobox's own stop is
            // reported with the records it left.
            Err(e @ SearchError::Sink(_)) => return Err(e.into()),
            Err(e) => Some(e.to_string()),
        };
        let best = crate::bayes::best(&bayes_archive, sc);
        progress.line(format!(
            "tune: {name}: Bayesian optimization: {} designs ({} preloaded), best J {}, {:.1} s{}",
            bayes_archive.items().len(),
            bayes_archive.preloaded_count(),
            best.map_or("none".to_string(), |(i, j)| format!("{j:.4} (#{i})")),
            t1.elapsed().as_secs_f64(),
            error
                .as_ref()
                .map(|e| format!("; stopped: {e}"))
                .unwrap_or_default()
        ));
        run = Some(BayesRun {
            archive: bayes_archive,
            error,
        });
    }
    progress.finish();
    Ok((archive, run))
}

/// The controllers of `spec` whose index `mine` accepts (a shard's), in the spec's order.
pub fn controllers_of(spec: &TuneSpec, mine: impl Fn(usize) -> bool) -> Vec<ControllerKind> {
    (spec.controllers.iter().enumerate())
        .filter(|(i, _)| mine(*i))
        .map(|(_, c)| *c)
        .collect()
}

/// What the searches of a run found: each controller's NSGA-II archive and Bayesian run, and the
/// base LQR that scales the Bayesian optimization.
pub struct Searches {
    /// The NSGA-II archive of each searched controller.
    pub archives: BTreeMap<&'static str, Archive>,
    /// The Bayesian optimization of each searched controller (with a `[bayes]` table).
    pub bayes_runs: BTreeMap<&'static str, BayesRun>,
    /// The base LQR ([`baseline`]).
    pub baseline: Option<Evaluated>,
    /// The Bayesian optimization's scalarization ([`scalarizer`]).
    pub scalarizer: Option<Scalarizer>,
}

/// The base LQR ([`baseline`]), the scalarization ([`scalarizer`]) and the searches of each
/// controller of `mine` ([`search_controller`]), in that order, over the preloaded records `pre`.
///
/// # Errors
/// As [`baseline`] and [`search_controller`].
pub fn search_all(
    spec: &TuneSpec,
    spec_path: &Path,
    mine: &[ControllerKind],
    budget_spec: &BudgetSpec,
    pre: &[Record],
    checkpoint: &mut Checkpoint,
    progress: &dyn Progress,
) -> Result<Searches, RunError> {
    let searches = !mine.is_empty();
    let baseline = baseline(spec, spec_path, searches, budget_spec, pre, checkpoint)?;
    let scalarizer = scalarizer(spec, baseline.as_ref());
    let mut archives = BTreeMap::new();
    let mut bayes_runs = BTreeMap::new();
    for &c in mine {
        let (archive, bayes_run) = search_controller(
            spec,
            c,
            budget_spec,
            scalarizer.as_ref(),
            pre,
            checkpoint,
            progress,
        )?;
        let name = c.name();
        if let Some(b) = bayes_run {
            bayes_runs.insert(name, b);
        }
        archives.insert(name, archive);
    }
    Ok(Searches {
        archives,
        bayes_runs,
        baseline,
        scalarizer,
    })
}

impl Searches {
    /// Stages evaluations.jsonl in `dir` (every record: each controller's NSGA-II and Bayesian
    /// designs, then the baseline) and, for a `whole` run (every controller of the spec), the
    /// report ([`crate::report::write_report`]) with summary.md and summary.json. Returns
    /// summary.json and the report's flag (`None` for a shard).
    ///
    /// # Errors
    /// [`ReportError`]: a file that cannot be staged or built, a figure that cannot be drawn.
    pub fn stage(
        &self,
        spec: &TuneSpec,
        fingerprint: &str,
        whole: bool,
        dir: &mut OutDir,
        out: &Path,
        quick: bool,
    ) -> Result<Option<(serde_json::Value, Option<String>)>, ReportError> {
        let mut all: Vec<(&str, Method, &Archive)> = Vec::new();
        for (name, arch) in &self.archives {
            all.push((name, Method::Nsga2, arch));
            if let Some(b) = self.bayes_runs.get(name) {
                all.push((name, Method::Bayes, &b.archive));
            }
        }
        let base_archive = self.baseline.clone().map(|e| Archive::preloaded(vec![e]));
        if let Some(b) = &base_archive {
            all.push((ControllerKind::Lqr.name(), Method::Baseline, b));
        }
        dir.write(RECORDS, crate::records::records_jsonl(fingerprint, &all)?)?;
        if !whole {
            return Ok(None);
        }
        let bayes_ctx = self.scalarizer.as_ref().map(|sc| BayesContext {
            scalarizer: sc,
            runs: &self.bayes_runs,
            baseline: self.baseline.as_ref(),
        });
        let (summary, json, flag) =
            crate::report::write_report(spec, &self.archives, bayes_ctx.as_ref(), dir, out, quick)?;
        dir.write("summary.md", &summary)?;
        dir.write("summary.json", serde_json::to_string_pretty(&json)?)?;
        Ok(Some((json, flag)))
    }
}

/// The fields of a search's manifest.json: its kind, spec name, budget (`quick` or `full`),
/// fingerprint, shard and wall time (s); the caller adds the summary.
pub fn manifest_fields(
    spec: &TuneSpec,
    quick: bool,
    fingerprint: &str,
    shard: &str,
    wall_s: f64,
) -> serde_json::Value {
    serde_json::json!({
        "kind": "tune",
        "spec": spec.name,
        "budget": if quick { "quick" } else { "full" },
        "fingerprint": fingerprint,
        "shard": shard,
        "wall_s": wall_s,
    })
}
