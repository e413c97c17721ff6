//! The design side of a scheduled N-drone run (issue 13, docs/time-varying.md): the design at
//! every distinct scheduled point, which point every sample sees, and the controllers that follow
//! the schedule.
//!
//! A scheduled point is the design parameters with the design schedule's payload mass m_P(t_j)
//! (t_j = j / f_s). Each distinct point is designed once per run ([`crate::fleet_design::fleet_gains`]:
//! trim, exact linearization, zero-order hold, the Nash first-stage gain and the LQR), so the
//! per-sample cost of an adaptive controller is its game solve or a lookup.
//!
//! - `frozen`: at sample j, `u = u_eq[p] - K[p] (x - x_ref[p])` with the point p of t_j, its trim
//!   (`x_ref[p]`: the point's trim with Drone 1's reference) and its time-invariant gain (rolling Nash
//!   first-stage gain, or the DARE gain).
//! - `ltv` (rolling Nash): at sample j, the game over the horizon with the scheduled models of
//!   t_{j+k}, k = 0..N-1, in coordinates relative to each stage's own reference
//!   `dx[k] = x[k] - x_ref[k]`. Each scheduled point is a hover trim the discrete model keeps in
//!   place, `x_eq = A_d x_eq + B_d u_eq` in absolute terms (the ZOH of f(x_eq, u_eq) = 0), so
//!   `x[k+1] - x_ref[k+1] = A[k] dx[k] + B[k] du[k] + c[k]` with `du[k] = u[k] - u_eq[k]` and the
//!   drift `c[k] = x_ref[k] - x_ref[k+1]`: the difference of the two stages' trims (their Drone 1
//!   parts are the same held reference and cancel). The game is solved again whenever its window
//!   changes (and at every sample in `resolve` mode); the control is `u = u_eq[0] + du[0]`.
//! - `ltv` (LQR): the time-varying finite-horizon LQR (`rollnash_baselines::tvlqr`) on the same
//!   models and drifts over the same horizon, with the centralized weights `Q~ = sum_j Q_j`,
//!   `R~ = blkdiag(R_jj)` and `S = Q~`: the grand coalition's problem, solved by a Riccati
//!   recursion instead of the game recursion. For a constant schedule it is the finite-horizon
//!   LQR, not the infinite-horizon DARE gain of `fixed` and `frozen`.

use crate::fleet_design::{FleetDesignError, FleetDesignSpec, FleetGains, fleet_gains};
use crate::realize::FormationReference;
use crate::schedule::Schedule;
use dgame::{BuildError, DgameError, Game, SolveError, Solver, SolverSettings, StageData};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{Col, Mat};
use rollnash_baselines::{StageVectors, Stages, TvLqr, TvLqrError, TvLqrProblem};
use rollnash_linalg::to_faer;
use rollnash_linearize::fleet_trim;
use rollnash_model::{Fleet, FleetParams};
use std::sync::Arc;

/// Shifts a trim of the model at formation angle `alpha` (deg) into the coordinates of the model at
/// `alpha0` (deg): the N-drone model at alpha_F with cable angles alpha_j is the model at alpha_F0
/// with alpha_j + (alpha_F - alpha_F0) (both rotate every cable about the vertical), and every other
/// coordinate is in the ground frame. Jacobians are unchanged by the shift.
fn shift_cable_azimuths(x: &mut [f64], drones: usize, alpha: f64, alpha0: f64) {
    let lay = rollnash_model::FleetLayout::new(drones);
    let d = (alpha - alpha0).to_radians();
    if d != 0.0 {
        for j in 0..drones {
            x[2 * lay.cable(j)] += d;
        }
    }
}

