//! The one closed loop of the workspace (docs/multi-drone.md): every run, of any number of
//! drones, with or without practical constraints, schedules and adaptation, steps through
//! `run_loop` on a [`Plant`]: the N-drone model, or the closed-form two-drone model where it
//! applies ([`run_fleet_with`]).
//!
//! The controller is a [`FleetControl`]: a fixed linear state feedback `u = u_eq - K (x - x_ref)`
//! (the LQR, or the rolling Nash first-stage gain in `cached` mode, which for this time-invariant
//! game gives the controls of `resolve` to round-off), the rolling Nash controller itself
//! (`rollnash_rhc::RollingNash`), which solves the game at every sample in `resolve` mode and reads
//! the reference over its horizon with reference preview, or a scheduled controller; or a two-drone
//! [`crate::controller::Controller`] ([`crate::sim::simulate`]). The plant is integrated by RK4
//! with sub-steps, the input and the disturbance held over each period.
//!
//! An N-drone run follows a scenario's [`LeaderSamples`]: Drone 1's reference and start position
//! and the disturbance; every other state's reference is the design trim (or the scheduled point's,
//! or a scheduled formation's), and the start state is the plant's trim with Drone 1 at its start
//! position, at rest.
//!
//! Checks and flags (the bounds of [`SimOptions`]): every state x[j], j = 0..M, is checked before
//! it is used (x[0] as the start state, x[M] after the last period) for non-finite values, Drone 1
//! beyond its bound from the reference and any angle beyond its bound; a failing model evaluation,
//! a controller error or a non-finite input stop the run; a slack cable is flagged with its first
//! time and the run goes on.
//!
//! Metrics (docs/conventions.md, section 14), as the one [`Metrics`] type of the workspace, from
//! the one implementation of their sums (`crate::metrics`): `pos_rmse_m` of Drone 1;
//! `swing_rmse_deg` over all 2N cable angles; `formation_rmse_m` over every follower's position
//! relative to Drone 1; `effort`, `effort_delta` over the whole input vector; tensions from each
//! drone's own equation, with the first slack cable and its time in the flags.

use crate::constraints::{Constraints, ConstraintsReport};
use crate::fleet_design::FleetGains;
use crate::fleet_schedule::{FleetSchedule, LtvLqr, LtvNash};
use crate::metrics::{MetricSums, Metrics, Sample};
use crate::realize::{FormationReference, LeaderSamples};
pub use crate::trajectory::Trajectory;
use crate::trajectory::{EventFlag, Flags, SlackFlag};
use faer::MatRef;
use nalgebra::DMatrix;
use rollnash_linearize::FleetTrim;
use rollnash_model::integrate::Rk4Scratch;
use rollnash_model::{Fleet, FleetError, FleetLayout, Model, Plant, fmt_num, two_drone_params};
use rollnash_rhc::{RhcError, RollingNash};
use serde::{Deserialize, Serialize};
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

/// Closed-loop settings (the defaults are the conventions' and the documented divergence bounds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimOptions {
    /// RK4 sub-steps per control period (default 20, i.e. 1 kHz at f_s = 50 Hz).
    pub substeps: usize,
    /// Divergence bound on |xi_Q1 - r| (m, default 10).
    pub max_position_error_m: f64,
    /// Divergence bound on each angle's deviation from its reference value (deg, default 80; the ZYX
    /// Euler angles are singular at theta = 90 deg and alpha_i at beta_i = 90 deg).
    pub max_angle_error_deg: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            substeps: 20,
            max_position_error_m: 10.0,
            max_angle_error_deg: 80.0,
        }
    }
}

/// Wall-time statistics of the control calls against the real-time budget 1 / f_s.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveTimeStats {
    /// Number of control calls timed.
    pub count: usize,
    /// Median (s); the mean of the two middle values for an even count.
    pub median_s: f64,
    /// 99th percentile (s), nearest rank: the ceil(0.99 count)-th smallest.
    pub p99_s: f64,
    /// Maximum (s).
    pub max_s: f64,
    /// The budget, one control period 1 / f_s (s).
    pub budget_s: f64,
    /// Number of calls slower than the budget.
    pub over_budget: usize,
}

