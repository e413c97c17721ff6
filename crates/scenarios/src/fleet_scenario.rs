//! Scenarios with N drones: a scenario file with `drones = N` (docs/scenarios.md), or one of the
//! two-drone scenarios run with N drones and given coalitions (`cargo xtask multi-drone`,
//! docs/multi-drone.md).
//!
//! The design is [`crate::fleet_design`]'s at the scenario's alpha_F, beta, f_s and horizon, with
//! rho_w1 for Drone 1 and rho_w2 for every follower; the closed loop is [`crate::fleet_sim`]'s on
//! the plant (the design model unless the scenario has a `[plant]`), over the scenario's
//! [`LeaderSamples`].

use crate::actuators::{ActuatorLimits, Saturation};
use crate::config::{Adaptation, ControllerKind, ControllerMode, Scenario};
use crate::constraints::{Constraints, Estimator, Links, WindLoad};
use crate::error::ScenarioError;
use crate::fleet_design::{FleetDesignError, FleetDesignSpec, FleetGains, fleet_gains};
use crate::fleet_schedule::{FleetSchedule, LtvLqr, LtvNash, formation_reference};
use crate::fleet_sim::{FleetControl, FleetRun, Trajectory, run_fleet, run_fleet_with};
use crate::inputs::ScenarioFiles;
use crate::network::{CommandLink, Network};
use crate::practical::EstimatorKind;
use crate::practical::{Execution, Station};
use crate::realize::LeaderSamples;
use crate::sensors::SensorNoise;
use crate::wind::air_velocity;
use rollnash_estimation::{KalmanFilter, KalmanSettings};
use rollnash_linearize::{FleetTrim, FleetTrimError, fleet_trim};
use rollnash_model::{Fleet, FleetError, FleetParams};
use rollnash_rhc::{RhcError, RhcSettings};
use serde::Serialize;
use std::sync::Arc;

/// Why a scenario could not be run with N drones.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetRunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The N-drone design failed.
    #[error(transparent)]
    Design(#[from] FleetDesignError),
    /// The plant model or its trim failed.
    #[error("N-drone plant: {0}")]
    Plant(FleetTrimError),
    /// The rolling Nash controller could not be built.
    #[error("rolling Nash design: {0}")]
    Nash(RhcError),
    /// The time-varying LQR could not be set up.
    #[error("LQR design (ltv): {0}")]
    Lqr(rollnash_baselines::TvLqrError),
    /// The model refused the run's data.
    #[error("N-drone model: {0}")]
    Model(#[from] FleetError),
    /// The scenario asks for something the N-drone runs do not do yet.
    #[error("scenario {scenario}: {what} is not supported yet")]
    Unsupported {
        /// The scenario's name.
        scenario: String,
        /// What.
        what: &'static str,
    },
    /// The scenario has no drone count: it is a two-drone scenario for the paper's pipeline.
    #[error(
        "scenario {scenario}: it has no `drones` field, so it is run by the two-drone pipeline"
    )]
    NotFleet {
        /// The scenario's name.
        scenario: String,
    },
}

/// Everything an N-drone run of a scenario starts from.
#[derive(Clone, Debug)]
pub struct FleetSetup {
    /// The design (model, trim, game, gains).
    pub design: FleetGains,
    /// The simulated plant.
    pub plant: Fleet,
    /// Its trim (the start state before Drone 1 is moved to the start position).
    pub plant_trim: FleetTrim,
    /// The scenario's leader reference, start and disturbance (and the plant's payload schedule).
    pub leader: LeaderSamples,
    /// The designs at every scheduled point, for an adaptive controller (`frozen`, `ltv`).
    pub schedule: Option<Arc<FleetSchedule>>,
}

/// The design and plant parameters of `scenario` with `drones` drones (their `drones` arrays, or
/// regular formations from their two-drone keys).
fn fleet_params(
    scenario: &Scenario,
    drones: usize,
) -> Result<(FleetParams, FleetParams), ScenarioError> {
    Ok((
        scenario.design_fleet(drones)?,
        scenario.plant_fleet(drones)?,
    ))
}

