//! The tuning spec (TOML): scenarios, seeds, objectives, parameters and their log-scaled ranges,
//! the budgets. Every field is checked before any work starts; errors name the file and field.
//! Beyond each field's own limits, a spec is refused when it lists a scenario twice (the same file,
//! or two files of the same scenario name), or when a scenario, as the searches run it (each
//! budget's `max_duration_s` applied), fails the checks every run makes first (no control sample
//! left, a recorded disturbance whose rows no longer match the samples, an unreadable CSV): every
//! design would be infeasible, whatever its weights.
//!
//! ```toml
//! name = "paper-scenario2"
//! seed = 1                       # the search RNG (moors' StdRng), same for both controllers
//! controllers = ["nash", "lqr"]
//! scenarios = ["../scenarios/paper-scenario1.toml", "../scenarios/paper-scenario2.toml"]
//! noise_seeds = [1, 2, 3]        # objective = median over these seeds
//! objectives = ["pos_rmse_m", "swing_rmse_deg", "formation_rmse_m", "effort_delta"]
//! nash_mode = "cached"           # or "resolve"
//!
//! [[parameter]]
//! name = "rho_w1"                # rho_w1, rho_w2, q1.<block>, q2.<block>
//! min = 0.1                      # log-scaled range [min, max], 0 < min < max
//! max = 10.0
//!
//! [bayes]                        # optional: Bayesian optimization of a scalarization too
//! scalarization = "chebyshev"    # or "weighted-sum"
//! scale = "base-lqr"             # or one value per objective
//! weights = [1.0, 1.0, 1.0, 1.0] # optional, default 1 each
//!
//! [search]
//! population = 24
//! generations = 10
//! bayes = { evaluations = 40, initial = 16 }   # with [bayes] only; batch = 1 by default
//!
//! [quick]                        # --quick
//! population = 6
//! generations = 1
//! max_duration_s = 4.0
//! bayes = { evaluations = 8, initial = 5 }
//! ```

use crate::bayes::{BayesBudget, Scalarization};
use crate::search::Budget;
use rollnash_scenarios::config::DisturbanceSpec;
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::error::fmt_num;
use rollnash_scenarios::weights::BLOCK_NAMES;
use rollnash_scenarios::{Metric, Scenario};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Largest population or offspring count accepted.
pub const MAX_POPULATION: usize = 1000;
/// Largest generation count accepted.
pub const MAX_GENERATIONS: usize = 1000;
/// Largest number of objectives (the exact hypervolume is exponential in it).
pub const MAX_OBJECTIVES: usize = 5;
/// Largest number of noise seeds.
pub const MAX_SEEDS: usize = 64;
/// Largest Bayesian-optimization budget (each GP fit is cubic in the designs evaluated).
pub const MAX_BAYES_EVALUATIONS: usize = 400;
/// Largest Bayesian-optimization batch (designs per iteration).
pub const MAX_BAYES_BATCH: usize = 16;

/// A spec that cannot be used: the file, the field and what is wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TuneSpecError {
    /// The file could not be read, is larger than its limit (an endless input such as
    /// /dev/zero) or is not UTF-8.
    #[error(transparent)]
    Read(rollnash_infile::ReadError),
    /// The TOML does not parse or has an unknown or mistyped field.
    #[error("{path}: {message}")]
    Toml {
        /// The spec file.
        path: PathBuf,
        /// toml's message (it names the field).
        message: String,
    },
    /// A field has a value outside its limits.
    #[error("{path}: {field} = {value}: {reason}")]
    Field {
        /// The spec file.
        path: PathBuf,
        /// The field.
        field: String,
        /// The value found.
        value: String,
        /// The limit it breaks.
        reason: String,
    },
    /// A scenario file is unusable.
    #[error("{path}: scenarios[{index}] = {file}: {message}")]
    Scenario {
        /// The spec file.
        path: PathBuf,
        /// Index in `scenarios`.
        index: usize,
        /// The scenario file.
        file: PathBuf,
        /// The scenario crate's error.
        message: String,
    },
}

