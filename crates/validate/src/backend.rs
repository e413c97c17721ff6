//! The thin layer between the matrix and the scenarios crate: a run's [`Scenario`] from its
//! [`RunConfig`], the key that says which runs share a design, the design itself and one closed-loop
//! run.
//!
//! Two-drone designs and runs are the scenarios crate's (`rollnash_scenarios::controllers`): for
//! `cached` Nash (the first-stage gain of the regulation game, exact for the time-invariant design
//! model) and LQR the input is `u = u_eq - K (x - x_ref)`, so one design is an 8x26 gain and `u_eq`
//! shared by every run that uses it.
//!
//! A run on the N-drone model (its scenario has `drones` or a practical table: see
//! [`scenario_for`]) is `rollnash_scenarios::fleet_scenario`'s: [`run_fleet`] designs it (trim,
//! game between the drones or coalitions, gains, plant) and runs `fleet_sim::run_fleet_with` with
//! the scenario's practical constraints, one design per run.

use crate::spec::{
    Axis, AxisValue, NO_SCHEDULE, RunConfig, ScheduleKnowledge, Spec, SpecError, Stream,
    apply_axes, apply_practical_axes, coalitions_text, stream_seed,
};
use rollnash_scenarios::controllers::DesignError;
use rollnash_scenarios::fleet_scenario::{
    FleetRunError, constraints_for, fleet_controller, fleet_drones, prepare_fleet,
};
use rollnash_scenarios::fleet_sim::{FleetRun, Trajectory, run_fleet_with};
use rollnash_scenarios::practical::CommSpec;
use rollnash_scenarios::{
    ControllerChoice, ControllerKind, DisturbanceSpec, Scenario, ScenarioError, SimOptions,
    SimResult, controllers,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// The base scenarios by name, loaded once before any run: the built-ins the spec uses and every
/// entry of `[scenarios]`, used or not (a listed file that is missing or invalid is an error before
/// any run, not only once some block names it).
pub fn load_scenarios(spec: &Spec) -> Result<BTreeMap<String, Scenario>, SpecError> {
    let err = |name: &str, reason: String| SpecError::Scenario {
        origin: String::new(),
        name: name.to_string(),
        reason,
    };
    let mut names = spec.used_scenarios();
    names.extend(spec.scenarios.keys().cloned());
    let mut out = BTreeMap::new();
    for name in names {
        let s = match rollnash_scenarios::builtin::builtin(&name) {
            Some(s) => s,
            None => {
                let other = name.as_str();
                let path = spec.scenario_path(other).ok_or_else(|| {
                    err(other, "not built in and not listed in [scenarios]".into())
                })?;
                Scenario::from_path(&path)
                    .and_then(|s| s.check_files().map(|()| s))
                    .map_err(|e| {
                        err(
                            other,
                            format!(
                                "[scenarios] entry `scenarios.{other}` ({}): {e}",
                                path.display()
                            ),
                        )
                    })?
            }
        };
        if !matches!(s.disturbance, DisturbanceSpec::Generated { .. }) {
            return Err(err(
                &name,
                "the matrix sets the square-wave amplitude and the noise seed, so the \
                 scenario's disturbance must be kind = \"generated\""
                    .into(),
            ));
        }
        // The coalitions are an axis of the matrix with every drone alone as its nominal value:
        // a file's own would be replaced without a word, so it is refused instead.
        if !s.controller.coalitions.is_empty() {
            return Err(err(
                &name,
                format!(
                    "the matrix sets the coalitions (axis `coalitions`, nominal: every drone \
                     alone), so the scenario file must not list controller.coalitions (it lists \
                     `{}`); list them in a block's `coalitions` instead",
                    coalitions_text(&s.controller.coalitions)
                ),
            ));
        }
        out.insert(name, s);
    }
    Ok(out)
}

/// The scenario of one run: the base scenario with the run's axis values applied.
///
/// - the drone count and the coalitions: the run's `drones` (else the base scenario's own, else
///   2) and `coalitions` go into `drones` and `controller.coalitions`, so that the scenario runs on
///   the N-drone model ([`run_fleet`]); except that two drones without coalitions or practical
///   tables on a base scenario without `drones` keep `drones` absent, the paper's two-drone
///   pipeline (the same numbers to round-off, `tests/multi_drone.rs`), so every two-drone spec
///   keeps its numbers;
/// - controller kind, rho_w1 (Drone 1), rho_w2 (every other drone) and the spec's mode into
///   `controller`, and the run's `adaptation` (when it sets one) into `controller.adaptation`;
/// - the run's `schedule` (when it sets one) into `schedule.design`: `"plant"` (known) or
///   `"none"` (unknown), the plant's schedule unchanged; a base scenario without `[schedule]` has
///   nothing to set, which is an error ([`check_blocks`] reports it first, naming the block);
/// - `alpha_f_deg` (the design is linearized at it, the path and disturbance rotate with it);
/// - the square-wave amplitude (a scenario without a square wave gets the conventions' one) and the
///   noise seed (when the scenario has noise);
/// - the plant: the design parameters (or the scenario's plant) with m_P and L_r scaled;
/// - the practical axes ([`apply_practical`]): a run with a practical table (the axes' or its base
///   scenario's own) runs on the N-drone model, with two drones for a two-drone scenario;
/// - the duration capped at `max_duration_s`.
pub fn scenario_for(
    spec: &Spec,
    bases: &BTreeMap<String, Scenario>,
    c: &RunConfig,
) -> Result<Scenario, ScenarioForError> {
    let s = bases
        .get(&c.scenario)
        .ok_or_else(|| ScenarioForError::NotLoaded {
            scenario: c.scenario.clone(),
        })?;
    Ok(scenario_of(spec, s, c)?)
}

/// Why [`scenario_for`] gives no scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioForError {
    /// The run's base scenario (its `scenario` value) is not among the loaded ones
    /// ([`load_scenarios`] loads every scenario the spec uses).
    #[error("scenario `{scenario}` not loaded")]
    NotLoaded {
        /// The run's scenario name.
        scenario: String,
    },
    /// The scenario with the run's axis values is not valid (the scenarios crate's error, which
    /// names the field).
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
}