/// Designs `scenario`'s controllers for `drones` drones and `coalitions` (1-based drone lists;
/// empty: every drone alone), builds and trims its plant and samples its leader reference and
/// disturbance with the loaded `files`.
///
/// # Errors
/// [`FleetRunError`], naming the step.
pub fn prepare_fleet(
    scenario: &Scenario,
    files: &ScenarioFiles,
    drones: usize,
    coalitions: &[Vec<usize>],
) -> Result<FleetSetup, FleetRunError> {
    let mut checked = scenario.clone();
    checked.drones = Some(drones);
    checked.controller.coalitions = coalitions.to_vec();
    checked.validate()?;
    let leader = checked.leader_samples(files)?;
    let (mut design_params, mut plant_params) = fleet_params(scenario, drones)?;
    // A payload schedule sets its side's m_P, from t = 0 on.
    let design_schedule = scenario.schedule.as_ref().map(|s| s.design_set());
    let design_payload = design_schedule.as_ref().and_then(|s| s.payload_kg.as_ref());
    if let Some(m) = design_payload {
        design_params.m_p = m.at(0.0);
    }
    if let Some(m) = scenario
        .schedule
        .as_ref()
        .and_then(|s| s.plant.payload_kg.as_ref())
    {
        plant_params.m_p = m.at(0.0);
    }
    let c = &scenario.controller;
    let mut rho_w = vec![c.rho_w2; drones];
    rho_w[0] = c.rho_w1;
    let spec = FleetDesignSpec {
        alpha_f_deg: scenario.alpha_f_deg,
        beta_deg: scenario.beta_deg,
        horizon: c.horizon_steps,
        rho_w,
        q_scaling: c.q_scaling,
        coalitions: coalitions.to_vec(),
        reference_preview: c.reference_preview,
        equilibrium: c.equilibrium,
    };
    let design = fleet_gains(&design_params, &spec)?;
    let design_alpha = design_schedule
        .as_ref()
        .and_then(|s| s.alpha_f_deg.as_ref());
    let schedule = match c.adaptation {
        Adaptation::Fixed => None,
        Adaptation::Frozen | Adaptation::Ltv => Some(Arc::new(FleetSchedule::build(
            &design_params,
            &spec,
            design_payload,
            design_alpha,
            leader.refs.len(),
        )?)),
    };
    // The formation the reference asks for, when the plant's schedule turns it.
    let mut leader = leader;
    if let Some(a) = scenario
        .schedule
        .as_ref()
        .and_then(|s| s.plant.alpha_f_deg.as_ref())
    {
        leader.formation = Some(Arc::new(formation_reference(
            &design_params,
            a,
            scenario.alpha_f_deg,
            scenario.beta_rad(),
            leader.refs.len(),
        )?));
    }
    let (plant, plant_trim) = if plant_params == design_params {
        (design.fleet.clone(), design.trim.clone())
    } else {
        let plant = Fleet::new(plant_params, scenario.alpha_f_rad())?;
        let trim = fleet_trim(&plant, scenario.beta_rad()).map_err(FleetRunError::Plant)?;
        (plant, trim)
    };
    Ok(FleetSetup {
        design,
        plant,
        plant_trim,
        leader,
        schedule,
    })
}

