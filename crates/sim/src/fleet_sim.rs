//! The closed loop of N drones on the nonlinear N-drone model (docs/multi-drone.md).
//!
//! The controller is a [`FleetControl`]: a fixed linear state feedback `u = u_eq - K (x - x_ref)`
//! (the LQR, or the rolling Nash first-stage gain in `cached` mode, which for this time-invariant
//! game gives the controls of `resolve` to round-off), or the rolling Nash controller itself
//! (`rollnash_rhc::RollingNash`), which solves the game at every sample in `resolve` mode and reads
//! the reference over its horizon with reference preview. The plant is integrated by RK4 with
//! sub-steps, the input and the disturbance held over each period.
//!
//! The run follows a scenario's [`LeaderSamples`]: Drone 1's reference and start position and the
//! disturbance; every other state's reference is the design trim, and the start state is the
//! plant's trim with Drone 1 at its start position, at rest.
//!
//! Metrics (docs/conventions.md, section 14), as the one [`Metrics`] type of the workspace:
//! `pos_rmse_m` of Drone 1; `swing_rmse_deg` over all 2N cable angles; `formation_rmse_m` over
//! every follower's position relative to Drone 1; `effort`, `effort_delta` over the whole input
//! vector; tensions from each drone's own equation, with the first slack cable and its time in the
//! flags. A run that diverges, or whose controller fails, stops and is flagged.

use crate::constraints::{Constraints, ConstraintsReport};
use crate::fleet_design::FleetGains;
use crate::fleet_schedule::{FleetSchedule, LtvLqr, LtvNash};
use crate::metrics::Metrics;
use crate::realize::LeaderSamples;
use crate::sim::SolveTimeStats;
use crate::trajectory::{EventFlag, Flags, SlackFlag};
use faer::Mat;
use nalgebra::DMatrix;
use rollnash_linearize::FleetTrim;
use rollnash_model::integrate::Rk4Scratch;
use rollnash_model::{Fleet, FleetError, Model, Plant, two_drone_params};
use rollnash_rhc::{RhcError, RollingNash};
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;

/// The controller of an N-drone closed loop.
#[derive(Debug)]
pub enum FleetControl {
    /// `u = u_eq - gain (x - x_ref)`, gain (4N) x n in drone order.
    Feedback {
        /// The gain.
        gain: DMatrix<f64>,
    },
    /// The rolling Nash controller of a (coalition) game; its inputs are in the game's player
    /// order and are scattered back to drone order.
    Rolling {
        /// The controller (solved at least once).
        nash: Box<RollingNash>,
        /// `rows[r]` is the drone-order input of the game's input r.
        rows: Vec<usize>,
    },
    /// `frozen`: at each sample the time-invariant gain and trim of the current scheduled point
    /// (`crate::fleet_schedule`).
    Frozen {
        /// The scheduled designs.
        schedule: Arc<FleetSchedule>,
        /// The LQR gain (true) or the rolling Nash first-stage gain (false).
        lqr: bool,
    },
    /// `ltv`: the rolling Nash controller over the scheduled models of the horizon.
    Ltv(Box<LtvNash>),
    /// `ltv` with the LQR: the time-varying finite-horizon LQR over the scheduled models.
    LtvLqr(Box<LtvLqr>),
}

impl FleetControl {
    /// The rolling Nash controller of `design`'s game with `settings` (mode, preview).
    ///
    /// # Errors
    /// [`RhcError`] when the game has no Nash solution.
    pub fn rolling(
        design: &FleetGains,
        settings: rollnash_rhc::RhcSettings,
    ) -> Result<Self, RhcError> {
        // RollingNash adds u_eq in the game's input order (players by smallest drone, each
        // coalition's drones in drone order), which differs from drone order for a coalition
        // such as {1, 3}.
        let u_eq: Vec<f64> = design
            .game_input_rows
            .iter()
            .map(|&d| design.trim.u.get(d).copied().unwrap_or(f64::NAN))
            .collect();
        let nash = RollingNash::new(design.game.clone(), &u_eq, settings)?;
        Ok(FleetControl::Rolling {
            nash: Box::new(nash),
            rows: design.game_input_rows.clone(),
        })
    }

