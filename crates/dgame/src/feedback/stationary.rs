//! The stationary (infinite-horizon) feedback Nash equilibrium of a time-invariant game: the
//! coupled algebraic Riccati equations
//!
//! (R_ii + B_i^T P_i B_i) H_i + B_i^T P_i sum_{j != i} B_j H_j = B_i^T P_i A,
//! P_i = Q_i + sum_j H_j^T R_ij H_j + F^T P_i F,   F = A - sum_j B_j H_j,
//!
//! by one of two methods ([`StationaryMethod`]), both accepted by the same test: the relative
//! residual max_i ||T_i(P) - P_i||_max / max(1, ||P_i||_max) of one step T of the finite-horizon
//! recursion ([`super::step`]) at most [`crate::StationarySettings::tolerance`], and a Schur stable closed
//! loop F (spectral radius < 1).
//!
//! - **Fixed point** (the coupled Riccati iteration; Engwerda, *LQ Dynamic Optimization and
//!   Differential Games*, Wiley 2005; Basar and Olsder 1999, Ch. 6, for the finite-horizon
//!   equilibrium whose limit this is): P^(t+1) = T(P^(t)) from P_i^(0) = S_i. It converges
//!   linearly, at about the rate rho(F)^2 per step: about a thousand steps for the paper's game
//!   (rho = 0.99).
//! - **Lyapunov iterations** (the default; Li and Gajic, "Lyapunov iterations for solving coupled
//!   algebraic Riccati equations of Nash differential games and algebraic Riccati equations of
//!   zero-sum games", *Annals of the ISDG* 3, 1995, whose continuous-time scheme this is in
//!   discrete time; for one player it is Hewer's policy iteration, "An iterative technique for
//!   the computation of the steady state gains for the discrete optimal regulator", IEEE TAC 16,
//!   1971, i.e. Newton's method on the Riccati equation): given P, the step T gives the gains
//!   H(P), the closed loop F and T(P); the next P solves every player's Stein (discrete Lyapunov)
//!   equation P_i' = Q_i + sum_j H_j^T R_ij H_j + F^T P_i' F for those gains, written as the
//!   increment X_i = P_i' - P_i of
//!
//!   X_i = (T_i(P) - P_i) + F^T X_i F,
//!
//!   solved by Smith's doubling over the powers G_k = F^(2^k) (X <- X + G_k^T X G_k from
//!   X = T_i(P) - P_i), squared until they show F Schur stable and every further term is below
//!   1e-18 of the sum. It starts from P_i = S_i; while the powers do not show F stable (from S_i
//!   the first gains often do not stabilize) a step is a fixed-point step instead. A residual
//!   that grows three Lyapunov steps running, or [`MAX_LYAPUNOV_STEPS`] steps (at most
//!   [`crate::StationarySettings::max_iterations`]) without convergence hand the solve to the
//!   fixed-point iteration from S_i ([`StationaryFeedback::method`] says which method
//!   converged).
//!
//! The coupled equations can have several solutions. The fixed-point iteration finds the limit of
//! the finite-horizon equilibria with terminal weights S_i, when that limit exists; the Lyapunov
//! iterations find a stabilizing solution near the start, which on every game tested here is the
//! same one (tests/feedback.rs compares both).

use faer::Mat;

use super::step::{Next, Out, Step, StepError};
use crate::error::{Players, SolveError};
use crate::game::Game;
use crate::settings::{SolverSettings, StationaryMethod};

/// Largest total work of [`stationary_feedback_nash`], and of [`super::certify_stationary`]:
/// [`crate::StationarySettings::max_iterations`] times the flops of one iteration
/// ([`stationary_iteration_flops`], [`stationary_certificate_iteration_flops`]) at most 1e11
/// flops, about ten seconds on the project's machine (the iteration ran at about 1e10 flop/s for
/// n = 40). Checked before the first iteration ([`SolveError::TooMuchWork`]). The paper's game
/// (n = 26, sum m_i = 8, P = 2) at the default 100 000 iterations needs 2.2e10 (the certificate
/// 3.3e10).
pub const MAX_STATIONARY_FLOPS: f64 = 1e11;