/// The controller a scenario's `[controller]` asks for, from `setup`: with `adaptation = "fixed"`
/// the LQR gain, the rolling Nash first-stage gain in `cached` mode without reference preview, else
/// the rolling Nash controller itself (re-solving at every sample in `resolve` mode); with
/// `"frozen"` the gain of the current scheduled point; with `"ltv"` the rolling Nash controller
/// over the scheduled models of the horizon.
///
/// # Errors
/// [`FleetRunError::Nash`] when a game has no Nash solution; [`FleetRunError::Unsupported`] for
/// `ltv` with reference preview.
pub fn fleet_controller(
    scenario: &Scenario,
    setup: &FleetSetup,
) -> Result<FleetControl, FleetRunError> {
    let c = &scenario.controller;
    let design = &setup.design;
    let unsupported = |what| FleetRunError::Unsupported {
        scenario: scenario.name.clone(),
        what,
    };
    let schedule = || {
        setup.schedule.clone().ok_or(unsupported(
            "an adaptive controller without its scheduled designs (prepare_fleet builds them)",
        ))
    };
    Ok(match (c.adaptation, c.kind) {
        (Adaptation::Frozen, kind) => FleetControl::Frozen {
            schedule: schedule()?,
            lqr: kind == ControllerKind::Lqr,
        },
        (Adaptation::Ltv, ControllerKind::Lqr) => FleetControl::LtvLqr(Box::new(
            LtvLqr::new(
                schedule()?,
                c.horizon_steps,
                c.mode == ControllerMode::Resolve,
            )
            .map_err(FleetRunError::Lqr)?,
        )),
        (Adaptation::Ltv, ControllerKind::Nash) => {
            if c.reference_preview {
                return Err(unsupported(
                    "controller.adaptation = \"ltv\" with controller.reference_preview",
                ));
            }
            FleetControl::Ltv(Box::new(
                LtvNash::new(schedule()?, c.mode == ControllerMode::Resolve)
                    .map_err(|e| FleetRunError::Design(FleetDesignError::Game(e.into())))?,
            ))
        }
        (Adaptation::Fixed, ControllerKind::Lqr) => FleetControl::Feedback {
            gain: design.lqr.clone(),
        },
        (Adaptation::Fixed, ControllerKind::Nash)
            if c.mode == ControllerMode::Cached && !c.reference_preview =>
        {
            FleetControl::Feedback {
                gain: design.nash_drone_order.clone(),
            }
        }
        (Adaptation::Fixed, ControllerKind::Nash) => FleetControl::rolling(
            design,
            RhcSettings::default()
                .with_mode(c.mode)
                .with_reference_preview(c.reference_preview)
                .with_equilibrium(c.equilibrium),
        )
        .map_err(FleetRunError::Nash)?,
    })
}

/// The practical constraints `scenario` asks for (its `[sensors]`, `[communication]`,
/// `[actuators]` and `[wind]` tables and `controller.execution`/`station`), for `setup`'s fleet;
/// [`Constraints::none`] when it has none.
///
/// # Errors
/// [`FleetRunError::Scenario`] for a table that does not fit the run.
pub fn constraints_for(
    scenario: &Scenario,
    setup: &FleetSetup,
) -> Result<Constraints, FleetRunError> {
    if !scenario.has_practical() {
        return Ok(Constraints::none());
    }
    let layout = setup.design.fleet.layout();
    let sensors = scenario
        .sensors
        .as_ref()
        .map(|s| SensorNoise::new(s, &layout));
    let estimator = match (&scenario.sensors, &sensors) {
        (Some(spec), Some(noise)) if spec.estimator == EstimatorKind::Kalman => {
            Some(kalman_for(scenario, setup, spec, noise)?)
        }
        _ => None,
    };
    let c = &scenario.controller;
    let links = scenario.communication.as_ref().map(|comm| {
        let execution = c.execution();
        let ground = execution == Execution::Central && c.station == Station::Ground;
        let local = (c.station == Station::Drone1).then_some(0);
        Links {
            network: Network::new(comm, &layout, ground),
            execution,
            station: c.station,
            commands: (execution == Execution::Central)
                .then(|| CommandLink::new(comm, &layout, local, &setup.design.trim.u)),
        }
    });
    let saturation = match &scenario.actuators {
        Some(a) => Some(Saturation::new(ActuatorLimits::from_spec(
            a,
            &setup.plant_trim.u,
        )?)),
        None => None,
    };
    let wind = match &scenario.wind {
        Some(w) => Some(WindLoad::new(
            air_velocity(w, scenario.f_s(), setup.leader.samples)?,
            &w.drag,
            layout.drones(),
        )),
        None => None,
    };
    Ok(Constraints::new(
        &layout, sensors, estimator, links, saturation, wind,
    ))
}

