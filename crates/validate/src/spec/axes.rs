//! The axes of the matrix, each declared once: [`AXES`] holds one row per axis (its name, its
//! lists in a block and in a criterion's `where`, its value when a block does not list it, how the
//! value is read from and written into a [`RunConfig`], the domain of a real value, a sample value
//! and how the value applies to a run's scenario). Everything else that goes over the axes
//! (parsing checks, run counts, expansion, keys, `where` filters, the scenario of a run) loops over
//! this table.
//!
//! Adding an axis is its row in the one [`declare_axes!`](super::axis_macro) invocation below (its
//! `Axis` variant and doc, its fields of [`Block`], [`Where`] and [`RunConfig`] with their serde
//! attributes, its group, sample, nominal value, domain and how it applies to a scenario), at its
//! place in the expansion order, and its line in docs/validate.md. The macro generates the
//! variant, the three structs' fields (in row order, which is their serde order: the spec's
//! fingerprint and runs.jsonl depend on it, so an axis goes where its field goes) and the row of
//! [`AXES`]; the axis counts ([`Axis::ALL`], [`Axis::PRACTICAL`], [`Axis::REALS`]) follow. Only an
//! axis with a `[nominal]` entry also needs its [`Nominal`] field (declared by hand: its serde
//! order, `seed` before the factors, is not the table's), and an axis of a new kind of value its
//! type ([`super::values`]) and its [`AxisValue`] and [`List`] variants. The tests check that
//! every row round-trips a sample value (parse, expand, key, scenario), that the structs' serde
//! fields are in table order and that docs/validate.md names every axis.