/// Most Lyapunov iterations before [`stationary_feedback_nash`] falls back to the fixed-point
/// iteration (each is one recursion step and one Stein solve per player).
pub const MAX_LYAPUNOV_STEPS: usize = 200;

/// Most squarings of the closed loop F before it counts as not shown stable (a fixed-point step
/// instead of a Lyapunov step): F^(2^24) shows every F with a spectral radius below about
/// 1 - 1e-6 stable, and an undecided F costs 24 n x n products, not more.
const MAX_DOUBLINGS: usize = 24;

/// Floating-point operations of one Lyapunov iteration of [`stationary_feedback_nash`], an upper
/// bound: one recursion step ([`stationary_iteration_flops`]) and `MAX_DOUBLINGS` (24) doublings, each
/// 2 n^3 (G^2) and per player 4 n^3 (G^T X G).
pub fn lyapunov_step_flops(n: usize, m_total: usize, players: usize) -> f64 {
    let (nf, p) = (n as f64, players as f64);
    stationary_iteration_flops(n, m_total, players)
        + MAX_DOUBLINGS as f64 * (2.0 + 4.0 * p) * nf * nf * nf
}

/// Floating-point operations of one iteration of [`stationary_feedback_nash`] for a game with `n`
/// states, `m_total` = sum m_i inputs and `players` players (multiply-add = 2 flops; M = sum
/// m_i): 2 n^2 M (T_i = B_i^T P_i), 2 n M (M + n + 1) (T [B | A | c]), (8/3) M^3 (LU and the
/// inverse), 2 M^2 (n + 1) (the gains), 2 n M (n + 1) (the closed loop), and per player
/// 2 (n + 1) (2 n^2 + n M + M^2) (P_i with the cross weights) and n^2 (the residual): about
/// 4 P n^3 for n >> M.
pub fn stationary_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    2.0 * n * n * m
        + 2.0 * n * m * (m + n + 1.0)
        + 8.0 / 3.0 * m * m * m
        + 2.0 * m * m * (n + 1.0)
        + 2.0 * n * m * (n + 1.0)
        + p * (2.0 * (n + 1.0) * (2.0 * n * n + n * m + m * m) + n * n)
}

/// Floating-point operations of one step of every player's algebraic Riccati iteration in
/// [`super::certify_stationary`] (an upper bound, with m_i <= M): per player 6 n^3 (the
/// products with the others' closed loop), 4 n^2 M + 2 n M^2 (that closed loop and its state
/// cost) and 8 n^2, and over the players 10 n^2 M + 4 n M^2 + M^3 / 3 (B_i^T V B_i, the gains and
/// the Cholesky factors): about 6 P n^3 for n >> M.
pub fn stationary_certificate_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    p * (6.0 * n * n * n + 4.0 * n * n * m + 2.0 * n * m * m + 8.0 * n * n)
        + 10.0 * n * n * m
        + 4.0 * n * m * m
        + m * m * m / 3.0
}

/// Flops of one iteration of the costlier of the two stationary loops, the solve
/// ([`stationary_iteration_flops`]) or its certificate ([`stationary_certificate_iteration_flops`]):
/// what one iteration of [`crate::StationarySettings::max_iterations`] may cost in both.
pub fn stationary_worst_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    stationary_iteration_flops(n, m_total, players)
        .max(stationary_certificate_iteration_flops(n, m_total, players))
}

/// The iteration cap that fits the work limit: `Some(K)` with K = floor([`MAX_STATIONARY_FLOPS`]
/// / w), w = [`stationary_worst_iteration_flops`], when 1 <= K < `max_iterations` (the solve and
/// its certificate then stop within the limit after K iterations instead of being refused);
/// `None` when `max_iterations` iterations already fit, or when not even one does (the solve
/// then refuses the game with [`SolveError::TooMuchWork`]).
pub fn stationary_iteration_cap(
    n: usize,
    m_total: usize,
    players: usize,
    max_iterations: usize,
) -> Option<usize> {
    let fits =
        (MAX_STATIONARY_FLOPS / stationary_worst_iteration_flops(n, m_total, players)).floor();
    // Bounded by max_iterations (a usize) when returned, so the cast is exact.
    (fits >= 1.0 && fits < max_iterations as f64).then_some(fits as usize)
}