/// The covariance (N^2, ground frame, 3 x 3) of the payload force the filter models: for a
/// generated disturbance along its (rotated) axis, sigma_n^2 + A^2 duty (1 - duty) (the square
/// wave's variance: its unknown level is treated as noise of the same variance); for a recorded
/// one, the sample covariance of the recorded samples; none: 0.
fn disturbance_covariance(scenario: &Scenario, setup: &FleetSetup) -> [[f64; 3]; 3] {
    use crate::config::DisturbanceSpec;
    let mut cov = [[0.0; 3]; 3];
    match &scenario.disturbance {
        DisturbanceSpec::None => {}
        DisturbanceSpec::Generated {
            axis,
            square,
            noise,
        } => {
            let var = noise.as_ref().map_or(0.0, |n| n.sigma_n * n.sigma_n)
                + square.as_ref().map_or(0.0, |q| {
                    q.amplitude_n * q.amplitude_n * q.duty * (1.0 - q.duty)
                });
            let a = if scenario.rotate_with_formation {
                scenario.alpha_f_rad()
            } else {
                0.0
            };
            let e = axis.unit();
            let (sn, cs) = a.sin_cos();
            let d = [cs * e[0] - sn * e[1], sn * e[0] + cs * e[1], e[2]];
            for i in 0..3 {
                for k in 0..3 {
                    cov[i][k] = var * d[i] * d[k];
                }
            }
        }
        DisturbanceSpec::Csv { .. } => {
            let w = &setup.leader.w;
            let m = w.len().max(1) as f64;
            let mean: [f64; 3] = std::array::from_fn(|i| w.iter().map(|v| v[i]).sum::<f64>() / m);
            for v in w {
                for i in 0..3 {
                    for k in 0..3 {
                        cov[i][k] += (v[i] - mean[i]) * (v[k] - mean[k]) / m;
                    }
                }
            }
        }
    }
    cov
}

/// The steady-state Kalman filter of `scenario`'s sensors on `setup`'s design (docs/robustness.md,
/// "Estimation"): A, B the design's discrete model, C = I, R = diag(sigma^2) of the sensors,
/// Q = B_w Sigma_w B_w^T + floor^2 I.
fn kalman_for(
    scenario: &Scenario,
    setup: &FleetSetup,
    spec: &crate::practical::SensorSpec,
    noise: &SensorNoise,
) -> Result<Estimator, FleetRunError> {
    use nalgebra::DMatrix;
    let d = &setup.design.discrete;
    let n = d.a_d.nrows();
    let sw = disturbance_covariance(scenario, setup);
    let sigma_w = DMatrix::from_fn(3, 3, |i, k| sw[i][k]);
    let floor = spec.process_noise_floor;
    let mut q = &d.b_wd * sigma_w * d.b_wd.transpose();
    for i in 0..n {
        q[(i, i)] += floor * floor;
    }
    q = 0.5 * (&q + q.transpose());
    let r = DMatrix::from_fn(n, n, |i, k| {
        if i == k {
            noise.sigma()[i] * noise.sigma()[i]
        } else {
            0.0
        }
    });
    let c = DMatrix::identity(n, n);
    let filter = KalmanFilter::steady(&d.a_d, &d.b_ud, &c, &q, &r, &KalmanSettings::default())
        .map_err(|error| {
            FleetRunError::Scenario(ScenarioError::InvalidField {
                field: "sensors.estimator".into(),
                value: "\"kalman\"".into(),
                reason: format!("the steady-state filter of the design model failed: {error}"),
            })
        })?;
    Ok(Estimator::new(
        filter,
        &setup.design.trim.x,
        &setup.design.trim.u,
    ))
}

