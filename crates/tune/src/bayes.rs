//! Bayesian optimization of a scalarized objective with a Gaussian-process surrogate: efficient
//! global optimization (EGO; Jones, Schonlau and Welch, "Efficient Global Optimization of
//! Expensive Black-Box Functions", J. Global Optim. 13, 1998) from the `egobox-ego` crate.
//!
//! The objectives `f_k` of a design are folded into one number with a [`Scalarizer`]:
//!
//! - `chebyshev`: `J = max_k w_k f_k / s_k`;
//! - `weighted-sum`: `J = (sum_k w_k f_k / s_k) / (sum_k w_k)`;
//!
//! where `s_k > 0` is the objective's scale and `w_k > 0` its weight. With `s` the objectives of
//! a baseline design and unit weights, `J < 1` (chebyshev) means better than the baseline on
//! every objective at once.
//!
//! egobox draws an initial Latin hypercube of `initial` designs, fits a GP (constant
//! regression, squared-exponential kernel, hyperparameters by 10 seeded multistarts) and then
//! adds `batch` designs per iteration, each maximizing the log expected improvement of the
//! surrogate, until `evaluations` designs are spent. Its RNG is seeded (`Xoshiro256Plus`), its
//! internal rayon reductions keep the leftmost minimum, and the designs of a call are evaluated
//! here in parallel and returned in order, so the evaluations are the same bit for bit for any
//! thread count (`tests/bayes.rs`). Infeasible designs are returned to egobox as NaN: its
//! `Viability` failsafe models the probability that a design succeeds and steers away from
//! failures; they stay in the [`Archive`] with their reason and never count as best.

use crate::search::{
    Archive, Evaluated, Outcome, Problem, SearchError, clamped_rows, evaluate_new,
};
use egobox_ego::{EgorBuilder, FailsafeStrategy};
use ndarray::{Array2, ArrayView2};
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// How the objectives are folded into one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scalarization {
    /// `max_k w_k f_k / s_k` (the default: below 1 means better than the scale on every one).
    #[default]
    Chebyshev,
    /// `(sum_k w_k f_k / s_k) / (sum_k w_k)`.
    WeightedSum,
}

impl Scalarization {
    /// The spec's name of the scalarization.
    pub fn name(self) -> &'static str {
        match self {
            Scalarization::Chebyshev => "chebyshev",
            Scalarization::WeightedSum => "weighted-sum",
        }
    }
}

/// A scalarization with its weights and scales (one each per objective, all finite and > 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scalarizer {
    /// Chebyshev or weighted sum.
    pub kind: Scalarization,
    /// `w_k`.
    pub weights: Vec<f64>,
    /// `s_k`.
    pub scale: Vec<f64>,
}

impl Scalarizer {
    /// `J` of objective values `f` (as many as the weights).
    pub fn value(&self, f: &[f64]) -> f64 {
        let terms = f
            .iter()
            .zip(&self.weights)
            .zip(&self.scale)
            .map(|((f, w), s)| w * f / s);
        match self.kind {
            Scalarization::Chebyshev => terms.fold(f64::NEG_INFINITY, f64::max),
            Scalarization::WeightedSum => terms.sum::<f64>() / self.weights.iter().sum::<f64>(),
        }
    }

    /// `J` of an outcome: None when it is infeasible or an objective is missing or not finite.
    pub fn of(&self, o: &Outcome) -> Option<f64> {
        if !o.feasible {
            return None;
        }
        let f: Option<Vec<f64>> = o.objectives.iter().copied().collect();
        let f = f.filter(|f| f.len() == self.weights.len() && f.iter().all(|v| v.is_finite()))?;
        Some(self.value(&f)).filter(|j| j.is_finite())
    }
}

/// The evaluation budget of one Bayesian optimization.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BayesBudget {
    /// Designs evaluated in all, the initial ones included (at most: a proposal that repeats an
    /// evaluated design is not evaluated again). `evaluations - initial` is a multiple of `batch`.
    pub evaluations: usize,
    /// Designs of the initial Latin hypercube.
    pub initial: usize,
    /// Designs added per iteration (q-EI with the kriging believer; default 1).
    #[serde(default = "one")]
    pub batch: usize,
}

fn one() -> usize {
    1
}

impl BayesBudget {
    /// Iterations after the initial design: `ceil((evaluations - initial) / batch)`.
    pub fn iterations(&self) -> usize {
        self.evaluations
            .saturating_sub(self.initial)
            .div_ceil(self.batch.max(1))
    }

