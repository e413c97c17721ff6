//! The closed loop of N drones on the nonlinear N-drone model (docs/multi-drone.md): a fixed
//! linear state feedback `u = u_eq - K (x - x_ref)` (the rolling Nash first-stage gain in `cached`
//! mode, which for this time-invariant game gives the same controls as `resolve`; or the LQR gain),
//! RK4 with sub-steps, the input and the disturbance held over each period, and the metrics of the
//! conventions for N drones.
//!
//! The scenario is one of the two-drone scenarios run with N drones: the same leader reference
//! (Drone 1's position and velocity), the same start position, the same disturbance samples; every
//! other state's reference is the N-drone trim.
//!
//! Metrics (docs/conventions.md, section 14): `pos_rmse_m` of Drone 1; `swing_rmse_deg` over all 2N
//! cable angles; `formation_rmse_m` over every follower's position relative to Drone 1; `effort`,
//! `effort_delta` over the whole input vector; tensions from each drone's own equation, with the first
//! slack cable and its time flagged. A run that diverges stops and is flagged.

use crate::realize::Realization;
use nalgebra::DMatrix;
use rollnash_linearize::FleetTrim;
use rollnash_model::{Fleet, FleetError};
use serde::Serialize;

/// How an N-drone run ended, and what it measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetRun {
    /// Drones N.
    pub drones: usize,
    /// Samples completed.
    pub samples: usize,
    /// All samples completed (no divergence).
    pub completed: bool,
    /// RMS of Drone 1's 3-D position error (m).
    pub pos_rmse_m: f64,
    /// RMS of the 2N cable angles' deviations from the trim (deg).
    pub swing_rmse_deg: f64,
    /// RMS of |u| (trim included).
    pub effort: f64,
    /// RMS of |u - u_eq|.
    pub effort_delta: f64,
    /// RMS of the followers' position errors relative to Drone 1 (m).
    pub formation_rmse_m: f64,
    /// Smallest tension over the run (N).
    pub min_tension_n: f64,
    /// Largest tension over the run (N).
    pub max_tension_n: f64,
    /// The first sample with a tension <= 0: (time in s, cable 1-based), if any.
    pub first_slack: Option<(f64, usize)>,
    /// Samples with some tension <= 0.
    pub slack_samples: usize,
    /// Why the run stopped early, with its time (s), if it did.
    pub diverged: Option<(f64, String)>,
    /// Drone 1's horizontal position (x, y) at every completed sample (m), for figures.
    #[serde(skip)]
    pub leader_path: Vec<[f64; 2]>,
    /// Its reference (x, y) at the same samples (m).
    #[serde(skip)]
    pub reference_path: Vec<[f64; 2]>,
}

/// Divergence bounds, as in the two-drone closed loop (`crate::sim::SimOptions`).
const MAX_POSITION_ERROR_M: f64 = 10.0;
const MAX_ANGLE_ERROR_DEG: f64 = 80.0;