/// One tuned parameter with its log-scaled range.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// `rho_w1`, `rho_w2`, or `q1.<block>` / `q2.<block>` with a block of
    /// `rollnash_scenarios::weights::BLOCK_NAMES`.
    pub name: String,
    /// Lower end (> 0).
    pub min: f64,
    /// Upper end (> min).
    pub max: f64,
}

impl Parameter {
    /// The value at normalized position `u` in `[0, 1]`: `min (max/min)^u` (log scale).
    pub fn value(&self, u: f64) -> f64 {
        let (lo, hi) = (self.min.log10(), self.max.log10());
        10f64.powf(lo + u.clamp(0.0, 1.0) * (hi - lo))
    }

    /// The normalized position of `v` (inverse of [`Parameter::value`]).
    pub fn position(&self, v: f64) -> f64 {
        let (lo, hi) = (self.min.log10(), self.max.log10());
        ((v.log10() - lo) / (hi - lo)).clamp(0.0, 1.0)
    }
}

/// A budget with its optional duration cap (`[search]`, `[quick]`).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetSpec {
    /// Population size.
    pub population: usize,
    /// Generations after the initial population (1 to [`MAX_GENERATIONS`]).
    pub generations: usize,
    /// Offspring per generation (default: the population).
    #[serde(default)]
    pub offspring: Option<usize>,
    /// Cap on every scenario's duration (s), e.g. for `--quick`; it must leave every scenario at
    /// least one control sample (and a scenario with a recorded disturbance uncut).
    #[serde(default)]
    pub max_duration_s: Option<f64>,
    /// The Bayesian optimization's budget (required with a `[bayes]` table, refused without).
    #[serde(default)]
    pub bayes: Option<BayesBudget>,
}

impl BudgetSpec {
    /// The search budget.
    pub fn budget(&self) -> Budget {
        Budget {
            population: self.population,
            generations: self.generations,
            offspring: self.offspring,
        }
    }
}

/// What the Bayesian optimization divides each objective by.
#[derive(Clone, Debug, PartialEq)]
pub enum Scale {
    /// `"base-lqr"`: the objectives of the LQR with the base scenarios' own weights (every
    /// tuned factor at 1), evaluated once before the search.
    BaseLqr,
    /// One value per objective.
    Values(Vec<f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BayesFile {
    #[serde(default)]
    scalarization: Scalarization,
    #[serde(default)]
    weights: Option<Vec<f64>>,
    /// `"base-lqr"` or one number per objective (read by hand for a clear error).
    #[serde(default)]
    scale: Option<toml::Value>,
}

/// The checked `[bayes]` table: what the Bayesian optimization minimizes
/// ([`crate::bayes::Scalarizer`] once the scale is known).
#[derive(Clone, Debug, PartialEq)]
pub struct BayesSettings {
    /// Chebyshev or weighted sum.
    pub scalarization: Scalarization,
    /// One weight per objective (default 1 each).
    pub weights: Vec<f64>,
    /// The scales (default `base-lqr`).
    pub scale: Scale,
}

fn default_controllers() -> Vec<ControllerKind> {
    vec![ControllerKind::Nash, ControllerKind::Lqr]
}
fn default_seeds() -> Vec<u64> {
    vec![1]
}
fn default_one() -> u64 {
    1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    name: String,
    #[serde(default = "default_one")]
    seed: u64,
    #[serde(default = "default_controllers")]
    controllers: Vec<ControllerKind>,
    scenarios: Vec<PathBuf>,
    #[serde(default = "default_seeds")]
    noise_seeds: Vec<u64>,
    objectives: Vec<String>,
    #[serde(default)]
    nash_mode: Option<ControllerMode>,
    #[serde(rename = "parameter")]
    parameters: Vec<Parameter>,
    search: BudgetSpec,
    quick: BudgetSpec,
    #[serde(default)]
    reference: Option<Vec<f64>>,
    #[serde(default)]
    bayes: Option<BayesFile>,
}

/// A checked tuning spec.
#[derive(Clone, Debug)]
pub struct TuneSpec {
    /// The spec's name.
    pub name: String,
    /// The spec file.
    pub path: PathBuf,
    /// The spec's text (fingerprinted into every record).
    pub text: String,
    /// Seed of the search RNG.
    pub seed: u64,
    /// The controllers searched, each with the same budget and seed.
    pub controllers: Vec<ControllerKind>,
    /// The scenario files (resolved against the spec's directory) and their loaded scenarios.
    pub scenarios: Vec<(PathBuf, rollnash_scenarios::Scenario)>,
    /// The disturbance noise seeds; each objective is the median over them.
    pub noise_seeds: Vec<u64>,
    /// The objectives (minimized), each the mean over the scenarios of the median over seeds.
    pub objectives: Vec<Metric>,
    /// The rolling Nash mode (default cached: the same controls as resolve for these
    /// time-invariant games, docs/conventions.md section 8).
    pub nash_mode: ControllerMode,
    /// The parameters.
    pub parameters: Vec<Parameter>,
    /// The full budget.
    pub search: BudgetSpec,
    /// The `--quick` budget.
    pub quick: BudgetSpec,
    /// The common hypervolume reference point, if given (else 1.1 x the nadir of both fronts).
    pub reference: Option<Vec<f64>>,
    /// The Bayesian optimization's objective (`[bayes]`), if it runs; its budgets are
    /// `search.bayes` and `quick.bayes`.
    pub bayes: Option<BayesSettings>,
}

fn positive_list(
    v: &[f64],
    n: usize,
    name: &str,
    field: &impl Fn(&str, String, &str) -> TuneSpecError,
) -> Result<(), TuneSpecError> {
    if v.len() != n {
        return Err(field(
            name,
            format!("{} values", v.len()),
            &format!("must have one value per objective ({n})"),
        ));
    }
    if let Some((i, x)) = v
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x > 0.0))
    {
        return Err(field(
            &format!("{name}[{i}]"),
            fmt_num(*x),
            "must be finite and > 0",
        ));
    }
    Ok(())
}