    /// The largest number of designs the search can evaluate.
    pub fn max_evaluations(&self) -> usize {
        self.initial + self.iterations() * self.batch.max(1)
    }
}

/// The best feasible design of an archive under `s`: its index and `J`. Ties keep the earliest.
pub fn best(archive: &Archive, s: &Scalarizer) -> Option<(usize, f64)> {
    best_of(archive.items(), s)
}

/// The best feasible design among `items` under `s` (index into `items`, `J`); ties keep the
/// earliest.
pub fn best_of(items: &[Evaluated], s: &Scalarizer) -> Option<(usize, f64)> {
    let mut out: Option<(usize, f64)> = None;
    for (i, e) in items.iter().enumerate() {
        if let Some(j) = s.of(&e.outcome)
            && out.is_none_or(|(_, b)| j < b)
        {
            out = Some((i, j));
        }
    }
    out
}

/// The best `J` so far after each evaluation of `items` (None before the first feasible one).
pub fn best_so_far(items: &[Evaluated], s: &Scalarizer) -> Vec<Option<f64>> {
    let mut b: Option<f64> = None;
    items
        .iter()
        .map(|e| {
            if let Some(j) = s.of(&e.outcome) {
                b = Some(b.map_or(j, |b| b.min(j)));
            }
            b
        })
        .collect()
}

/// The unwinding payload that stops egobox after the sink failed.
struct SinkStop;

/// Runs EGO on `problem`, minimizing `scalarizer`'s `J` over `[0, 1]^n` with `budget` and
/// `seed`, evaluating through `archive` (designs already in it are not evaluated again, so a
/// preloaded archive replays a search). `sink` gets each batch of new evaluations, in order, as
/// soon as it is done; its error stops the search.
///
/// # Errors
/// [`SearchError::Egor`]: egobox refused the configuration, stopped, or panicked (the archive
/// keeps what was evaluated); [`SearchError::Sink`]: the sink's error (the search stops at once).
pub fn bayes<P: Problem>(
    problem: &P,
    scalarizer: &Scalarizer,
    budget: &BayesBudget,
    seed: u64,
    archive: &mut Archive,
    sink: &mut (dyn FnMut(&[Evaluated]) -> Result<(), String> + Send),
) -> Result<(), SearchError> {
    let n = problem.variables();
    let state = Mutex::new((std::mem::take(archive), sink, None::<String>));
    let objective = |x: &ArrayView2<f64>| -> Array2<f64> {
        let rows = clamped_rows(x.view());
        let mut guard = state.lock().unwrap_or_else(|p| p.into_inner());
        let (arch, sink, failed) = &mut *guard;
        if failed.is_none()
            && let Err(e) = evaluate_new(problem, &rows, arch, &mut **sink)
        {
            *failed = Some(e);
            drop(guard);
            // Stop egobox at once (it would go on fitting GPs to NaNs); caught below.
            // resume_unwind does not run the panic hook: nothing is printed.
            std::panic::resume_unwind(Box::new(SinkStop));
        }
        let mut y = Array2::from_elem((rows.len(), 1), f64::NAN);
        for (i, r) in rows.iter().enumerate() {
            if let Some(j) = arch.get(r).and_then(|e| scalarizer.of(&e.outcome)) {
                y[(i, 0)] = j;
            }
        }
        y
    };
    let mut xlimits = Array2::zeros((n, 2));
    xlimits.column_mut(1).fill(1.0);
    let batch = budget.batch.max(1);
    // egobox has `expect`s on paths a search can reach (a surrogate that cannot be trained); a
    // panic there becomes an error, and the archive (with every evaluation) is kept.
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        EgorBuilder::optimize(objective)
            .configure(|c| {
                c.n_doe(budget.initial)
                    .max_iters(budget.iterations())
                    .configure_qei(|q| q.batch(batch))
                    .failsafe_strategy(FailsafeStrategy::Viability)
                    .seed(seed)
            })
            .min_within(&xlimits)
            .map_err(|e| SearchError::Egor(e.to_string()))
            .and_then(|egor| egor.run().map_err(|e| SearchError::Egor(e.to_string())))
    }))
    .unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "stopped".into());
        Err(SearchError::Egor(format!("egobox panicked: {message}")))
    });
    let (arch, _, failed) = state.into_inner().unwrap_or_else(|p| p.into_inner());
    *archive = arch;
    if let Some(e) = failed {
        return Err(SearchError::Sink(e));
    }
    run.map(|_| ())
}
