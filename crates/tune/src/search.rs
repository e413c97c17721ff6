//! The search driver: NSGA-II from the `moors` crate (Deb et al., 2002) over a design space
//! normalized to `[0, 1]^n`, with every distinct design evaluated once.
//!
//! moors owns the generational loop and its seeded RNG (`StdRng::seed_from_u64`); it runs single
//! threaded and hands whole populations to the fitness function. Here each population's designs
//! not yet in the [`Archive`] are evaluated in parallel on the current rayon pool and collected in
//! population order, so the evaluations, their order and the front do not depend on the thread
//! count. NSGA-II re-evaluates the parents of every generation; those are archive hits. An archive
//! preloaded from earlier records (resume, or shards) makes a repeated search replay without
//! simulating: the same seed asks for the same designs in the same order.
//!
//! Infeasible designs get a constraint violation of 1 (moors' constraint domination ranks them
//! after every feasible design) and penalty objectives; they stay in the archive with their
//! reason and never enter a front ([`Archive::front`]).

use moors::{
    CloseDuplicatesCleaner, GaussianMutation, Nsga2Builder, RandomSamplingFloat,
    SimulatedBinaryCrossover,
};
use ndarray::{Array1, Array2};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Mutex;

/// The objective value given to an infeasible design (only ranks it; never reported).
const PENALTY: f64 = 1e12;

/// What one design gave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// True when every constraint holds.
    pub feasible: bool,
    /// Why the design is infeasible (None when feasible).
    pub reason: Option<String>,
    /// The objectives (minimized); None where a value does not exist (an infeasible run).
    pub objectives: Vec<Option<f64>>,
    /// Problem-specific details (per-scenario metrics), recorded as given.
    pub detail: serde_json::Value,
}

/// A problem the driver can search: `n` normalized variables in `[0, 1]`.
pub trait Problem: Sync {
    /// Number of variables.
    fn variables(&self) -> usize;
    /// Number of objectives.
    fn objectives(&self) -> usize;
    /// Evaluates one design (`x` in `[0, 1]^n`). Must be a pure function of `x`.
    fn evaluate(&self, x: &[f64]) -> Outcome;
}

/// One evaluated design: its normalized variables and outcome.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluated {
    /// The variables in `[0, 1]` (clamped), exactly as evaluated.
    pub x: Vec<f64>,
    /// What it gave.
    pub outcome: Outcome,
}

/// Every distinct design evaluated, in first-evaluation order, with a lookup by bits.
#[derive(Clone, Debug, Default)]
pub struct Archive {
    items: Vec<Evaluated>,
    index: HashMap<Vec<u64>, usize>,
    /// How many of `items` were preloaded (not evaluated by this process).
    preloaded: usize,
}

