//! Feedback (stagewise, Markov-perfect) Nash equilibria of the same games as the open-loop solver.
//!
//! In the feedback information structure every player observes the state x\[k\] at every stage and
//! plays a law of it; a feedback Nash equilibrium is a set of laws u_i\[k\] = -K_i\[k\] x - k_i\[k\]
//! from which no player gains by deviating at any stage and state (Basar and Olsder, *Dynamic
//! Noncooperative Game Theory*, 2nd ed., SIAM 1999, Ch. 6: the feedback Nash equilibrium of
//! affine-quadratic difference games, derived by dynamic programming). The value functions
//! are V_i\[k\](x) = 1/2 x^T P_i\[k\] x - p_i\[k\]^T x + const_i\[k\], from V_i\[N\](x) =
//! 1/2 (x - r_i\[N\])^T S_i (x - r_i\[N\]), and at every stage k, with Z_i = P_i\[k+1\], z_i = p_i\[k+1\],
//! the first-order conditions of all players together are one linear system for all gains,
//!
//! (R_ii + B_i^T Z_i B_i) \[K_i | k_i\] + B_i^T Z_i sum_{j != i} B_j \[K_j | k_j\]
//!     = \[B_i^T Z_i A | B_i^T (Z_i c - z_i)\],   i = 1..P,
//!
//! (the stage matrix has the open-loop form, with the feedback P_i), and with F = A - sum_j B_j K_j,
//! d = c - sum_j B_j k_j:
//!
//! P_i\[k\] = Q_i + sum_j K_j^T R_ij K_j + F^T Z_i F   (symmetric; stored exactly symmetric),
//! p_i\[k\] = Q_i r_i + F^T (z_i - Z_i d) - sum_j K_j^T R_ij k_j,
//! const_i\[k\] = const_i\[k+1\] + 1/2 r_i^T Q_i r_i + 1/2 sum_j k_j^T R_ij k_j + 1/2 d^T Z_i d - z_i^T d.
//!
//! Unlike the open-loop equilibrium, the cross weights R_ij (i != j) enter P_i and so the gains of
//! every later (earlier in time) stage: player i's cost depends on u_j = -K_j x - k_j, and x is
//! what player i steers. The equilibrium exists (and is unique among affine laws) when every stage
//! matrix is non-singular; it is a Nash equilibrium when in addition every player's own problem is
//! strictly convex (R_ii + B_i^T Z_i B_i positive definite), which [`certify_feedback`] checks.
//!
//! - [`FeedbackSolver`]: the finite-horizon recursion, allocation-free after construction, with the
//!   accessors of the open-loop [`crate::Solver`] (gains, feedforward, value functions, the
//!   equilibrium for an x\[0\], the first-stage law for receding-horizon use).
//! - [`stationary_feedback_nash`]: the stationary (infinite-horizon) feedback Nash gains of a
//!   time-invariant game, by Lyapunov iterations (a recursion step, then every player's Stein
//!   equation for its gains) with the coupled Riccati iteration of the same recursion as the
//!   fallback ([`StationaryMethod`]), with the closed loop's spectral radius.
//! - [`certify_feedback`], [`certify_stationary`]: each player's best response (a Riccati recursion on
//!   the others' closed loop) against its equilibrium law.
//! - `serde` feature: [`FeedbackFile`] and [`StationaryFile`], the JSON output forms.
//!
//! Exact decoupling: a game that splits into independent sub-games is solved one sub-game at a
//! time ([`FeedbackSettings::decouple`], on by default). The split is
//! [`crate::decouple::feedback_decoupled_blocks`], which also links the inputs that a cross weight
//! R_ij couples (R_ij enters P_i here); the paper's game, whose R_ij are diagonal, splits into the
//! same longitudinal (12 states) and lateral (14 states) blocks as for the open-loop solver.
//! [`FeedbackSolver::update_feedforward`] recomputes only the affine terms for new references.
//!
//! [`stationary_feedback_nash`] splits a decoupled game the same way. Not done: a stationary
//! feedforward (the stationary gains do not depend on c or r_i).

mod certificate;
mod decoupled;
#[cfg(feature = "serde")]
mod json;
mod stationary;
mod step;

use faer::{ColRef, Mat, MatMut, MatRef, Par};

use crate::decouple::Block;
use crate::equilibrium::Equilibrium;
use crate::error::{DgameError, MatrixKind, MatrixName};
use crate::game::Game;
use crate::solution::{Diagnostics, Solution};
use crate::stage::{StageConditioning, StageTolerances};
use step::{Next, Out, Step};

