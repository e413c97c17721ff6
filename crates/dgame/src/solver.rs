//! [`Solver`], the one solver core of every equilibrium: it owns a game, its solution and every
//! buffer; runs the backward recursion of the equilibrium its settings name (dense or decoupled),
//! the feedforward update, the forward pass and the receding-horizon first-stage law, and never
//! hands out a feedforward that is stale with respect to the game's references.
//!
//! An equilibrium plugs in through [`crate::engine`]: its dense backward recursion on one game's
//! buffers ([`crate::engine::Recursion`]), its feedforward update and the terms its solution adds
//! (which the decoupling layer scatters); its certificate is the one `match` on the kind here
//! ([`Solver::certificate`]). The state machine, the decoupling into
//! sub-games ([`crate::decouple`], [`crate::engine::Decoupled`]), the forward pass and the
//! first-stage law are shared.

use faer::{Mat, MatMut, MatRef};

use crate::certificate::{Certificate, certify};
use crate::decouple::Block;
use crate::engine::{self, Decoupled, Recursion};

use crate::equilibrium::Equilibrium;
use crate::error::{BuildError, MatrixKind, MatrixName, SolveError};
use crate::feedback::certify_feedback;
use crate::game::Game;
use crate::information::InformationStructure;
use crate::settings::SolverSettings;
use crate::solution::Solution;

/// Whether the solution buffers hold a valid solution of the current game.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum State {
    /// No successful solve yet, or the last one failed.
    Unsolved,
    /// Gains and feedforward terms match the game.
    Solved,
    /// The gains match the game, but the references changed since the feedforward terms were
    /// computed ([`Solver::reference_mut`], [`Solver::game_mut`]).
    FeedforwardStale,
}

/// Which recursion solves the game.
enum Engine {
    /// The whole game at once.
    Dense(Box<Recursion>),
    /// Two or more independent sub-games.
    Decoupled(Box<Decoupled>),
}

/// The solver of every equilibrium ([`SolverSettings::equilibrium`]: open-loop by default, or
/// feedback). Owns a [`Game`] and every buffer of the recursion: after [`Solver::new`], [`Solver::solve`],
/// [`Solver::update_feedforward`], [`Solver::equilibrium`] and [`Solver::first_stage_input`] do not
/// allocate.
///
/// **Stale feedforward.** The feedforward terms h\[k\] (and d\[k\], alpha_i\[k\]) depend on the
/// references r_i; the gains H\[k\] and P_i\[k\] do not. Writing references through
/// [`Solver::reference_mut`], [`Solver::clear_references`] or [`Solver::game_mut`] marks the
/// feedforward stale: until [`Solver::update_feedforward`] (cheap) or [`Solver::solve`] runs,
/// [`Solver::solution`], [`Solver::equilibrium`], [`Solver::first_stage_input`] and
/// [`Solver::certificate`] fail with [`SolveError::FeedforwardStale`] instead of returning a control
/// computed for the old references. [`Solver::first_stage_gain`] stays available (H\[0\] does not
/// depend on the references).
///
/// ```
/// use dgame::{DgameError, Game, Player, SolveError, Solver, SolverSettings};
/// use dgame::faer::{Col, Mat};
/// let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
/// let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
/// let eye = Mat::<f64>::identity(2, 2);
/// let player = |r: f64| {
///     Player::new(b.clone())
///         .state_weight(eye.clone())
///         .terminal_weight(eye.clone())
///         .input_weight(Mat::from_fn(1, 1, |_, _| r))
///         .reference(Col::zeros(2))
/// };
/// let game = Game::builder(20).dynamics(a).player(player(1.0)).player(player(2.0)).build()?;
/// let mut solver = Solver::new(game, SolverSettings::default())?;
/// solver.solve()?;
/// let mut u = [0.0; 2];
/// solver.first_stage_input(&[1.0, 0.0], &mut u)?;
/// // A receding-horizon step: new references, then the cheap feedforward update.
/// solver.reference_mut(0)?.fill(0.5);
/// assert_eq!(solver.first_stage_input(&[1.0, 0.0], &mut u), Err(SolveError::FeedforwardStale));
/// solver.update_feedforward()?;
/// solver.first_stage_input(&[1.0, 0.0], &mut u)?;
/// # Ok::<(), DgameError>(())
/// ```
pub struct Solver {
    game: Game,
    settings: SolverSettings,
    sol: Solution,
    eq: Equilibrium,
    state: State,
    /// The groups solved independently (one group holding everything: the dense recursion).
    blocks: Vec<Block>,
    engine: Engine,
    /// n x w and M x w work columns of the feedforward update and the forward pass (w = 2
    /// open-loop, 3 feedback).
    vx: Mat<f64>,
    vu: Mat<f64>,
}