/// Refuses `iterations` iterations of `per_iteration` flops each over [`MAX_STATIONARY_FLOPS`].
pub(crate) fn check_work(
    what: &'static str,
    game: &Game,
    iterations: usize,
    per_iteration: f64,
) -> Result<(), SolveError> {
    let flops = iterations as f64 * per_iteration;
    if flops > MAX_STATIONARY_FLOPS {
        return Err(SolveError::TooMuchWork {
            what,
            n: game.state_dim(),
            m_total: game.total_inputs(),
            players: game.players(),
            iterations,
            per_iteration,
            flops,
            limit: MAX_STATIONARY_FLOPS,
        });
    }
    Ok(())
}

/// The stationary feedback Nash equilibrium: u_i = -H_i x.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StationaryFeedback {
    /// H_i (m_i x n), one per player.
    pub gains: Vec<Mat<f64>>,
    /// P_i (n x n, symmetric), one per player: V_i(x) = 1/2 x^T P_i x.
    pub cost_to_go: Vec<Mat<f64>>,
    /// The method that converged: [`StationaryMethod::FixedPoint`] also when the Lyapunov
    /// iterations handed over to it.
    pub method: StationaryMethod,
    /// Steps of that method: Lyapunov iterations, or Riccati steps of the fixed-point iteration.
    pub iterations: usize,
    /// max_i ||T_i(P) - P_i||_max / max(1, ||P_i||_max) at the returned P (T: one step of the
    /// recursion): the relative residual of the coupled algebraic Riccati equations.
    pub residual: f64,
    /// Spectral radius of the closed loop F = A - sum_j B_j H_j (< 1).
    pub spectral_radius: f64,
}

impl StationaryFeedback {
    /// Stacked gain [H_1; ...; H_P] (sum m_i x n).
    pub fn gain_stacked(&self) -> Mat<f64> {
        let mt: usize = self.gains.iter().map(Mat::nrows).sum();
        let n = self.gains.first().map_or(0, Mat::ncols);
        let mut h = Mat::zeros(mt, n);
        let mut off = 0;
        for g in &self.gains {
            h.as_mut().subrows_mut(off, g.nrows()).copy_from(g);
            off += g.nrows();
        }
        h
    }
}

/// Spectral radius max |lambda| of a square matrix (faer's eigenvalues).
pub(crate) fn spectral_radius(m: faer::MatRef<'_, f64>) -> Result<f64, SolveError> {
    let ev = m
        .to_owned()
        .eigenvalues()
        .map_err(|_| SolveError::EigenvaluesFailed)?;
    Ok(ev.iter().fold(0.0f64, |a, z| a.max(z.re.hypot(z.im))))
}

/// The stationary feedback Nash gains of a time-invariant `game` (its horizon, drift and references
/// are not used: the gains do not depend on them).
///
/// # Errors
/// [`BuildError::InvalidSetting`](crate::BuildError::InvalidSetting) for bad settings; [`SolveError::NotTimeInvariant`] when A, a B_i,
/// Q_i or R_ij varies; [`SolveError::SingularIteration`] when a stage system of the iteration is
/// singular or ill-conditioned; [`SolveError::NotConverged`] when the iteration does not reach
/// `settings.stationary.tolerance` within `settings.stationary.max_iterations` steps (residual infinite when the iterates
/// overflowed: an unstabilizable game); [`SolveError::TooMuchWork`], before the first iteration,
/// when `settings.stationary.max_iterations` iterations would take more than [`MAX_STATIONARY_FLOPS`]; [`SolveError::UnstableClosedLoop`] when the fixed point's
/// closed loop is not Schur stable; [`SolveError::EigenvaluesFailed`] if faer's eigenvalue
/// iteration fails.
pub fn stationary_feedback_nash(
    game: &Game,
    settings: SolverSettings,
) -> Result<StationaryFeedback, SolveError> {
    settings.validate()?;
    if !game.is_time_invariant() {
        return Err(SolveError::NotTimeInvariant);
    }
    let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
    check_work(
        "stationary feedback iteration",
        game,
        settings.stationary.max_iterations,
        stationary_iteration_flops(n, mt, np),
    )?;
    if settings.decouple
        && let Some(split) = decoupled(game, settings)?
    {
        return Ok(split);
    }
    let (w, method, iterations) = solve_dense(game, settings)?;
    w.finish(game, method, iterations)
}