    /// Horizon of the reference window the controller reads (1 for a fixed gain and without
    /// preview).
    fn window(&self) -> usize {
        match self {
            FleetControl::Feedback { .. }
            | FleetControl::Frozen { .. }
            | FleetControl::Ltv(_)
            | FleetControl::LtvLqr(_) => 1,
            FleetControl::Rolling { nash, .. } => {
                if nash.settings().reference_preview {
                    nash.horizon() + 1
                } else {
                    1
                }
            }
        }
    }
}

/// The recorded samples of an N-drone run, one row per control sample j (t = j / f_s); every
/// per-sample vector is stored row after row in one buffer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FleetTrajectory {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// Drones N.
    pub drones: usize,
    /// States x[j] (n = 6 + 10N each).
    pub x: Vec<f64>,
    /// Inputs u[j] (4N each, drone order, trim included).
    pub u: Vec<f64>,
    /// Disturbances w[j].
    pub w: Vec<[f64; 3]>,
    /// References x_ref[j] (n each).
    pub x_ref: Vec<f64>,
    /// Cable tensions T_1..T_N at (x[j], u[j], w[j]) (N each).
    pub tension: Vec<f64>,
    /// Payload, then Drone 1..N positions at x[j] (N + 1 each, plant geometry, ground frame).
    pub bodies: Vec<[f64; 3]>,
    /// Wall time of each control call (s); statistics only.
    pub solve_s: Vec<f64>,
    /// With sensors: the measured (or estimated) state the links carry (n each); else empty.
    pub estimate: Vec<f64>,
    /// With actuator limits: the commanded inputs before the limits (4N each); else empty (the
    /// plant's inputs are `u`).
    pub command: Vec<f64>,
    /// With wind: the air velocity held over the sample (m/s, ground frame); else empty.
    pub air: Vec<[f64; 3]>,
    /// With wind: the drag at x[j] on the payload, then on Drone 1..N (N + 1 each, N, ground
    /// frame); else empty.
    pub drag: Vec<[f64; 3]>,
}

impl FleetTrajectory {
    fn reserve(&mut self, samples: usize, n: usize) {
        let (nx, nu) = (6 + 10 * n, 4 * n);
        self.x.reserve(samples * nx);
        self.u.reserve(samples * nu);
        self.w.reserve(samples);
        self.x_ref.reserve(samples * nx);
        self.tension.reserve(samples * n);
        self.bodies.reserve(samples * (n + 1));
        self.solve_s.reserve(samples);
    }

    /// Number of recorded samples.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    /// True when no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// Time of sample j (s), j / f_s.
    pub fn time(&self, j: usize) -> f64 {
        j as f64 / self.f_s
    }
}

/// How an N-drone run ended, and what it measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetRun {
    /// Drones N.
    pub drones: usize,
    /// The metrics of the conventions for N drones, and the flags.
    #[serde(flatten)]
    pub metrics: Metrics,
    /// Wall-time statistics of the control calls (not deterministic).
    pub solve_time: SolveTimeStats,
    /// What the practical constraints measured (None without constraints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constraints: Option<ConstraintsReport>,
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

/// The reference states x_ref[j], j = 0..M-1+N, as columns: the design trim with Drone 1's
/// position and velocity replaced by the leader's.
/// With a scheduled formation (`leader.formation`), the states past Drone 1's are the turned
/// formation's at each sample instead.
fn reference_columns(trim: &FleetTrim, leader: &LeaderSamples) -> Mat<f64> {
    let nx = trim.x.len();
    Mat::from_fn(nx, leader.refs.len(), |i, j| {
        let r = &leader.refs[j];
        match i {
            0 | 2 | 4 => r.position_m[i / 2],
            1 | 3 | 5 => r.velocity_m_s[i / 2],
            _ => match &leader.formation {
                Some(f) => f.x[f.point_at(j)][i],
                None => trim.x[i],
            },
        }
    })
}