pub use certificate::{
    FeedbackCertificate, FeedbackPlayerGap, certify_feedback, certify_stationary,
};
#[cfg(feature = "serde")]
pub use json::{FeedbackCertificateJson, FeedbackFile, StationaryFile};
pub use stationary::{
    MAX_LYAPUNOV_STEPS, MAX_STATIONARY_FLOPS, StationaryFeedback, StationaryMethod,
    lyapunov_step_flops, stationary_certificate_iteration_flops, stationary_feedback_nash,
    stationary_iteration_cap, stationary_iteration_flops, stationary_worst_iteration_flops,
};

/// Largest [`FeedbackSettings::max_iterations`].
pub const MAX_ITERATIONS: usize = 100_000_000;

/// Typed, validated settings of the feedback solvers.
///
/// `#[non_exhaustive]`: start from [`FeedbackSettings::default`] and the `with_*` methods.
///
/// ```
/// use dgame::FeedbackSettings;
/// let s = FeedbackSettings::default().with_tolerance(1e-10).with_max_iterations(500);
/// assert!(s.validate().is_ok());
/// assert!(FeedbackSettings::default().with_max_iterations(0).validate().is_err());
/// ```
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FeedbackSettings {
    /// A stage system whose smallest/largest |LU pivot| is at or below this is rejected
    /// ([`DgameError::SingularStage`]). Default 1e-14. Must be in [0, 1).
    pub pivot_tolerance: f64,
    /// A stage system whose reciprocal 1-norm condition number is at or below this is rejected.
    /// Default 1e-12. Must be in [0, 1).
    pub rcond_tolerance: f64,
    /// Stationary iteration: stop when max_i ||P_i^(t+1) - P_i^(t)||_max / max(1, ||P_i^(t+1)||_max)
    /// is at or below this. Default 1e-12. Must be finite and in (0, 1).
    pub tolerance: f64,
    /// Stationary iteration: most iterations (stages) before [`DgameError::NotConverged`].
    /// Default 100 000. Must be in 1..=[`MAX_ITERATIONS`], and the iterations' work at most
    /// [`MAX_STATIONARY_FLOPS`] for the game ([`DgameError::TooMuchWork`], checked by
    /// [`stationary_feedback_nash`] and [`certify_stationary`] before the first iteration).
    pub max_iterations: usize,
    /// Solve a game that splits exactly into independent sub-games one sub-game at a time, the
    /// stationary solve included (see
    /// [`crate::decouple::feedback_decoupled_blocks`]: unlike the open-loop split, the cross
    /// weights R_ij couple inputs too). Same equilibrium up to rounding. Default true (as
    /// [`crate::SolverSettings::decouple`]).
    pub decouple: bool,
    /// faer parallelism for the dense kernels. Default `Par::Seq`.
    pub par: Par,
    /// How [`stationary_feedback_nash`] finds its fixed point. Default
    /// [`StationaryMethod::Lyapunov`] (with the fixed-point iteration as its fallback).
    pub stationary_method: StationaryMethod,
}

impl Default for FeedbackSettings {
    fn default() -> Self {
        Self {
            pivot_tolerance: 1e-14,
            rcond_tolerance: 1e-12,
            tolerance: 1e-12,
            max_iterations: 100_000,
            decouple: true,
            par: Par::Seq,
            stationary_method: StationaryMethod::Lyapunov,
        }
    }
}

