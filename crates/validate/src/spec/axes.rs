//! The axes of the matrix, each declared once: [`AXES`] holds one row per axis (its name, its
//! lists in a block and in a criterion's `where`, its value when a block does not list it, how the
//! value is read from and written into a [`RunConfig`], the domain of a real value, a sample value
//! and how the value applies to a run's scenario). Everything else that goes over the axes
//! (parsing checks, run counts, expansion, keys, `where` filters, the scenario of a run) loops over
//! this table.
//!
//! Adding an axis: a variant of [`Axis`] (in table order), its row in [`AXES`], its field in
//! [`Block`], [`Where`] and [`RunConfig`] (serde fields: the spec's fingerprint and runs.jsonl
//! depend on their order, so they are declared, not generated), a [`Nominal`] field if it has a
//! nominal value, and its line in docs/validate.md. The tests check that every row round-trips a
//! sample value (parse, expand, key, scenario) and that docs/validate.md names every axis.

use super::{
    AxisValue, Block, Nominal, RunConfig, SeedAxis, Where,
    values::{Controller, Saturation, ScheduleKnowledge, TurbulenceLevel},
};
use rollnash_scenarios::config::Adaptation;
use rollnash_scenarios::practical::{
    CommSpec, EstimatorKind, Execution, SensorSpec, Station, WindSpec,
};
use rollnash_scenarios::{DisturbanceSpec, Scenario, ScenarioError, SquareWaveSpec};
use std::fmt;

/// An axis of the matrix. Its [`name`](Axis::name) is the spec's field name, the key's
/// `axis=` prefix and the column name of summary.csv.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum Axis {
    /// The controller ([`Controller`]).
    Controller,
    /// The scenario (built in, or a key of `[scenarios]`).
    Scenario,
    /// The number of drones N (2..=[`rollnash_model::MAX_DRONES`]); nominal: the base scenario's
    /// own count.
    Drones,
    /// The coalition structure of the rolling Nash game (1-based drone lists); nominal: every
    /// drone alone.
    Coalitions,
    /// How the controller follows the design's schedule (`controller.adaptation`:
    /// [`Adaptation`]); nominal: the base scenario's own.
    Adaptation,
    /// Whether the design knows the plant's schedule ([`ScheduleKnowledge`]: `schedule.design`
    /// = `"plant"` or `"none"`); nominal: the base scenario's own.
    Schedule,
    /// rho_w1, the factor of R_11.
    RhoW1,
    /// rho_w2, the factor of R_22.
    RhoW2,
    /// The formation angle alpha_F (deg).
    AlphaFDeg,
    /// The square-wave amplitude of the disturbance (N).
    DisturbanceN,
    /// Plant payload mass / design payload mass.
    PayloadMassFactor,
    /// Plant cable length / design cable length.
    CableLengthFactor,
    /// Where the controller runs (`controller.execution`: [`Execution`]); nominal: the base
    /// scenario's own (rolling Nash distributed, the LQR central).
    Execution,
    /// Where a central controller runs (`controller.station`: [`Station`]); nominal: the base
    /// scenario's own. A distributed run has none ([`RunConfig::normalize`]).
    Station,
    /// The communication delay in control samples (`communication.delay_samples`, at most
    /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)); nominal: the base scenario's own.
    Delay,
    /// The packet-loss probability (`communication.loss`, in [0, 1]); nominal: the base
    /// scenario's own.
    Loss,
    /// The factor of every sensor noise sigma (`sensors.noise_scale`, >= 0); nominal: the base
    /// scenario's own.
    NoiseScale,
    /// What the controllers get (`sensors.estimator`: [`EstimatorKind`]); nominal: the base
    /// scenario's own.
    Estimator,
    /// Dryden turbulence of a named intensity ([`TurbulenceLevel`]: `wind.turbulence`);
    /// nominal: the base scenario's own.
    Turbulence,
    /// The rotor-model input limits on or off ([`Saturation`]: `[actuators]`); nominal: the base
    /// scenario's own.
    Saturation,
    /// The noise seed (of the disturbance, and of the sensors, the links and the turbulence:
    /// [`stream_seed`](super::stream_seed)).
    Seed,
}