/// The per-sample state of an adaptive controller: its scheduled point and horizon at sample j.
fn advance(control: &mut FleetControl, j: usize) -> Result<(), String> {
    match control {
        FleetControl::Ltv(l) => l.advance(j).map_err(|e| e.to_string()),
        FleetControl::LtvLqr(l) => l.advance(j).map_err(|e| e.to_string()),
        _ => Ok(()),
    }
}

/// The control law at sample j from the state `x` the controller sees, into `u` (drone order,
/// trim included). Pure in `x` once [`advance`] has run for j, so that every drone of a
/// distributed execution can evaluate it on its own information.
fn control_law(
    control: &mut FleetControl,
    j: usize,
    x: &[f64],
    x_ref: &[f64],
    base: &FleetTrim,
    trim: &FleetTrim,
    refs: &Mat<f64>,
    window: usize,
    u_game: &mut [f64],
    u: &mut [f64],
) -> Result<(), String> {
    let (nu, nx) = (u.len(), x.len());
    match control {
        FleetControl::Feedback { gain } => {
            for r in 0..nu {
                let mut acc = 0.0;
                for c in 0..nx {
                    acc += gain[(r, c)] * (x[c] - x_ref[c]);
                }
                u[r] = trim.u[r] - acc;
            }
        }
        FleetControl::Rolling { nash, rows } => {
            let k = window.min(refs.ncols() - j);
            nash.control(x, refs.subcols(j, k), u_game)
                .map_err(|e| e.to_string())?;
            for (r, &d) in rows.iter().enumerate() {
                u[d] = u_game[r];
            }
        }
        FleetControl::Frozen { schedule, lqr } => {
            let d = &schedule.designs[schedule.point_at(j)];
            let gain = if *lqr { &d.lqr } else { &d.nash_drone_order };
            for r in 0..nu {
                let mut acc = 0.0;
                for c in 0..nx {
                    acc += gain[(r, c)] * (x[c] - x_ref[c]);
                }
                u[r] = d.trim.u[r] - acc;
            }
        }
        FleetControl::Ltv(l) => {
            for i in 0..nx {
                l.x_delta[i] = x[i] - x_ref[i];
            }
            l.solver
                .first_stage_input(&l.x_delta, &mut l.du)
                .map_err(|e| e.to_string())?;
            for (r, &d) in l.rows.iter().enumerate() {
                u[d] = base.u[d] + l.du[r];
            }
        }
        FleetControl::LtvLqr(l) => {
            for i in 0..nx {
                l.x_delta[i] = x[i] - x_ref[i];
            }
            l.first_input().map_err(|e| e.to_string())?;
            for r in 0..nu {
                u[r] = base.u[r] + l.du[r];
            }
        }
    }
    Ok(())
}

/// Runs the closed loop of the `plant` started at its trim `plant_trim` (Drone 1 moved to the
/// leader's start, at rest) with `control` designed at `design`, over `leader`'s samples, with
/// `substeps` RK4 steps per period. When `trajectory` is given, every sample is recorded into it
/// (cleared first).
///
/// Allocation-free per sample: every buffer is sized before the loop.
///
/// # Errors
/// [`FleetError::Length`] when the plant, the design, the gain and the trims disagree in size;
/// a model or controller failure during the run ends it with a flag instead.
pub fn run_fleet(
    plant: &Fleet,
    plant_trim: &FleetTrim,
    design: &FleetGains,
    control: &mut FleetControl,
    leader: &LeaderSamples,
    substeps: usize,
    trajectory: Option<&mut FleetTrajectory>,
) -> Result<FleetRun, FleetError> {
    run_fleet_with(
        plant, plant_trim, design, control, leader, substeps, None, trajectory,
    )
}