impl FeedbackSettings {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }
    /// With [`FeedbackSettings::pivot_tolerance`] set.
    pub fn with_pivot_tolerance(mut self, v: f64) -> Self {
        self.pivot_tolerance = v;
        self
    }
    /// With [`FeedbackSettings::rcond_tolerance`] set.
    pub fn with_rcond_tolerance(mut self, v: f64) -> Self {
        self.rcond_tolerance = v;
        self
    }
    /// With [`FeedbackSettings::tolerance`] set.
    pub fn with_tolerance(mut self, v: f64) -> Self {
        self.tolerance = v;
        self
    }
    /// With [`FeedbackSettings::max_iterations`] set.
    pub fn with_max_iterations(mut self, v: usize) -> Self {
        self.max_iterations = v;
        self
    }
    /// With [`FeedbackSettings::decouple`] set.
    pub fn with_decouple(mut self, decouple: bool) -> Self {
        self.decouple = decouple;
        self
    }
    /// With [`FeedbackSettings::par`] set.
    pub fn with_par(mut self, par: Par) -> Self {
        self.par = par;
        self
    }
    /// With [`FeedbackSettings::stationary_method`] set.
    pub fn with_stationary_method(mut self, method: StationaryMethod) -> Self {
        self.stationary_method = method;
        self
    }
    /// Checks every field's range ([`DgameError::InvalidSetting`] names the field).
    pub fn validate(&self) -> Result<(), DgameError> {
        crate::settings::check_stage_tolerances(self.pivot_tolerance, self.rcond_tolerance)?;
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(DgameError::InvalidSetting {
                field: "tolerance",
                value: self.tolerance,
                reason: "must be finite and in (0, 1)",
            });
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(DgameError::InvalidSetting {
                field: "max_iterations",
                value: self.max_iterations as f64,
                reason: "must be in 1..=100000000 (dgame::feedback::MAX_ITERATIONS)",
            });
        }
        Ok(())
    }
    pub(crate) fn stage_tolerances(&self) -> StageTolerances {
        StageTolerances {
            pivot: self.pivot_tolerance,
            rcond: self.rcond_tolerance,
        }
    }
}

/// The result of the feedback recursion: the laws u_i\[k\] = -K_i\[k\] x - k_i\[k\] and the value
/// functions V_i\[k\](x) = 1/2 x^T P_i\[k\] x - p_i\[k\]^T x + const_i\[k\] (see the module docs).
///
/// Player indices are 0-based; the accessors panic on an out-of-range player or stage, like slice
/// indexing.
#[derive(Clone, Debug)]
pub struct FeedbackSolution {
    /// Storage shared with the open-loop layout: `gains[k]` = [K\[k\] | k\[k\]], `p[k]` = stacked
    /// P_i\[k\], `phi[k]` = [F\[k\] | d\[k\]], `kinv[k]` = the stage matrix's inverse, conditioning.
    /// (`alpha` is unused.)
    inner: Solution,
    /// [p_1\[k\] | ... | p_P\[k\]] (n x P), k = 0..N.
    lin: Vec<Mat<f64>>,
    /// const_i\[k\] at `consts[k * P + i]`, k = 0..N.
    consts: Vec<f64>,
}

impl FeedbackSolution {
    fn zeros(game: &Game) -> Self {
        let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
        FeedbackSolution {
            inner: Solution::zeros(game, false),
            lin: (0..=nh).map(|_| Mat::zeros(n, np)).collect(),
            consts: vec![0.0; (nh + 1) * np],
        }
    }
    fn copy_from(&mut self, other: &FeedbackSolution) {
        self.inner.copy_from(&other.inner);
        for (d, s) in self.lin.iter_mut().zip(&other.lin) {
            d.copy_from(s);
        }
        self.consts.copy_from_slice(&other.consts);
    }
    /// Number of players P.
    pub fn players(&self) -> usize {
        self.inner.players()
    }
    /// Horizon N.
    pub fn horizon(&self) -> usize {
        self.inner.horizon()
    }
    /// State dimension n.
    pub fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }
    /// Feedback gain K_i\[k\] (m_i x n).
    pub fn gain(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.inner.gain(i, k)
    }
    /// Stacked K\[k\] = [K_1\[k\]; ...; K_P\[k\]] (sum m_i x n).
    pub fn gain_stacked(&self, k: usize) -> MatRef<'_, f64> {
        self.inner.gain_stacked(k)
    }
    /// Feedforward k_i\[k\] (m_i): u_i\[k\] = -K_i\[k\] x\[k\] - k_i\[k\]. Zero without drift and references.
    pub fn feedforward(&self, i: usize, k: usize) -> ColRef<'_, f64> {
        self.inner.feedforward(i, k)
    }
    /// Stacked feedforward k\[k\].
    pub fn feedforward_stacked(&self, k: usize) -> ColRef<'_, f64> {
        self.inner.feedforward_stacked(k)
    }
    /// Value matrix P_i\[k\], k = 0..N (P_i\[N\] = S_i), symmetric.
    pub fn cost_to_go(&self, i: usize, k: usize) -> MatRef<'_, f64> {
        self.inner.cost_to_go(i, k)
    }
    /// Linear term p_i\[k\] of V_i\[k\](x) = 1/2 x^T P_i x - p_i^T x + const_i, k = 0..N
    /// (p_i\[N\] = S_i r_i\[N\]).
    pub fn value_offset(&self, i: usize, k: usize) -> ColRef<'_, f64> {
        self.lin[k].col(i)
    }
    /// Constant const_i\[k\] of V_i\[k\], k = 0..N.
    pub fn value_constant(&self, i: usize, k: usize) -> f64 {
        self.consts[k * self.players() + i]
    }
    /// V_i\[k\](x): player i's cost from stage k and state x when everyone plays the equilibrium
    /// laws (so V_i\[0\](x\[0\]) = Gamma_i). `x` must have n entries.
    pub fn value(&self, i: usize, k: usize, x: &[f64]) -> Result<f64, DgameError> {
        let n = self.state_dim();
        check_len(MatrixKind::X0, n, x.len())?;
        let (p, l) = (self.cost_to_go(i, k), self.value_offset(i, k));
        let mut v = self.value_constant(i, k);
        for c in 0..n {
            let mut px = 0.0;
            for r in 0..n {
                px += p[(r, c)] * x[r];
            }
            v += x[c] * (0.5 * px - l[c]);
        }
        Ok(v)
    }
    /// Closed-loop transition F\[k\] = A\[k\] - sum_j B_j\[k\] K_j\[k\].
    pub fn transition(&self, k: usize) -> MatRef<'_, f64> {
        self.inner.transition(k)
    }
    /// Closed-loop offset d\[k\] = c\[k\] - sum_j B_j\[k\] k_j\[k\].
    pub fn transition_offset(&self, k: usize) -> ColRef<'_, f64> {
        self.inner.transition_offset(k)
    }
    /// Conditioning of stage k's system.
    pub fn stage_conditioning(&self, k: usize) -> StageConditioning {
        self.inner.stage_conditioning(k)
    }
    /// Worst conditioning over the horizon.
    pub fn diagnostics(&self) -> Diagnostics {
        self.inner.diagnostics()
    }
}