fn key(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

impl Archive {
    /// An archive holding `items` (earlier records); a repeated design keeps its first record.
    pub fn preloaded(items: Vec<Evaluated>) -> Self {
        let mut a = Archive::default();
        for e in items {
            a.insert(e);
        }
        a.preloaded = a.items.len();
        a
    }

    pub(crate) fn insert(&mut self, e: Evaluated) {
        let k = key(&e.x);
        if !self.index.contains_key(&k) {
            self.index.insert(k, self.items.len());
            self.items.push(e);
        }
    }

    /// The record of design `x`, if evaluated.
    pub fn get(&self, x: &[f64]) -> Option<&Evaluated> {
        self.index.get(&key(x)).and_then(|&i| self.items.get(i))
    }

    /// Every record, in first-evaluation order.
    pub fn items(&self) -> &[Evaluated] {
        &self.items
    }

    /// Number of records preloaded rather than evaluated here.
    pub fn preloaded_count(&self) -> usize {
        self.preloaded
    }

    /// Indices (into [`Archive::items`]) of the non-dominated feasible designs. Infeasible
    /// designs, and feasible ones with a missing objective, never enter.
    pub fn front(&self) -> Vec<usize> {
        let feasible: Vec<(usize, Vec<f64>)> = self
            .items
            .iter()
            .enumerate()
            .filter(|(_, e)| e.outcome.feasible)
            .filter_map(|(i, e)| {
                let o: Option<Vec<f64>> = e.outcome.objectives.iter().copied().collect();
                o.filter(|v| v.iter().all(|x| x.is_finite()))
                    .map(|v| (i, v))
            })
            .collect();
        let pts: Vec<Vec<f64>> = feasible.iter().map(|(_, v)| v.clone()).collect();
        crate::pareto::non_dominated(&pts)
            .into_iter()
            .map(|k| feasible[k].0)
            .collect()
    }
}

/// The rows of `genes`, each clamped to `[0, 1]` (the searches' normalized design space).
pub(crate) fn clamped_rows(genes: ndarray::ArrayView2<f64>) -> Vec<Vec<f64>> {
    genes
        .rows()
        .into_iter()
        .map(|r| r.iter().map(|v| v.clamp(0.0, 1.0)).collect())
        .collect()
}

/// Evaluates the designs of `rows` that `archive` lacks (each distinct one once) in parallel on
/// the current rayon pool, collected in row order so the result does not depend on the thread
/// count; hands them to `sink` and adds them to the archive (also when the sink fails, whose error
/// is returned).
pub(crate) fn evaluate_new<P: Problem>(
    problem: &P,
    rows: &[Vec<f64>],
    archive: &mut Archive,
    sink: &mut (dyn FnMut(&[Evaluated]) -> Result<(), String> + Send),
) -> Result<(), String> {
    let mut missing: Vec<&Vec<f64>> = Vec::new();
    for r in rows {
        if archive.get(r).is_none() && !missing.contains(&r) {
            missing.push(r);
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    let done: Vec<Evaluated> = missing
        .par_iter()
        .map(|x| Evaluated {
            x: x.to_vec(),
            outcome: problem.evaluate(x),
        })
        .collect();
    let result = sink(&done);
    for e in done {
        archive.insert(e);
    }
    result
}

/// The budget and operators of one NSGA-II search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    /// Population size.
    pub population: usize,
    /// Generations after the initial population.
    pub generations: usize,
    /// Offspring per generation (default: the population size).
    #[serde(default)]
    pub offspring: Option<usize>,
}

impl Budget {
    /// The largest number of designs the search can evaluate (initial population plus every
    /// generation's offspring).
    pub fn max_evaluations(&self) -> usize {
        self.population + self.generations * self.offspring.unwrap_or(self.population)
    }
}

/// Why a search failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SearchError {
    /// moors refused the configuration (the message is its own).
    #[error("NSGA-II (moors) configuration: {0}")]
    Build(String),
    /// moors stopped with an error.
    #[error("NSGA-II (moors) run: {0}")]
    Run(String),
    /// egobox refused the Bayesian optimization's configuration or stopped (its message).
    #[error("Bayesian optimization (egobox): {0}")]
    Egor(String),
    /// The callback for new evaluations failed (e.g. appending records).
    #[error("{0}")]
    Sink(String),
}

/// Runs NSGA-II on `problem` with `budget` and `seed`, evaluating through `archive` (designs
/// already in it are not evaluated again). `sink` gets each batch of new evaluations, in order,
/// as soon as it is done (to append records and advance a progress bar); its error stops the
/// search.
///
/// # Errors
/// [`SearchError`]: a configuration moors refuses, a moors failure, or the sink's error.
pub fn nsga2<P: Problem>(
    problem: &P,
    budget: &Budget,
    seed: u64,
    archive: &mut Archive,
    sink: &mut (dyn FnMut(&[Evaluated]) -> Result<(), String> + Send),
) -> Result<(), SearchError> {
    let n_obj = problem.objectives();
    let state = Mutex::new((std::mem::take(archive), sink, None::<String>));
    let evaluate_rows = |genes: &Array2<f64>| -> Vec<Evaluated> {
        let rows = clamped_rows(genes.view());
        let mut guard = state.lock().unwrap_or_else(|p| p.into_inner());
        let (arch, sink, failed) = &mut *guard;
        if failed.is_none()
            && let Err(e) = evaluate_new(problem, &rows, arch, &mut **sink)
        {
            *failed = Some(e);
        }
        rows.iter()
            .map(|r| {
                arch.get(r).cloned().unwrap_or(Evaluated {
                    x: r.clone(),
                    outcome: Outcome {
                        feasible: false,
                        reason: Some("not evaluated (the search is stopping)".into()),
                        objectives: vec![None; n_obj],
                        detail: serde_json::Value::Null,
                    },
                })
            })
            .collect()
    };
    let fitness = |genes: &Array2<f64>| -> Array2<f64> {
        let ev = evaluate_rows(genes);
        let mut f = Array2::zeros((ev.len(), n_obj));
        for (i, e) in ev.iter().enumerate() {
            for k in 0..n_obj {
                let v = e.outcome.objectives.get(k).copied().flatten();
                f[(i, k)] = match v {
                    Some(v) if e.outcome.feasible && v.is_finite() => v,
                    _ => PENALTY,
                };
            }
        }
        f
    };
    let constraints = |genes: &Array2<f64>| -> Array1<f64> {
        let ev = evaluate_rows(genes);
        ev.iter()
            .map(|e| if e.outcome.feasible { 0.0 } else { 1.0 })
            .collect()
    };
    let offspring = budget.offspring.unwrap_or(budget.population);
    let mut algo = Nsga2Builder::default()
        .fitness_fn(fitness)
        .constraints_fn(constraints)
        .sampler(RandomSamplingFloat::new(0.0, 1.0))
        .crossover(SimulatedBinaryCrossover::new(15.0))
        .mutation(GaussianMutation::new(0.5, 0.1))
        .duplicates_cleaner(CloseDuplicatesCleaner::new(1e-9))
        .num_vars(problem.variables())
        .population_size(budget.population)
        .num_offsprings(offspring)
        .num_iterations(budget.generations)
        .crossover_rate(0.9)
        .mutation_rate(0.2)
        .keep_infeasible(true)
        .verbose(false)
        .seed(seed)
        .build()
        .map_err(|e| SearchError::Build(e.to_string()))?;
    let run = algo.run();
    drop(algo);
    let (arch, _, failed) = state.into_inner().unwrap_or_else(|p| p.into_inner());
    *archive = arch;
    if let Some(e) = failed {
        return Err(SearchError::Sink(e));
    }
    run.map_err(|e| SearchError::Run(e.to_string()))
}