/// [`run_fleet`] with the practical constraints of `constraints` between the plant and the
/// controller (`crate::constraints`; None, or [`Constraints::none`], runs exactly as
/// [`run_fleet`]).
///
/// The plant is integrated in closed form ([`rollnash_model::Model`]) when `plant` is exactly
/// the two-drone model ([`two_drone_params`]: two drones at azimuths 0 and 180 deg on equal
/// cables) and the run has no wind (the closed form has no air drag); otherwise by the N-drone
/// model itself. Both run the one loop of [`run_plant`].
///
/// # Errors
/// As [`run_fleet`].
pub fn run_fleet_with(
    plant: &Fleet,
    plant_trim: &FleetTrim,
    design: &FleetGains,
    control: &mut FleetControl,
    leader: &LeaderSamples,
    substeps: usize,
    constraints: Option<&mut Constraints>,
    trajectory: Option<&mut FleetTrajectory>,
) -> Result<FleetRun, FleetError> {
    let windy = constraints.as_deref().is_some_and(|c| c.wind.is_some());
    let closed_form = two_drone_params(plant.params())
        .filter(|_| !windy)
        .and_then(|p| Model::new(p, plant.alpha_f()).ok());
    match closed_form {
        Some(model) => run_plant(
            &model,
            plant_trim,
            design,
            control,
            leader,
            substeps,
            constraints,
            trajectory,
        ),
        None => run_plant(
            plant,
            plant_trim,
            design,
            control,
            leader,
            substeps,
            constraints,
            trajectory,
        ),
    }
}

