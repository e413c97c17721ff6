//! The spec's structs (what the TOML file holds: nominal values, blocks, criteria, summary
//! settings) and a run's configuration ([`RunConfig`]: one value per axis, its key).

use super::parse::{de_count, de_f64, de_seed};
use super::{Axis, AxisValue, Block, Execution, RunConfig, Where, canonical_coalitions};
use rollnash_scenarios::{ControllerChoice, ControllerKind, ControllerMode};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The axis values of the runs a block does not vary (defaults: the paper's configuration).
///
/// `drones` and `coalitions` have no entry here: a block that does not list them runs the base
/// scenario's own drone count (its `drones`, or the paper's two-drone pipeline without it) with
/// every drone alone. Nor have `adaptation` and `schedule`: a block that does not list them runs
/// the base scenario's own `controller.adaptation` and `schedule.design`. Nor have the practical
/// axes ([`Axis::PRACTICAL`]): a block that does not list them runs the base scenario's own
/// `[sensors]`, `[communication]`, `[actuators]`, `[wind]` and `controller.execution`/`station`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nominal {
    /// The controller.
    pub controller: ControllerChoice,
    /// Scenario name (built in, or a key of `[scenarios]`).
    pub scenario: String,
    /// rho_w1 (scales R_11).
    #[serde(deserialize_with = "de_f64")]
    pub rho_w1: f64,
    /// rho_w2 (scales R_22).
    #[serde(deserialize_with = "de_f64")]
    pub rho_w2: f64,
    /// Formation angle alpha_F (deg); the design is re-linearized and the scenario rotated with it.
    #[serde(deserialize_with = "de_f64")]
    pub alpha_f_deg: f64,
    /// Square-wave amplitude of the disturbance (N); the white noise (sigma 0.1 N) stays.
    #[serde(deserialize_with = "de_f64")]
    pub disturbance_n: f64,
    /// Noise seed.
    #[serde(deserialize_with = "de_seed")]
    pub seed: u64,
    /// Plant payload mass / design payload mass.
    #[serde(deserialize_with = "de_f64")]
    pub payload_mass_factor: f64,
    /// Plant cable length / design cable length.
    #[serde(deserialize_with = "de_f64")]
    pub cable_length_factor: f64,
}

impl Nominal {
    /// The values of the real axes, in [`Axis::REALS`] order.
    pub fn reals(&self) -> [f64; Axis::REALS.len()] {
        Axis::REALS.map(|a| real((a.def().nominal)(self)))
    }
}

/// The value of a real axis (every row of [`Axis::REALS`] gives an [`AxisValue::Real`]).
fn real(v: AxisValue) -> f64 {
    match v {
        AxisValue::Real(x) => x,
        _ => f64::NAN,
    }
}

impl Default for Nominal {
    fn default() -> Self {
        Self {
            controller: ControllerChoice::NASH,
            scenario: "paper-scenario1".into(),
            rho_w1: 1.0,
            rho_w2: 1.0,
            alpha_f_deg: 0.0,
            disturbance_n: 0.5,
            seed: 1,
            payload_mass_factor: 1.0,
            cable_length_factor: 1.0,
        }
    }
}

impl Block {
    /// True when the block lists axis `axis` (has its field): for an axis without a `[nominal]`
    /// entry, exactly when its runs set the axis ([`RunConfig::sets`]).
    pub fn lists(&self, axis: Axis) -> bool {
        (axis.def().block)(self).is_some()
    }
}

/// A condition every selected run must meet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Requirement {
    /// The design exists (no DARE / Nash existence failure at design time).
    DesignOk,
    /// No divergence (non-finite state, bounds of the simulation exceeded, model failure).
    NoDivergence,
    /// No controller failure during the run (e.g. no Nash solution).
    NoControllerError,
    /// All M samples were simulated.
    Completed,
    /// `stable`: design ok, completed, no divergence, no controller error.
    Stable,
    /// No sample with a cable tension <= 0.
    NoSlack,
}

impl Requirement {
    /// The name used in the spec.
    pub fn name(self) -> &'static str {
        match self {
            Requirement::DesignOk => "design_ok",
            Requirement::NoDivergence => "no_divergence",
            Requirement::NoControllerError => "no_controller_error",
            Requirement::Completed => "completed",
            Requirement::Stable => "stable",
            Requirement::NoSlack => "no_slack",
        }
    }
}

/// A named pass/fail criterion: every selected run meets every requirement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// Name (unique).
    pub name: String,
    /// What it checks, in words (printed in the summary).
    #[serde(default)]
    pub description: String,
    /// The requirements (at least one).
    pub require: Vec<Requirement>,
    /// Only runs belonging to one of these blocks (absent: all blocks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocks: Option<Vec<String>>,
    /// Only runs whose axis values are in these lists (absent: no restriction).
    #[serde(default, rename = "where")]
    pub filter: Where,
}

/// Summary settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SummarySpec {
    /// The ratio `numerator / denominator` controller pair (default nash / lqr).
    pub ratio: [ControllerChoice; 2],
    /// Bootstrap resamples for the ratio confidence intervals.
    #[serde(deserialize_with = "de_count")]
    pub bootstrap_resamples: usize,
    /// Seed of the bootstrap generator (the intervals are deterministic).
    #[serde(deserialize_with = "de_seed")]
    pub bootstrap_seed: u64,
    /// Confidence level of the intervals, in (0, 1).
    #[serde(deserialize_with = "de_f64")]
    pub confidence: f64,
}

impl Default for SummarySpec {
    fn default() -> Self {
        Self {
            ratio: [ControllerChoice::NASH, ControllerChoice::Lqr],
            bootstrap_resamples: 2000,
            bootstrap_seed: 1,
            confidence: 0.95,
        }
    }
}

