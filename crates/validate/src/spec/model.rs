//! The spec's structs (what the TOML file holds: nominal values, blocks, criteria, summary
//! settings) and a run's configuration ([`RunConfig`]: one value per axis, its key).

use super::parse::{de_coalitions, de_count, de_delays, de_drones, de_f64, de_f64_list, de_seed};
use super::{
    Adaptation, Axis, AxisValue, Controller, EstimatorKind, Execution, Saturation,
    ScheduleKnowledge, SeedAxis, Station, TurbulenceLevel, canonical_coalitions,
};
use rollnash_scenarios::ControllerMode;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// axes ([`Axis::PRACTICAL`]): a block that does not list them runs the base scenario's own
/// `[sensors]`, `[communication]`, `[actuators]`, `[wind]` and `controller.execution`/`station`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nominal {
    /// The controller.
    pub controller: Controller,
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
    pub fn reals(&self) -> [f64; 6] {
        [
            self.rho_w1,
            self.rho_w2,
            self.alpha_f_deg,
            self.disturbance_n,
            self.payload_mass_factor,
            self.cable_length_factor,
        ]
    }
}

impl Default for Nominal {
    fn default() -> Self {
        Self {
            controller: Controller::Nash,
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

/// One block: a full factorial over the axes it lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Block name (unique, used in outputs and criteria).
    pub name: String,
    /// Controllers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Vec<Controller>>,
    /// Scenario names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Vec<String>>,
    /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]).
    #[serde(
        default,
        deserialize_with = "de_drones",
        skip_serializing_if = "Option::is_none"
    )]
    pub drones: Option<Vec<usize>>,
    /// Coalition structures, each a list of coalitions of 1-based drones (`[]`: every drone
    /// alone).
    #[serde(
        default,
        deserialize_with = "de_coalitions",
        skip_serializing_if = "Option::is_none"
    )]
    pub coalitions: Option<Vec<Vec<Vec<usize>>>>,
    /// Adaptations (`fixed`, `frozen`, `ltv`); anything but `fixed` needs a run on the N-drone
    /// model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Vec<Adaptation>>,
    /// Schedule knowledge (`known`, `unknown`); only for base scenarios with a `[schedule]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<ScheduleKnowledge>>,
    /// rho_w1 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w1: Option<Vec<f64>>,
    /// rho_w2 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w2: Option<Vec<f64>>,
    /// alpha_F values (deg).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub alpha_f_deg: Option<Vec<f64>>,
    /// Square-wave amplitudes (N).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub disturbance_n: Option<Vec<f64>>,
    /// Payload mass factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub payload_mass_factor: Option<Vec<f64>>,
    /// Cable length factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub cable_length_factor: Option<Vec<f64>>,
    /// Executions (`distributed`, `central`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Vec<Execution>>,
    /// Stations of a central controller (`drone1`, `ground`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Vec<Station>>,
    /// Communication delays (control samples, at most
    /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)).
    #[serde(
        default,
        deserialize_with = "de_delays",
        skip_serializing_if = "Option::is_none"
    )]
    pub delay: Option<Vec<usize>>,
    /// Packet-loss probabilities, in [0, 1].
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub loss: Option<Vec<f64>>,
    /// Sensor noise scales (>= 0).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub noise_scale: Option<Vec<f64>>,
    /// Estimators (`none`, `kalman`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<Vec<EstimatorKind>>,
    /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<Vec<TurbulenceLevel>>,
    /// Input saturation (`off`, `on`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Vec<Saturation>>,
    /// Noise seeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<SeedAxis>,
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