/// The dense solve: the Lyapunov iterations when asked for and when they fit beside the whole
/// fallback in the work limit (so that no solve does more than [`MAX_STATIONARY_FLOPS`]), else or
/// after them the fixed-point iteration. Returns the converged work (P in `cur`, the gains and
/// closed loop of its last step), the method and its steps.
fn solve_dense(
    game: &Game,
    settings: SolverSettings,
) -> Result<(Work, StationaryMethod, usize), SolveError> {
    let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
    let fixed_point_flops =
        settings.stationary.max_iterations as f64 * stationary_iteration_flops(n, mt, np);
    let lyapunov_flops = MAX_LYAPUNOV_STEPS as f64 * lyapunov_step_flops(n, mt, np);
    let mut w = Work::new(game, settings);
    if settings.stationary.method == StationaryMethod::Lyapunov
        && fixed_point_flops + lyapunov_flops <= MAX_STATIONARY_FLOPS
        && let Some(iterations) = w.lyapunov(game)?
    {
        return Ok((w, StationaryMethod::Lyapunov, iterations));
    }
    let iterations = w.fixed_point(game)?;
    Ok((w, StationaryMethod::FixedPoint, iterations))
}

/// The stationary solve of a game that splits exactly into independent sub-games
/// ([`crate::decouple::feedback_decoupled_blocks`]), one dense solve per sub-game, then one step
/// of the full recursion at the assembled P_i: the full game's gains, closed loop and residual,
/// accepted by the dense solve's test. `None` (the caller solves densely) when the game does not
/// split, a sub-game fails [`Game::new`]'s checks or its solve fails early (a singular stage
/// system, an unstable closed loop: the dense solve then names the error), or the assembled step
/// fails or its residual is over the tolerance. A sub-game that does not converge is
/// [`SolveError::NotConverged`] at once (its iterations and residual). Steps: the most of any
/// sub-game; method: [`StationaryMethod::FixedPoint`] when any sub-game fell back to it.
fn decoupled(
    game: &Game,
    settings: SolverSettings,
) -> Result<Option<StationaryFeedback>, SolveError> {
    let blocks = crate::decouple::feedback_decoupled_blocks(game);
    if blocks.len() < 2 {
        return Ok(None);
    }
    let (n, np) = (game.state_dim(), game.players());
    let spec = game.to_spec();
    let mut full = Work::new(game, settings);
    let (mut iterations, mut method) = (0, StationaryMethod::Lyapunov);
    for block in &blocks {
        let Some(sub) = crate::decouple::sub_game(game, &spec, block, true) else {
            return Ok(None);
        };
        let (part, how, steps) = match solve_dense(&sub, settings) {
            Ok(done) => done,
            // A sub-game that does not converge has spent its iteration budget: said at once,
            // not repeated densely, so that the work limit holds for the solve as a whole.
            Err(e @ SolveError::NotConverged { .. }) => return Err(e),
            Err(_) => return Ok(None),
        };
        iterations = iterations.max(steps);
        if how == StationaryMethod::FixedPoint {
            method = StationaryMethod::FixedPoint;
        }
        let (st, nb) = (&block.states, block.states.len());
        for i in 0..np {
            for (c, &sc) in st.iter().enumerate() {
                for (r, &sr) in st.iter().enumerate() {
                    full.cur[(i * n + sr, sc)] = part.cur[(i * nb + r, c)];
                }
            }
        }
    }
    if !full.step(game, iterations).unwrap_or(false)
        || full.residual.is_nan()
        || full.residual > settings.stationary.tolerance
    {
        return Ok(None);
    }
    full.finish(game, method, iterations).map(Some)
}