/// The drone count a scenario runs with on the N-drone path ([`Scenario::fleet_drone_count`]):
/// `drones` (or a `drones` array), or 2 for a two-drone scenario with a practical table, a
/// schedule, an adaptation or coalitions (for two drones the loop integrates the paper's closed-form
/// model); None for the paper's two-drone pipeline.
pub fn fleet_drones(scenario: &Scenario) -> Option<usize> {
    scenario.fleet_drone_count()
}

/// One N-drone run of a scenario file: what `cargo xtask simulate` writes.
#[derive(Clone, Debug)]
pub struct FleetResult {
    /// The scenario's name.
    pub scenario: String,
    /// `"nash"` or `"lqr"`.
    pub controller: &'static str,
    /// The rolling Nash players (1-based drone lists); for the LQR the one centralized player.
    pub players: Vec<Vec<usize>>,
    /// Spectral radius of the designed linear closed loop.
    pub spectral_radius: f64,
    /// The metrics, flags and control-call times.
    pub run: FleetRun,
    /// Every sample.
    pub trajectory: Trajectory,
}

/// The substeps of the N-drone closed loop: the two-drone loop's default.
fn substeps() -> usize {
    crate::sim::SimOptions::default().substeps
}

/// Runs a scenario with `drones = N` (its coalitions, controller and plant) with its loaded
/// `files`, recording every sample.
///
/// # Errors
/// [`FleetRunError::NotFleet`] for a scenario without `drones`; else [`FleetRunError`], naming
/// the step.
pub fn run_fleet_scenario(
    scenario: &Scenario,
    files: &ScenarioFiles,
) -> Result<FleetResult, FleetRunError> {
    let drones = fleet_drones(scenario).ok_or_else(|| FleetRunError::NotFleet {
        scenario: scenario.name.clone(),
    })?;
    let setup = prepare_fleet(scenario, files, drones, &scenario.controller.coalitions)?;
    let mut control = fleet_controller(scenario, &setup)?;
    let mut constraints = constraints_for(scenario, &setup)?;
    let mut trajectory = Trajectory::default();
    let run = run_fleet_with(
        &setup.plant,
        &setup.plant_trim,
        &setup.design,
        &mut control,
        &setup.leader,
        substeps(),
        Some(&mut constraints),
        Some(&mut trajectory),
    )?;
    let (controller, players, spectral_radius) = match scenario.controller.kind {
        ControllerKind::Nash => (
            scenario.controller.output_name(),
            setup.design.players.clone(),
            setup.design.nash_spectral_radius,
        ),
        ControllerKind::Lqr => (
            "lqr",
            vec![(1..=drones).collect()],
            setup.design.lqr_spectral_radius,
        ),
    };
    Ok(FleetResult {
        scenario: scenario.name.clone(),
        controller,
        players,
        spectral_radius,
        run,
        trajectory,
    })
}

/// A scenario with N drones and given coalitions: its design, and the closed loops of the rolling
/// Nash (or coalition) controller and of the LQR.
#[derive(Clone, Debug)]
pub struct FleetScenarioRuns {
    /// The design (gains, trim, model).
    pub design: FleetGains,
    /// The rolling Nash run (first-stage gain; coalitions as designed).
    pub nash: FleetRun,
    /// The LQR run, when asked for.
    pub lqr: Option<FleetRun>,
}