use super::parse::{de_coalitions, de_delays, de_drones, de_f64_list};
use super::{
    AxisValue, Nominal, SeedAxis,
    values::{Saturation, ScheduleKnowledge, TurbulenceLevel},
};
use rollnash_scenarios::config::Adaptation;
use rollnash_scenarios::practical::{
    CommSpec, EstimatorKind, Execution, SensorSpec, Station, WindSpec,
};
use rollnash_scenarios::{
    ControllerChoice, DisturbanceSpec, Scenario, ScenarioError, SquareWaveSpec,
};
use serde::{Deserialize, Serialize};
use std::fmt;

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
    Controllers(&'a [ControllerChoice]),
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

declare_axes! {
    /// The controller ([`ControllerChoice`]).
    Controller => controller {
        group: Other,
        sample: "\"lqr\"",
        value: Controller,
        list: Controllers,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<ControllerChoice>>,
        /// Controllers.
        block,
        /// Controllers.
        filter,
        /// Controller.
        run: ControllerChoice,
        nominal: |n| AxisValue::Controller(n.controller),
        domain: any_value,
        apply: |s, c| {
            c.controller.apply(&mut s.controller);
            Ok(())
        },
    },
    /// The scenario (built in, or a key of `[scenarios]`).
    Scenario => scenario {
        group: Other,
        sample: "\"paper-scenario2\"",
        value: Name,
        list: Names,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<String>>,
        /// Scenario names.
        block,
        /// Scenario names.
        filter,
        /// Scenario name.
        run: String,
        nominal: |n| AxisValue::Name(n.scenario.clone()),
        domain: any_value,
        // The base scenario itself (`backend::scenario_for` starts from it).
        apply: no_scenario_change,
    },
    /// The number of drones N (2..=[`rollnash_model::MAX_DRONES`]); nominal: the base scenario's
    /// own count.
    Drones => drones {
        group: Other,
        sample: "3",
        value: Drones,
        list: Drones,
        #[serde(default, deserialize_with = "de_drones", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<usize>>,
        /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]).
        block,
        /// Drone counts N (2..=[`rollnash_model::MAX_DRONES`]): runs whose block lists one of them
        /// (a run at the base scenario's own count has no `drones` value and is not selected).
        filter,
        /// Drones N; None (absent in JSON, left out of the key): the base scenario's own count, 2 for
        /// a scenario without `drones`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<usize>,
        nominal: |_| AxisValue::Drones(None),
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
    /// The coalition structure of the rolling Nash game (1-based drone lists); nominal: every
    /// drone alone.
    Coalitions => coalitions {
        group: Other,
        sample: "[[1, 2]]",
        value: Coalitions,
        list: Coalitions,
        #[serde(default, deserialize_with = "de_coalitions", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<Vec<Vec<usize>>>>,
        /// Coalition structures, each a list of coalitions of 1-based drones (`[]`: every drone
        /// alone).
        block,
        /// Coalition structures (compared in canonical form; `[]` selects the runs where every drone
        /// is alone, the LQR's included).
        filter,
        /// The coalitions of the rolling Nash game in canonical form ([`canonical_coalitions`]);
        /// empty (absent in JSON, left out of the key): every drone alone. Always empty for the LQR,
        /// which has no players ([`RunConfig::normalize`]).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        run: Vec<Vec<usize>>,
        nominal: |_| AxisValue::Coalitions(Vec::new()),
        domain: any_value,
        apply: |s, c| {
            s.controller.coalitions = c.coalitions.clone();
            Ok(())
        },
    },
    /// How the controller follows the design's schedule (`controller.adaptation`:
    /// [`Adaptation`]); nominal: the base scenario's own.
    Adaptation => adaptation {
        group: Other,
        sample: "\"fixed\"",
        value: Adaptation,
        list: Adaptations,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<Adaptation>>,
        /// Adaptations (`fixed`, `frozen`, `ltv`); anything but `fixed` needs a run on the N-drone
        /// model.
        block,
        /// Adaptations: runs whose block lists one of them (a run at the base scenario's own
        /// adaptation has no `adaptation` value and is not selected).
        filter,
        /// The controller's adaptation; None (absent in JSON, left out of the key): the base
        /// scenario's own `controller.adaptation`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<Adaptation>,
        nominal: |_| AxisValue::Adaptation(None),
        domain: any_value,
        apply: |s, c| {
            if let Some(a) = c.adaptation {
                s.controller.adaptation = a;
            }
            Ok(())
        },
    },
    /// Whether the design knows the plant's schedule ([`ScheduleKnowledge`]: `schedule.design`
    /// = `"plant"` or `"none"`); nominal: the base scenario's own.
    Schedule => schedule {
        group: Other,
        sample: "\"unknown\"",
        value: Schedule,
        list: Schedules,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<ScheduleKnowledge>>,
        /// Schedule knowledge (`known`, `unknown`); only for base scenarios with a `[schedule]`.
        block,
        /// Schedule knowledge: runs whose block lists one of them (as for `adaptation`).
        filter,
        /// Whether the design knows the plant's schedule; None (absent in JSON, left out of the key):
        /// the base scenario's own `schedule.design`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<ScheduleKnowledge>,
        nominal: |_| AxisValue::Schedule(None),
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
    /// rho_w1, the factor of R_11.
    RhoW1 => rho_w1 {
        group: Real,
        sample: "2.5",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// rho_w1 values.
        block,
        /// rho_w1 values.
        filter,
        /// rho_w1.
        run: f64,
        nominal: |n| AxisValue::Real(n.rho_w1),
        domain: positive,
        apply: |s, c| {
            s.controller.rho_w1 = c.rho_w1;
            Ok(())
        },
    },
    /// rho_w2, the factor of R_22.
    RhoW2 => rho_w2 {
        group: Real,
        sample: "0.5",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// rho_w2 values.
        block,
        /// rho_w2 values.
        filter,
        /// rho_w2.
        run: f64,
        nominal: |n| AxisValue::Real(n.rho_w2),
        domain: positive,
        apply: |s, c| {
            s.controller.rho_w2 = c.rho_w2;
            Ok(())
        },
    },
    /// The formation angle alpha_F (deg).
    AlphaFDeg => alpha_f_deg {
        group: Real,
        sample: "30",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// alpha_F values (deg).
        block,
        /// alpha_F values.
        filter,
        /// alpha_F (deg).
        run: f64,
        nominal: |n| AxisValue::Real(n.alpha_f_deg),
        domain: any_value,
        apply: |s, c| {
            s.alpha_f_deg = c.alpha_f_deg;
            Ok(())
        },
    },
    /// The square-wave amplitude of the disturbance (N).
    DisturbanceN => disturbance_n {
        group: Real,
        sample: "0.25",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// Square-wave amplitudes (N).
        block,
        /// Amplitudes.
        filter,
        /// Square-wave amplitude (N).
        run: f64,
        nominal: |n| AxisValue::Real(n.disturbance_n),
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
    /// Plant payload mass / design payload mass.
    PayloadMassFactor => payload_mass_factor {
        group: Real,
        sample: "1.2",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// Payload mass factors.
        block,
        /// Payload mass factors.
        filter,
        /// Plant payload mass factor.
        run: f64,
        nominal: |n| AxisValue::Real(n.payload_mass_factor),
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
    /// Plant cable length / design cable length.
    CableLengthFactor => cable_length_factor {
        group: Real,
        sample: "0.9",
        value: Real,
        list: Reals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// Cable length factors.
        block,
        /// Cable length factors.
        filter,
        /// Plant cable length factor.
        run: f64,
        nominal: |n| AxisValue::Real(n.cable_length_factor),
        domain: positive,
        // As for the payload mass: every cable length L_r scaled.
        apply: |s, c| {
            if c.cable_length_factor != 1.0 {
                s.scale_plant(1.0, c.cable_length_factor);
            }
            Ok(())
        },
    },
    /// Where the controller runs (`controller.execution`: [`Execution`]); nominal: the base
    /// scenario's own (rolling Nash distributed, the LQR central).
    Execution => execution {
        group: Practical,
        sample: "\"central\"",
        value: Execution,
        list: Executions,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<Execution>>,
        /// Executions (`distributed`, `central`).
        block,
        /// Executions: runs whose block lists one of them (as for `adaptation`; so for every practical
        /// axis below).
        filter,
        /// `controller.execution`; None (absent in JSON, left out of the key, as for every practical
        /// axis below): the base scenario's own.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<Execution>,
        nominal: |_| AxisValue::Execution(None),
        domain: any_value,
        apply: |s, c| {
            if let Some(e) = c.execution {
                s.controller.execution = Some(e);
            }
            Ok(())
        },
    },
    /// Where a central controller runs (`controller.station`: [`Station`]); nominal: the base
    /// scenario's own. A distributed run has none ([`RunConfig::normalize`]).
    Station => station {
        group: Practical,
        sample: "\"ground\"",
        value: Station,
        list: Stations,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<Station>>,
        /// Stations of a central controller (`drone1`, `ground`).
        block,
        /// Stations of a central controller (`drone1`, `ground`).
        filter,
        /// `controller.station`; always None for a distributed run ([`RunConfig::normalize`]).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<Station>,
        nominal: |_| AxisValue::Station(None),
        domain: any_value,
        apply: |s, c| {
            if let Some(st) = c.station {
                s.controller.station = st;
            }
            Ok(())
        },
    },
    /// The communication delay in control samples (`communication.delay_samples`, at most
    /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)); nominal: the base scenario's own.
    Delay => delay {
        group: Practical,
        sample: "2",
        value: Delay,
        list: Delays,
        #[serde(default, deserialize_with = "de_delays", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<usize>>,
        /// Communication delays (control samples, at most
        /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)).
        block,
        /// Communication delays (control samples, at most
        /// [`MAX_DELAY_SAMPLES`](super::MAX_DELAY_SAMPLES)).
        filter,
        /// `communication.delay_samples`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<usize>,
        nominal: |_| AxisValue::Delay(None),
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
    /// The packet-loss probability (`communication.loss`, in [0, 1]); nominal: the base
    /// scenario's own.
    Loss => loss {
        group: Practical,
        sample: "0.1",
        value: OptReal,
        list: OptReals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// Packet-loss probabilities, in [0, 1].
        block,
        /// Packet-loss probabilities, in [0, 1].
        filter,
        /// `communication.loss`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<f64>,
        nominal: |_| AxisValue::OptReal(None),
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
    /// The factor of every sensor noise sigma (`sensors.noise_scale`, >= 0); nominal: the base
    /// scenario's own.
    NoiseScale => noise_scale {
        group: Practical,
        sample: "2",
        value: OptReal,
        list: OptReals,
        #[serde(default, deserialize_with = "de_f64_list", skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<f64>>,
        /// Sensor noise scales (>= 0).
        block,
        /// Sensor noise scales (>= 0).
        filter,
        /// `sensors.noise_scale`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<f64>,
        nominal: |_| AxisValue::OptReal(None),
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
    /// What the controllers get (`sensors.estimator`: [`EstimatorKind`]); nominal: the base
    /// scenario's own.
    Estimator => estimator {
        group: Practical,
        sample: "\"kalman\"",
        value: Estimator,
        list: Estimators,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<EstimatorKind>>,
        /// Estimators (`none`, `kalman`).
        block,
        /// Estimators (`none`, `kalman`).
        filter,
        /// `sensors.estimator`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<EstimatorKind>,
        nominal: |_| AxisValue::Estimator(None),
        domain: any_value,
        apply: |s, c| {
            if let Some(e) = c.estimator {
                s.sensors.get_or_insert_with(SensorSpec::default).estimator = e;
            }
            Ok(())
        },
    },
    /// Dryden turbulence of a named intensity ([`TurbulenceLevel`]: `wind.turbulence`);
    /// nominal: the base scenario's own.
    Turbulence => turbulence {
        group: Practical,
        sample: "\"light\"",
        value: Turbulence,
        list: Turbulences,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<TurbulenceLevel>>,
        /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
        block,
        /// Turbulence levels (`none`, `light`, `moderate`, `severe`).
        filter,
        /// `wind.turbulence`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<TurbulenceLevel>,
        nominal: |_| AxisValue::Turbulence(None),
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
    /// The rotor-model input limits on or off ([`Saturation`]: `[actuators]`); nominal: the base
    /// scenario's own.
    Saturation => saturation {
        group: Practical,
        sample: "\"on\"",
        value: Saturation,
        list: Saturations,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<Vec<Saturation>>,
        /// Input saturation (`off`, `on`).
        block,
        /// Input saturation (`off`, `on`).
        filter,
        /// `[actuators]` off or on.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        run: Option<Saturation>,
        nominal: |_| AxisValue::Saturation(None),
        domain: any_value,
        apply: |s, c| {
            if let Some(x) = c.saturation {
                s.actuators = x.spec();
            }
            Ok(())
        },
    },
    /// The noise seed (of the disturbance, and of the sensors, the links and the turbulence:
    /// [`stream_seed`](super::stream_seed)).
    Seed => seed {
        group: Other,
        sample: "7",
        value: Seed,
        list: Seeds,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        lists: Option<SeedAxis>,
        /// Noise seeds.
        block,
        /// Seeds.
        filter,
        /// Noise seed.
        run: u64,
        nominal: |n| AxisValue::Seed(n.seed),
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
}

// Row i of the table is axis i (Axis::def indexes the table by the variant).
const _: () = {
    let mut i = 0;
    while i < AXES.len() {
        assert!(AXES[i].axis as usize == i, "AXES is not in Axis order");
        i += 1;
    }
};

/// The number of axes of group `g`.
const fn count(g: Group) -> usize {
    let (mut i, mut n) = (0, 0);
    while i < AXES.len() {
        if AXES[i].group as u8 == g as u8 {
            n += 1;
        }
        i += 1;
    }
    n
}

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
    /// The axes of the practical constraints (issue 14, docs/robustness.md), in expansion order: a
    /// run whose block lists any of them runs on the N-drone closed loop with its constraints
    /// ([`RunConfig::is_practical`]).
    pub const PRACTICAL: [Axis; count(Group::Practical)] = group(Group::Practical);

    /// The real-valued axes with a `[nominal]` entry, in expansion order.
    pub const REALS: [Axis; count(Group::Real)] = group(Group::Real);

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
