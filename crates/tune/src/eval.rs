//! One design of the weight search evaluated on the spec's scenarios and seeds: the
//! [`Problem`](crate::search::Problem) of rolling Nash or LQR weight tuning.
//!
//! A design is feasible when, on every scenario and seed, the design exists (trim, the Nash game
//! solvable at every stage of the horizon, or a stabilizing DARE solution), its linear closed
//! loop is stable (spectral radius of `A_d - B_ud gain` < 1), and the nonlinear run completes
//! with no divergence, no controller failure and taut cables (`Flags::ok`). Otherwise it is
//! infeasible, with the first failure as its reason.
//!
//! Objective k = mean over the scenarios of the median over the noise seeds of metric k.
//!
//! The scenarios and seeds of a design run in parallel on the current rayon pool; the results
//! are collected in order, so a record does not depend on the thread count.

use crate::search::{Outcome, Problem};
use crate::spec::{Parameter, TuneSpec};
use rayon::prelude::*;
use rollnash_scenarios::config::{ControllerKind, DisturbanceSpec};
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::run::run_with;
use rollnash_scenarios::weights::QScaling;
use rollnash_scenarios::{Metric, Scenario, SimOptions};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The Table 2 metrics recorded for every scenario of a design (medians over seeds).
pub const TABLE2: [Metric; 5] = [
    Metric::PosRmse,
    Metric::SwingRmse,
    Metric::FormationRmse,
    Metric::EffortDelta,
    Metric::Effort,
];

/// One scenario's result for a design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioResult {
    /// The scenario's name.
    pub scenario: String,
    /// Spectral radius of the design's linear closed loop.
    pub spectral_radius: Option<f64>,
    /// Median over the seeds of each [`TABLE2`] metric (by metrics.json name).
    pub median: BTreeMap<String, f64>,
    /// Smallest cable tension over every seed's run (N).
    pub min_tension_n: Option<f64>,
}

/// The weight-tuning problem of one controller.
#[derive(Clone, Debug)]
pub struct WeightProblem {
    /// Which controller's weights.
    pub controller: ControllerKind,
    /// The scenarios, with the spec's Nash mode and the budget's duration cap applied.
    pub scenarios: Vec<Scenario>,
    /// Noise seeds.
    pub seeds: Vec<u64>,
    /// Objectives.
    pub objectives: Vec<Metric>,
    /// Parameters (log-scaled).
    pub parameters: Vec<Parameter>,
}

/// The median of `v` (mean of the middle two for an even count); NaN for none.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

impl WeightProblem {
    /// The problem of `controller` under `spec`, scenarios capped at `max_duration_s`.
    pub fn new(spec: &TuneSpec, controller: ControllerKind, max_duration_s: Option<f64>) -> Self {
        let scenarios = spec.run_scenarios(controller, max_duration_s);
        Self {
            controller,
            scenarios,
            seeds: spec.noise_seeds.clone(),
            objectives: spec.objectives.clone(),
            parameters: spec.parameters.clone(),
        }
    }

    /// The parameter values of normalized design `x`, by name.
    pub fn values(&self, x: &[f64]) -> BTreeMap<String, f64> {
        self.parameters
            .iter()
            .zip(x)
            .map(|(p, &u)| (p.name.clone(), p.value(u)))
            .collect()
    }

    /// Writes parameter values into a scenario's controller (names as [`crate::spec::is_parameter`]).
    pub fn apply(values: &BTreeMap<String, f64>, s: &mut Scenario) {
        let mut q = QScaling::default();
        for (name, &v) in values {
            match name.as_str() {
                "rho_w1" => s.controller.rho_w1 = v,
                "rho_w2" => s.controller.rho_w2 = v,
                other => {
                    if let Some((drone, block)) = other.split_once('.') {
                        let b = if drone == "q1" { &mut q.q1 } else { &mut q.q2 };
                        b.set(block, v);
                    }
                }
            }
        }
        s.controller.q_scaling = q;
    }