/// The buffers of the stationary solve (allocated once, before any iteration).
struct Work {
    settings: SolverSettings,
    step: Step,
    /// The iterate [P_1; ...; P_P] and the step's T(P).
    cur: Mat<f64>,
    nxt: Mat<f64>,
    lin0: Mat<f64>,
    lin: Mat<f64>,
    consts0: Vec<f64>,
    consts: Vec<f64>,
    kinv: Mat<f64>,
    /// [H | h] and [F | d] of the last step (of `cur`).
    gains: Mat<f64>,
    phi: Mat<f64>,
    /// Smith's doubling: the increments X_i, the powers F^(2^k) of the closed loop and G^T X_i.
    x: Mat<f64>,
    powers: Vec<Mat<f64>>,
    gx: Mat<f64>,
    /// The residual ||T(cur) - cur|| of the last step.
    residual: f64,
}

impl Work {
    fn new(game: &Game, settings: SolverSettings) -> Self {
        let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
        Work {
            settings,
            step: Step::new(game, settings.par),
            cur: Mat::zeros(np * n, n),
            nxt: Mat::zeros(np * n, n),
            lin0: Mat::zeros(n, np),
            lin: Mat::zeros(n, np),
            consts0: vec![0.0; np],
            consts: vec![0.0; np],
            kinv: Mat::zeros(mt, mt),
            gains: Mat::zeros(mt, n + 1),
            phi: Mat::zeros(n, n + 1),
            x: Mat::zeros(np * n, n),
            powers: Vec::new(),
            gx: Mat::zeros(n, n),
            residual: f64::INFINITY,
        }
    }

    /// P_i = S_i.
    fn start(&mut self, game: &Game) {
        let n = game.state_dim();
        for i in 0..game.players() {
            self.cur.as_mut().subrows_mut(i * n, n).copy_from(game.s(i));
        }
    }

    /// One recursion step at `cur`: the gains, the closed loop, T(cur) in `nxt` and the residual;
    /// false when the gains are not finite. `iteration` names a singular stage system.
    fn step(&mut self, game: &Game, iteration: usize) -> Result<bool, SolveError> {
        let next = Next {
            p: self.cur.as_ref(),
            lin: self.lin0.as_ref(),
            consts: &self.consts0,
        };
        let out = Out {
            kinv: self.kinv.as_mut(),
            gains: self.gains.as_mut(),
            phi: self.phi.as_mut(),
            p: self.nxt.as_mut(),
            lin: self.lin.as_mut(),
            consts: &mut self.consts,
        };
        let tol = self.settings.stage_tolerances();
        match self
            .step
            .run(game, 0, false, next, out, tol, self.settings.par)
        {
            Ok(_) => {}
            Err(StepError::Singular(f)) => {
                return Err(SolveError::SingularIteration {
                    iteration,
                    players: Players(f.players),
                    pivot_ratio: f.conditioning.pivot_ratio,
                    rcond: f.conditioning.rcond,
                });
            }
            Err(StepError::NonFiniteGains) => {
                self.residual = f64::INFINITY;
                return Ok(false);
            }
        }
        let (np, n) = (game.players(), game.state_dim());
        self.residual = relative_change(self.cur.as_ref(), self.nxt.as_ref(), np, n);
        Ok(true)
    }

    /// The fixed-point iteration from S_i: the number of steps to the tolerance.
    fn fixed_point(&mut self, game: &Game) -> Result<usize, SolveError> {
        let (tolerance, max) = (
            self.settings.stationary.tolerance,
            self.settings.stationary.max_iterations,
        );
        self.start(game);
        let mut iterations = 0;
        while iterations < max {
            if !self.step(game, iterations)? {
                return Err(SolveError::NotConverged {
                    iterations,
                    residual: f64::INFINITY,
                    tolerance,
                });
            }
            iterations += 1;
            if !self.residual.is_finite() {
                return Err(SolveError::NotConverged {
                    iterations,
                    residual: f64::INFINITY,
                    tolerance,
                });
            }
            if self.residual <= tolerance {
                return Ok(iterations);
            }
            core::mem::swap(&mut self.cur, &mut self.nxt);
        }
        Err(SolveError::NotConverged {
            iterations,
            residual: self.residual,
            tolerance,
        })
    }