/// Owns a [`Game`] and every buffer of the feedback recursion: after [`FeedbackSolver::new`],
/// [`FeedbackSolver::solve`], [`FeedbackSolver::update_feedforward`],
/// [`FeedbackSolver::equilibrium`] and [`FeedbackSolver::first_stage_input`] do not allocate.
/// Mirrors the open-loop [`crate::Solver`]: the same decoupling (with the cross weights as extra
/// couplings), the same stale-feedforward rule after [`FeedbackSolver::reference_mut`].
///
/// ```
/// use dgame::faer::Mat;
/// use dgame::{FeedbackSettings, FeedbackSolver, Game, Player};
/// let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
/// let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
/// let eye = Mat::<f64>::identity(2, 2);
/// let r = |v: f64| Mat::from_fn(1, 1, |_, _| v);
/// let game = Game::builder(20)
///     .dynamics(a)
///     .player(Player::new(b.clone()).state_weight(eye.clone()).terminal_weight(eye.clone()).input_weight(r(1.0)))
///     .player(Player::new(b).state_weight(eye.clone()).terminal_weight(eye).input_weight(r(2.0)))
///     .build()?;
/// let mut solver = FeedbackSolver::new(game, FeedbackSettings::default())?;
/// solver.solve()?;
/// let costs = solver.equilibrium(&[1.0, 0.0])?.costs().to_vec();
/// // The value functions give the same costs.
/// let v = solver.solution()?.value(0, 0, &[1.0, 0.0])?;
/// assert!((v - costs[0]).abs() < 1e-12 * costs[0]);
/// assert!(solver.certificate()?.max_gap_rel() < 1e-9);
/// # Ok::<(), dgame::DgameError>(())
/// ```
pub struct FeedbackSolver {
    game: Game,
    settings: FeedbackSettings,
    sol: FeedbackSolution,
    eq: Equilibrium,
    state: State,
    /// The groups solved independently (one group holding everything: the dense recursion).
    blocks: Vec<Block>,
    engine: Engine,
    /// n x 3 and M x 3 work columns of the feedforward update and the forward pass.
    vx: Mat<f64>,
    vu: Mat<f64>,
}

/// Which recursion solves the game.
enum Engine {
    /// The whole game at once.
    Dense(Box<Step>),
    /// Two or more independent sub-games.
    Decoupled(Box<decoupled::Decoupled>),
}

/// Whether the solution buffers hold a valid solution of the current game (as the open-loop
/// [`crate::Solver`]'s).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum State {
    /// No successful solve yet, or the last one failed.
    Unsolved,
    /// Gains, value functions and feedforward terms match the game.
    Solved,
    /// The gains K_i\[k\] and P_i\[k\] match the game, but the references changed since the
    /// feedforward terms (k_i, d, p_i, const_i) were computed.
    FeedforwardStale,
}