/// Checks `[bayes]` against `search.bayes` / `quick.bayes` (both required with it, refused
/// without it) and the budgets' limits.
fn check_bayes(
    f: &SpecFile,
    n_obj: usize,
    field: &impl Fn(&str, String, &str) -> TuneSpecError,
) -> Result<Option<BayesSettings>, TuneSpecError> {
    let Some(b) = &f.bayes else {
        for (name, budget) in [("search", &f.search), ("quick", &f.quick)] {
            if budget.bayes.is_some() {
                return Err(field(
                    &format!("{name}.bayes"),
                    "{ ... }".into(),
                    "a Bayesian-optimization budget needs a [bayes] table (what it minimizes)",
                ));
            }
        }
        return Ok(None);
    };
    for (name, budget) in [("search", &f.search), ("quick", &f.quick)] {
        let Some(bb) = &budget.bayes else {
            return Err(field(
                &format!("{name}.bayes"),
                "(absent)".into(),
                "required with a [bayes] table, e.g. bayes = { evaluations = 40, initial = 16 }",
            ));
        };
        let at = |k: &str| format!("{name}.bayes.{k}");
        if !(3..=MAX_BAYES_EVALUATIONS).contains(&bb.evaluations) {
            return Err(field(
                &at("evaluations"),
                bb.evaluations.to_string(),
                &format!("must be 3..={MAX_BAYES_EVALUATIONS}"),
            ));
        }
        if !(2..bb.evaluations).contains(&bb.initial) {
            return Err(field(
                &at("initial"),
                bb.initial.to_string(),
                "must be >= 2 and < evaluations (at least one design chosen by the surrogate)",
            ));
        }
        if !(1..=MAX_BAYES_BATCH).contains(&bb.batch) {
            return Err(field(
                &at("batch"),
                bb.batch.to_string(),
                &format!("must be 1..={MAX_BAYES_BATCH}"),
            ));
        }
        if (bb.evaluations - bb.initial) % bb.batch != 0 {
            return Err(field(
                &at("batch"),
                bb.batch.to_string(),
                &format!(
                    "must divide evaluations - initial = {} (every iteration adds a whole batch)",
                    bb.evaluations - bb.initial
                ),
            ));
        }
    }
    let weights = b.weights.clone().unwrap_or_else(|| vec![1.0; n_obj]);
    positive_list(&weights, n_obj, "bayes.weights", field)?;
    let wrong = |v: &toml::Value| {
        field(
            "bayes.scale",
            v.to_string(),
            "must be \"base-lqr\" or a list of one number per objective",
        )
    };
    let scale = match &b.scale {
        None => Scale::BaseLqr,
        Some(toml::Value::String(s)) if s == "base-lqr" => Scale::BaseLqr,
        Some(toml::Value::Array(items)) => {
            let mut v = Vec::new();
            for (i, x) in items.iter().enumerate() {
                match x {
                    toml::Value::Float(f) => v.push(*f),
                    toml::Value::Integer(k) => v.push(*k as f64),
                    other => {
                        return Err(field(
                            &format!("bayes.scale[{i}]"),
                            other.to_string(),
                            "must be a number",
                        ));
                    }
                }
            }
            positive_list(&v, n_obj, "bayes.scale", field)?;
            Scale::Values(v)
        }
        Some(other) => return Err(wrong(other)),
    };
    Ok(Some(BayesSettings {
        scalarization: b.scalarization,
        weights,
        scale,
    }))
}