    /// The Lyapunov iterations from S_i: `Some(steps)` at the tolerance, `None` when they hand
    /// over to the fixed-point iteration (a growing residual, the step limit:
    /// [`MAX_LYAPUNOV_STEPS`], or [`crate::StationarySettings::max_iterations`] if smaller). A step whose
    /// closed loop is not shown Schur stable ([`Work::powers_of_the_closed_loop`]) is a fixed-point
    /// step instead: from S_i the first gains often do not stabilize.
    fn lyapunov(&mut self, game: &Game) -> Result<Option<usize>, SolveError> {
        self.start(game);
        let (mut growing, mut warmup, mut next_test) = (0, 0usize, 0usize);
        let mut last = f64::INFINITY;
        let n = game.state_dim();
        for steps in 1..=MAX_LYAPUNOV_STEPS.min(self.settings.stationary.max_iterations) {
            if !self.step(game, steps - 1)? || !self.residual.is_finite() {
                return Ok(None);
            }
            if self.residual <= self.settings.stationary.tolerance {
                return Ok(Some(steps));
            }
            // Before the first stabilizing gains, F is tested after 0, 1, 2, 3, 5, 8, 12, ...
            // fixed-point steps (each test costs up to MAX_DOUBLINGS products).
            let depth = if warmup >= next_test {
                self.powers_of_the_closed_loop(n)
            } else {
                None
            };
            let Some(depth) = depth else {
                if warmup >= next_test {
                    next_test = warmup + 1 + warmup / 2;
                }
                warmup += 1;
                core::mem::swap(&mut self.cur, &mut self.nxt);
                continue;
            };
            // Stabilizing once: test every step from now on.
            next_test = 0;
            warmup = 0;
            growing = if self.residual > last { growing + 1 } else { 0 };
            if growing >= 3 {
                return Ok(None);
            }
            last = self.residual;
            if !self.stein_increment(game, depth) {
                return Ok(None);
            }
            // P <- P + X, kept exactly symmetric as the recursion keeps its P_i.
            for c in 0..n {
                for r in 0..self.cur.nrows() {
                    let (i, rr) = (r / n, r % n);
                    self.cur[(r, c)] += 0.5 * (self.x[(r, c)] + self.x[(i * n + c, rr)]);
                }
            }
        }
        Ok(None)
    }

    /// The powers G_k = F^(2^k) of the last step's closed loop F, k = 0..d, squared until
    /// n max|G_d| <= 1e-9: then rho(F)^(2^d) <= ||G_d||_2 < 1, so F is Schur stable, and every
    /// further term of the Stein series is below 1e-18 of the sum. `Some(d)`, or `None` when the
    /// powers grow past 1e12, overflow, stop shrinking after 2^10 steps or are still undecided
    /// after [`MAX_DOUBLINGS`] squarings (not shown stable). Allocates a power only the first time a depth is reached.
    fn powers_of_the_closed_loop(&mut self, n: usize) -> Option<usize> {
        use faer::Accum;
        use faer::linalg::matmul::matmul;
        if self.powers.is_empty() {
            self.powers.push(Mat::zeros(n, n));
        }
        self.powers[0].copy_from(self.phi.as_ref().subcols(0, n));
        let mut previous = f64::INFINITY;
        for d in 0..MAX_DOUBLINGS {
            let size = max_abs(self.powers[d].as_ref());
            // Growing past 1e12, or not shrinking after 2^10 steps: not shown stable (a stable
            // F's powers shrink once its transient is over).
            if size.is_nan() || size > 1e12 || (d >= 10 && size >= previous) {
                return None;
            }
            previous = size;
            if n as f64 * size <= 1e-9 {
                return Some(d);
            }
            if self.powers.len() == d + 1 {
                self.powers.push(Mat::zeros(n, n));
            }
            let (done, rest) = self.powers.split_at_mut(d + 1);
            let g = done[d].as_ref();
            matmul(
                rest[0].as_mut(),
                Accum::Replace,
                g,
                g,
                1.0,
                self.settings.par,
            );
        }
        None
    }