impl SolveTimeStats {
    /// Statistics of `times` (s) against `budget_s`.
    pub fn from_times(times: &[f64], budget_s: f64) -> Self {
        let n = times.len();
        if n == 0 {
            return Self {
                budget_s,
                ..Self::default()
            };
        }
        let mut s = times.to_vec();
        s.sort_unstable_by(f64::total_cmp);
        let median_s = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        Self {
            count: n,
            median_s,
            p99_s: s[rank - 1],
            max_s: s[n - 1],
            budget_s,
            over_budget: s.iter().filter(|&&t| t > budget_s).count(),
        }
    }
}

/// The largest |coordinate| (m) of Drone 1's position a run accepts. The state holds absolute
/// positions, so far from the origin double precision (relative 2.2e-16) cannot resolve the
/// formation: at 1e6 m a position is resolved to 2e-10 m, at 1e16 m not to the 1 m of a cable,
/// and a start at 1e300 m would report a perfect run of a formation that no longer exists.
pub const MAX_ABS_POSITION_M: f64 = 1e6;

/// Why Drone 1's position `p` is beyond [`MAX_ABS_POSITION_M`], or None.
fn position_beyond_range(p: [f64; 3]) -> Option<String> {
    let (axis, v) = ["x", "y", "z"]
        .into_iter()
        .zip(p)
        .find(|(_, v)| v.abs() > MAX_ABS_POSITION_M)?;
    Some(format!(
        "Drone 1's {axis} = {} m is beyond the +-{} m a run resolves (double precision loses the formation's geometry there)",
        fmt_num(v),
        fmt_num(MAX_ABS_POSITION_M)
    ))
}

/// `v` with `digits` decimals when that is short (|v| < 1e6), else as [`fmt_num`] (1e300, not
/// 300 digits).
fn fmt_fixed(v: f64, digits: usize) -> String {
    if v.is_finite() && v.abs() < 1e6 {
        format!("{v:.digits$}")
    } else {
        fmt_num(v)
    }
}

/// The reference states x_ref[j], j = 0..M-1+N, column after column (n values each): the design
/// trim with Drone 1's position and velocity replaced by the leader's. With a scheduled formation
/// (`leader.formation`), the states past Drone 1's are the turned formation's at each sample.
fn reference_columns(trim: &FleetTrim, leader: &LeaderSamples) -> Vec<f64> {
    let nx = trim.x.len();
    let mut refs = Vec::with_capacity(nx * leader.refs.len());
    for (j, r) in leader.refs.iter().enumerate() {
        refs.extend((0..nx).map(|i| match i {
            0 | 2 | 4 => r.position_m[i / 2],
            1 | 3 | 5 => r.velocity_m_s[i / 2],
            _ => match &leader.formation {
                Some(f) => f.x[f.point_at(j)][i],
                None => trim.x[i],
            },
        }));
    }
    refs
}

/// What the one closed loop runs, in the plant's state order ([`rollnash_model::FleetLayout`]):
/// the sampled scenario and the design side it regulates to. [`run_plant`] builds it from a
/// scenario's [`LeaderSamples`] and the design trim, [`crate::sim::simulate`] from a two-drone
/// [`crate::realize::Realization`].
pub(crate) struct LoopPlan<'a> {
    /// Control frequency f_s (Hz).
    pub f_s: f64,
    /// The samples M asked for (a run with fewer references or disturbances stops earlier and is
    /// not complete).
    pub samples: usize,
    /// The start state x[0] (n).
    pub x0: &'a [f64],
    /// The design trim's state: the reference of every state past Drone 1's position and velocity
    /// when the run has a schedule (n).
    pub x_trim: &'a [f64],
    /// The design trim's input u_eq: the efforts are measured about it (4N).
    pub u_trim: &'a [f64],
    /// Drone 1..N's positions relative to Drone 1 at the design trim (Drone 1's zero): the
    /// formation is measured against them.
    pub offsets: &'a [[f64; 3]],
    /// The reference states x_ref[j], j = 0..M-1+N, column after column (n values each).
    pub refs: &'a [f64],
    /// The disturbance w[j], j = 0..M-1.
    pub w: &'a [[f64; 3]],
    /// The plant's payload mass at each sample, when scheduled.
    pub plant_payload_kg: Option<&'a [f64]>,
    /// The formation a scheduled alpha_F asks for.
    pub formation: Option<&'a FormationReference>,
}