/// Runs the closed loop of `fleet` with the feedback `u = trim.u - gain (x - x_ref)` over the
/// leader reference, start and disturbance of `realization`, with `substeps` RK4 steps per period.
///
/// # Errors
/// [`FleetError::Length`] when `gain` is not (4N) x n or the trim has another size; a model error
/// during the run ends it as diverged instead (flagged, not an error).
pub fn run_fleet(
    fleet: &Fleet,
    trim: &FleetTrim,
    gain: &DMatrix<f64>,
    realization: &Realization,
    substeps: usize,
) -> Result<FleetRun, FleetError> {
    let lay = fleet.layout();
    let (n, nx, nu) = (lay.drones(), lay.nx(), lay.nu());
    for (what, expected, found) in [
        ("gain rows", nu, gain.nrows()),
        ("gain columns", nx, gain.ncols()),
        ("trim x", nx, trim.x.len()),
        ("trim u", nu, trim.u.len()),
    ] {
        if expected != found {
            return Err(FleetError::Length {
                what,
                expected,
                found,
            });
        }
    }
    // Leader states (x1, dx1, y1, dy1, z1, dz1) are the first six of every state vector.
    let leader = |x: &[f64; rollnash_model::NX]| [x[0], x[1], x[2], x[3], x[4], x[5]];
    let trim_pos = fleet.positions(&(0..lay.nq()).map(|i| trim.x[2 * i]).collect::<Vec<_>>())?;
    let offsets: Vec<[f64; 3]> = trim_pos
        .drones
        .iter()
        .map(|d| std::array::from_fn(|i| d[i] - trim_pos.drones[0][i]))
        .collect();
    let mut x = trim.x.clone();
    x[..6].copy_from_slice(&leader(&realization.x0));
    let mut x_ref = trim.x.clone();
    let mut u = vec![0.0; nu];
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; nx],
        vec![0.0; nx],
        vec![0.0; nx],
        vec![0.0; nx],
        vec![0.0; nx],
    );
    let mut work = fleet.workspace::<f64>();
    let dt = 1.0 / realization.f_s;
    let h = dt / substeps.max(1) as f64;
    let mut q = vec![0.0; lay.nq()];
    let mut tensions = vec![0.0; n];
    let mut drone_pos = vec![[0.0; 3]; n];
    let (mut s_pos, mut s_swing, mut s_eff, mut s_effd, mut s_form) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut t_min, mut t_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut first_slack, mut slack_samples, mut diverged) = (None, 0, None);
    let mut done = 0;
    let mut leader_path = Vec::with_capacity(realization.samples);
    let mut reference_path = Vec::with_capacity(realization.samples);
    for j in 0..realization.samples {
        let t = j as f64 * dt;
        x_ref[..6].copy_from_slice(&leader(&realization.refs[j]));
        let w = realization.w[j];
        // Divergence checks on the measured state.
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            diverged = Some((t, format!("non-finite state {}", lay.state_names()[i])));
            break;
        }
        let e: [f64; 3] = std::array::from_fn(|i| x[2 * i] - x_ref[2 * i]);
        let e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if e2.sqrt() > MAX_POSITION_ERROR_M {
            diverged = Some((t, format!("Drone 1 {:.1} m from its reference", e2.sqrt())));
            break;
        }
        if let Some(c) = (3..lay.nq())
            .find(|&c| (x[2 * c] - x_ref[2 * c]).abs().to_degrees() > MAX_ANGLE_ERROR_DEG)
        {
            diverged = Some((
                t,
                format!("{} beyond {MAX_ANGLE_ERROR_DEG} deg", lay.coord_names()[c]),
            ));
            break;
        }
        // Control.
        for r in 0..nu {
            let mut acc = 0.0;
            for c in 0..nx {
                acc += gain[(r, c)] * (x[c] - x_ref[c]);
            }
            u[r] = trim.u[r] - acc;
        }
        // Metrics at x[j], u[j].
        leader_path.push([x[0], x[2]]);
        reference_path.push([x_ref[0], x_ref[2]]);
        s_pos += e2;
        for jj in 0..n {
            let c = lay.cable(jj);
            for a in [c, c + 1] {
                let d = (x[2 * a] - trim.x[2 * a]).to_degrees();
                s_swing += d * d;
            }
        }
        for r in 0..nu {
            s_eff += u[r] * u[r];
            let d = u[r] - trim.u[r];
            s_effd += d * d;
        }
        for (i, v) in q.iter_mut().enumerate() {
            *v = x[2 * i];
        }
        fleet.positions_into(&q, &mut drone_pos)?;
        for jj in 1..n {
            for i in 0..3 {
                let d = drone_pos[jj][i] - drone_pos[0][i] - offsets[jj][i];
                s_form += d * d;
            }
        }
        match fleet.cable_tensions_into(&x, &u, &w, &mut work, &mut tensions) {
            Ok(()) => {
                let mut slack = false;
                if let Some(c) = tensions.iter().position(|v| !v.is_finite()) {
                    diverged = Some((t, format!("non-finite tension of cable {}", c + 1)));
                    break;
                }
                for (c, &tc) in tensions.iter().enumerate() {
                    t_min = t_min.min(tc);
                    t_max = t_max.max(tc);
                    if tc <= 0.0 {
                        slack = true;
                        if first_slack.is_none() {
                            first_slack = Some((t, c + 1));
                        }
                    }
                }
                slack_samples += usize::from(slack);
            }
            Err(e) => {
                diverged = Some((t, e.to_string()));
                break;
            }
        }
        done = j + 1;
        // RK4 over the period, u and w held.
        let mut step = || -> Result<(), FleetError> {
            for _ in 0..substeps.max(1) {
                fleet.dynamics(&x, &u, &w, &mut work, &mut k1)?;
                for i in 0..nx {
                    tmp[i] = x[i] + 0.5 * h * k1[i];
                }
                fleet.dynamics(&tmp, &u, &w, &mut work, &mut k2)?;
                for i in 0..nx {
                    tmp[i] = x[i] + 0.5 * h * k2[i];
                }
                fleet.dynamics(&tmp, &u, &w, &mut work, &mut k3)?;
                for i in 0..nx {
                    tmp[i] = x[i] + h * k3[i];
                }
                fleet.dynamics(&tmp, &u, &w, &mut work, &mut k4)?;
                for i in 0..nx {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
            }
            Ok(())
        };
        if let Err(e) = step() {
            diverged = Some((t + dt, e.to_string()));
            break;
        }
    }
    // The state after the last period is checked as the two-drone loop checks it.
    if diverged.is_none() && done == realization.samples {
        let t = done as f64 * dt;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            diverged = Some((t, format!("non-finite state {}", lay.state_names()[i])));
        }
    }
    // No sample: every metric is undefined (NaN), not zero.
    let m = if done == 0 { f64::NAN } else { done as f64 };
    Ok(FleetRun {
        drones: n,
        samples: done,
        completed: diverged.is_none(),
        pos_rmse_m: (s_pos / m).sqrt(),
        swing_rmse_deg: (s_swing / (m * 2.0 * n as f64)).sqrt(),
        effort: (s_eff / m).sqrt(),
        effort_delta: (s_effd / m).sqrt(),
        formation_rmse_m: (s_form / (m * (n - 1) as f64)).sqrt(),
        min_tension_n: t_min,
        max_tension_n: t_max,
        first_slack,
        slack_samples,
        diverged,
        leader_path,
        reference_path,
    })
}