/// Whether `name` is a tunable parameter.
pub fn is_parameter(name: &str) -> bool {
    if name == "rho_w1" || name == "rho_w2" {
        return true;
    }
    match name.split_once('.') {
        Some(("q1" | "q2", block)) => BLOCK_NAMES.contains(&block),
        _ => false,
    }
}

impl TuneSpec {
    /// Reads and checks a spec file (and loads its scenarios).
    ///
    /// # Errors
    /// [`TuneSpecError`], naming the file and the field.
    pub fn from_path(path: &Path) -> Result<Self, TuneSpecError> {
        let text = rollnash_infile::read_text(path, rollnash_infile::TEXT_LIMIT)
            .map_err(TuneSpecError::Read)?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and checks a spec's text; `path` names it in errors and resolves the scenarios.
    ///
    /// # Errors
    /// [`TuneSpecError`], naming the file and the field.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, TuneSpecError> {
        let f: SpecFile = toml::from_str(text).map_err(|e| TuneSpecError::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let field = |field: &str, value: String, reason: &str| TuneSpecError::Field {
            path: path.to_path_buf(),
            field: field.to_string(),
            value,
            reason: reason.to_string(),
        };
        if f.name.trim().is_empty() {
            return Err(field("name", "\"\"".into(), "must not be empty"));
        }
        if f.controllers.is_empty() {
            return Err(field(
                "controllers",
                "[]".into(),
                "must list nash and/or lqr",
            ));
        }
        for (i, c) in f.controllers.iter().enumerate() {
            if f.controllers[..i].contains(c) {
                return Err(field(
                    "controllers",
                    format!("{c:?}"),
                    "lists a controller twice",
                ));
            }
        }
        if f.scenarios.is_empty() {
            return Err(field(
                "scenarios",
                "[]".into(),
                "must list at least one scenario file",
            ));
        }
        if f.noise_seeds.is_empty() || f.noise_seeds.len() > MAX_SEEDS {
            return Err(field(
                "noise_seeds",
                format!("{} seeds", f.noise_seeds.len()),
                &format!("must list 1..={MAX_SEEDS} seeds"),
            ));
        }
        if !(2..=MAX_OBJECTIVES).contains(&f.objectives.len()) {
            return Err(field(
                "objectives",
                format!("{} objectives", f.objectives.len()),
                &format!("must list 2..={MAX_OBJECTIVES} metrics (a Pareto front needs two)"),
            ));
        }
        let mut objectives = Vec::new();
        for (i, o) in f.objectives.iter().enumerate() {
            let m: Metric = o.parse().map_err(|e: rollnash_scenarios::UnknownMetric| {
                field(
                    &format!("objectives[{i}]"),
                    format!("\"{o}\""),
                    &e.to_string(),
                )
            })?;
            if !m.is_rms() {
                return Err(field(
                    &format!("objectives[{i}]"),
                    format!("\"{o}\""),
                    "must be a minimized RMS metric (pos_rmse_m, swing_rmse_deg, effort, effort_delta, formation_rmse_m)",
                ));
            }
            if objectives.contains(&m) {
                return Err(field(
                    &format!("objectives[{i}]"),
                    format!("\"{o}\""),
                    "is listed twice",
                ));
            }
            objectives.push(m);
        }
        if f.parameters.is_empty() {
            return Err(field(
                "parameter",
                "[]".into(),
                "must list at least one [[parameter]]",
            ));
        }
        for (i, p) in f.parameters.iter().enumerate() {
            let at = |k: &str| format!("parameter[{i}].{k}");
            if !is_parameter(&p.name) {
                return Err(field(
                    &at("name"),
                    format!("\"{}\"", p.name),
                    &format!(
                        "must be rho_w1, rho_w2, or q1.<block> / q2.<block> with a block of {}",
                        BLOCK_NAMES.join(", ")
                    ),
                ));
            }
            if f.parameters[..i].iter().any(|q| q.name == p.name) {
                return Err(field(
                    &at("name"),
                    format!("\"{}\"", p.name),
                    "is listed twice",
                ));
            }
            use rollnash_scenarios::limits::{WEIGHT_FACTOR_MAX, WEIGHT_FACTOR_MIN};
            if !(p.min.is_finite() && p.min >= WEIGHT_FACTOR_MIN) {
                return Err(field(
                    &at("min"),
                    fmt_num(p.min),
                    &format!(
                        "must be finite and >= {} (log scale; WEIGHT_FACTOR_MIN, the scenarios' smallest weight factor)",
                        fmt_num(WEIGHT_FACTOR_MIN)
                    ),
                ));
            }
            if !(p.max.is_finite() && p.max > p.min && p.max <= WEIGHT_FACTOR_MAX) {
                return Err(field(
                    &at("max"),
                    fmt_num(p.max),
                    &format!(
                        "must be finite, > min and <= {} (WEIGHT_FACTOR_MAX, the scenarios' largest weight factor)",
                        fmt_num(WEIGHT_FACTOR_MAX)
                    ),
                ));
            }
        }
        for (name, b) in [("search", &f.search), ("quick", &f.quick)] {
            if !(4..=MAX_POPULATION).contains(&b.population) {
                return Err(field(
                    &format!("{name}.population"),
                    b.population.to_string(),
                    &format!(
                        "must be 4..={MAX_POPULATION} (NSGA-II selects by binary tournaments)"
                    ),
                ));
            }
            if let Some(o) = b.offspring
                && !(2..=MAX_POPULATION).contains(&o)
            {
                return Err(field(
                    &format!("{name}.offspring"),
                    o.to_string(),
                    &format!("must be 2..={MAX_POPULATION}"),
                ));
            }
            if !(1..=MAX_GENERATIONS).contains(&b.generations) {
                return Err(field(
                    &format!("{name}.generations"),
                    b.generations.to_string(),
                    &format!(
                        "must be 1..={MAX_GENERATIONS} (NSGA-II runs at least one generation after the initial population; moors refuses 0)"
                    ),
                ));
            }
            if let Some(d) = b.max_duration_s
                && !(d.is_finite() && d > 0.0)
            {
                return Err(field(
                    &format!("{name}.max_duration_s"),
                    fmt_num(d),
                    "must be finite and > 0",
                ));
            }
        }
        let bayes = check_bayes(&f, objectives.len(), &field)?;
        if let Some(r) = &f.reference {
            if r.len() != objectives.len() {
                return Err(field(
                    "reference",
                    format!("{} values", r.len()),
                    "must have one value per objective",
                ));
            }
            if let Some(v) = r.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                return Err(field("reference", fmt_num(*v), "must be finite and > 0"));
            }
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let mut scenarios: Vec<(PathBuf, rollnash_scenarios::Scenario)> = Vec::new();
        // The resolved files so far (symbolic links and `..` followed), for duplicates.
        let mut seen: Vec<PathBuf> = Vec::new();
        for (index, file) in f.scenarios.iter().enumerate() {
            let full = base.join(file);
            let s = rollnash_scenarios::Scenario::from_path(&full).map_err(|e| {
                TuneSpecError::Scenario {
                    path: path.to_path_buf(),
                    index,
                    file: full.clone(),
                    message: e.to_string(),
                }
            })?;
            if s.drone_count().is_some() {
                return Err(TuneSpecError::Scenario {
                    path: path.to_path_buf(),
                    index,
                    file: full,
                    message: "an N-drone scenario: the tuned weights are the two-drone ones".into(),
                });
            }
            let own = &s.controller;
            let reason = if own.equilibrium
                != rollnash_scenarios::config::InformationStructure::OpenLoop
            {
                Some(
                    "sets controller.equilibrium: the search tunes the open-loop rolling Nash and the LQR; remove it",
                )
            } else if own.q_scaling != rollnash_scenarios::weights::QScaling::default() {
                Some("sets controller.q_scaling: the search sets the Q scalings itself; remove it")
            } else {
                None
            };
            if let Some(message) = reason {
                return Err(TuneSpecError::Scenario {
                    path: path.to_path_buf(),
                    index,
                    file: full,
                    message: message.into(),
                });
            }
            // The same scenario twice would count twice in every objective's mean and write its
            // tuned-<controller>-<name>.toml twice: refused, naming both entries.
            let resolved = std::fs::canonicalize(&full).unwrap_or_else(|_| full.clone());
            if let Some(first) = seen.iter().position(|p| *p == resolved) {
                return Err(field(
                    &format!("scenarios[{index}]"),
                    format!("\"{}\"", file.display()),
                    &format!(
                        "is the same file as scenarios[{first}] = \"{}\" (entries {} and {} of the list): list each scenario once",
                        f.scenarios[first].display(),
                        first + 1,
                        index + 1
                    ),
                ));
            }
            if let Some(first) = scenarios.iter().position(|(_, t)| t.name == s.name) {
                return Err(field(
                    &format!("scenarios[{index}]"),
                    format!("\"{}\"", file.display()),
                    &format!(
                        "has the same scenario name \"{}\" as scenarios[{first}] = \"{}\" (entries {} and {} of the list): the results and the tuned-<controller>-{}.toml files are named by it; list each scenario once, or give each its own name",
                        s.name,
                        f.scenarios[first].display(),
                        first + 1,
                        index + 1,
                        s.name
                    ),
                ));
            }
            seen.push(resolved);
            scenarios.push((full, s));
        }
        let spec = TuneSpec {
            name: f.name,
            path: path.to_path_buf(),
            text: text.to_string(),
            seed: f.seed,
            controllers: f.controllers,
            scenarios,
            noise_seeds: f.noise_seeds,
            objectives,
            nash_mode: f.nash_mode.unwrap_or(ControllerMode::Cached),
            parameters: f.parameters,
            search: f.search,
            quick: f.quick,
            reference: f.reference,
            bayes,
        };
        spec.check_runs()?;
        Ok(spec)
    }

    /// Checks every scenario as the searches run it (each controller's kind, the Nash mode, the
    /// duration cap of each budget), with the checks every run makes before it starts (the
    /// scenario's fields and its CSV files). A scenario that fails them fails them for every
    /// design, whatever its weights: the search would only record infeasible designs, so the spec
    /// is refused before any work, naming the scenario or the budget's `max_duration_s`.
    /// The base scenarios as a search of `controller` runs them: its kind, the spec's Nash mode,
    /// the open-loop equilibrium, and durations capped at `max_duration_s`
    /// ([`crate::eval::WeightProblem`]'s scenarios).
    pub fn run_scenarios(
        &self,
        controller: ControllerKind,
        max_duration_s: Option<f64>,
    ) -> Vec<Scenario> {
        self.scenarios
            .iter()
            .map(|(_, s)| {
                let mut s = s.clone();
                s.controller.kind = controller;
                if controller == ControllerKind::Nash {
                    s.controller.mode = self.nash_mode;
                }
                // TuneSpec refuses base scenarios with another equilibrium (the search is of the
                // open-loop rolling Nash and the LQR); kept explicit for the LQR's validation.
                s.controller.equilibrium =
                    rollnash_scenarios::config::InformationStructure::OpenLoop;
                if let Some(d) = max_duration_s {
                    s.duration_s = s.duration_s.min(d);
                }
                s
            })
            .collect()
    }

    fn check_runs(&self) -> Result<(), TuneSpecError> {
        let caps = [
            (None, None),
            (Some("search"), self.search.max_duration_s),
            (Some("quick"), self.quick.max_duration_s),
        ];
        for (budget, cap) in caps {
            if budget.is_some() && cap.is_none() {
                continue;
            }
            let runs: Vec<Vec<Scenario>> = self
                .controllers
                .iter()
                .map(|c| self.run_scenarios(*c, cap))
                .collect();
            for (index, (file, base)) in self.scenarios.iter().enumerate() {
                let Some(run) = runs.first().and_then(|r| r.get(index)) else {
                    continue;
                };
                // Each controller's scenario validated; the files once (they do not depend on it).
                let checked = || {
                    runs.iter()
                        .filter_map(|r| r.get(index))
                        .try_for_each(|s| s.validate())
                        .and_then(|()| run.check_files())
                };
                let (Some(budget), Some(cap)) = (budget, cap) else {
                    if let Err(e) = checked() {
                        return Err(TuneSpecError::Scenario {
                            path: self.path.clone(),
                            index,
                            file: file.clone(),
                            message: format!(
                                "{e}: every design would be infeasible (every run checks it first)"
                            ),
                        });
                    }
                    continue;
                };
                if run.duration_s >= base.duration_s {
                    // Not cut: the uncapped check above holds for it.
                    continue;
                }
                let field = format!("{budget}.max_duration_s");
                let cut = format!(
                    "cuts scenarios[{index}] ({}) from duration_s = {} s to {} s",
                    file.display(),
                    fmt_num(base.duration_s),
                    fmt_num(run.duration_s)
                );
                let refuse = |reason: String| TuneSpecError::Field {
                    path: self.path.clone(),
                    field: field.clone(),
                    value: fmt_num(cap),
                    reason,
                };
                let f_s = run.f_s();
                if run.samples() == 0 {
                    return Err(refuse(format!(
                        "{cut}, which gives no control sample at f_s = {} Hz (round(duration_s * f_s) = 0): every design would be infeasible; must give at least one sample (max_duration_s * f_s >= 0.5, e.g. {} s, one control period)",
                        fmt_num(f_s),
                        fmt_num(1.0 / f_s)
                    )));
                }
                if let DisturbanceSpec::Csv { file: csv } = &run.disturbance
                    && run.samples() != base.samples()
                {
                    return Err(refuse(format!(
                        "{cut} ({} control samples instead of {}), but its recorded disturbance (disturbance.file = {}) has one row per control sample of the whole run: every design would be infeasible; remove {field} or make it >= {} (the scenario's duration_s)",
                        run.samples(),
                        base.samples(),
                        csv.display(),
                        fmt_num(base.duration_s)
                    )));
                }
                if let Err(e) = checked() {
                    return Err(refuse(format!(
                        "{cut}, where it is refused ({e}): every design would be infeasible"
                    )));
                }
            }
        }
        Ok(())
    }

    /// A fingerprint of the spec text and of every scenario it loads (FNV-1a 64, the scenarios as
    /// their TOML): records of another spec, or of the same spec over edited scenario files, are
    /// refused.
    pub fn fingerprint(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(self.text.as_bytes());
        for (_, s) in &self.scenarios {
            // A scenario that cannot be written as TOML still counts by its name.
            let t = s.to_toml_string().unwrap_or_else(|_| s.name.clone());
            eat(&[0]);
            eat(t.as_bytes());
        }
        format!("{h:016x}")
    }
}