/// A controller of the one closed loop: the N-drone [`FleetControl`], or a two-drone
/// [`Controller`] ([`crate::sim::simulate`]).
pub(crate) trait LoopControl {
    /// [`FleetError::Length`] when the controller's sizes differ from the plant's (N drones,
    /// n states, `nu` inputs).
    fn check_sizes(&self, n: usize, nx: usize, nu: usize) -> Result<(), FleetError>;
    /// How many reference columns from sample j on the law reads (at least 1).
    fn window(&self) -> usize;
    /// The scheduled designs an adaptive controller follows.
    fn schedule(&self) -> Option<&Arc<FleetSchedule>>;
    /// The stateful part of sample j, once per sample (an adaptive controller's scheduled point).
    fn advance(&mut self, j: usize) -> Result<(), String>;
    /// The input at sample j from the state `x` the controller sees, into `u` (drone order, trim
    /// included); pure in `x` once [`LoopControl::advance`] has run for j, so that every drone of
    /// a distributed execution can evaluate it on its own information. `scratch` holds 4N values
    /// the law may use.
    fn law(
        &mut self,
        sample: &LawSample<'_>,
        x: &[f64],
        scratch: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), String>;
}

/// What a control law reads at one sample besides the state.
pub(crate) struct LawSample<'a> {
    /// The sample j.
    pub j: usize,
    /// The reference x_ref[j].
    pub x_ref: &'a [f64],
    /// The trim input of the scheduled point (the design's without a schedule).
    pub base_u: &'a [f64],
    /// The design trim input.
    pub trim_u: &'a [f64],
    /// The reference columns j.. of the window (n values each).
    pub window: &'a [f64],
}

/// `u = u_trim - gain (x - x_ref)`: the one fixed-gain kernel
/// ([`crate::controller::linear_law`]) on the loop's column-major gain.
fn feedback(gain: &DMatrix<f64>, u_trim: &[f64], x: &[f64], x_ref: &[f64], u: &mut [f64]) {
    let view = MatRef::from_column_major_slice(gain.as_slice(), gain.nrows(), gain.ncols());
    crate::controller::linear_law(view, u_trim, x, x_ref, u);
}

/// [`FleetError::Length`] unless `expected == found`.
fn same(what: &'static str, expected: usize, found: usize) -> Result<(), FleetError> {
    FleetError::check_length(what, expected, found)
}

impl LoopControl for FleetControl {
    fn check_sizes(&self, n: usize, nx: usize, nu: usize) -> Result<(), FleetError> {
        let scheduled = |s: &FleetSchedule| {
            for d in &s.designs {
                same("scheduled design drones", n, d.fleet.layout().drones())?;
            }
            Ok(())
        };
        match self {
            FleetControl::Feedback { gain } => {
                same("gain rows", nu, gain.nrows())?;
                same("gain columns", nx, gain.ncols())
            }
            FleetControl::Rolling { nash, rows } => {
                same("controller state", nx, nash.state_dim())?;
                same("controller input", nu, nash.input_dim())?;
                same("controller input order", nu, rows.len())
            }
            FleetControl::Frozen { schedule, .. } => scheduled(schedule),
            FleetControl::LtvLqr(l) => {
                same("controller state", nx, l.x_delta.len())?;
                same("controller input", nu, l.du.len())?;
                scheduled(&l.schedule)
            }
            FleetControl::Ltv(l) => {
                same("controller state", nx, l.solver.game().state_dim())?;
                same("controller input order", nu, l.rows.len())?;
                scheduled(&l.schedule)
            }
        }?;
        let rows: Option<&Vec<usize>> = match self {
            FleetControl::Rolling { rows, .. } => Some(rows),
            FleetControl::Ltv(l) => Some(&l.rows),
            _ => None,
        };
        match rows.and_then(|r| r.iter().find(|&&r| r >= nu)) {
            Some(&found) => Err(FleetError::Length {
                what: "controller input order entry",
                expected: nu,
                found,
            }),
            None => Ok(()),
        }
    }

    fn window(&self) -> usize {
        FleetControl::window(self)
    }