/// Runs `scenario` with `drones` drones in a regular formation and `coalitions` (1-based drone
/// lists; empty: every drone alone, the Nash game), whatever its own `drones` says: its leader
/// reference, start, disturbance and plant, its alpha_F, beta, f_s and horizon; rho_w1 for Drone 1
/// and rho_w2 for every follower. The LQR is run too when `with_lqr` (whatever `controller.kind`
/// says); the rolling Nash controller as `controller.mode` and `reference_preview` say, except that
/// `resolve` without preview runs the first-stage gain (the same controls to round-off for this
/// time-invariant game, test `resolve_and_cached_agree_for_three_drones`), so that the tables stay
/// fast.
///
/// # Errors
/// [`FleetRunError`], naming the step.
pub fn run_scenario_with_drones(
    scenario: &Scenario,
    drones: usize,
    coalitions: &[Vec<usize>],
    with_lqr: bool,
) -> Result<FleetScenarioRuns, FleetRunError> {
    let mut s = scenario.clone();
    s.drones = Some(drones);
    s.controller.coalitions = coalitions.to_vec();
    s.validate()?;
    let files = s.load_files()?;
    let setup = prepare_fleet(&s, &files, drones, coalitions)?;
    s.controller.kind = ControllerKind::Nash;
    if !s.controller.reference_preview {
        s.controller.mode = ControllerMode::Cached;
    }
    let run = |control: &mut FleetControl| {
        run_fleet(
            &setup.plant,
            &setup.plant_trim,
            &setup.design,
            control,
            &setup.leader,
            substeps(),
            None,
        )
    };
    let nash = run(&mut fleet_controller(&s, &setup)?)?;
    let lqr = if with_lqr {
        s.controller.kind = ControllerKind::Lqr;
        Some(run(&mut fleet_controller(&s, &setup)?)?)
    } else {
        None
    };
    Ok(FleetScenarioRuns {
        design: setup.design,
        nash,
        lqr,
    })
}

/// One row of the multi-drone table: a scenario, a drone count, the players and a controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetTableRow {
    /// The scenario's name.
    pub scenario: String,
    /// Drones N.
    pub drones: usize,
    /// The players (1-based drone lists) of the rolling Nash game; empty for the LQR.
    pub players: Vec<Vec<usize>>,
    /// `"nash"` (or the coalition game) or `"lqr"`.
    pub controller: &'static str,
    /// Spectral radius of the designed linear closed loop.
    pub spectral_radius: f64,
    /// The run.
    pub run: FleetRun,
}

/// The multi-drone comparison (docs/multi-drone.md): both paper scenarios with every drone count of
/// `drones` (rolling Nash and LQR); when 3 is among them, every coalition structure of three
/// drones; when 4 is, the star at a 120 s lap (`paper-scenario2-lap120`), where four drones stay
/// taut under rolling Nash (at the paper's 30 s lap they do not).
///
/// # Errors
/// The first [`FleetRunError`].
pub fn multi_drone_table(drones: &[usize]) -> Result<Vec<FleetTableRow>, FleetRunError> {
    let mut rows = Vec::new();
    let mut scenarios = vec![
        crate::builtin::paper_scenario1(),
        crate::builtin::paper_scenario2(),
    ];
    if drones.contains(&4) {
        let mut slow = crate::builtin::paper_scenario2();
        if let crate::config::ReferenceSpec::Pentagram { lap_s, .. } = &mut slow.reference {
            *lap_s = 120.0;
        }
        slow.duration_s = 120.0;
        slow.name = "paper-scenario2-lap120".into();
        scenarios.push(slow);
    }
    for scenario in scenarios {
        let slow_lap = scenario.name.ends_with("-lap120");
        let mut cases: Vec<(usize, Vec<Vec<usize>>)> = if slow_lap {
            vec![(4, vec![])]
        } else {
            drones.iter().map(|&n| (n, vec![])).collect()
        };
        if drones.contains(&3) && !slow_lap {
            for c in [
                vec![vec![1, 2]],
                vec![vec![1, 3]],
                vec![vec![2, 3]],
                vec![vec![1, 2, 3]],
            ] {
                cases.push((3, c));
            }
        }
        for (n, coalitions) in cases {
            // A coalition case has no LQR row: its LQR is the singleton case's.
            let r = run_scenario_with_drones(&scenario, n, &coalitions, coalitions.is_empty())?;
            rows.push(FleetTableRow {
                scenario: scenario.name.clone(),
                drones: n,
                players: r.design.players.clone(),
                controller: "nash",
                spectral_radius: r.design.nash_spectral_radius,
                run: r.nash,
            });
            if let Some(lqr) = r.lqr {
                rows.push(FleetTableRow {
                    scenario: scenario.name.clone(),
                    drones: n,
                    players: vec![],
                    controller: "lqr",
                    spectral_radius: r.design.lqr_spectral_radius,
                    run: lqr,
                });
            }
        }
    }
    Ok(rows)
}