/// A validation matrix spec (the TOML file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Name of the spec (outputs, manifests).
    pub name: String,
    /// Controller mode of every run (default cached: the first-stage gain computed once, equal to
    /// resolve for the time-invariant design to 1e-10).
    #[serde(default = "default_mode")]
    pub mode: ControllerMode,
    /// Optional cap on every scenario's duration (s): shorter runs for smoke tests. Absent: the
    /// scenarios' own durations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_duration_s: Option<f64>,
    /// Extra scenario files by name (paths relative to the spec file).
    #[serde(default)]
    pub scenarios: std::collections::BTreeMap<String, PathBuf>,
    /// Values of the axes a block does not list.
    #[serde(default)]
    pub nominal: Nominal,
    /// Summary settings.
    #[serde(default)]
    pub summary: SummarySpec,
    /// The blocks (at least one).
    #[serde(rename = "block")]
    pub blocks: Vec<Block>,
    /// Pass/fail criteria.
    #[serde(default, rename = "criterion")]
    pub criteria: Vec<Criterion>,
    /// Directory the `[scenarios]` paths are relative to (the spec file's; not part of the spec).
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

fn default_mode() -> ControllerMode {
    ControllerMode::Cached
}

impl RunConfig {
    /// The value of axis `axis`.
    pub fn get(&self, axis: Axis) -> AxisValue {
        (axis.def().get)(self)
    }

    /// Sets the value of axis `axis` (a value of another axis's type changes nothing).
    pub fn set_value(&mut self, axis: Axis, value: AxisValue) {
        (axis.def().set)(self, value);
    }

    /// True when the run sets axis `axis` (false for an axis whose value is the base scenario's
    /// own: `drones`, `adaptation`, `schedule`, the practical axes when None, `coalitions` when
    /// every drone is alone); the key shows exactly these axes and the always-set ones.
    pub fn sets(&self, axis: Axis) -> bool {
        !self.get(axis).is_own()
    }

    /// True when the run sets a practical axis ([`Axis::PRACTICAL`]): it runs on the N-drone
    /// closed loop with its constraints (`backend::scenario_for` gives it a practical table in
    /// any case, so that every run of its block takes the same path).
    pub fn is_practical(&self) -> bool {
        Axis::PRACTICAL.iter().any(|a| self.sets(*a))
    }

    /// The value of a numeric axis (the real axes, `drones`, `delay`, `loss`, `noise_scale`,
    /// `seed`), None for another axis or an axis the run does not set.
    pub fn number(&self, axis: Axis) -> Option<f64> {
        self.get(axis).number()
    }

    /// The execution in effect as far as the configuration says: its `execution`, else the
    /// scenarios crate's default for its controller (rolling Nash distributed, the LQR central;
    /// a base scenario file's own `controller.execution` is not known here).
    pub fn execution_or_default(&self) -> Execution {
        self.execution.unwrap_or(match self.controller.kind() {
            ControllerKind::Nash => Execution::Distributed,
            ControllerKind::Lqr => Execution::Central,
        })
    }

    /// The values of the real axes, in [`Axis::REALS`] order.
    pub fn reals(&self) -> [f64; Axis::REALS.len()] {
        Axis::REALS.map(|a| real(self.get(a)))
    }

    /// Brings the configuration to the form the run list uses: coalitions in canonical form, and
    /// none for the LQR (the centralized controller has no players, so its runs over coalition
    /// structures are one run, and a Nash run of any structure pairs with it in the ratios).
    ///
    /// Likewise a distributed run has no station (`controller.station` applies to a central
    /// controller only): a station on a run whose execution is distributed
    /// ([`RunConfig::execution_or_default`]) is dropped and the execution written out instead, so
    /// the run keeps a practical axis and its block's path ([`RunConfig::is_practical`]), and its
    /// runs over stations are one run. A loss or noise scale of -0 is written 0 (the same value).
    pub fn normalize(&mut self) {
        if self.controller == ControllerChoice::Lqr {
            self.coalitions.clear();
        } else {
            self.coalitions = canonical_coalitions(&self.coalitions);
        }
        if self.station.is_some() && self.execution_or_default() == Execution::Distributed {
            self.station = None;
            self.execution = Some(Execution::Distributed);
        }
        for v in [&mut self.loss, &mut self.noise_scale]
            .into_iter()
            .flatten()
        {
            if *v == 0.0 {
                *v = 0.0;
            }
        }
    }

    /// The canonical key `axis=value,...` in [`Axis::ALL`] order (values in Rust's shortest
    /// round-trip form, so equal keys mean bit-equal configurations). `drones` appears only when
    /// the run sets it, `coalitions` only when some drones form a coalition (e.g.
    /// `coalitions={1,2}`), `adaptation` and `schedule` only when the run sets them (e.g.
    /// `adaptation=ltv,schedule=known`), and so every practical axis (e.g. `delay=2,loss=0.1`),
    /// so the keys of specs without these axes are what they always were.
    pub fn key(&self) -> String {
        self.key_without(&[])
    }

    /// The key with some axes left out (e.g. `seed`, to group runs over seeds).
    pub fn key_without(&self, skip: &[Axis]) -> String {
        let mut s = String::new();
        for a in Axis::ALL {
            if !self.sets(a) || skip.contains(&a) {
                continue;
            }
            if !s.is_empty() {
                s.push(',');
            }
            s.push_str(&format!("{a}={}", self.get(a)));
        }
        s
    }
}

/// One entry of the run list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// Position in the run list (stable: same spec, same id).
    pub id: usize,
    /// [`RunConfig::key`].
    pub key: String,
    /// The blocks that contain this configuration (first one first).
    pub blocks: Vec<String>,
    /// The configuration.
    pub config: RunConfig,
}