/// The formation of `schedule` (deg) over samples j = 0..len-1 at f_s = `params.f_s`, for the
/// model of `params` at cable elevation `beta` (rad); coordinates of the model at `alpha0` (deg).
///
/// # Errors
/// A trim that fails at some angle.
pub fn formation_reference(
    params: &FleetParams,
    schedule: &Schedule,
    alpha0: f64,
    beta: f64,
    len: usize,
) -> Result<FormationReference, FleetDesignError> {
    let n = params.drones.len();
    let (mut angles, mut xs, mut offsets) = (Vec::new(), Vec::new(), Vec::new());
    let mut point = Vec::with_capacity(len);
    for j in 0..len.max(1) {
        let a = schedule.at(j as f64 / params.f_s);
        let p = match angles
            .iter()
            .position(|&v: &f64| v.to_bits() == a.to_bits())
        {
            Some(p) => p,
            None => {
                let fleet =
                    Fleet::new(params.clone(), a.to_radians()).map_err(FleetDesignError::Model)?;
                let trim = fleet_trim(&fleet, beta).map_err(FleetDesignError::Trim)?;
                let q: Vec<f64> = (0..fleet.layout().nq()).map(|i| trim.x[2 * i]).collect();
                let pos = fleet.positions(&q).map_err(FleetDesignError::Model)?;
                offsets.push(
                    pos.drones
                        .iter()
                        .map(|d| std::array::from_fn(|i| d[i] - pos.drones[0][i]))
                        .collect(),
                );
                let mut x = trim.x;
                shift_cable_azimuths(&mut x, n, a, alpha0);
                xs.push(x);
                angles.push(a);
                angles.len() - 1
            }
        };
        point.push(p);
    }
    Ok(FormationReference {
        alpha_f_deg: angles,
        x: xs,
        offsets,
        point,
    })
}

/// The designs of a scheduled run and which one each sample sees.
#[derive(Clone, Debug)]
pub struct FleetSchedule {
    /// The design at every distinct scheduled point, the point of t = 0 first.
    pub designs: Vec<FleetGains>,
    /// The design payload mass of each point (kg).
    pub payload_kg: Vec<f64>,
    /// The design formation angle of each point (deg); its trim is shifted into the run's
    /// coordinates (those of the model at the scenario's alpha_F).
    pub alpha_f_deg: Vec<f64>,
    /// `point[j]`: the point of sample j, j = 0..M-1+N (the horizon past the run repeats the last).
    pub point: Vec<usize>,
}

impl FleetSchedule {
    /// Designs every distinct point of `payload` (the design's payload schedule; None: the
    /// parameters' own m_P throughout) over samples j = 0..len-1 at f_s = `params.f_s`.
    ///
    /// # Errors
    /// The first point's [`FleetDesignError`].
    pub fn build(
        params: &FleetParams,
        spec: &FleetDesignSpec,
        payload: Option<&Schedule>,
        alpha_f_deg: Option<&Schedule>,
        len: usize,
    ) -> Result<Self, FleetDesignError> {
        let n = params.drones.len();
        let mut designs = Vec::new();
        let mut payload_kg: Vec<f64> = Vec::new();
        let mut angles: Vec<f64> = Vec::new();
        let mut point = Vec::with_capacity(len);
        for j in 0..len.max(1) {
            let t = j as f64 / params.f_s;
            let m = payload.map_or(params.m_p, |s| s.at(t));
            let a = alpha_f_deg.map_or(spec.alpha_f_deg, |s| s.at(t));
            // Points are few for steps: a linear search keeps them in time order.
            let known = (0..designs.len()).find(|&p| {
                payload_kg[p].to_bits() == m.to_bits() && angles[p].to_bits() == a.to_bits()
            });
            let p = match known {
                Some(p) => p,
                None => {
                    let mut at = params.clone();
                    at.m_p = m;
                    let mut d = fleet_gains(
                        &at,
                        &FleetDesignSpec {
                            alpha_f_deg: a,
                            ..spec.clone()
                        },
                    )?;
                    shift_cable_azimuths(&mut d.trim.x, n, a, spec.alpha_f_deg);
                    designs.push(d);
                    payload_kg.push(m);
                    angles.push(a);
                    designs.len() - 1
                }
            };
            point.push(p);
        }
        Ok(Self {
            designs,
            payload_kg,
            alpha_f_deg: angles,
            point,
        })
    }

    /// The point of sample `j` (the last one past the end).
    pub fn point_at(&self, j: usize) -> usize {
        self.point[j.min(self.point.len() - 1)]
    }

    /// The (point, next point) of a window stage that starts at sample `j`, when it differs from
    /// what the stage holds (`held`); None when the stage is current.
    fn stage_change(&self, held: Option<(usize, usize)>, j: usize) -> Option<(usize, usize)> {
        let now = (self.point_at(j), self.point_at(j + 1));
        (held != Some(now)).then_some(now)
    }