/// [`scenario_for`] on its base scenario, with the scenario crate's error: every axis through
/// the axis table ([`apply_axes`]), then what depends on several axes at once.
fn scenario_of(spec: &Spec, base: &Scenario, c: &RunConfig) -> Result<Scenario, ScenarioError> {
    let mut s = base.clone();
    apply_axes(&mut s, c)?;
    practical_defaults(&mut s, c);
    let drones = c.drones.or(base.drone_count()).unwrap_or(2);
    let fleet = base.drone_count().is_some()
        || drones != 2
        || !c.coalitions.is_empty()
        || s.has_practical();
    s.drones = fleet.then_some(drones);
    if !fleet {
        s.controller.coalitions = Vec::new();
    }
    // A station means something for a central controller only: a run that ends up distributed
    // (its execution, or its controller's default) drops a station the base file set.
    if s.controller.execution() == rollnash_scenarios::practical::Execution::Distributed {
        s.controller.station = rollnash_scenarios::practical::Station::default();
    }
    s.controller.mode = spec.mode;
    if let Some(d) = spec.max_duration_s {
        s.duration_s = s.duration_s.min(d);
    }
    s.name = c.scenario.clone();
    s.validate()?;
    Ok(s)
}

/// The practical axes of run `c` applied to its scenario `s` (docs/robustness.md):
///
/// - `execution` into `controller.execution`, `station` into `controller.station`;
/// - `delay` and `loss` into `[communication]` (`delay_samples`, `loss`), created at its defaults
///   (no delay, no loss) when the scenario has none;
/// - `noise_scale` and `estimator` into `[sensors]`, created at its defaults (the stated sensor
///   suite at scale 1, no bias, no estimator) when the scenario has none;
/// - `turbulence` into `wind.turbulence` (None for `none`, else [`TurbulenceLevel::spec`]), with a
///   `[wind]` table at its defaults (no steady wind, no gust, the default drag) when the scenario
///   has none, so every level of a block has the same drag;
/// - `saturation` into `[actuators]`: None (`off`) or the default rotor model (`on`);
/// - a run that sets any practical axis ([`RunConfig::is_practical`]) and still has no practical
///   table gets `[communication]` at its defaults (delay 0, no loss: it changes nothing but the
///   path), so that every run of a block listing a practical axis runs on the N-drone closed loop
///   and a block compares like with like (`saturation = "off"` against `"on"`, for instance);
/// - the run's seed into every random stream the scenario then has ([`stream_seed`]):
///   `sensors.seed`, `communication.seed` and `wind.turbulence.seed` (the disturbance's noise seed
///   is set by [`scenario_for`] itself).
///
/// The first five are the practical axes' rows of the axis table; [`scenario_for`] applies them
/// with every other axis.
///
/// [`TurbulenceLevel::spec`]: crate::spec::TurbulenceLevel::spec
pub fn apply_practical(s: &mut Scenario, c: &RunConfig) {
    apply_practical_axes(s, c);
    practical_defaults(s, c);
}