    fn schedule(&self) -> Option<&Arc<FleetSchedule>> {
        match self {
            FleetControl::Frozen { schedule, .. } => Some(schedule),
            FleetControl::Ltv(l) => Some(&l.schedule),
            FleetControl::LtvLqr(l) => Some(&l.schedule),
            _ => None,
        }
    }

    fn advance(&mut self, j: usize) -> Result<(), String> {
        match self {
            FleetControl::Ltv(l) => l.advance(j).map_err(|e| e.to_string()),
            FleetControl::LtvLqr(l) => l.advance(j).map_err(|e| e.to_string()),
            _ => Ok(()),
        }
    }

    fn law(
        &mut self,
        s: &LawSample<'_>,
        x: &[f64],
        scratch: &mut [f64],
        u: &mut [f64],
    ) -> Result<(), String> {
        let nx = x.len();
        match self {
            FleetControl::Feedback { gain } => feedback(gain, s.trim_u, x, s.x_ref, u),
            FleetControl::Rolling { nash, rows } => {
                let window = MatRef::from_column_major_slice(s.window, nx, s.window.len() / nx);
                // The game's inputs in game order, then scattered to drone order.
                nash.control(x, window, scratch)
                    .map_err(|e| e.to_string())?;
                for (r, &d) in rows.iter().enumerate() {
                    u[d] = scratch[r];
                }
            }
            FleetControl::Frozen { schedule, lqr } => {
                let d = &schedule.designs[schedule.point_at(s.j)];
                let gain = if *lqr { &d.lqr } else { &d.nash_drone_order };
                feedback(gain, &d.trim.u, x, s.x_ref, u)
            }
            FleetControl::Ltv(l) => {
                for i in 0..nx {
                    l.x_delta[i] = x[i] - s.x_ref[i];
                }
                l.solver
                    .first_stage_input(&l.x_delta, &mut l.du)
                    .map_err(|e| e.to_string())?;
                for (r, &d) in l.rows.iter().enumerate() {
                    u[d] = s.base_u[d] + l.du[r];
                }
            }
            FleetControl::LtvLqr(l) => {
                for i in 0..nx {
                    l.x_delta[i] = x[i] - s.x_ref[i];
                }
                l.first_input().map_err(|e| e.to_string())?;
                for r in 0..u.len() {
                    u[r] = s.base_u[r] + l.du[r];
                }
            }
        }
        Ok(())
    }
}

/// Runs the closed loop of the `plant` started at its trim `plant_trim` (Drone 1 moved to the
/// leader's start, at rest) with `control` designed at `design`, over `leader`'s samples, with
/// `substeps` RK4 steps per period and the divergence bounds of [`SimOptions`]. When `trajectory`
/// is given, every sample is recorded into it (cleared first).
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
    trajectory: Option<&mut Trajectory>,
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
    trajectory: Option<&mut Trajectory>,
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

/// The closed loop of a scenario's leader samples on any [`Plant`] ([`run_fleet_with`] picks the
/// plant model): the start state is `plant_trim` with Drone 1 at the leader's start, at rest; the
/// reference is `design`'s trim with Drone 1's position and velocity the leader's.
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
    trajectory: Option<&mut Trajectory>,
) -> Result<FleetRun, FleetError> {
    let lay = plant.layout();
    let (n, nx, nu) = (lay.drones(), lay.nx(), lay.nu());
    let trim = &design.trim;
    same("design drones", n, design.fleet.layout().drones())?;
    same("design trim x", nx, trim.x.len())?;
    same("design trim u", nu, trim.u.len())?;
    same("plant trim x", nx, plant_trim.x.len())?;
    // The drones' positions relative to Drone 1 at the design trim.
    let q_trim: Vec<f64> = (0..lay.nq()).map(|i| trim.x[2 * i]).collect();
    let trim_pos = design.fleet.positions(&q_trim)?;
    let offsets: Vec<[f64; 3]> = trim_pos
        .drones
        .iter()
        .map(|d| std::array::from_fn(|i| d[i] - trim_pos.drones[0][i]))
        .collect();
    let mut x0 = plant_trim.x.clone();
    for i in 0..3 {
        x0[2 * i] = leader.start_m[i];
        x0[2 * i + 1] = 0.0;
    }
    let refs = reference_columns(trim, leader);
    let plan = LoopPlan {
        f_s: leader.f_s,
        samples: leader.samples,
        x0: &x0,
        x_trim: &trim.x,
        u_trim: &trim.u,
        offsets: &offsets,
        refs: &refs,
        w: &leader.w,
        plant_payload_kg: leader.plant_payload_kg.as_deref(),
        formation: leader.formation.as_deref(),
    };
    let opts = SimOptions {
        substeps,
        ..SimOptions::default()
    };
    run_loop(plant, &plan, control, &opts, constraints, trajectory)
}