    fn scenario_result(
        &self,
        base: &Scenario,
        values: &BTreeMap<String, f64>,
    ) -> Result<ScenarioResult, String> {
        let mut s = base.clone();
        Self::apply(values, &mut s);
        s.validate().map_err(|e| format!("{}: {e}", s.name))?;
        let design = Design::for_scenario(&s).map_err(|e| format!("{}: design: {e}", s.name))?;
        if design.spectral_radius().is_nan() || design.spectral_radius() >= 1.0 {
            return Err(format!(
                "{}: unstable linear closed loop (spectral radius {})",
                s.name,
                design.spectral_radius()
            ));
        }
        // The seeds' runs in parallel (a Bayesian optimization often evaluates one design at a
        // time); every run goes, even after a failure, so that the first failure is the same one;
        // collected in seed order, so the first failure and the medians do not depend on the
        // thread count.
        let runs: Vec<Result<rollnash_scenarios::SimResult, String>> = self
            .seeds
            .par_iter()
            .map(|&seed| {
                let mut r = s.clone();
                if let DisturbanceSpec::Generated { noise: Some(n), .. } = &mut r.disturbance {
                    n.seed = seed;
                }
                let out = run_with(&r, &design, &SimOptions::default())
                    .map_err(|e| format!("{} seed {seed}: {e}", s.name))?;
                if let Some(why) = out.metrics.flags.summary() {
                    return Err(format!("{} seed {seed}: {why}", s.name));
                }
                Ok(out)
            })
            .collect();
        let mut per_metric: Vec<Vec<f64>> = vec![Vec::new(); TABLE2.len()];
        let mut min_t = f64::INFINITY;
        for out in runs {
            let out = out?;
            for (k, m) in TABLE2.iter().enumerate() {
                per_metric[k].push(m.value(&out.metrics));
            }
            min_t = min_t.min(out.metrics.min_tension_n);
        }
        Ok(ScenarioResult {
            scenario: s.name.clone(),
            spectral_radius: Some(design.spectral_radius()),
            median: TABLE2
                .iter()
                .zip(per_metric.iter_mut())
                .map(|(m, v)| (m.name().to_string(), median(v)))
                .collect(),
            min_tension_n: Some(min_t),
        })
    }
}

/// The detail recorded with every design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Detail {
    /// The parameter values.
    pub params: BTreeMap<String, f64>,
    /// One result per scenario evaluated (up to the first failure).
    pub scenarios: Vec<ScenarioResult>,
}

impl Problem for WeightProblem {
    fn variables(&self) -> usize {
        self.parameters.len()
    }

    fn objectives(&self) -> usize {
        self.objectives.len()
    }

    fn evaluate(&self, x: &[f64]) -> Outcome {
        let params = self.values(x);
        let mut results = Vec::new();
        let mut reason = None;
        let each: Vec<Result<ScenarioResult, String>> = self
            .scenarios
            .par_iter()
            .map(|s| self.scenario_result(s, &params))
            .collect();
        for r in each {
            match r {
                Ok(r) => results.push(r),
                Err(e) => {
                    reason = Some(e);
                    break;
                }
            }
        }
        let objectives = if reason.is_none() {
            self.objectives
                .iter()
                .map(|m| {
                    let vals: Vec<f64> = results
                        .iter()
                        .filter_map(|r| r.median.get(m.name()).copied())
                        .collect();
                    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
                    mean.is_finite().then_some(mean)
                })
                .collect()
        } else {
            vec![None; self.objectives.len()]
        };
        let feasible = reason.is_none() && objectives.iter().all(Option::is_some);
        if reason.is_none() && !feasible {
            reason = Some("a metric is not finite".into());
        }
        Outcome {
            feasible,
            reason,
            objectives,
            detail: serde_json::to_value(Detail {
                params,
                scenarios: results,
            })
            .unwrap_or(serde_json::Value::Null),
        }
    }
}