/// After the axes: the default `[communication]` of a practical run without a practical table,
/// and the run's seed into every random stream the scenario then has ([`apply_practical`]).
fn practical_defaults(s: &mut Scenario, c: &RunConfig) {
    if c.is_practical() && !s.has_practical() {
        s.communication = Some(CommSpec::default());
    }
    if let Some(x) = &mut s.sensors {
        x.seed = stream_seed(c.seed, Stream::Sensors);
    }
    if let Some(x) = &mut s.communication {
        x.seed = stream_seed(c.seed, Stream::Communication);
    }
    if let Some(t) = s.wind.as_mut().and_then(|w| w.turbulence.as_mut()) {
        t.seed = stream_seed(c.seed, Stream::Turbulence);
    }
}

/// True when the run of scenario `s` (from [`scenario_for`]) is on the N-drone model: it has
/// `drones` (or a `drones` array), a practical table, a schedule, an adaptation other than
/// `fixed` or coalitions (`rollnash_scenarios::fleet_scenario::fleet_drones`).
pub fn is_fleet(s: &Scenario) -> bool {
    fleet_drones(s).is_some()
}

/// Checks, before any run, that every block's drone counts, coalition structures, adaptations and
/// schedule values fit every scenario of the block: a `schedule` value needs a base scenario
/// with a `[schedule]`; then each (scenario, drones, coalitions, adaptation, schedule) of a block,
/// with the other axes at their first value, goes through [`scenario_for`] and so through the
/// scenario's own validation (`Scenario::validate`: a coalition naming a drone above N, an
/// adaptation other than `fixed` on the two-drone pipeline, ...), and each (estimator, noise
/// scale, adaptation) likewise (a Kalman filter needs noise in every group and a fixed design).
/// The error names the block, the axis, the value, the drone count and the
/// scenario's reason, e.g.
/// `` `block[1].coalitions[2]` (block "c"): `{1,4}` with 3 drones (...): names drone 4, but the
/// drones are 1..3 ``.
pub fn check_blocks(spec: &Spec, bases: &BTreeMap<String, Scenario>) -> Result<(), SpecError> {
    let n = &spec.nominal;
    for (bi, b) in spec.blocks.iter().enumerate() {
        let ctx = format!(" (block \"{}\")", b.name);
        let values = |axis| spec.block_values(&b.name, axis);
        for sc in values(Axis::Scenario) {
            let AxisValue::Name(scenario) = sc else {
                continue;
            };
            let Some(base) = bases.get(&scenario) else {
                return Err(SpecError::Scenario {
                    origin: String::new(),
                    name: scenario,
                    reason: "not loaded (internal: load_scenarios first)".into(),
                });
            };
            // The matrix tells a distributed run (which has no station) from a central one by
            // the run's execution or its controller's default: a base scenario with an execution
            // of its own would be misread, so a block listing `station` must list `execution`.
            if b.station.is_some()
                && b.execution.is_none()
                && let Some(e) = base.controller.execution
            {
                return Err(SpecError::Field {
                    origin: String::new(),
                    field: format!("block[{bi}].station"),
                    context: ctx,
                    reason: format!(
                        "scenario `{scenario}` sets controller.execution = \"{}\" itself, and the matrix decides which runs have a station from the block's `execution`: list `execution` in the block too",
                        e.name()
                    ),
                });
            }
            // The schedule axis changes the base scenario's [schedule]: without one it has
            // nothing to change (the scenario's validation cannot say so: nothing is set).
            if base.schedule.is_none()
                && let Some((si, k)) =
                    values(Axis::Schedule)
                        .into_iter()
                        .enumerate()
                        .find_map(|(i, v)| match v {
                            AxisValue::Schedule(Some(k)) => Some((i, k)),
                            _ => None,
                        })
            {
                return Err(SpecError::Field {
                    origin: String::new(),
                    field: format!("block[{bi}].schedule[{si}]"),
                    context: ctx,
                    reason: format!("`{k}` on scenario `{scenario}`: {NO_SCHEDULE}"),
                });
            }
            // Every other axis at the block's first value (the practical ones too, so that the
            // probe takes the runs' path). Nash, so that the coalitions apply (the LQR ignores
            // them, but a structure that cannot be formed is an error in any block).
            // The template: every axis at the block's first value, then the ones the probes
            // below vary (or that would refuse the probe for another reason) at the base
            // scenario's own.
            let mut template = RunConfig::default();
            for a in Axis::ALL {
                if let Some(v) = values(a).into_iter().next() {
                    template.set_value(a, v);
                }
            }
            template.controller = ControllerChoice::NASH;
            template.scenario = scenario.clone();
            template.coalitions = Vec::new();
            template.adaptation = None;
            template.schedule = None;
            template.station = None;
            template.noise_scale = None;
            template.estimator = None;
            template.seed = n.seed;
            let adaptations = values(Axis::Adaptation);
            check_sensors(spec, bi, &ctx, base, &template, &adaptations)?;
            let schedules: Vec<Option<ScheduleKnowledge>> = values(Axis::Schedule)
                .into_iter()
                .filter_map(|v| match v {
                    AxisValue::Schedule(k) => Some(k),
                    _ => None,
                })
                .collect();
            for (di, dv) in values(Axis::Drones).into_iter().enumerate() {
                let AxisValue::Drones(drones) = dv else {
                    continue;
                };
                for (ci, cv) in values(Axis::Coalitions).into_iter().enumerate() {
                    let AxisValue::Coalitions(coalitions) = cv else {
                        continue;
                    };
                    for (ai, av) in adaptations.iter().enumerate() {
                        let AxisValue::Adaptation(adaptation) = *av else {
                            continue;
                        };
                        for &schedule in &schedules {
                            let probe = RunConfig {
                                drones,
                                coalitions: coalitions.clone(),
                                adaptation,
                                schedule,
                                ..template.clone()
                            };
                            let Err(e) = scenario_of(spec, base, &probe) else {
                                continue;
                            };
                            let count = drones.or(base.drone_count()).unwrap_or(2);
                            let from = match drones {
                                Some(_) => format!("`block[{bi}].drones[{di}]`"),
                                None => format!("scenario `{scenario}`'s own count"),
                            };
                            // Only the drone count, the coalitions and the adaptation are judged
                            // here; another field's error (e.g. a plant factor) is the run's,
                            // reported when execute builds it.
                            let ScenarioError::InvalidField { field, reason, .. } = &e else {
                                continue;
                            };
                            let (field, what, hint) = if field.starts_with("controller.coalitions")
                            {
                                (
                                    format!("block[{bi}].coalitions[{ci}]"),
                                    format!("`{}`", coalitions_text(&coalitions)),
                                    "",
                                )
                            } else if field == "drones" {
                                (
                                    format!("block[{bi}].drones[{di}]"),
                                    format!("{count} drones"),
                                    "",
                                )
                            } else if let ("controller.adaptation", Some(a)) =
                                (field.as_str(), adaptation)
                            {
                                (
                                    format!("block[{bi}].adaptation[{ai}]"),
                                    format!("`{}`", a.name()),
                                    // An adaptation always runs on the N-drone loop; what the
                                    // scenario refuses is a combination (e.g. with preview).
                                    "",
                                )
                            } else {
                                continue;
                            };
                            return Err(SpecError::Field {
                                origin: String::new(),
                                field,
                                context: ctx,
                                reason: format!(
                                    "{what} with {count} drones ({from}) on scenario `{scenario}`: {reason}{hint}"
                                ),
                            });
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// Checks every (estimator, noise scale, adaptation) of block `bi` on `base` (other axes as in
/// `template`): the scenario refuses a Kalman filter where some group has no noise (its
/// measurement covariance would be singular, e.g. `noise_scale = 0`) or on an adaptive
/// controller. The error names the estimator value (else the noise scale's, else the
/// adaptation's), the other two values, the scenario and its reason.
fn check_sensors(
    spec: &Spec,
    bi: usize,
    ctx: &str,
    base: &Scenario,
    template: &RunConfig,
    adaptations: &[AxisValue],
) -> Result<(), SpecError> {
    let Some(b) = spec.blocks.get(bi) else {
        return Ok(());
    };
    let estimators = spec.block_values(&b.name, Axis::Estimator);
    let noises = spec.block_values(&b.name, Axis::NoiseScale);
    for (ei, ev) in estimators.iter().enumerate() {
        let AxisValue::Estimator(estimator) = *ev else {
            continue;
        };
        for (ni, nv) in noises.iter().enumerate() {
            let AxisValue::OptReal(noise_scale) = *nv else {
                continue;
            };
            for (ai, av) in adaptations.iter().enumerate() {
                let AxisValue::Adaptation(adaptation) = *av else {
                    continue;
                };
                let probe = RunConfig {
                    estimator,
                    noise_scale,
                    adaptation,
                    ..template.clone()
                };
                let Err(ScenarioError::InvalidField { field, reason, .. }) =
                    scenario_of(spec, base, &probe)
                else {
                    continue;
                };
                if !field.starts_with("sensors.") {
                    continue;
                }
                let show = |v: &AxisValue, own: &str| {
                    let t = v.to_string();
                    if t.is_empty() { own.to_string() } else { t }
                };
                let at = if estimator.is_some() {
                    format!("block[{bi}].estimator[{ei}]")
                } else if noise_scale.is_some() {
                    format!("block[{bi}].noise_scale[{ni}]")
                } else {
                    format!("block[{bi}].adaptation[{ai}]")
                };
                return Err(SpecError::Field {
                    origin: String::new(),
                    field: at,
                    context: ctx.to_string(),
                    reason: format!(
                        "estimator `{}` with noise_scale {} and adaptation `{}` on scenario `{}`: `{field}`: {reason}",
                        show(ev, "the scenario's own"),
                        show(nv, "the scenario's own"),
                        show(av, "the scenario's own"),
                        template.scenario
                    ),
                });
            }
        }
    }
    Ok(())
}

/// What determines a design (the scenarios crate's key: controller, weights, mode, horizon,
/// preview, alpha_F, beta, design parameters; not the plant, disturbance or reference).
pub type DesignKey = controllers::DesignKey;

/// A computed design (trim, discrete model, gain), shared read-only by the runs with its key.
pub type Design = controllers::Design;

/// The design key of a scenario.
pub fn design_key(s: &Scenario) -> DesignKey {
    DesignKey::of(s)
}

/// Design-time statistics recorded with every run that uses the design.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct DesignInfo {
    /// Spectral radius of the discrete closed loop A_d - B_ud K of the design model (< 1: the
    /// linearized nominal loop is stable).
    #[serde(deserialize_with = "f64_or_null")]
    pub spectral_radius: f64,
}

/// JSON writes NaN as `null`; read it back as NaN.
fn f64_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The statistics of a design.
pub fn design_info(d: &Design) -> DesignInfo {
    DesignInfo {
        spectral_radius: d.spectral_radius(),
    }
}

/// Computes the design of a scenario (trim, linearization, ZOH, then the Nash first-stage gain or
/// the LQR gain).
///
/// # Errors
/// The scenarios crate's [`DesignError`] (no trim, no stabilizing DARE solution, no Nash
/// solution, ...).
pub fn design_for(s: &Scenario) -> Result<Design, DesignError> {
    Design::for_scenario(s)
}

/// Realizes the scenario (design trim for the reference, plant trim for the start) and runs the
/// closed loop with a fresh controller of the design.
///
/// # Errors
/// The scenarios crate's [`DesignError`] of the run (the scenario's data or files, the plant).
pub fn run(s: &Scenario, d: &Design) -> Result<SimResult, DesignError> {
    rollnash_scenarios::run::run_with(s, d, &SimOptions::default())
}

/// An N-drone run of the matrix ([`run_fleet`]): its design and its closed loop.
#[derive(Clone, Debug)]
pub struct FleetOutcome {
    /// Wall time of the design (trim, game, gains, plant and its trim, controller) (s).
    pub design_s: f64,
    /// The design's statistics (the spectral radius of the run's controller); None when the
    /// design or the set-up failed before the design was complete.
    pub design: Option<DesignInfo>,
    /// The closed loop (which may have diverged: see its flags), or why there is none.
    pub result: Result<FleetDone, FleetFailure>,
}

/// Why an N-drone run has no closed loop.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FleetFailure {
    /// The design does not exist (no trim of the design model, a game without a Nash solution,
    /// no stabilizing DARE solution, ...): the error text.
    Design(String),
    /// The run could not be set up (scenario data, the plant or its trim, the model): the error
    /// text.
    SetUp(String),
}

/// A completed N-drone closed loop.
#[derive(Clone, Debug)]
pub struct FleetDone {
    /// Metrics, flags and control-call times.
    pub run: FleetRun,
    /// Every sample.
    pub trajectory: Trajectory,
    /// The design trim's state (the cable angles' reference of the swing statistics).
    pub trim_x: Vec<f64>,
}

/// The failure class of an N-drone error: the design's own steps (game, gains, rolling Nash
/// controller) are design errors, as for two drones; the rest (scenario data, plant, model) set-up
/// errors.
fn failure(e: &FleetRunError) -> FleetFailure {
    let msg = e.to_string();
    match e {
        FleetRunError::Design(_) | FleetRunError::Nash(_) => FleetFailure::Design(msg),
        _ => FleetFailure::SetUp(msg),
    }
}

/// Designs and runs an N-drone scenario (from [`scenario_for`], with `drones`):
/// `fleet_scenario::prepare_fleet` (design at the scenario's alpha_F, beta, f_s, horizon and
/// weights, rho_w1 for Drone 1 and rho_w2 for every follower, its coalitions; plant from the
/// scenario's plant parameters), `fleet_controller` (the LQR, the cached first-stage gain, or the
/// rolling Nash controller in `resolve` mode), `fleet_scenario::constraints_for` (the scenario's
/// practical constraints; none without a practical table) and `fleet_sim::run_fleet_with` with
/// the two-drone loop's sub-steps, recording the trajectory.
pub fn run_fleet(s: &Scenario) -> FleetOutcome {
    let t = Instant::now();
    let fail = |e: FleetRunError| FleetOutcome {
        design_s: t.elapsed().as_secs_f64(),
        design: None,
        result: Err(failure(&e)),
    };
    let Some(drones) = fleet_drones(s) else {
        return fail(FleetRunError::NotFleet {
            scenario: s.name.clone(),
        });
    };
    let files = match s.load_files() {
        Ok(f) => f,
        Err(e) => return fail(e.into()),
    };
    let setup = match prepare_fleet(s, &files, drones, &s.controller.coalitions) {
        Ok(x) => x,
        Err(e) => return fail(e),
    };
    let mut control = match fleet_controller(s, &setup) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let design_s = t.elapsed().as_secs_f64();
    let spectral_radius = match s.controller.kind {
        ControllerKind::Lqr => setup.design.lqr_spectral_radius,
        ControllerKind::Nash => setup.design.nash_spectral_radius,
    };
    // No practical table: Constraints::none(), the arithmetic of a run without constraints.
    let mut constraints = match constraints_for(s, &setup) {
        Ok(c) => c,
        Err(e) => return fail(e),
    };
    let mut trajectory = Trajectory::default();
    let run = run_fleet_with(
        &setup.plant,
        &setup.plant_trim,
        &setup.design,
        &mut control,
        &setup.leader,
        SimOptions::default().substeps,
        Some(&mut constraints),
        Some(&mut trajectory),
    );
    FleetOutcome {
        design_s,
        design: Some(DesignInfo { spectral_radius }),
        result: run
            .map(|run| FleetDone {
                run,
                trajectory,
                trim_x: setup.design.trim.x.clone(),
            })
            .map_err(|e| failure(&FleetRunError::Model(e))),
    }
}