/// Why the state `x` at sample j is out of the documented bounds against `x_ref` (the start state
/// at j = 0), or None.
fn out_of_bounds(x: &[f64], x_ref: &[f64], lay: &FleetLayout, opts: &SimOptions) -> Option<String> {
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        let names = lay.state_names();
        let name = names.get(k).map_or("?", String::as_str);
        return Some(format!("non-finite state x[{k}] ({name}) = {}", x[k]));
    }
    if let Some(reason) = position_beyond_range([x[0], x[2], x[4]]) {
        return Some(reason);
    }
    let mut d2 = 0.0;
    for i in 0..3 {
        let e = x[2 * i] - x_ref[2 * i];
        d2 += e * e;
    }
    if d2.sqrt() > opts.max_position_error_m {
        return Some(format!(
            "Drone 1 is {} m from its reference (bound {} m)",
            fmt_fixed(d2.sqrt(), 3),
            fmt_num(opts.max_position_error_m)
        ));
    }
    let bound = opts.max_angle_error_deg.to_radians();
    for c in 3..lay.nq() {
        let e = x[2 * c] - x_ref[2 * c];
        if e.abs() > bound {
            return Some(format!(
                "{} is {} deg from its reference (bound {} deg)",
                lay.coord_names()[c],
                fmt_fixed(e.to_degrees(), 1),
                fmt_num(opts.max_angle_error_deg)
            ));
        }
    }
    None
}