impl core::fmt::Debug for FeedbackSolver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("FeedbackSolver")
            .field("game", &self.game)
            .field("settings", &self.settings)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

impl FeedbackSolver {
    /// Validates `settings`, checks the size limits ([`crate::limits`]) and allocates every buffer.
    pub fn new(game: Game, settings: FeedbackSettings) -> Result<FeedbackSolver, DgameError> {
        settings.validate()?;
        let (n, mt) = (game.state_dim(), game.total_inputs());
        crate::limits::check_stored_values(
            n,
            mt,
            game.players(),
            game.horizon(),
            game.stores_per_stage(),
            false,
        )?;
        let sol = FeedbackSolution::zeros(&game);
        let eq = Equilibrium::zeros(&game);
        let decoupled = if settings.decouple {
            decoupled::Decoupled::new(&game, &settings)?
        } else {
            None
        };
        let (blocks, engine) = match decoupled {
            Some(d) => (
                d.blocks().cloned().collect(),
                Engine::Decoupled(Box::new(d)),
            ),
            None => (
                vec![Block {
                    states: (0..n).collect(),
                    inputs: (0..mt).collect(),
                }],
                Engine::Dense(Box::new(Step::new(&game, settings.par))),
            ),
        };
        Ok(FeedbackSolver {
            sol,
            eq,
            state: State::Unsolved,
            blocks,
            engine,
            vx: Mat::zeros(n, 3),
            vu: Mat::zeros(mt, 3),
            game,
            settings,
        })
    }

    /// A second solver for the same game and settings holding the same solution, with buffers of
    /// its own (allocates as [`FeedbackSolver::new`]).
    pub fn try_clone(&self) -> Result<FeedbackSolver, DgameError> {
        let mut s = FeedbackSolver::new(self.game.clone(), self.settings)?;
        s.sol.copy_from(&self.sol);
        s.eq.copy_from(&self.eq);
        s.state = self.state;
        Ok(s)
    }

    /// The game.
    pub fn game(&self) -> &Game {
        &self.game
    }
    /// The settings.
    pub fn settings(&self) -> &FeedbackSettings {
        &self.settings
    }

    /// Runs the backward recursion from P_i\[N\] = S_i, p_i\[N\] = S_i r_i\[N\] (module docs).
    /// Allocation-free. Fails with [`DgameError::SingularStage`] at the first (largest) stage k
    /// whose system is singular or ill-conditioned, with [`DgameError::NonFiniteSolution`] on
    /// overflow and with [`DgameError::NonFinite`] for a non-finite reference.
    pub fn solve(&mut self) -> Result<&FeedbackSolution, DgameError> {
        self.state = State::Unsolved;
        self.game.check_references()?;
        match &mut self.engine {
            Engine::Dense(step) => backward(&self.game, step, &mut self.sol, &self.settings)?,
            Engine::Decoupled(d) => d.solve(&self.game, &self.settings, &mut self.sol)?,
        }
        self.state = State::Solved;
        Ok(&self.sol)
    }