impl core::fmt::Debug for Solver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Solver")
            .field("game", &self.game)
            .field("settings", &self.settings)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

impl Solver {
    /// Validates `settings`, checks the size limits ([`crate::limits`]) and allocates every buffer
    /// for `game` and `settings.equilibrium`.
    pub fn new(game: Game, settings: SolverSettings) -> Result<Solver, BuildError> {
        settings.validate()?;
        let (n, mt) = (game.state_dim(), game.total_inputs());
        // `Game::new` checked the sizes without psi; psi adds (N+1) n^2 values.
        crate::limits::check_stored_values(
            n,
            mt,
            game.players(),
            game.horizon(),
            game.stores_per_stage(),
            settings.compute_psi,
        )?;
        // Allocation order as before the module split (solution, equilibrium, then the recursion's
        // work buffers): the buffers' relative addresses change the cache behaviour measurably.
        let sol = Solution::zeros(&game, settings.equilibrium, settings.compute_psi);
        let eq = Equilibrium::zeros(&game);
        let decoupled = if settings.decouple {
            Decoupled::new(&game, &settings)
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
                Engine::Dense(Box::new(Recursion::new(&game, &settings))),
            ),
        };
        let work = engine::work_columns(settings.equilibrium);
        Ok(Solver {
            sol,
            eq,
            blocks,
            engine,
            vx: Mat::zeros(n, work),
            vu: Mat::zeros(mt, work),
            game,
            settings,
            state: State::Unsolved,
        })
    }

    /// A second solver for the same game and settings that holds the same solution (and the same
    /// stale mark), with buffers of its own: a receding-horizon controller designed once can start
    /// many runs without solving the game again. Allocates as [`Solver::new`] does, in the same
    /// order; copies the solution in place.
    ///
    /// # Errors
    /// None in practice: `self` passed the same checks in [`Solver::new`]. The `Result` keeps the
    /// constructor's checks honest instead of assuming them.
    pub fn try_clone(&self) -> Result<Solver, BuildError> {
        let mut s = Solver::new(self.game.clone(), self.settings)?;
        s.sol.copy_from(&self.sol);
        s.eq.copy_from(&self.eq);
        s.state = self.state;
        Ok(s)
    }

    /// The game.
    pub fn game(&self) -> &Game {
        &self.game
    }
    /// The game, mutable (for [`Game::reference_mut`] and [`Game::clear_references`]). Marks the
    /// feedforward stale (see [`Solver`]): call [`Solver::update_feedforward`] or [`Solver::solve`]
    /// before asking for a control. [`Solver::reference_mut`] is the direct way.
    pub fn game_mut(&mut self) -> &mut Game {
        self.mark_stale();
        &mut self.game
    }
    /// Replaces stage `k`'s dynamics ([`Game::set_stage_dynamics`], allocation-free) and marks the
    /// game unsolved: call [`Solver::solve`] before asking for a control.
    ///
    /// # Errors
    /// As [`Game::set_stage_dynamics`]; also [`BuildError::StageUpdate`] when this solver split the
    /// game into independent blocks (their structure came from the data it was built with: build
    /// the solver with `decouple = false` to change the dynamics).
    pub fn set_stage_dynamics(
        &mut self,
        k: usize,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        c: Option<faer::ColRef<'_, f64>>,
    ) -> Result<(), BuildError> {
        if self.blocks.len() > 1 {
            return Err(BuildError::StageUpdate {
                stage: k,
                reason: "the solver split the game into independent blocks (build it with decouple = false)",
            });
        }
        self.game.set_stage_dynamics(k, a, b, c)?;
        self.state = State::Unsolved;
        Ok(())
    }

    /// Writable references of player i (n x (N+1), column k = r_i\[k\]; see [`Game::reference_mut`]).
    /// Marks the feedforward stale; allocation-free. The values are checked (finite) by the next
    /// [`Solver::update_feedforward`] or [`Solver::solve`].
    pub fn reference_mut(&mut self, i: usize) -> Result<MatMut<'_, f64>, BuildError> {
        self.mark_stale();
        self.game.reference_mut(i)
    }
    /// Removes every reference ([`Game::clear_references`]); marks the feedforward stale.
    pub fn clear_references(&mut self) {
        self.mark_stale();
        self.game.clear_references();
    }
    fn mark_stale(&mut self) {
        if self.state == State::Solved {
            self.state = State::FeedforwardStale;
        }
    }
    /// The settings.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }
    /// The equilibrium this solver computes ([`SolverSettings::equilibrium`]).
    pub fn equilibrium_kind(&self) -> InformationStructure {
        self.settings.equilibrium
    }
    /// The last solution: [`SolveError::NotSolved`] before a successful [`Solver::solve`],
    /// [`SolveError::FeedforwardStale`] after a reference change not yet followed by
    /// [`Solver::update_feedforward`] or [`Solver::solve`].
    pub fn solution(&self) -> Result<&Solution, SolveError> {
        self.check_current()?;
        Ok(&self.sol)
    }
    fn check_current(&self) -> Result<(), SolveError> {
        match self.state {
            State::Solved => Ok(()),
            State::Unsolved => Err(SolveError::NotSolved),
            State::FeedforwardStale => Err(SolveError::FeedforwardStale),
        }
    }
    /// The independent sub-games this solver solves one by one: the exact decoupling of the game
    /// for its equilibrium ([`crate::decouple::decoupled_blocks`],
    /// [`crate::decouple::feedback_decoupled_blocks`]) when [`SolverSettings::decouple`] is set,
    /// else (or when the game does not split) one block holding every state and input (the dense
    /// recursion).
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Runs the full backward recursion of the solver's equilibrium. Open-loop: from
    /// P_i\[N\] = S_i, alpha_i\[N\] = -S_i r_i\[N\], at every stage k = N-1..0 build and factor the
    /// stacked system
    /// sum_j (delta_ij R_ii + B_i^T P_i\[k+1\] B_j) [H_j | h_j] = [B_i^T P_i\[k+1\] A | B_i^T (P_i\[k+1\] c + alpha_i\[k+1\])],
    /// then P_i\[k\] = Q_i + A^T P_i\[k+1\] Phi\[k\] and
    /// alpha_i\[k\] = A^T (P_i\[k+1\] d\[k\] + alpha_i\[k+1\]) - Q_i r_i\[k\]. Feedback: the value
    /// recursion of [`crate::feedback`], from P_i\[N\] = S_i, p_i\[N\] = S_i r_i\[N\].
    /// Allocation-free. Fails with [`SolveError::SingularStage`] naming the first (largest) stage k
    /// whose system is singular or ill-conditioned, with [`SolveError::NonFiniteSolution`] on
    /// overflow and with [`BuildError::NonFinite`] for a non-finite reference.
    pub fn solve(&mut self) -> Result<&Solution, SolveError> {
        self.state = State::Unsolved;
        self.game.check_references()?;
        match &mut self.engine {
            Engine::Dense(d) => d.solve(&self.game, &self.settings, &mut self.sol)?,
            Engine::Decoupled(d) => d.solve(&self.game, &self.settings, &mut self.sol)?,
        }
        self.state = State::Solved;
        Ok(&self.sol)
    }

    /// Recomputes only the affine terms for the current drift c and references r_i, reusing the
    /// factored stage systems and P_i\[k\] of the last [`Solver::solve`] (the gains do not depend
    /// on the references). Open-loop: h\[k\], d\[k\], alpha_i\[k\], about 6 P n^2 flops per stage.
    /// Feedback: k_i\[k\], d\[k\], p_i\[k\] and const_i\[k\] (formulas at
    /// [`crate::feedback`]), about P (6 n^2 + 2 n M) + 4 n M flops per stage. Allocation-free. Clears the stale mark; fails with [`SolveError::NotSolved`] before a
    /// successful solve, with [`BuildError::NonFinite`] on a non-finite reference and with
    /// [`SolveError::NonFiniteSolution`] on overflow (the feedforward then stays stale).
    pub fn update_feedforward(&mut self) -> Result<&Solution, SolveError> {
        if self.state == State::Unsolved {
            return Err(SolveError::NotSolved);
        }
        self.state = State::FeedforwardStale;
        self.game.check_references()?;
        engine::feedforward(
            self.settings.equilibrium,
            &self.game,
            &mut self.sol,
            self.vx.as_mut(),
            self.vu.as_mut(),
            self.settings.par,
        )?;
        self.state = State::Solved;
        Ok(&self.sol)
    }

    /// The best-response certificate of the last solution (allocates; a diagnostic). Open-loop:
    /// of the equilibrium from `x0` ([`crate::certificate`]). Feedback: of the laws at every stage
    /// and state ([`certify_feedback`]; `x0` is checked for its length only).
    pub fn certificate(&mut self, x0: &[f64]) -> Result<Certificate, SolveError> {
        match self.settings.equilibrium {
            InformationStructure::OpenLoop => {
                self.equilibrium(x0)?;
                certify(&self.game, &self.eq).map(Certificate::OpenLoop)
            }
            InformationStructure::Feedback => {
                self.check_current()?;
                check_len(MatrixKind::X0, self.game.state_dim(), x0.len())?;
                certify_feedback(&self.game, &self.sol).map(Certificate::Feedback)
            }
        }
    }

    /// Stacked first-stage gain H\[0\] = [H_1\[0\]; ...; H_P\[0\]] (sum m_i x n) of the last solve: the
    /// receding-horizon law is u\[0\] = -H\[0\] x0 - h\[0\]. H\[0\] does not depend on x0, the drift or
    /// the references, so it stays valid while the feedforward is stale, and for a time-invariant
    /// game it can be computed once.
    pub fn first_stage_gain(&self) -> Result<MatRef<'_, f64>, SolveError> {
        if self.state == State::Unsolved {
            return Err(SolveError::NotSolved);
        }
        Ok(self.sol.gain_stacked(0))
    }

    /// Writes the first-stage equilibrium input u\[0\] = -H\[0\] x0 - h\[0\] (stacked, sum m_i) into `u`.
    /// Allocation-free; O(n sum m_i). Fails with [`SolveError::FeedforwardStale`] after a reference
    /// change not yet followed by [`Solver::update_feedforward`] or [`Solver::solve`].
    pub fn first_stage_input(&self, x0: &[f64], u: &mut [f64]) -> Result<(), SolveError> {
        self.check_current()?;
        let (n, mt) = (self.game.state_dim(), self.game.total_inputs());
        check_len(MatrixKind::X0, n, x0.len())?;
        check_len(MatrixKind::U, mt, u.len())?;
        let gk = self.sol.gains[0].as_ref();
        for (r, ur) in u.iter_mut().enumerate() {
            let mut acc = gk[(r, n)];
            for (c, xc) in x0.iter().enumerate() {
                acc += gk[(r, c)] * xc;
            }
            *ur = -acc;
        }
        Ok(())
    }

    /// The equilibrium for initial state `x0`: x\[k+1\] = A x\[k\] + B u\[k\] + c\[k\] with
    /// u\[k\] = -H\[k\] x\[k\] - h\[k\], and every player's cost Gamma_i. Allocation-free.
    /// Fails with [`SolveError::NonFiniteEquilibrium`] (the first non-finite state, input or cost,
    /// with its stage) when the values overflow f64, e.g. for x0 = 1e308, and with
    /// [`SolveError::FeedforwardStale`] as [`Solver::first_stage_input`] does.
    pub fn equilibrium(&mut self, x0: &[f64]) -> Result<&Equilibrium, SolveError> {
        self.check_current()?;
        check_len(MatrixKind::X0, self.game.state_dim(), x0.len())?;
        self.eq.compute(
            &self.game,
            &self.sol,
            x0,
            self.vx.as_mut(),
            self.vu.as_mut().col_mut(0),
            self.settings.par,
        )?;
        Ok(&self.eq)
    }
}

fn check_len(kind: MatrixKind, expected: usize, found: usize) -> Result<(), BuildError> {
    if found != expected {
        return Err(BuildError::Length {
            matrix: MatrixName::new(kind),
            expected,
            found,
        });
    }
    Ok(())
}