/// The one closed loop (module docs): `plan` on `plant` with `control`, the practical
/// `constraints` between them, every sample recorded into `trajectory` when given.
pub(crate) fn run_loop<P: Plant, C: LoopControl + ?Sized>(
    plant: &P,
    plan: &LoopPlan<'_>,
    control: &mut C,
    opts: &SimOptions,
    constraints: Option<&mut Constraints>,
    mut trajectory: Option<&mut Trajectory>,
) -> Result<FleetRun, FleetError> {
    let mut constraints = constraints.filter(|c| !c.is_none());
    let lay = plant.layout();
    let (n, nx, nu) = (lay.drones(), lay.nx(), lay.nu());
    same("start state", nx, plan.x0.len())?;
    same("design trim x", nx, plan.x_trim.len())?;
    same("design trim u", nu, plan.u_trim.len())?;
    same("design trim drone offsets", n, plan.offsets.len())?;
    same(
        "reference columns of n states",
        0,
        plan.refs.len() % nx.max(1),
    )?;
    control.check_sizes(n, nx, nu)?;
    let ref_cols = plan.refs.len() / nx.max(1);
    if let Some(f) = plan.formation {
        if f.point.is_empty() || f.x.is_empty() {
            return Err(FleetError::Length {
                what: "formation reference samples",
                expected: ref_cols,
                found: f.point.len(),
            });
        }
        for (x, o) in f.x.iter().zip(&f.offsets) {
            same("formation reference state", nx, x.len())?;
            same("formation reference drones", n, o.len())?;
        }
        if let Some(&p) = f
            .point
            .iter()
            .find(|&&p| p >= f.x.len() || p >= f.offsets.len())
        {
            same("formation reference point", f.x.len(), p)?;
        }
    }
    // The scheduled designs an adaptive controller follows (an Arc clone, not a copy).
    let schedule: Option<Arc<FleetSchedule>> = control.schedule().cloned();
    if let Some(sch) = &schedule {
        if sch.point.is_empty() || sch.designs.is_empty() {
            return Err(FleetError::Length {
                what: "scheduled design samples",
                expected: ref_cols,
                found: sch.point.len(),
            });
        }
        if let Some(&p) = sch.point.iter().find(|&&p| p >= sch.designs.len()) {
            same("scheduled design point", sch.designs.len(), p)?;
        }
        for d in &sch.designs {
            same("scheduled trim x", nx, d.trim.x.len())?;
            same("scheduled trim u", nu, d.trim.u.len())?;
        }
    }
    let samples = plan.samples.min(plan.w.len()).min(ref_cols);
    let window = control.window().max(1);
    // A scheduled trim or formation replaces the reference past Drone 1's position and velocity.
    let rescheduled = schedule.is_some() || plan.formation.is_some();
    // The plant's payload may change along the run (a schedule): a copy of its own.
    let mut plant = plant.clone();
    // x, x_ref, u, the law's scratch, q and the tensions in one buffer.
    let mut buf = vec![0.0; 2 * nx + 2 * nu + lay.nq() + n];
    let (x, rest) = buf.split_at_mut(nx);
    let (x_ref, rest) = rest.split_at_mut(nx);
    let (u, rest) = rest.split_at_mut(nu);
    let (scratch, rest) = rest.split_at_mut(nu);
    let (q, tensions) = rest.split_at_mut(lay.nq());
    x.copy_from_slice(plan.x0);
    let mut drone_pos = vec![[0.0; 3]; n];
    let mut rk4_scratch = Rk4Scratch::new(nx);
    let mut work = plant.workspace();
    let dt = 1.0 / plan.f_s;
    let time = |j: usize| j as f64 / plan.f_s;
    let mut sums = MetricSums::new(n);
    let mut flags = Flags::default();
    let mut slack: Option<SlackFlag> = None;
    let mut done = 0;
    let mut stopped = false;
    let mut leader_path = Vec::with_capacity(samples);
    let mut reference_path = Vec::with_capacity(samples);
    let mut solve_s = Vec::with_capacity(samples);
    if let Some(t) = trajectory.as_deref_mut() {
        t.f_s = plan.f_s;
        t.drones = n;
        t.clear();
        t.reserve(samples);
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
    // The trims the controller regulates to at sample j: its scheduled point's, or the design's;
    // and the reference x_ref[j] into `x_ref`.
    let reference_at = |j: usize, x_ref: &mut [f64]| {
        let col = j.min(ref_cols.saturating_sub(1));
        x_ref.copy_from_slice(
            plan.refs
                .get(col * nx..(col + 1) * nx)
                .unwrap_or(plan.x_trim),
        );
        let base_x = schedule
            .as_ref()
            .map_or(plan.x_trim, |s| &s.designs[s.point_at(j)].trim.x[..]);
        let formation_point = plan.formation.map(|f| (f, f.point_at(j)));
        let ref_x = formation_point.map_or(base_x, |(f, p)| &f.x[p][..]);
        if rescheduled {
            x_ref[6..].copy_from_slice(&ref_x[6..]);
        }
    };
    for j in 0..samples {
        let t = time(j);
        reference_at(j, x_ref);
        let base_u = schedule
            .as_ref()
            .map_or(plan.u_trim, |s| &s.designs[s.point_at(j)].trim.u[..]);
        let ref_offsets = plan
            .formation
            .map_or(plan.offsets, |f| &f.offsets[f.point_at(j)][..]);
        if let Some(m) = plan.plant_payload_kg.and_then(|m| m.get(j))
            && plant.payload_mass() != *m
            && let Err(e) = plant.set_payload_mass(*m)
        {
            flags.diverged = event(t, j, format!("plant payload mass: {e}"));
            stopped = true;
            break;
        }
        // x[j] within the bounds (x[0]: the start state).
        if let Some(reason) = out_of_bounds(x, x_ref, &lay, opts) {
            let reason = if j == 0 {
                format!("start state: {reason}")
            } else {
                reason
            };
            flags.diverged = event(t, j, reason);
            stopped = true;
            break;
        }
        let w = plan.w[j];
        // Control: the stateful part once per sample, then the law on what each controller sees.
        let start = Instant::now();
        if let Err(e) = control.advance(j) {
            flags.controller_error = event(t, j, e);
            stopped = true;
            break;
        }
        let k = window.min(ref_cols - j);
        let law_sample = LawSample {
            j,
            x_ref,
            base_u,
            trim_u: plan.u_trim,
            window: &plan.refs[j * nx..(j + k) * nx],
        };
        let mut law = |x_in: &[f64], out: &mut [f64]| control.law(&law_sample, x_in, scratch, out);
        let decided = match constraints.as_deref_mut() {
            None => law(x, u),
            Some(c) => c.decide(x, &mut law, u),
        };
        let elapsed = start.elapsed().as_secs_f64();
        if let Err(e) = decided {
            flags.controller_error = event(t, j, e);
            stopped = true;
            break;
        }
        if let Some(k) = u.iter().position(|v| !v.is_finite()) {
            flags.controller_error = event(t, j, format!("non-finite input u[{k}] = {}", u[k]));
            stopped = true;
            break;
        }
        for (i, v) in q.iter_mut().enumerate() {
            *v = x[2 * i];
        }
        let payload = match plant.positions(q, &mut drone_pos) {
            Ok(p) => p,
            Err(e) => {
                flags.diverged = event(t, j, format!("body positions: {e}"));
                stopped = true;
                break;
            }
        };
        // Wind: sample j's air on the workspace; the model adds the drag at every evaluation's own
        // state (the tensions at x[j] here, every RK4 stage below).
        if let Some(wl) = constraints.as_deref().and_then(|c| c.wind.as_ref())
            && let Err(e) = wl.set(&plant, j, &mut work)
        {
            flags.diverged = event(t, j, format!("wind: {e}"));
            stopped = true;
            break;
        }
        if let Err(e) = plant.cable_tensions(x, u, &w, &mut work, tensions) {
            flags.diverged = event(t, j, format!("cable tensions: {e}"));
            stopped = true;
            break;
        }
        // A finite state can still give non-finite tensions (rates near overflow): the taut-cable
        // model has lost meaning there, so the run stops as diverged.
        if let Some(i) = tensions.iter().position(|v| !v.is_finite()) {
            flags.diverged = event(
                t,
                j,
                format!("cable tension T_{} = {} is not finite", i + 1, tensions[i]),
            );
            stopped = true;
            break;
        }
        if let Some(c) = tensions.iter().position(|&tc| tc <= 0.0) {
            match &mut slack {
                Some(s) => s.count += 1,
                None => {
                    slack = Some(SlackFlag {
                        first_t_s: t,
                        first_sample: j,
                        first_cable: c + 1,
                        count: 1,
                    })
                }
            }
        }
        sums.add(
            Sample {
                x,
                x_ref,
                u,
                tensions,
                drones: &drone_pos,
            },
            plan.u_trim,
            ref_offsets,
        );
        leader_path.push([x[0], x[2]]);
        reference_path.push([x_ref[0], x_ref[2]]);
        solve_s.push(elapsed);
        if let Some(tr) = trajectory.as_deref_mut() {
            tr.x.extend_from_slice(x);
            tr.u.extend_from_slice(u);
            tr.w.push(w);
            tr.x_ref.extend_from_slice(x_ref);
            tr.tension.extend_from_slice(tensions);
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
        let step = plant.rk4(x, u, &w, dt, opts.substeps, &mut work, &mut rk4_scratch);
        if let Err(e) = step {
            flags.diverged = event(
                time(j + 1),
                j + 1,
                format!("dynamics over [{t}, {}] s: {e}", time(j + 1)),
            );
            stopped = true;
            break;
        }
    }
    // The state after the last period (the start state of a run without samples) within the
    // bounds, against the reference of that sample.
    if !stopped {
        reference_at(done, x_ref);
        if let Some(reason) = out_of_bounds(x, x_ref, &lay, opts) {
            let reason = if done == 0 {
                format!("start state: {reason}")
            } else {
                reason
            };
            flags.diverged = event(time(done), done, reason);
        }
    }
    flags.completed = done == plan.samples;
    flags.samples = done;
    flags.slack = slack;
    Ok(FleetRun {
        drones: n,
        metrics: sums.finish(flags),
        solve_time: SolveTimeStats::from_times(&solve_s, dt),
        constraints: constraints.as_deref().map(Constraints::report),
        leader_path,
        reference_path,
    })
}