    /// The independent sub-games this solver solves one by one: the exact feedback decoupling of
    /// the game ([`crate::decouple::feedback_decoupled_blocks`]) when
    /// [`FeedbackSettings::decouple`] is set, else (or when the game does not split) one block
    /// holding every state and input (the dense recursion).
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Writable references of player i (n x (N+1), column k = r_i\[k\]; see [`Game::reference_mut`]).
    /// Marks the feedforward stale (as [`crate::Solver::reference_mut`]): until
    /// [`FeedbackSolver::update_feedforward`] (cheap) or [`FeedbackSolver::solve`] runs,
    /// [`FeedbackSolver::solution`], [`FeedbackSolver::equilibrium`],
    /// [`FeedbackSolver::first_stage_input`] and [`FeedbackSolver::certificate`] fail with
    /// [`DgameError::FeedforwardStale`]; [`FeedbackSolver::first_stage_gain`] stays valid.
    /// Allocation-free. The values are checked (finite) by those calls.
    pub fn reference_mut(&mut self, i: usize) -> Result<MatMut<'_, f64>, DgameError> {
        if self.state == State::Solved {
            self.state = State::FeedforwardStale;
        }
        self.game.reference_mut(i)
    }

    /// Recomputes only the affine terms for the current drift and references: k_i\[k\], d\[k\],
    /// p_i\[k\] and const_i\[k\], reusing the stage systems' inverses, the gains K_i\[k\] and the
    /// P_i\[k\] of the last [`FeedbackSolver::solve`] (which do not depend on c or r_i). Per stage,
    /// from Z_i = P_i\[k+1\], z_i = p_i\[k+1\]:
    ///
    /// k = M^{-1} f with f_i = B_i^T (Z_i c - z_i); d = c - B k; y_i = Z_i d - z_i;
    /// p_i\[k\] = Q_i r_i - F^T y_i - K^T R_i k (R_i = blockdiag_j R_ij);
    /// const_i\[k\] = const_i\[k+1\] + 1/2 r_i^T Q_i r_i + 1/2 k^T R_i k + 1/2 d^T Z_i d - z_i^T d.
    ///
    /// About P (6 n^2 + 2 n M) + 4 n M flops per stage; allocation-free. Clears the stale mark;
    /// fails with [`DgameError::NotSolved`] before a successful solve, with
    /// [`DgameError::NonFinite`] on a non-finite reference and with
    /// [`DgameError::NonFiniteSolution`] on overflow (the feedforward then stays stale).
    pub fn update_feedforward(&mut self) -> Result<&FeedbackSolution, DgameError> {
        if self.state == State::Unsolved {
            return Err(DgameError::NotSolved);
        }
        self.state = State::FeedforwardStale;
        self.game.check_references()?;
        feedforward(
            &self.game,
            &mut self.sol,
            self.vx.as_mut(),
            self.vu.as_mut(),
            self.settings.par,
        )?;
        self.state = State::Solved;
        Ok(&self.sol)
    }

    /// The last solution: [`DgameError::NotSolved`] before a successful [`FeedbackSolver::solve`],
    /// [`DgameError::FeedforwardStale`] after a reference change not yet followed by
    /// [`FeedbackSolver::update_feedforward`] or [`FeedbackSolver::solve`].
    pub fn solution(&self) -> Result<&FeedbackSolution, DgameError> {
        self.check_current()?;
        Ok(&self.sol)
    }
    fn check_current(&self) -> Result<(), DgameError> {
        match self.state {
            State::Solved => Ok(()),
            State::Unsolved => Err(DgameError::NotSolved),
            State::FeedforwardStale => Err(DgameError::FeedforwardStale),
        }
    }

    /// Stacked first-stage gain K\[0\] (sum m_i x n): the receding-horizon law is
    /// u\[0\] = -K\[0\] x0 - k\[0\]. K\[0\] does not depend on x0, the drift or the references,
    /// so it stays valid while the feedforward is stale ([`DgameError::NotSolved`] only before a
    /// successful solve).
    pub fn first_stage_gain(&self) -> Result<MatRef<'_, f64>, DgameError> {
        if self.state == State::Unsolved {
            return Err(DgameError::NotSolved);
        }
        Ok(self.sol.gain_stacked(0))
    }

    /// Writes u\[0\] = -K\[0\] x0 - k\[0\] (stacked, sum m_i) into `u`. Allocation-free.
    pub fn first_stage_input(&self, x0: &[f64], u: &mut [f64]) -> Result<(), DgameError> {
        self.check_current()?;
        let (n, mt) = (self.game.state_dim(), self.game.total_inputs());
        check_len(MatrixKind::X0, n, x0.len())?;
        check_len(MatrixKind::U, mt, u.len())?;
        let gk = self.sol.inner.gains[0].as_ref();
        for (r, ur) in u.iter_mut().enumerate() {
            let mut acc = gk[(r, n)];
            for (c, xc) in x0.iter().enumerate() {
                acc += gk[(r, c)] * xc;
            }
            *ur = -acc;
        }
        Ok(())
    }

    /// The equilibrium from `x0`: x\[k+1\] = A x\[k\] + B u\[k\] + c\[k\] with
    /// u\[k\] = -K\[k\] x\[k\] - k\[k\], and the costs Gamma_i. Allocation-free. Fails with
    /// [`DgameError::NonFiniteEquilibrium`] on overflow.
    pub fn equilibrium(&mut self, x0: &[f64]) -> Result<&Equilibrium, DgameError> {
        self.check_current()?;
        check_len(MatrixKind::X0, self.game.state_dim(), x0.len())?;
        self.eq.compute(
            &self.game,
            &self.sol.inner,
            x0,
            self.vx.as_mut(),
            self.vu.as_mut().col_mut(0),
            self.settings.par,
        )?;
        Ok(&self.eq)
    }

    /// The [`certify_feedback`] certificate of the last solution (allocates; a diagnostic).
    pub fn certificate(&self) -> Result<FeedbackCertificate, DgameError> {
        self.check_current()?;
        certify_feedback(&self.game, &self.sol)
    }
}