/// Restricts a criterion to runs whose axis values are in the given lists.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Where {
    /// Controllers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<Vec<Controller>>,
    /// Scenario names.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<Vec<String>>,
    /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]): runs whose block lists one of them
    /// (a run at the base scenario's own count has no `drones` value and is not selected).
    #[serde(
        default,
        deserialize_with = "de_drones",
        skip_serializing_if = "Option::is_none"
    )]
    pub drones: Option<Vec<usize>>,
    /// Coalition structures (compared in canonical form; `[]` selects the runs where every drone
    /// is alone, the LQR's included).
    #[serde(
        default,
        deserialize_with = "de_coalitions",
        skip_serializing_if = "Option::is_none"
    )]
    pub coalitions: Option<Vec<Vec<Vec<usize>>>>,
    /// Adaptations: runs whose block lists one of them (a run at the base scenario's own
    /// adaptation has no `adaptation` value and is not selected).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Vec<Adaptation>>,
    /// Schedule knowledge: runs whose block lists one of them (as for `adaptation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<Vec<ScheduleKnowledge>>,
    /// rho_w1 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w1: Option<Vec<f64>>,
    /// rho_w2 values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub rho_w2: Option<Vec<f64>>,
    /// alpha_F values.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub alpha_f_deg: Option<Vec<f64>>,
    /// Amplitudes.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub disturbance_n: Option<Vec<f64>>,
    /// Payload mass factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub payload_mass_factor: Option<Vec<f64>>,
    /// Cable length factors.
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub cable_length_factor: Option<Vec<f64>>,
    /// Executions: runs whose block lists one of them (as for `adaptation`; so for every practical
    /// axis below).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Vec<Execution>>,
    /// Stations of a central controller (`drone1`, `ground`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Vec<Station>>,
    /// Communication delays (control samples, at most
    /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)).
    #[serde(
        default,
        deserialize_with = "de_delays",
        skip_serializing_if = "Option::is_none"
    )]
    pub delay: Option<Vec<usize>>,
    /// Packet-loss probabilities, in [0, 1].
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub loss: Option<Vec<f64>>,
    /// Sensor noise scales (>= 0).
    #[serde(
        default,
        deserialize_with = "de_f64_list",
        skip_serializing_if = "Option::is_none"
    )]
    pub noise_scale: Option<Vec<f64>>,
    /// Estimators (`none`, `kalman`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<Vec<EstimatorKind>>,
    /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<Vec<TurbulenceLevel>>,
    /// Input saturation (`off`, `on`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Vec<Saturation>>,
    /// Seeds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<SeedAxis>,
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
    pub ratio: [Controller; 2],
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
            ratio: [Controller::Nash, Controller::Lqr],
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

/// One run's configuration (one value per axis). The default is no run of the matrix (every
/// value zero, empty or the base scenario's own); the matrix sets every axis.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Controller.
    pub controller: Controller,
    /// Scenario name.
    pub scenario: String,
    /// Drones N; None (absent in JSON, left out of the key): the base scenario's own count, 2 for
    /// a scenario without `drones`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drones: Option<usize>,
    /// The coalitions of the rolling Nash game in canonical form ([`canonical_coalitions`]);
    /// empty (absent in JSON, left out of the key): every drone alone. Always empty for the LQR,
    /// which has no players ([`RunConfig::normalize`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coalitions: Vec<Vec<usize>>,
    /// The controller's adaptation; None (absent in JSON, left out of the key): the base
    /// scenario's own `controller.adaptation`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptation: Option<Adaptation>,
    /// Whether the design knows the plant's schedule; None (absent in JSON, left out of the key):
    /// the base scenario's own `schedule.design`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub schedule: Option<ScheduleKnowledge>,
    /// rho_w1.
    pub rho_w1: f64,
    /// rho_w2.
    pub rho_w2: f64,
    /// alpha_F (deg).
    pub alpha_f_deg: f64,
    /// Square-wave amplitude (N).
    pub disturbance_n: f64,
    /// Plant payload mass factor.
    pub payload_mass_factor: f64,
    /// Plant cable length factor.
    pub cable_length_factor: f64,
    /// `controller.execution`; None (absent in JSON, left out of the key, as for every practical
    /// axis below): the base scenario's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub execution: Option<Execution>,
    /// `controller.station`; always None for a distributed run ([`RunConfig::normalize`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<Station>,
    /// `communication.delay_samples`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<usize>,
    /// `communication.loss`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<f64>,
    /// `sensors.noise_scale`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_scale: Option<f64>,
    /// `sensors.estimator`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorKind>,
    /// `wind.turbulence`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<TurbulenceLevel>,
    /// `[actuators]` off or on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<Saturation>,
    /// Noise seed.
    pub seed: u64,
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
        self.execution.unwrap_or(match self.controller {
            Controller::Nash | Controller::NashFeedback => Execution::Distributed,
            Controller::Lqr => Execution::Central,
        })
    }

    /// The values of the real axes, in [`Axis::REALS`] order.
    pub fn reals(&self) -> [f64; 6] {
        [
            self.rho_w1,
            self.rho_w2,
            self.alpha_f_deg,
            self.disturbance_n,
            self.payload_mass_factor,
            self.cable_length_factor,
        ]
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
        if self.controller == Controller::Lqr {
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