    /// Entry `i` of the drift between the stage trims of points `p` and `next`,
    /// `c = x_ref[k] - x_ref[k+1]`: zero for Drone 1's position and velocity, the held reference
    /// of both stages.
    fn drift(&self, p: usize, next: usize, i: usize) -> f64 {
        if i < 6 {
            0.0
        } else {
            self.designs[p].trim.x[i] - self.designs[next].trim.x[i]
        }
    }

    /// True when every sample sees the same point.
    pub fn is_constant(&self) -> bool {
        self.designs.len() == 1
    }
}

/// The rolling Nash controller of a time-varying game (`ltv`): the game over the horizon with the
/// scheduled models, its stages replaced in place as the window moves.
#[derive(Debug)]
pub struct LtvNash {
    /// The scheduled designs the game's stages come from.
    pub schedule: Arc<FleetSchedule>,
    /// The solver of the window's game (its stages replaced in place).
    pub solver: Solver,
    /// `rows[r]`: the drone-order input of the game's input r.
    pub rows: Vec<usize>,
    /// A_d and B_d (columns in game input order) per point.
    a: Vec<Mat<f64>>,
    b: Vec<Mat<f64>>,
    /// The (point, next point) each stage holds (None: not set yet).
    stages: Vec<Option<(usize, usize)>>,
    /// Solve at every sample even when the window did not change.
    pub resolve_always: bool,
    c: Col<f64>,
    /// Scratch: the state deviation x - x_ref the loop writes before a solve.
    pub x_delta: Vec<f64>,
    /// Scratch: the first-stage input deviation (game input order) a solve writes.
    pub du: Vec<f64>,
}

impl LtvNash {
    /// The controller for `schedule` (its first design's players and weights over the horizon).
    ///
    /// # Errors
    /// [`BuildError`] when the game cannot be built.
    pub fn new(schedule: Arc<FleetSchedule>, resolve_always: bool) -> Result<Self, BuildError> {
        let first = &schedule.designs[0];
        let rows = first.game_input_rows.clone();
        let horizon = first.game.horizon();
        let mut spec = first.game.to_spec();
        let n = first.game.state_dim();
        // Per-stage storage, so the stages can be replaced in place.
        spec.a = StageData::Varying(vec![spec.a.at(0).clone(); horizon]);
        for b in &mut spec.b {
            *b = StageData::Varying(vec![b.at(0).clone(); horizon]);
        }
        spec.c = Some(StageData::Varying(vec![Col::zeros(n); horizon]));
        let solver = Solver::new(
            Game::new(spec)?,
            SolverSettings::default().with_decouple(false),
        )?;
        let a = schedule
            .designs
            .iter()
            .map(|d| to_faer(&d.discrete.a_d))
            .collect();
        let b = schedule
            .designs
            .iter()
            .map(|d| Mat::from_fn(n, rows.len(), |i, r| d.discrete.b_ud[(i, rows[r])]))
            .collect();
        let m = rows.len();
        Ok(Self {
            schedule,
            solver,
            rows,
            a,
            b,
            stages: vec![None; horizon],
            resolve_always,
            c: Col::zeros(n),
            x_delta: vec![0.0; n],
            du: vec![0.0; m],
        })
    }

    /// Moves the window to sample `j` (stages k = 0..N-1 hold the points of samples j + k and
    /// their drifts) and solves the game if it changed (or always, with `resolve_always`).
    /// Allocation-free.
    ///
    /// # Errors
    /// [`DgameError::Build`] when a stage cannot be set, [`DgameError::Solve`] when the game has no
    /// Nash solution.
    pub fn advance(&mut self, j: usize) -> Result<(), DgameError> {
        let mut changed = false;
        for k in 0..self.stages.len() {
            let Some((p, next)) = self.schedule.stage_change(self.stages[k], j + k) else {
                continue;
            };
            for i in 0..self.c.nrows() {
                self.c[i] = self.schedule.drift(p, next, i);
            }
            self.solver.set_stage_dynamics(
                k,
                self.a[p].as_ref(),
                self.b[p].as_ref(),
                Some(self.c.as_ref()),
            )?;
            self.stages[k] = Some((p, next));
            changed = true;
        }
        if changed || self.resolve_always {
            self.solver.solve()?;
        }
        Ok(())
    }