/// Why a scenario could not be run with N drones.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetRunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] crate::error::ScenarioError),
    /// The N-drone design failed.
    #[error(transparent)]
    Design(#[from] crate::fleet_design::FleetDesignError),
    /// The model refused the run's data.
    #[error("N-drone model: {0}")]
    Model(#[from] FleetError),
    /// The scenario uses something the N-drone runs do not support yet.
    #[error("scenario {scenario}: {what} is not supported with N drones yet")]
    Unsupported {
        /// The scenario's name.
        scenario: String,
        /// What (e.g. `controller.reference_preview`).
        what: &'static str,
    },
}

/// A scenario with N drones and given coalitions: its design, and the closed loops of the rolling
/// Nash (or coalition) controller and of the LQR.
#[derive(Clone, Debug)]
pub struct FleetScenarioRuns {
    /// The design (gains, trim, model).
    pub design: crate::fleet_design::FleetGains,
    /// The rolling Nash run (first-stage gain; coalitions as designed).
    pub nash: FleetRun,
    /// The LQR run, when asked for.
    pub lqr: Option<FleetRun>,
}

/// Runs `scenario` with `drones` drones in a regular formation built from its design parameters
/// and `coalitions` (1-based drone lists; empty: every drone alone, the Nash game): its leader
/// reference, start and disturbance, its alpha_F, beta, f_s and horizon; rho_w1 for Drone 1 and
/// rho_w2 for every follower. The LQR is run too when `with_lqr` (whatever `controller.kind` says), the rolling
/// Nash one with its first-stage gain whatever `controller.mode` says (the same controls for this
/// time-invariant game). A plant that differs from the design model and reference preview are
/// refused ([`FleetRunError::Unsupported`]) rather than ignored.
///
/// # Errors
/// [`FleetRunError`], naming the step.
pub fn run_scenario_with_drones(
    scenario: &crate::config::Scenario,
    drones: usize,
    coalitions: &[Vec<usize>],
    with_lqr: bool,
) -> Result<FleetScenarioRuns, FleetRunError> {
    use crate::fleet_design::{FleetDesignSpec, fleet_gains};
    let prepared = scenario.prepare()?;
    let unsupported = |what| FleetRunError::Unsupported {
        scenario: scenario.name.clone(),
        what,
    };
    // The N-drone plant is built from the design parameters: refuse what would be ignored.
    if prepared.plant_model.params() != prepared.design_model.params() {
        return Err(unsupported("a plant that differs from the design model"));
    }
    if scenario.controller.reference_preview {
        return Err(unsupported("controller.reference_preview"));
    }
    let params = prepared.design_model.params().clone();
    let fp = rollnash_model::FleetParams::regular(drones, &params);
    let c = &scenario.controller;
    let mut rho_w = vec![c.rho_w2; drones];
    if let Some(r) = rho_w.first_mut() {
        *r = c.rho_w1;
    }
    let spec = FleetDesignSpec {
        alpha_f_deg: scenario.alpha_f_deg,
        beta_deg: scenario.beta_deg,
        horizon: c.horizon_steps,
        rho_w,
        coalitions: coalitions.to_vec(),
    };
    let design = fleet_gains(&fp, &spec)?;
    let substeps = crate::sim::SimOptions::default().substeps;
    let run = |gain: &DMatrix<f64>| {
        run_fleet(
            &design.fleet,
            &design.trim,
            gain,
            &prepared.realization,
            substeps,
        )
    };
    let nash = run(&design.nash_drone_order)?;
    let lqr = if with_lqr {
        Some(run(&design.lqr)?)
    } else {
        None
    };
    Ok(FleetScenarioRuns { design, nash, lqr })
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
            r.players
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
        };
        let mut flags = Vec::new();
        if let Some((t, c)) = r.run.first_slack {
            flags.push(format!(
                "slack: cable {c} first at t = {t:.2} s, {} samples",
                r.run.slack_samples
            ));
        }
        if let Some((t, why)) = &r.run.diverged {
            flags.push(format!("diverged at t = {t:.2} s: {why}"));
        }
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.4} | {:.3} | {:.4} | {:.3} | {:.4} | {:.3} | {} |",
            r.scenario,
            r.drones,
            r.controller,
            players,
            r.run.pos_rmse_m,
            r.run.swing_rmse_deg,
            r.run.formation_rmse_m,
            r.run.effort,
            r.run.effort_delta,
            r.run.min_tension_n,
            if flags.is_empty() {
                "ok".to_string()
            } else {
                flags.join("; ")
            }
        );
    }
    s
}