/// The closed loop on any [`Plant`] (module docs; [`run_fleet_with`] picks the plant model).
///
/// # Errors
/// As [`run_fleet`].
pub fn run_plant<P: Plant>(
    plant: &P,
    plant_trim: &FleetTrim,
    design: &FleetGains,
    control: &mut FleetControl,
    leader: &LeaderSamples,
    substeps: usize,
    constraints: Option<&mut Constraints>,
    mut trajectory: Option<&mut FleetTrajectory>,
) -> Result<FleetRun, FleetError> {
    let mut constraints = constraints.filter(|c| !c.is_none());
    let lay = plant.layout();
    let (n, nx, nu) = (lay.drones(), lay.nx(), lay.nu());
    let trim = &design.trim;
    let mut sizes = vec![
        ("design drones", n, design.fleet.layout().drones()),
        ("design trim x", nx, trim.x.len()),
        ("design trim u", nu, trim.u.len()),
        ("plant trim x", nx, plant_trim.x.len()),
    ];
    match control {
        FleetControl::Feedback { gain } => {
            sizes.push(("gain rows", nu, gain.nrows()));
            sizes.push(("gain columns", nx, gain.ncols()));
        }
        FleetControl::Rolling { nash, rows } => {
            sizes.push(("controller state", nx, nash.state_dim()));
            sizes.push(("controller input", nu, nash.input_dim()));
            sizes.push(("controller input order", nu, rows.len()));
        }
        FleetControl::Frozen { schedule, .. } => {
            for d in &schedule.designs {
                sizes.push(("scheduled design drones", n, d.fleet.layout().drones()));
            }
        }
        FleetControl::LtvLqr(l) => {
            sizes.push(("controller state", nx, l.x_delta.len()));
            sizes.push(("controller input", nu, l.du.len()));
            for d in &l.schedule.designs {
                sizes.push(("scheduled design drones", n, d.fleet.layout().drones()));
            }
        }
        FleetControl::Ltv(l) => {
            sizes.push(("controller state", nx, l.solver.game().state_dim()));
            sizes.push(("controller input order", nu, l.rows.len()));
            for d in &l.schedule.designs {
                sizes.push(("scheduled design drones", n, d.fleet.layout().drones()));
            }
        }
    }
    if let Some(f) = &leader.formation {
        if f.point.is_empty() || f.x.is_empty() {
            return Err(FleetError::Length {
                what: "formation reference samples",
                expected: leader.refs.len(),
                found: f.point.len(),
            });
        }
        for (x, o) in f.x.iter().zip(&f.offsets) {
            sizes.push(("formation reference state", nx, x.len()));
            sizes.push(("formation reference drones", n, o.len()));
        }
        if let Some(&p) = f
            .point
            .iter()
            .find(|&&p| p >= f.x.len() || p >= f.offsets.len())
        {
            sizes.push(("formation reference point", f.x.len(), p));
        }
    }
    let scheduled = match &*control {
        FleetControl::Frozen { schedule, .. } => Some(schedule),
        FleetControl::Ltv(l) => Some(&l.schedule),
        FleetControl::LtvLqr(l) => Some(&l.schedule),
        _ => None,
    };
    if let Some(sch) = scheduled {
        if sch.point.is_empty() || sch.designs.is_empty() {
            return Err(FleetError::Length {
                what: "scheduled design samples",
                expected: leader.refs.len(),
                found: sch.point.len(),
            });
        }
        if let Some(&p) = sch.point.iter().find(|&&p| p >= sch.designs.len()) {
            sizes.push(("scheduled design point", sch.designs.len(), p));
        }
        for d in &sch.designs {
            sizes.push(("scheduled trim x", nx, d.trim.x.len()));
            sizes.push(("scheduled trim u", nu, d.trim.u.len()));
        }
    }
    for (what, expected, found) in sizes {
        if expected != found {
            return Err(FleetError::Length {
                what,
                expected,
                found,
            });
        }
    }
    let rows_of: Option<&Vec<usize>> = match &*control {
        FleetControl::Rolling { rows, .. } => Some(rows),
        FleetControl::Ltv(l) => Some(&l.rows),
        _ => None,
    };
    if let Some(rows) = rows_of
        && let Some(&found) = rows.iter().find(|&&r| r >= nu)
    {
        return Err(FleetError::Length {
            what: "controller input order entry",
            expected: nu,
            found,
        });
    }
    let samples = leader.samples.min(leader.w.len()).min(leader.refs.len());
    // The followers' positions relative to Drone 1 at the design trim.
    let q_trim: Vec<f64> = (0..lay.nq()).map(|i| trim.x[2 * i]).collect();
    let trim_pos = design.fleet.positions(&q_trim)?;
    let offsets: Vec<[f64; 3]> = trim_pos
        .drones
        .iter()
        .map(|d| std::array::from_fn(|i| d[i] - trim_pos.drones[0][i]))
        .collect();
    let refs = reference_columns(trim, leader);
    let window = control.window();
    // The scheduled designs an adaptive controller follows (an Arc clone, not a copy).
    let schedule: Option<Arc<FleetSchedule>> = match control {
        FleetControl::Frozen { schedule, .. } => Some(schedule.clone()),
        FleetControl::Ltv(l) => Some(l.schedule.clone()),
        FleetControl::LtvLqr(l) => Some(l.schedule.clone()),
        _ => None,
    };
    // The plant's payload may change along the run (a schedule): a copy of its own.
    let mut plant = plant.clone();
    let plant_payload = leader.plant_payload_kg.as_deref();
    let mut x = plant_trim.x.clone();
    for i in 0..3 {
        x[2 * i] = leader.start_m[i];
        x[2 * i + 1] = 0.0;
    }
    let mut x_ref = trim.x.clone();
    let mut u = vec![0.0; nu];
    let mut u_game = vec![0.0; nu];
    let mut rk4_scratch = Rk4Scratch::new(nx);
    let mut work = plant.workspace();
    let dt = 1.0 / leader.f_s;
    let mut q = vec![0.0; lay.nq()];
    let mut tensions = vec![0.0; n];
    let mut drone_pos = vec![[0.0; 3]; n];
    let (mut s_pos, mut s_swing, mut s_eff, mut s_effd, mut s_form) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut t_min, mut t_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut flags = Flags::default();
    let mut slack: Option<SlackFlag> = None;
    let mut done = 0;
    let mut leader_path = Vec::with_capacity(samples);
    let mut reference_path = Vec::with_capacity(samples);
    let mut solve_s = Vec::with_capacity(samples);
    if let Some(t) = trajectory.as_deref_mut() {
        *t = FleetTrajectory {
            f_s: leader.f_s,
            drones: n,
            ..std::mem::take(t)
        };
        t.x.clear();
        t.u.clear();
        t.w.clear();
        t.x_ref.clear();
        t.tension.clear();
        t.bodies.clear();
        t.solve_s.clear();
        t.estimate.clear();
        t.command.clear();
        t.air.clear();
        t.drag.clear();
        t.reserve(samples, n);
        if let Some(c) = constraints.as_deref() {
            if c.sensors.is_some() {
                t.estimate.reserve(samples * nx);
            }
            if c.saturation.is_some() {
                t.command.reserve(samples * nu);
            }
            if c.wind.is_some() {
                t.air.reserve(samples);
                t.drag.reserve(samples * (n + 1));
            }
        }
    }
    let event = |t_s: f64, sample: usize, reason: String| {
        Some(EventFlag {
            t_s,
            sample,
            reason,
        })
    };
    for j in 0..samples {
        let t = j as f64 / leader.f_s;
        // The trim the controller regulates to at this sample: its scheduled point's, or the design's.
        let base = schedule
            .as_ref()
            .map_or(trim, |s| &s.designs[s.point_at(j)].trim);
        // The formation a turning schedule asks for replaces the controller's own trim there.
        let formation_point = leader.formation.as_ref().map(|f| (f, f.point_at(j)));
        let ref_x = formation_point.map_or(&base.x, |(f, p)| &f.x[p]);
        let ref_offsets = formation_point.map_or(&offsets, |(f, p)| &f.offsets[p]);
        for (i, v) in x_ref.iter_mut().enumerate() {
            *v = if i < 6 { refs[(i, j)] } else { ref_x[i] };
        }
        if let Some(m) = plant_payload.and_then(|m| m.get(j))
            && plant.payload_mass() != *m
            && let Err(e) = plant.set_payload_mass(*m)
        {
            flags.diverged = event(t, j, format!("plant payload mass: {e}"));
            break;
        }
        let w = leader.w[j];
        // Divergence checks on the measured state.
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            flags.diverged = event(t, j, format!("non-finite state {}", lay.state_names()[i]));
            break;
        }
        if let Some(reason) = crate::sim::position_beyond_range([x[0], x[2], x[4]]) {
            flags.diverged = event(t, j, reason);
            break;
        }
        let e: [f64; 3] = std::array::from_fn(|i| x[2 * i] - x_ref[2 * i]);
        let e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if e2.sqrt() > MAX_POSITION_ERROR_M {
            flags.diverged = event(
                t,
                j,
                format!(
                    "Drone 1 {} m from its reference",
                    crate::sim::fmt_fixed(e2.sqrt(), 1)
                ),
            );
            break;
        }
        if let Some(c) = (3..lay.nq())
            .find(|&c| (x[2 * c] - x_ref[2 * c]).abs().to_degrees() > MAX_ANGLE_ERROR_DEG)
        {
            flags.diverged = event(
                t,
                j,
                format!("{} beyond {MAX_ANGLE_ERROR_DEG} deg", lay.coord_names()[c]),
            );
            break;
        }
        // Control: the stateful part once per sample, then the law on what each controller sees.
        let start = Instant::now();
        if let Err(e) = advance(control, j) {
            flags.controller_error = event(t, j, e);
            break;
        }
        let mut law = |x_in: &[f64], out: &mut [f64]| {
            control_law(
                control,
                j,
                x_in,
                &x_ref,
                base,
                trim,
                &refs,
                window,
                &mut u_game,
                out,
            )
        };
        let decided = match constraints.as_deref_mut() {
            None => law(&x, &mut u),
            Some(c) => c.decide(&x, &mut law, &mut u),
        };
        if let Err(e) = decided {
            flags.controller_error = event(t, j, e);
            break;
        }
        let elapsed = start.elapsed().as_secs_f64();
        solve_s.push(elapsed);
        // Metrics at x[j], u[j].
        leader_path.push([x[0], x[2]]);
        reference_path.push([x_ref[0], x_ref[2]]);
        s_pos += e2;
        for jj in 0..n {
            let c = lay.cable(jj);
            for a in [c, c + 1] {
                // Against the reference's cable angles: the design trim's, or the turned formation's.
                let d = (x[2 * a] - x_ref[2 * a]).to_degrees();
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
        let payload = match plant.positions(&q, &mut drone_pos) {
            Ok(p) => p,
            Err(e) => {
                flags.diverged = event(t, j, format!("body positions: {e}"));
                break;
            }
        };
        for jj in 1..n {
            for i in 0..3 {
                let d = drone_pos[jj][i] - drone_pos[0][i] - ref_offsets[jj][i];
                s_form += d * d;
            }
        }
        // Wind: sample j's air on the workspace; the model adds the drag at every evaluation's own
        // state (the tensions at x[j] here, every RK4 stage below).
        if let Some(wl) = constraints.as_deref().and_then(|c| c.wind.as_ref())
            && let Err(e) = wl.set(&plant, j, &mut work)
        {
            flags.diverged = event(t, j, format!("wind: {e}"));
            break;
        }
        if let Err(e) = plant.cable_tensions(&x, &u, &w, &mut work, &mut tensions) {
            flags.diverged = event(t, j, format!("cable tensions: {e}"));
            break;
        }
        if let Some(c) = tensions.iter().position(|v| !v.is_finite()) {
            flags.diverged = event(t, j, format!("non-finite tension of cable {}", c + 1));
            break;
        }
        let mut first_slack_cable = None;
        for (c, &tc) in tensions.iter().enumerate() {
            t_min = t_min.min(tc);
            t_max = t_max.max(tc);
            if tc <= 0.0 && first_slack_cable.is_none() {
                first_slack_cable = Some(c + 1);
            }
        }
        if let Some(cable) = first_slack_cable {
            match &mut slack {
                Some(s) => s.count += 1,
                None => {
                    slack = Some(SlackFlag {
                        first_t_s: t,
                        first_sample: j,
                        first_cable: cable,
                        count: 1,
                    })
                }
            }
        }
        if let Some(tr) = trajectory.as_deref_mut() {
            tr.x.extend_from_slice(&x);
            tr.u.extend_from_slice(&u);
            tr.w.push(w);
            tr.x_ref.extend_from_slice(&x_ref);
            tr.tension.extend_from_slice(&tensions);
            tr.bodies.push(payload);
            tr.bodies.extend_from_slice(&drone_pos);
            tr.solve_s.push(elapsed);
            if let Some(wl) = constraints.as_deref_mut().and_then(|c| c.wind.as_mut()) {
                wl.record(P::drag(&work));
            }
            if let Some(c) = constraints.as_deref() {
                if let Some(wl) = &c.wind {
                    tr.air.push(wl.air.get(j).copied().unwrap_or([f64::NAN; 3]));
                    tr.drag.push(wl.payload);
                    tr.drag.extend_from_slice(&wl.drones);
                }
                if c.sensors.is_some() {
                    tr.estimate.extend_from_slice(c.estimate());
                }
                if c.saturation.is_some() {
                    tr.command.extend_from_slice(c.commanded());
                }
            }
        }
        done = j + 1;
        // RK4 over the period, u and w held.
        let step = plant.rk4(&mut x, &u, &w, dt, substeps, &mut work, &mut rk4_scratch);
        if let Err(e) = step {
            flags.diverged = event((j + 1) as f64 / leader.f_s, j + 1, e.to_string());
            break;
        }
    }
    // The state after the last period is checked as the two-drone loop checks it.
    if flags.diverged.is_none() && flags.controller_error.is_none() && done == leader.samples {
        let t = done as f64 / leader.f_s;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            flags.diverged = event(
                t,
                done,
                format!("non-finite state {}", lay.state_names()[i]),
            );
        }
    }
    flags.completed =
        done == leader.samples && flags.diverged.is_none() && flags.controller_error.is_none();
    flags.samples = done;
    flags.slack = slack;
    // No sample: every metric is undefined (NaN), not zero.
    let m = if done == 0 { f64::NAN } else { done as f64 };
    let (t_min, t_max) = if done == 0 {
        (f64::NAN, f64::NAN)
    } else {
        (t_min, t_max)
    };
    Ok(FleetRun {
        drones: n,
        metrics: Metrics {
            pos_rmse_m: (s_pos / m).sqrt(),
            swing_rmse_deg: (s_swing / (m * 2.0 * n as f64)).sqrt(),
            effort: (s_eff / m).sqrt(),
            effort_delta: (s_effd / m).sqrt(),
            formation_rmse_m: (s_form / (m * (n - 1) as f64)).sqrt(),
            min_tension_n: t_min,
            max_tension_n: t_max,
            flags,
        },
        solve_time: SolveTimeStats::from_times(&solve_s, dt),
        constraints: constraints.as_deref().map(Constraints::report),
        leader_path,
        reference_path,
    })
}