    /// Every player's increment X_i = (T_i(P) - P_i) + F^T X_i F by Smith's doubling over the
    /// powers G_0..G_{depth-1} of F: X <- X + G_k^T X G_k from X = T_i(P) - P_i. False when the
    /// sum overflows.
    fn stein_increment(&mut self, game: &Game, depth: usize) -> bool {
        use faer::Accum;
        use faer::linalg::matmul::matmul;
        let (n, np) = (game.state_dim(), game.players());
        let par = self.settings.par;
        self.x.copy_from(&self.nxt);
        self.x -= &self.cur;
        for g in &self.powers[..depth] {
            for i in 0..np {
                let xi = self.x.as_ref().subrows(i * n, n);
                matmul(
                    self.gx.as_mut(),
                    Accum::Replace,
                    g.transpose(),
                    xi,
                    1.0,
                    par,
                );
                let mut xi = self.x.as_mut().subrows_mut(i * n, n);
                matmul(
                    xi.as_mut(),
                    Accum::Add,
                    self.gx.as_ref(),
                    g.as_ref(),
                    1.0,
                    par,
                );
            }
        }
        self.x.as_ref().is_all_finite()
    }

    /// The result at `cur` (gains and closed loop of the last step), or the unstable closed loop.
    fn finish(
        &self,
        game: &Game,
        method: StationaryMethod,
        iterations: usize,
    ) -> Result<StationaryFeedback, SolveError> {
        let (n, np) = (game.state_dim(), game.players());
        // `gains` and `phi` are H(cur) and its closed loop; `residual` is ||T(cur) - cur||.
        let spectral_radius = spectral_radius(self.phi.as_ref().subcols(0, n))?;
        if spectral_radius.is_nan() || spectral_radius >= 1.0 {
            return Err(SolveError::UnstableClosedLoop { spectral_radius });
        }
        let off = game.input_offsets();
        let dims = game.input_dims();
        Ok(StationaryFeedback {
            gains: (0..np)
                .map(|i| {
                    self.gains
                        .as_ref()
                        .submatrix(off[i], 0, dims[i], n)
                        .to_owned()
                })
                .collect(),
            cost_to_go: (0..np)
                .map(|i| self.cur.as_ref().subrows(i * n, n).to_owned())
                .collect(),
            method,
            iterations,
            residual: self.residual,
            spectral_radius,
        })
    }
}

/// max |m_rc| (NaN propagates).
pub(crate) fn max_abs(m: faer::MatRef<'_, f64>) -> f64 {
    let mut worst = 0.0f64;
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            let v = m[(r, c)].abs();
            if v.is_nan() || v > worst {
                worst = v;
            }
        }
    }
    worst
}

/// max_i ||b_i - a_i||_max / max(1, ||a_i||_max) over the stacked n x n blocks (NaN propagates).
pub(crate) fn relative_change(
    a: faer::MatRef<'_, f64>,
    b: faer::MatRef<'_, f64>,
    np: usize,
    n: usize,
) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..np {
        let (mut diff, mut scale) = (0.0f64, 0.0f64);
        for c in 0..n {
            for r in i * n..(i + 1) * n {
                let d = (b[(r, c)] - a[(r, c)]).abs();
                if d.is_nan() || d > diff {
                    diff = d;
                }
                scale = scale.max(a[(r, c)].abs());
            }
        }
        let rel = diff / scale.max(1.0);
        if rel.is_nan() || rel > worst {
            worst = rel;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iteration_cap_fits_the_work_limit() {
        // The paper's game at the default 100 000 iterations fits: no cap.
        assert_eq!(stationary_iteration_cap(26, 8, 2, 100_000), None);
        // A two-player n = 50 game does not: capped to the iterations that fit.
        let per = stationary_worst_iteration_flops(50, 8, 2);
        let k = stationary_iteration_cap(50, 8, 2, 100_000).expect("capped");
        assert_eq!(k, (MAX_STATIONARY_FLOPS / per).floor() as usize);
        assert!((1..100_000).contains(&k));
        assert!(k as f64 * per <= MAX_STATIONARY_FLOPS);
        assert!((k + 1) as f64 * per > MAX_STATIONARY_FLOPS);
        // The worst loop is the certificate's for n >> M.
        assert_eq!(per, stationary_certificate_iteration_flops(50, 8, 2));
        // Not one iteration fits: no cap (the solve refuses the game).
        assert_eq!(stationary_iteration_cap(100_000, 8, 2, 100_000), None);
        // A cap never exceeds the requested count.
        assert_eq!(stationary_iteration_cap(50, 8, 2, k), None);
    }
}