/// The dense backward recursion of `g` into `s` (the whole game, or one sub-game of a decoupled
/// one). Allocation-free. Fails with [`DgameError::SingularStage`] at the first (largest) failing
/// stage and with [`DgameError::NonFiniteSolution`] on overflow.
fn backward(
    g: &Game,
    step: &mut Step,
    s: &mut FeedbackSolution,
    settings: &FeedbackSettings,
) -> Result<(), DgameError> {
    let (np, nh) = (g.players(), g.horizon());
    let affine = g.is_affine();
    let par = settings.par;
    let tol = settings.stage_tolerances();
    step::terminal(
        g,
        s.inner.p[nh].as_mut(),
        s.lin[nh].as_mut(),
        &mut s.consts[nh * np..],
        par,
    );
    let mut diag = Diagnostics::none();
    for k in (0..nh).rev() {
        let (p_lo, p_hi) = s.inner.p.split_at_mut(k + 1);
        let (l_lo, l_hi) = s.lin.split_at_mut(k + 1);
        let (c_lo, c_hi) = s.consts.split_at_mut((k + 1) * np);
        let next = Next {
            p: p_hi[0].as_ref(),
            lin: l_hi[0].as_ref(),
            consts: &c_hi[..np],
        };
        let out = Out {
            kinv: s.inner.kinv[k].as_mut(),
            gains: s.inner.gains[k].as_mut(),
            phi: s.inner.phi[k].as_mut(),
            p: p_lo[k].as_mut(),
            lin: l_lo[k].as_mut(),
            consts: &mut c_lo[k * np..],
        };
        let (cond, norms) = step
            .run(g, k, affine, next, out, tol, par)
            .map_err(|e| step::stage_error(e, k))?;
        s.inner.conditioning[k] = cond;
        s.inner.norms[k] = norms;
        diag.record(k, cond);
    }
    if !s.inner.p[0].as_ref().is_all_finite() {
        return Err(DgameError::NonFiniteSolution {
            quantity: "cost-to-go P_i",
            stage: 0,
        });
    }
    if !s.lin[0].as_ref().is_all_finite() || !s.consts[..np].iter().all(|c| c.is_finite()) {
        return Err(DgameError::NonFiniteSolution {
            quantity: "value offsets p_i",
            stage: 0,
        });
    }
    s.inner.diagnostics = diag;
    Ok(())
}

fn check_len(kind: MatrixKind, expected: usize, found: usize) -> Result<(), DgameError> {
    if found != expected {
        return Err(DgameError::Length {
            matrix: MatrixName::new(kind),
            expected,
            found,
        });
    }
    Ok(())
}