/// What kind of axis a row is: it decides [`Axis::REALS`] and [`Axis::PRACTICAL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Group {
    /// An axis of its own kind (controller, scenario, drones, coalitions, adaptation, schedule,
    /// seed).
    Other,
    /// A real-valued axis with a `[nominal]` entry.
    Real,
    /// A practical constraint (docs/robustness.md): a run that sets one runs on the N-drone
    /// closed loop with its constraints.
    Practical,
}

/// The list an axis has in a block or a criterion's `where`, by the type of its values.
#[derive(Clone, Copy, Debug)]
pub(crate) enum List<'a> {
    /// Controllers.
    Controllers(&'a [Controller]),
    /// Scenario names.
    Names(&'a [String]),
    /// Drone counts.
    Drones(&'a [usize]),
    /// Coalition structures (as written; compared in canonical form).
    Coalitions(&'a [Vec<Vec<usize>>]),
    /// Adaptations.
    Adaptations(&'a [Adaptation]),
    /// Schedule knowledge.
    Schedules(&'a [ScheduleKnowledge]),
    /// Reals of an axis with a `[nominal]` entry ([`AxisValue::Real`]).
    Reals(&'a [f64]),
    /// Executions.
    Executions(&'a [Execution]),
    /// Stations.
    Stations(&'a [Station]),
    /// Delays (control samples).
    Delays(&'a [usize]),
    /// Reals of an axis without a `[nominal]` entry ([`AxisValue::OptReal`]).
    OptReals(&'a [f64]),
    /// Estimators.
    Estimators(&'a [EstimatorKind]),
    /// Turbulence levels.
    Turbulences(&'a [TurbulenceLevel]),
    /// Saturation values.
    Saturations(&'a [Saturation]),
    /// Seeds.
    Seeds(&'a SeedAxis),
}

/// One axis: everything about it that is not its serde field.
pub(crate) struct AxisDef {
    /// The axis.
    pub axis: Axis,
    /// The name in the spec, the keys and the outputs.
    pub name: &'static str,
    /// Its group.
    pub group: Group,
    /// A value of the axis as TOML text, unlike its nominal one (for the tests of the table).
    pub sample: &'static str,
    /// The block's list (None: not listed).
    pub block: fn(&Block) -> Option<List<'_>>,
    /// The criterion's `where` list (None: no restriction on the axis).
    pub filter: fn(&Where) -> Option<List<'_>>,
    /// The value of a run whose block does not list the axis.
    pub nominal: fn(&Nominal) -> AxisValue,
    /// The run's value.
    pub get: fn(&RunConfig) -> AxisValue,
    /// Sets the run's value (a value of another axis's type is ignored: the table never gives
    /// one).
    pub set: fn(&mut RunConfig, AxisValue),
    /// For a real axis: why a finite value is out of its domain (None: it is in it).
    pub domain: fn(f64) -> Option<&'static str>,
    /// Writes the run's value into its scenario ([`apply_axes`]); what depends on several
    /// axes at once is done after every axis (`backend::scenario_for`).
    pub apply: fn(&mut Scenario, &RunConfig) -> Result<(), ScenarioError>,
}

/// Why a run cannot set the `schedule` axis on its base scenario.
pub(crate) const NO_SCHEDULE: &str = "the scenario has no [schedule] table, so there is no schedule for the \
     design to know or not know: list `schedule` only in blocks whose scenarios have a [schedule]";

/// No domain beyond finiteness (and for an axis that is not real).
fn any_value(_: f64) -> Option<&'static str> {
    None
}

fn positive(v: f64) -> Option<&'static str> {
    (v <= 0.0).then_some("must be > 0")
}

fn no_scenario_change(_: &mut Scenario, _: &RunConfig) -> Result<(), ScenarioError> {
    Ok(())
}

/// The table of the axes, in expansion order (the last varies fastest); row i is axis i of
/// [`Axis::ALL`].
pub(crate) const AXES: [AxisDef; 21] = [
    AxisDef {
        axis: Axis::Controller,
        name: "controller",
        group: Group::Other,
        sample: "\"lqr\"",
        block: |b| b.controller.as_deref().map(List::Controllers),
        filter: |w| w.controller.as_deref().map(List::Controllers),
        nominal: |n| AxisValue::Controller(n.controller),
        get: |c| AxisValue::Controller(c.controller),
        set: |c, v| {
            if let AxisValue::Controller(x) = v {
                c.controller = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            s.controller.kind = c.controller.kind();
            s.controller.equilibrium = c.controller.equilibrium();
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Scenario,
        name: "scenario",
        group: Group::Other,
        sample: "\"paper-scenario2\"",
        block: |b| b.scenario.as_deref().map(List::Names),
        filter: |w| w.scenario.as_deref().map(List::Names),
        nominal: |n| AxisValue::Name(n.scenario.clone()),
        get: |c| AxisValue::Name(c.scenario.clone()),
        set: |c, v| {
            if let AxisValue::Name(x) = v {
                c.scenario = x;
            }
        },
        domain: any_value,
        // The base scenario itself (`backend::scenario_for` starts from it).
        apply: no_scenario_change,
    },
    AxisDef {
        axis: Axis::Drones,
        name: "drones",
        group: Group::Other,
        sample: "3",
        block: |b| b.drones.as_deref().map(List::Drones),
        filter: |w| w.drones.as_deref().map(List::Drones),
        nominal: |_| AxisValue::Drones(None),
        get: |c| AxisValue::Drones(c.drones),
        set: |c, v| {
            if let AxisValue::Drones(x) = v {
                c.drones = x;
            }
        },
        domain: any_value,
        // Whether the run is on the N-drone model is decided after every axis (a practical table
        // puts it there too).
        apply: |s, c| {
            if let Some(n) = c.drones {
                s.drones = Some(n);
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Coalitions,
        name: "coalitions",
        group: Group::Other,
        sample: "[[1, 2]]",
        block: |b| b.coalitions.as_deref().map(List::Coalitions),
        filter: |w| w.coalitions.as_deref().map(List::Coalitions),
        nominal: |_| AxisValue::Coalitions(Vec::new()),
        get: |c| AxisValue::Coalitions(c.coalitions.clone()),
        set: |c, v| {
            if let AxisValue::Coalitions(x) = v {
                c.coalitions = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            s.controller.coalitions = c.coalitions.clone();
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Adaptation,
        name: "adaptation",
        group: Group::Other,
        sample: "\"fixed\"",
        block: |b| b.adaptation.as_deref().map(List::Adaptations),
        filter: |w| w.adaptation.as_deref().map(List::Adaptations),
        nominal: |_| AxisValue::Adaptation(None),
        get: |c| AxisValue::Adaptation(c.adaptation),
        set: |c, v| {
            if let AxisValue::Adaptation(x) = v {
                c.adaptation = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            if let Some(a) = c.adaptation {
                s.controller.adaptation = a;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Schedule,
        name: "schedule",
        group: Group::Other,
        sample: "\"unknown\"",
        block: |b| b.schedule.as_deref().map(List::Schedules),
        filter: |w| w.schedule.as_deref().map(List::Schedules),
        nominal: |_| AxisValue::Schedule(None),
        get: |c| AxisValue::Schedule(c.schedule),
        set: |c, v| {
            if let AxisValue::Schedule(x) = v {
                c.schedule = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            let Some(k) = c.schedule else {
                return Ok(());
            };
            let Some(sched) = &mut s.schedule else {
                return Err(ScenarioError::InvalidField {
                    field: "schedule".into(),
                    value: format!("`{k}` (axis `schedule`)"),
                    reason: NO_SCHEDULE.into(),
                });
            };
            sched.design = k.design_schedule();
            // A base scenario's `design = "own"` table is read only with "own" (the scenario's
            // validation refuses it otherwise); known and unknown do not use it.
            sched.design_own = None;
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::RhoW1,
        name: "rho_w1",
        group: Group::Real,
        sample: "2.5",
        block: |b| b.rho_w1.as_deref().map(List::Reals),
        filter: |w| w.rho_w1.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.rho_w1),
        get: |c| AxisValue::Real(c.rho_w1),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.rho_w1 = x;
            }
        },
        domain: positive,
        apply: |s, c| {
            s.controller.rho_w1 = c.rho_w1;
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::RhoW2,
        name: "rho_w2",
        group: Group::Real,
        sample: "0.5",
        block: |b| b.rho_w2.as_deref().map(List::Reals),
        filter: |w| w.rho_w2.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.rho_w2),
        get: |c| AxisValue::Real(c.rho_w2),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.rho_w2 = x;
            }
        },
        domain: positive,
        apply: |s, c| {
            s.controller.rho_w2 = c.rho_w2;
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::AlphaFDeg,
        name: "alpha_f_deg",
        group: Group::Real,
        sample: "30",
        block: |b| b.alpha_f_deg.as_deref().map(List::Reals),
        filter: |w| w.alpha_f_deg.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.alpha_f_deg),
        get: |c| AxisValue::Real(c.alpha_f_deg),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.alpha_f_deg = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            s.alpha_f_deg = c.alpha_f_deg;
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::DisturbanceN,
        name: "disturbance_n",
        group: Group::Real,
        sample: "0.25",
        block: |b| b.disturbance_n.as_deref().map(List::Reals),
        filter: |w| w.disturbance_n.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.disturbance_n),
        get: |c| AxisValue::Real(c.disturbance_n),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.disturbance_n = x;
            }
        },
        domain: |v| (v < 0.0).then_some("must be >= 0 (the sign is the axis direction)"),
        // A scenario without a square wave gets the conventions' one.
        apply: |s, c| {
            if let DisturbanceSpec::Generated { square, .. } = &mut s.disturbance {
                square
                    .get_or_insert_with(SquareWaveSpec::default)
                    .amplitude_n = c.disturbance_n;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::PayloadMassFactor,
        name: "payload_mass_factor",
        group: Group::Real,
        sample: "1.2",
        block: |b| b.payload_mass_factor.as_deref().map(List::Reals),
        filter: |w| w.payload_mass_factor.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.payload_mass_factor),
        get: |c| AxisValue::Real(c.payload_mass_factor),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.payload_mass_factor = x;
            }
        },
        domain: positive,
        // The plant (the design parameters, or the scenario's plant) with m_P scaled; a factor of
        // 1 leaves the scenario without a plant of its own.
        apply: |s, c| {
            if c.payload_mass_factor != 1.0 {
                s.scale_plant(c.payload_mass_factor, 1.0);
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::CableLengthFactor,
        name: "cable_length_factor",
        group: Group::Real,
        sample: "0.9",
        block: |b| b.cable_length_factor.as_deref().map(List::Reals),
        filter: |w| w.cable_length_factor.as_deref().map(List::Reals),
        nominal: |n| AxisValue::Real(n.cable_length_factor),
        get: |c| AxisValue::Real(c.cable_length_factor),
        set: |c, v| {
            if let AxisValue::Real(x) = v {
                c.cable_length_factor = x;
            }
        },
        domain: positive,
        // As for the payload mass: every cable length L_r scaled.
        apply: |s, c| {
            if c.cable_length_factor != 1.0 {
                s.scale_plant(1.0, c.cable_length_factor);
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Execution,
        name: "execution",
        group: Group::Practical,
        sample: "\"central\"",
        block: |b| b.execution.as_deref().map(List::Executions),
        filter: |w| w.execution.as_deref().map(List::Executions),
        nominal: |_| AxisValue::Execution(None),
        get: |c| AxisValue::Execution(c.execution),
        set: |c, v| {
            if let AxisValue::Execution(x) = v {
                c.execution = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            if let Some(e) = c.execution {
                s.controller.execution = Some(e);
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Station,
        name: "station",
        group: Group::Practical,
        sample: "\"ground\"",
        block: |b| b.station.as_deref().map(List::Stations),
        filter: |w| w.station.as_deref().map(List::Stations),
        nominal: |_| AxisValue::Station(None),
        get: |c| AxisValue::Station(c.station),
        set: |c, v| {
            if let AxisValue::Station(x) = v {
                c.station = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            if let Some(st) = c.station {
                s.controller.station = st;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Delay,
        name: "delay",
        group: Group::Practical,
        sample: "2",
        block: |b| b.delay.as_deref().map(List::Delays),
        filter: |w| w.delay.as_deref().map(List::Delays),
        nominal: |_| AxisValue::Delay(None),
        get: |c| AxisValue::Delay(c.delay),
        set: |c, v| {
            if let AxisValue::Delay(x) = v {
                c.delay = x;
            }
        },
        domain: any_value,
        // `[communication]` created at its defaults (no delay, no loss) when the scenario has
        // none; so for `loss`.
        apply: |s, c| {
            if let Some(d) = c.delay {
                s.communication
                    .get_or_insert_with(CommSpec::default)
                    .delay_samples = d;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Loss,
        name: "loss",
        group: Group::Practical,
        sample: "0.1",
        block: |b| b.loss.as_deref().map(List::OptReals),
        filter: |w| w.loss.as_deref().map(List::OptReals),
        nominal: |_| AxisValue::OptReal(None),
        get: |c| AxisValue::OptReal(c.loss),
        set: |c, v| {
            if let AxisValue::OptReal(x) = v {
                c.loss = x;
            }
        },
        domain: |v| {
            (!(0.0..=1.0).contains(&v)).then_some("must be a packet-loss probability in [0, 1]")
        },
        apply: |s, c| {
            if let Some(p) = c.loss {
                s.communication.get_or_insert_with(CommSpec::default).loss = p;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::NoiseScale,
        name: "noise_scale",
        group: Group::Practical,
        sample: "2",
        block: |b| b.noise_scale.as_deref().map(List::OptReals),
        filter: |w| w.noise_scale.as_deref().map(List::OptReals),
        nominal: |_| AxisValue::OptReal(None),
        get: |c| AxisValue::OptReal(c.noise_scale),
        set: |c, v| {
            if let AxisValue::OptReal(x) = v {
                c.noise_scale = x;
            }
        },
        domain: |v| (v < 0.0).then_some("must be >= 0 (it multiplies every sensor sigma)"),
        // `[sensors]` created at its defaults (the stated sensor suite at scale 1, no bias, no
        // estimator) when the scenario has none; so for `estimator`.
        apply: |s, c| {
            if let Some(k) = c.noise_scale {
                s.sensors
                    .get_or_insert_with(SensorSpec::default)
                    .noise_scale = k;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Estimator,
        name: "estimator",
        group: Group::Practical,
        sample: "\"kalman\"",
        block: |b| b.estimator.as_deref().map(List::Estimators),
        filter: |w| w.estimator.as_deref().map(List::Estimators),
        nominal: |_| AxisValue::Estimator(None),
        get: |c| AxisValue::Estimator(c.estimator),
        set: |c, v| {
            if let AxisValue::Estimator(x) = v {
                c.estimator = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            if let Some(e) = c.estimator {
                s.sensors.get_or_insert_with(SensorSpec::default).estimator = e;
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Turbulence,
        name: "turbulence",
        group: Group::Practical,
        sample: "\"light\"",
        block: |b| b.turbulence.as_deref().map(List::Turbulences),
        filter: |w| w.turbulence.as_deref().map(List::Turbulences),
        nominal: |_| AxisValue::Turbulence(None),
        get: |c| AxisValue::Turbulence(c.turbulence),
        set: |c, v| {
            if let AxisValue::Turbulence(x) = v {
                c.turbulence = x;
            }
        },
        domain: any_value,
        // A `[wind]` table at its defaults (no steady wind, no gust, the default drag) when the
        // scenario has none, so every level of a block has the same drag.
        apply: |s, c| {
            if let Some(t) = c.turbulence {
                s.wind.get_or_insert_with(WindSpec::default).turbulence = t.spec();
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Saturation,
        name: "saturation",
        group: Group::Practical,
        sample: "\"on\"",
        block: |b| b.saturation.as_deref().map(List::Saturations),
        filter: |w| w.saturation.as_deref().map(List::Saturations),
        nominal: |_| AxisValue::Saturation(None),
        get: |c| AxisValue::Saturation(c.saturation),
        set: |c, v| {
            if let AxisValue::Saturation(x) = v {
                c.saturation = x;
            }
        },
        domain: any_value,
        apply: |s, c| {
            if let Some(x) = c.saturation {
                s.actuators = x.spec();
            }
            Ok(())
        },
    },
    AxisDef {
        axis: Axis::Seed,
        name: "seed",
        group: Group::Other,
        sample: "7",
        block: |b| b.seed.as_ref().map(List::Seeds),
        filter: |w| w.seed.as_ref().map(List::Seeds),
        nominal: |n| AxisValue::Seed(n.seed),
        get: |c| AxisValue::Seed(c.seed),
        set: |c, v| {
            if let AxisValue::Seed(x) = v {
                c.seed = x;
            }
        },
        domain: any_value,
        // The disturbance's noise seed (when the scenario has noise); the other streams' seeds
        // follow once every table of the run is there (`backend::scenario_for`).
        apply: |s, c| {
            if let DisturbanceSpec::Generated { noise: Some(n), .. } = &mut s.disturbance {
                n.seed = c.seed;
            }
            Ok(())
        },
    },
];

// Row i of the table is axis i (Axis::def indexes the table by the variant).
const _: () = {
    let mut i = 0;
    while i < AXES.len() {
        assert!(AXES[i].axis as usize == i, "AXES is not in Axis order");
        i += 1;
    }
};

/// The axes of group `g`, in table order (`N` must be their number: checked at compile time).
const fn group<const N: usize>(g: Group) -> [Axis; N] {
    let mut out = [Axis::Controller; N];
    let (mut i, mut n) = (0, 0);
    while i < AXES.len() {
        if AXES[i].group as u8 == g as u8 {
            assert!(n < N, "more axes in the group than its array holds");
            out[n] = AXES[i].axis;
            n += 1;
        }
        i += 1;
    }
    assert!(n == N, "fewer axes in the group than its array holds");
    out
}

impl Axis {
    /// Every axis, in expansion order (the last varies fastest).
    pub const ALL: [Axis; 21] = {
        let mut out = [Axis::Controller; 21];
        let mut i = 0;
        while i < AXES.len() {
            out[i] = AXES[i].axis;
            i += 1;
        }
        out
    };

    /// The axes of the practical constraints (issue 14, docs/robustness.md), in expansion order: a
    /// run whose block lists any of them runs on the N-drone closed loop with its constraints
    /// ([`RunConfig::is_practical`]).
    pub const PRACTICAL: [Axis; 8] = group(Group::Practical);

    /// The real-valued axes with a `[nominal]` entry, in expansion order.
    pub const REALS: [Axis; 6] = group(Group::Real);

    /// The axis's row of [`AXES`].
    pub(crate) fn def(self) -> &'static AxisDef {
        &AXES[self as usize]
    }

    /// The name in the spec, the keys and the outputs.
    pub fn name(self) -> &'static str {
        self.def().name
    }

    /// The axis of a name (None for a name that is no axis).
    pub fn from_name(name: &str) -> Option<Axis> {
        Axis::ALL.into_iter().find(|a| a.name() == name)
    }

    /// A value of the axis as TOML text, unlike its nominal one (e.g. `2.5` for `rho_w1`,
    /// `"kalman"` for `estimator`): what the tests of the axis table put in a block's list.
    pub fn sample(self) -> &'static str {
        self.def().sample
    }

    /// The position among [`Axis::REALS`] (None for controller, scenario, drones, coalitions,
    /// adaptation, schedule, the practical axes and seed).
    pub fn real_index(self) -> Option<usize> {
        Axis::REALS.iter().position(|a| *a == self)
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Writes every axis value of run `c` into scenario `s`, in table order (each row's `apply`).
/// What depends on several axes at once (whether the run is on the N-drone model, a distributed
/// run's station, the random streams' seeds, the controller mode, the duration cap) is
/// `backend::scenario_for`'s, after this.
///
/// # Errors
/// The row's error: a `schedule` value on a scenario without a `[schedule]`
/// ([`ScenarioError::InvalidField`] of field `schedule`).
pub fn apply_axes(s: &mut Scenario, c: &RunConfig) -> Result<(), ScenarioError> {
    AXES.iter().try_for_each(|d| (d.apply)(s, c))
}

/// Writes the practical axes of run `c` into scenario `s` (the rows of [`Axis::PRACTICAL`]).
pub(crate) fn apply_practical_axes(s: &mut Scenario, c: &RunConfig) {
    for a in Axis::PRACTICAL {
        // The practical rows never fail (only `schedule` does).
        let _ = (a.def().apply)(s, c);
    }
}