/// The table as Markdown: one line per row, the metrics and the slack/divergence flags.
pub fn multi_drone_markdown(rows: &[FleetTableRow]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "| scenario | N | controller | players | pos_rmse_m | swing_rmse_deg | formation_rmse_m | effort | effort_delta | min tension (N) | flags |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let players = if r.players.is_empty() {
            "centralized".to_string()
        } else {
            players_text(&r.players)
        };
        let m = &r.run.metrics;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.4} | {:.3} | {:.4} | {:.3} | {:.4} | {:.3} | {} |",
            r.scenario,
            r.drones,
            r.controller,
            players,
            m.pos_rmse_m,
            m.swing_rmse_deg,
            m.formation_rmse_m,
            m.effort,
            m.effort_delta,
            m.min_tension_n,
            flags_text(&m.flags).unwrap_or_else(|| "ok".to_string())
        );
    }
    s
}

/// Players as `{1} {2,3}`.
pub fn players_text(players: &[Vec<usize>]) -> String {
    players
        .iter()
        .map(|p| {
            format!(
                "{{{}}}",
                p.iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            )
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The slack, divergence and controller flags of an N-drone run as one line, naming the first
/// slack cable; None for a clean run.
pub fn flags_text(f: &crate::trajectory::Flags) -> Option<String> {
    let mut flags = Vec::new();
    if let Some(sl) = &f.slack {
        flags.push(format!(
            "slack: cable {} first at t = {:.2} s, {} samples",
            sl.first_cable, sl.first_t_s, sl.count
        ));
    }
    if let Some(e) = &f.diverged {
        flags.push(format!("diverged at t = {:.2} s: {}", e.t_s, e.reason));
    }
    if let Some(e) = &f.controller_error {
        flags.push(format!(
            "controller failed at t = {:.2} s: {}",
            e.t_s, e.reason
        ));
    }
    (!flags.is_empty()).then(|| flags.join("; "))
}

/// The runs of the multi-drone figure: paper scenario 2, rolling Nash with every drone alone and
/// the LQR of each drone count (the coalition rows have no LQR twin), labelled `N = n, rolling
/// Nash` or `N = n, LQR`.
pub fn multi_drone_star_runs(rows: &[FleetTableRow]) -> Vec<(String, &FleetRun)> {
    rows.iter()
        .filter(|r| {
            r.scenario == "paper-scenario2"
                && (r.controller == "lqr" || r.players.len() == r.drones)
        })
        .map(|r| {
            let controller = if r.controller == "lqr" {
                "LQR"
            } else {
                "rolling Nash"
            };
            (format!("N = {}, {controller}", r.drones), &r.run)
        })
        .collect()
}

/// The one-line flag of a multi-drone table whose runs went slack, diverged or did not complete
/// (naming each), `None` when every run is clean.
pub fn multi_drone_flag(rows: &[FleetTableRow]) -> Option<String> {
    let flagged: Vec<String> = rows
        .iter()
        .filter(|r| !r.run.metrics.flags.ok())
        .map(|r| format!("{} with {} drones ({})", r.scenario, r.drones, r.controller))
        .collect();
    (!flagged.is_empty()).then(|| {
        format!(
            "{} of {} runs went slack, diverged or did not complete: {}",
            flagged.len(),
            rows.len(),
            flagged.join(", ")
        )
    })
}