/// The affine part of the feedback recursion alone (see [`FeedbackSolver::update_feedforward`]),
/// reusing M\[k\]^{-1}, [K | .], [F | .] and P_i\[k\] already in `s`. `vx` is n x 3, `vu` is
/// M x 3. Allocation-free.
fn feedforward(
    g: &Game,
    s: &mut FeedbackSolution,
    mut vx: MatMut<'_, f64>,
    mut vu: MatMut<'_, f64>,
    par: Par,
) -> Result<(), DgameError> {
    use faer::Accum;
    use faer::linalg::matmul::matmul;
    use faer::reborrow::{Reborrow, ReborrowMut};
    let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
    let (off, dims) = (g.input_offsets(), g.input_dims());
    step::terminal(
        g,
        s.inner.p[nh].as_mut(),
        s.lin[nh].as_mut(),
        &mut s.consts[nh * np..],
        par,
    );
    for k in (0..nh).rev() {
        let (l_lo, l_hi) = s.lin.split_at_mut(k + 1);
        let (c_lo, c_hi) = s.consts.split_at_mut((k + 1) * np);
        let (zl_next, c_next) = (l_hi[0].as_ref(), &c_hi[..np]);
        let (lin_k, c_k) = (&mut l_lo[k], &mut c_lo[k * np..(k + 1) * np]);
        let z_next = s.inner.p[k + 1].as_ref();
        let (mut f, rest) = vu.rb_mut().split_at_col_mut(1);
        let (mut kf, mut rk) = rest.split_at_col_mut(1);
        // f_i = B_i^T (Z_i c - z_i).
        for i in 0..np {
            let mut w = vx.rb_mut().col_mut(0);
            for (wr, zr) in w.rb_mut().iter_mut().zip(zl_next.col(i).iter()) {
                *wr = -zr;
            }
            if let Some(c) = g.c(k) {
                matmul(
                    w.rb_mut().as_mat_mut(),
                    Accum::Add,
                    z_next.subrows(i * n, n),
                    c.as_mat(),
                    1.0,
                    par,
                );
            }
            matmul(
                f.rb_mut().subrows_mut(off[i], dims[i]),
                Accum::Replace,
                g.b_transpose(k).subrows(off[i], dims[i]),
                w.as_mat(),
                1.0,
                par,
            );
        }
        // k = M^{-1} f.
        matmul(
            kf.rb_mut(),
            Accum::Replace,
            s.inner.kinv[k].as_ref(),
            f.rb(),
            1.0,
            par,
        );
        if !kf.rb().is_all_finite() {
            return Err(DgameError::NonFiniteSolution {
                quantity: "feedback gains [K | k]",
                stage: k,
            });
        }
        s.inner.gains[k]
            .as_mut()
            .col_mut(n)
            .copy_from(kf.rb().col(0));
        // d = c - B k.
        let phi = &mut s.inner.phi[k];
        {
            let mut d = phi.as_mut().col_mut(n);
            match g.c(k) {
                Some(c) => d.copy_from(c),
                None => d.fill(0.0),
            }
            matmul(d.as_mat_mut(), Accum::Add, g.b(k), kf.rb(), -1.0, par);
        }
        let phi = phi.as_ref();
        let d = phi.col(n);
        let kk = s.inner.gains[k].as_ref().subcols(0, n);
        for i in 0..np {
            // rk = R_i k (block j: R_ij k_j; zero for an absent R_ij).
            for j in 0..np {
                let mut blk = rk.rb_mut().subrows_mut(off[j], dims[j]);
                match g.r(i, j, k) {
                    Some(rij) => matmul(
                        blk.rb_mut(),
                        Accum::Replace,
                        rij,
                        kf.rb().subrows(off[j], dims[j]),
                        1.0,
                        par,
                    ),
                    None => blk.fill(0.0),
                }
            }
            let (mut y, mut qr) = vx.rb_mut().split_at_col_mut(1);
            let mut y = y.rb_mut().col_mut(0);
            // y = Z_i d - z_i; const terms 1/2 d^T Z_i d - z_i^T d = 1/2 d^T (y - z_i).
            matmul(
                y.rb_mut().as_mat_mut(),
                Accum::Replace,
                z_next.subrows(i * n, n),
                d.as_mat(),
                1.0,
                par,
            );
            let zi = zl_next.col(i);
            let mut cst = 0.0;
            for r in 0..n {
                y[r] -= zi[r];
                cst += 0.5 * d[r] * (y[r] - zi[r]);
            }
            for r in 0..kf.nrows() {
                cst += 0.5 * kf[(r, 0)] * rk[(r, 0)];
            }
            // p_i = Q_i r_i - F^T y - K^T R_i k.
            let mut lin = lin_k.as_mut().col_mut(i);
            matmul(
                lin.rb_mut().as_mat_mut(),
                Accum::Replace,
                phi.subcols(0, n).transpose(),
                y.rb().as_mat(),
                -1.0,
                par,
            );
            matmul(
                lin.rb_mut().as_mat_mut(),
                Accum::Add,
                kk.transpose(),
                rk.rb(),
                -1.0,
                par,
            );
            if g.has_reference(i) {
                let rr = g.reference(i).col(k);
                let mut qr = qr.rb_mut().col_mut(0);
                matmul(
                    qr.rb_mut().as_mat_mut(),
                    Accum::Replace,
                    g.q(i, k),
                    rr.as_mat(),
                    1.0,
                    par,
                );
                for r in 0..n {
                    lin[r] += qr[r];
                    cst += 0.5 * rr[r] * qr[r];
                }
            }
            c_k[i] = c_next[i] + cst;
        }
    }
    if !s.lin[0].as_ref().is_all_finite() || !s.consts[..np].iter().all(|c| c.is_finite()) {
        return Err(DgameError::NonFiniteSolution {
            quantity: "value offsets p_i",
            stage: 0,
        });
    }
    Ok(())
}