    /// dgame's best-response certificate of the current window's equilibrium from the state
    /// deviation `x_delta0` (allocates: a diagnostic).
    ///
    /// # Errors
    /// [`SolveError`] before a solve, or when a best response is not defined.
    pub fn certificate(&mut self, x_delta0: &[f64]) -> Result<dgame::Certificate, SolveError> {
        self.solver.certificate(x_delta0)
    }
}

/// The time-varying finite-horizon LQR over the scheduled models of the horizon (`ltv` with the
/// LQR; module docs).
pub struct LtvLqr {
    /// The scheduled designs the window's models come from.
    pub schedule: Arc<FleetSchedule>,
    lqr: TvLqr,
    /// The window's A[k], B[k] (drone order) and drifts (column k).
    a: Vec<Mat<f64>>,
    b: Vec<Mat<f64>>,
    c: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    stages: Vec<Option<(usize, usize)>>,
    solved: bool,
    resolve_always: bool,
    mem: MemBuffer,
    /// Scratch: the state deviation x - x_ref the loop writes before [`LtvLqr::first_input`].
    pub x_delta: Vec<f64>,
    /// Scratch: the first input deviation (drone order) [`LtvLqr::first_input`] writes.
    pub du: Vec<f64>,
}

impl std::fmt::Debug for LtvLqr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LtvLqr")
            .field("horizon", &self.stages.len())
            .field("solved", &self.solved)
            .finish_non_exhaustive()
    }
}

impl LtvLqr {
    /// The controller for `schedule` over `horizon` steps (its first design's LQR weights).
    ///
    /// # Errors
    /// [`TvLqrError`] for sizes over its limits.
    pub fn new(
        schedule: Arc<FleetSchedule>,
        horizon: usize,
        resolve_always: bool,
    ) -> Result<Self, TvLqrError> {
        let first = &schedule.designs[0];
        let (n, m) = (first.discrete.a_d.nrows(), first.discrete.b_ud.ncols());
        let lqr = TvLqr::new(n, m, horizon)?;
        Ok(Self {
            lqr,
            a: vec![Mat::zeros(n, n); horizon],
            b: vec![Mat::zeros(n, m); horizon],
            c: Mat::zeros(n, horizon),
            q: to_faer(&first.lqr_weights.0),
            r: to_faer(&first.lqr_weights.1),
            stages: vec![None; horizon],
            solved: false,
            resolve_always,
            mem: MemBuffer::new(TvLqr::solve_scratch(n, m)),
            x_delta: vec![0.0; n],
            du: vec![0.0; m],
            schedule,
        })
    }

    /// Moves the window to sample `j` and solves the recursion if it changed (or always, with
    /// `resolve_always`). Allocation-free.
    ///
    /// # Errors
    /// [`TvLqrError`] when the recursion fails (e.g. a stage not convex).
    pub fn advance(&mut self, j: usize) -> Result<(), TvLqrError> {
        let mut changed = false;
        for k in 0..self.stages.len() {
            let Some((p, next)) = self.schedule.stage_change(self.stages[k], j + k) else {
                continue;
            };
            let dp = &self.schedule.designs[p];
            // nalgebra stores column-major, as faer reads it: a view, no copy until copy_from.
            self.a[k].copy_from(column_major_view(&dp.discrete.a_d));
            self.b[k].copy_from(column_major_view(&dp.discrete.b_ud));
            for i in 0..self.c.nrows() {
                self.c[(i, k)] = self.schedule.drift(p, next, i);
            }
            self.stages[k] = Some((p, next));
            changed = true;
        }
        if changed || self.resolve_always || !self.solved {
            let problem = TvLqrProblem::new(
                Stages::Varying(&self.a),
                Stages::Varying(&self.b),
                Stages::Invariant(&self.q),
                Stages::Invariant(&self.r),
                &self.q,
            )
            .with_drift(StageVectors::Varying(self.c.as_ref()));
            self.solved = false;
            self.lqr.solve(&problem, MemStack::new(&mut self.mem))?;
            self.solved = true;
        }
        Ok(())
    }

    /// The first input deviation `du = -K[0] x_delta - kff[0]` for `self.x_delta` into `self.du`.
    pub fn first_input(&mut self) -> Result<(), TvLqrError> {
        self.lqr.first_input(&self.x_delta, &mut self.du)
    }
}

/// A faer view of a nalgebra matrix (both column-major): no copy.
fn column_major_view(m: &nalgebra::DMatrix<f64>) -> faer::MatRef<'_, f64> {
    faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}
