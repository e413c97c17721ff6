//! # rollnash-rhc: the rolling (receding-horizon) Nash controller, open-loop or feedback
//!
//! At every sample `j` the controller measures `x[j]`, forms `x_delta = x[j] - x_ref[j]` and solves
//! an open-loop Nash game over the `N` steps of its [`dgame::Game`]
//!
//! ```text
//! x[k+1] = A x[k] + sum_i B_i u_i[k],   x[0] = x_delta,
//! Gamma_i = 1/2 (x[N] - r_i[N])^T S_i (x[N] - r_i[N])
//!         + 1/2 sum_k ( (x[k] - r_i[k])^T Q_i (x[k] - r_i[k]) + sum_j u_j[k]^T R_ij u_j[k] ),
//! ```
//!
//! then applies only the first equilibrium input, `u[j] = u_eq + u_bar[0] = u_eq - H[0] x_delta - h[0]`
//! (the paper's sign: `u_i = -H_ui x`). Any number of players, states and inputs: the sizes are the
//! game's.
//!
//! The equilibrium is the open-loop Nash equilibrium of the paper by default; with
//! [`RhcSettings::equilibrium`] = [`InformationStructure::Feedback`] (`RhcSettings::solver`'s
//! equilibrium) it is the feedback
//! (Markov-perfect) Nash equilibrium of the same game ([`dgame::feedback`]), whose first stage is
//! `u = u_eq - K[0] x_delta - k[0]`. Everything else (modes, preview, errors) is the same. For the paper's two-drone game (Algorithm 1 of the paper) the game and its weights are
//! built by `rollnash-scenarios` (docs/conventions.md, "Controllers").
//!
//! Two modes give the same controls for a time-invariant game ([`SolveMode`]):
//! - [`SolveMode::Resolve`]: the paper's algorithm, the full backward recursion at every sample
//!   (dgame splits a game that decouples into independent sub-games: docs/dgame.md);
//! - [`SolveMode::Cached`]: the first-stage gain `H[0]` does not depend on the state, so it is
//!   computed once and every sample costs one matrix-vector product (plus the feedforward update when
//!   previewing).
//!
//! With [`RhcSettings::reference_preview`] the game tracks the reference over the horizon:
//! `r_i[k] = x_ref[j+k] - x_ref[j]` (in the shifted coordinates whose origin is `x_ref[j]`), which adds
//! the feedforward term `h[0]`; it is off by default, as in the paper.
//!
//! ```
//! use rollnash_rhc::{RhcSettings, RollingNash};
//! use rollnash_rhc::dgame::{Game, Player};
//! use rollnash_rhc::dgame::faer::{Mat, mat};
//!
//! // Two players pushing one double integrator (dt = 0.1), each with its own cost.
//! let a = mat![[1.0, 0.1], [0.0, 1.0]];
//! let b = mat![[0.005], [0.1]];
//! let player = |q: f64, r: f64| {
//!     Player::new(b.clone())
//!         .state_weight(Mat::from_fn(2, 2, |i, j| if i == j { q } else { 0.0 }))
//!         .terminal_weight(Mat::from_fn(2, 2, |i, j| if i == j { q } else { 0.0 }))
//!         .input_weight(mat![[r]])
//! };
//! let game = Game::builder(30).dynamics(a).player(player(1.0, 0.1)).player(player(0.5, 0.2)).build()?;
//! let mut rhc = RollingNash::new(game, &[0.0, 0.0], RhcSettings::default())?;
//! let x_ref = Mat::<f64>::zeros(2, 1); // one reference sample: x_ref[j]
//! let mut u = [0.0; 2];
//! rhc.control(&[1.0, 0.0], x_ref.as_ref(), &mut u)?;
//! assert!(u[0] < 0.0 && u[1] < 0.0); // both players push back towards the origin
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## What it does not do
//! No nonlinear model, no simulation (see `rollnash-scenarios`), no constraints or input saturation,
//! no paper constants. The game (model matrices and weights) comes from
//! the caller.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub use dgame;

use dgame::{BuildError, DgameError, Game, SolveError, Solver, SolverSettings};
use faer::{Mat, MatRef};

/// How the game is solved at each sample: the one type for this choice in the workspace (scenario
/// files' `controller.mode`, the validation spec and the CLI's `--mode` all use it, by the names
/// [`SolveMode::NAMES`]).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum SolveMode {
    /// Solve the full open-loop Nash game at every sample (the paper's algorithm).
    #[default]
    Resolve,
    /// Compute the first-stage gain once and reuse it (exact for time-invariant data).
    Cached,
}

impl SolveMode {
    /// The names of the modes, as written in files and on the command line.
    pub const NAMES: [&'static str; 2] = ["resolve", "cached"];

    /// The mode's name (`"resolve"` or `"cached"`).
    pub fn name(self) -> &'static str {
        match self {
            SolveMode::Resolve => Self::NAMES[0],
            SolveMode::Cached => Self::NAMES[1],
        }
    }
}

/// A name that is not one of [`SolveMode::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown solve mode `{0}`: expected resolve or cached")]
pub struct UnknownSolveMode(pub String);

impl std::str::FromStr for SolveMode {
    type Err = UnknownSolveMode;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "resolve" => Ok(SolveMode::Resolve),
            "cached" => Ok(SolveMode::Cached),
            other => Err(UnknownSolveMode(other.to_string())),
        }
    }
}

impl std::fmt::Display for SolveMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which Nash equilibrium the controller plays at every sample: dgame's one type for this choice,
/// used by the whole workspace (scenario files' `controller.equilibrium`, the validation spec and
/// the CLI's `--equilibrium`, by the names [`InformationStructure::NAMES`]). The rolling
/// controller applies the first stage of either, so both give a linear law
/// `u - u_eq = -H[0] x_delta - h[0]`; only the gain differs (for one player both equal the
/// finite-horizon LQR gain).
pub use dgame::{InformationStructure, UnknownInformationStructure};

/// Settings of the rolling Nash controller (the horizon is the game's).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct RhcSettings {
    /// [`SolveMode::Resolve`] (default) or [`SolveMode::Cached`].
    pub mode: SolveMode,
    /// Track the reference over the horizon (`r_i[k] = x_ref[j+k] - x_ref[j]`) instead of regulating
    /// `x_delta` to zero. Off by default (the paper). Needs a game whose players all have
    /// references (`dgame::Player::reference`); their values are overwritten at every sample.
    pub reference_preview: bool,
    /// The game solver's settings: which equilibrium (`solver.equilibrium`: open-loop, the
    /// paper's and the default, or feedback) and its existence/conditioning tolerances.
    pub solver: SolverSettings,
}

impl Default for RhcSettings {
    fn default() -> Self {
        Self {
            mode: SolveMode::Resolve,
            reference_preview: false,
            solver: SolverSettings::default(),
        }
    }
}

impl RhcSettings {
    /// These settings with solve mode `mode`.
    pub fn with_mode(mut self, mode: SolveMode) -> Self {
        self.mode = mode;
        self
    }

    /// These settings with reference preview on or off.
    pub fn with_reference_preview(mut self, on: bool) -> Self {
        self.reference_preview = on;
        self
    }

    /// These settings with equilibrium `equilibrium` (sets `solver.equilibrium`).
    pub fn with_equilibrium(mut self, equilibrium: InformationStructure) -> Self {
        self.solver.equilibrium = equilibrium;
        self
    }

    /// The equilibrium the controller plays (`solver.equilibrium`).
    pub fn equilibrium(&self) -> InformationStructure {
        self.solver.equilibrium
    }

    /// These settings with the game solver's settings `solver`, its equilibrium included.
    pub fn with_solver(mut self, solver: SolverSettings) -> Self {
        self.solver = solver;
        self
    }
}

/// Errors of the rolling Nash controller.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RhcError {
    /// A vector or the reference window has the wrong length for the game.
    #[error("{what} has length {found}, expected {expected}")]
    Length {
        /// `"u_eq"`, `"state"`, `"input"` or `"reference window rows"`.
        what: &'static str,
        /// The length the game requires.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// Reference preview is on but a player of the game has no reference to overwrite.
    #[error(
        "reference preview needs a reference for every player; player {player} has none (give it one with dgame::Player::reference)"
    )]
    PreviewWithoutReference {
        /// The player, 0-based as in dgame.
        player: usize,
    },
    /// The reference window passed to [`RollingNash::control`] has no sample.
    #[error("the reference window is empty")]
    EmptyReference,
    /// The measured state, the reference or the trim input has a non-finite entry.
    #[error("non-finite {what} at index {index}")]
    NonFinite {
        /// `"state"`, `"reference"` or `"u_eq"`.
        what: &'static str,
        /// Index of the offending entry (for the reference: its row).
        index: usize,
    },
    /// The game has no open-loop Nash solution of the recursive form at stage `stage`
    /// (a singular or ill-conditioned stacked stage system).
    #[error("no Nash solution at stage {stage} of the horizon: {error}")]
    NoNashSolution {
        /// Stage k of the horizon.
        stage: usize,
        /// The solver's error (part of the message, not a separate `source()`).
        error: SolveError,
    },
    /// Any other game-solver error (settings, a non-finite solution), of either phase.
    #[error("game solver: {0}")]
    Game(DgameError),
}

impl From<SolveError> for RhcError {
    fn from(e: SolveError) -> Self {
        match e {
            SolveError::SingularStage { stage, .. } => RhcError::NoNashSolution { stage, error: e },
            other => RhcError::Game(DgameError::Solve(other)),
        }
    }
}

impl From<BuildError> for RhcError {
    fn from(e: BuildError) -> Self {
        RhcError::Game(DgameError::Build(e))
    }
}

impl From<DgameError> for RhcError {
    fn from(e: DgameError) -> Self {
        match e {
            DgameError::Solve(e) => e.into(),
            other => RhcError::Game(other),
        }
    }
}

/// The rolling Nash controller over any [`dgame::Game`], open-loop or feedback
/// ([`RhcSettings::equilibrium`]): one [`dgame::Solver`] whatever the equilibrium.
///
/// Built once from the game (the discrete model about a trim and every player's weights), the trim
/// input `u_eq` (stacked like the game's inputs) and [`RhcSettings`]; [`RollingNash::control`] then
/// allocates nothing.
#[derive(Debug)]
pub struct RollingNash {
    solver: Solver,
    u_eq: Vec<f64>,
    settings: RhcSettings,
    /// First-stage stacked gain H[0] (sum m_i x n), kept for `Cached` mode and for inspection.
    h0: Mat<f64>,
    x_delta: Vec<f64>,
    u_delta: Vec<f64>,
}

impl RollingNash {
    /// Builds the controller and solves the game once, which checks that an equilibrium exists and
    /// gives the first-stage gain.
    ///
    /// # Errors
    /// [`RhcError::Length`] / [`RhcError::NonFinite`] for a bad `u_eq`;
    /// [`RhcError::PreviewWithoutReference`]; [`RhcError::NoNashSolution`] (naming the stage) and
    /// [`RhcError::Game`] from the solver.
    pub fn new(game: Game, u_eq: &[f64], settings: RhcSettings) -> Result<Self, RhcError> {
        let (n, m) = (game.state_dim(), game.total_inputs());
        if u_eq.len() != m {
            return Err(RhcError::Length {
                what: "u_eq",
                expected: m,
                found: u_eq.len(),
            });
        }
        if let Some(index) = u_eq.iter().position(|v| !v.is_finite()) {
            return Err(RhcError::NonFinite {
                what: "u_eq",
                index,
            });
        }
        if settings.reference_preview
            && let Some(player) = (0..game.players()).find(|&i| !game.has_reference(i))
        {
            return Err(RhcError::PreviewWithoutReference { player });
        }
        let mut solver = Solver::new(game, settings.solver)?;
        solver.solve()?;
        let h0 = solver.first_stage_gain()?.to_owned();
        Ok(Self {
            solver,
            u_eq: u_eq.to_vec(),
            settings,
            h0,
            x_delta: vec![0.0; n],
            u_delta: vec![0.0; m],
        })
    }

    /// A second controller with the same game, trim, settings and solution, and buffers of its own
    /// (no new solve): one design, many runs.
    ///
    /// # Errors
    /// As [`dgame::Solver::try_clone`] (none in practice).
    pub fn try_clone(&self) -> Result<Self, RhcError> {
        Ok(Self {
            solver: self.solver.try_clone()?,
            u_eq: self.u_eq.clone(),
            settings: self.settings,
            h0: self.h0.clone(),
            x_delta: self.x_delta.clone(),
            u_delta: self.u_delta.clone(),
        })
    }

    /// The settings the controller was built with.
    pub fn settings(&self) -> &RhcSettings {
        &self.settings
    }

    /// The trim input `u_eq` (stacked, `sum m_i`).
    pub fn u_eq(&self) -> &[f64] {
        &self.u_eq
    }

    /// Number of states n.
    pub fn state_dim(&self) -> usize {
        self.solver.game().state_dim()
    }

    /// Number of stacked inputs `sum m_i`.
    pub fn input_dim(&self) -> usize {
        self.solver.game().total_inputs()
    }

    /// Number of players.
    pub fn players(&self) -> usize {
        self.solver.game().players()
    }

    /// The prediction horizon N (samples).
    pub fn horizon(&self) -> usize {
        self.solver.game().horizon()
    }

    /// The stacked first-stage gain `H[0] = [H_u1[0]; ...; H_uP[0]]` (`sum m_i` x n) of the
    /// regulation game, with `u - u_eq = -H[0] x_delta` (plus `-h[0]` when previewing).
    pub fn first_stage_gain(&self) -> MatRef<'_, f64> {
        self.h0.as_ref()
    }

    /// Player `i`'s rows `H_ui[0]` (m_i x n) of [`RollingNash::first_stage_gain`], or `None` for a
    /// player the game does not have.
    pub fn player_gain(&self, i: usize) -> Option<MatRef<'_, f64>> {
        let g = self.solver.game();
        (i < g.players()).then(|| {
            self.h0
                .as_ref()
                .subrows(g.input_offsets()[i], g.input_dims()[i])
        })
    }

    /// The game the controller solves at every sample (with the last references written to it).
    pub fn game(&self) -> &Game {
        self.solver.game()
    }

    /// The game solver (for diagnostics: conditioning, P_i, the equilibrium; for feedback also the
    /// value functions), of the equilibrium [`RhcSettings::equilibrium`] names.
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Writes the absolute input `u = u_eq + u_bar[0]` (stacked, `sum m_i`) for the measured state
    /// `x` (length n) and the reference window `refs` (n rows; column k is `x_ref[j+k]`, at least
    /// one column; when previewing, past its last column the last one is repeated).
    /// Allocation-free.
    ///
    /// # Errors
    /// [`RhcError::Length`], [`RhcError::EmptyReference`], [`RhcError::NonFinite`] for bad input,
    /// checked before any work; [`RhcError::NoNashSolution`] when a re-solve fails.
    pub fn control(
        &mut self,
        x: &[f64],
        refs: MatRef<'_, f64>,
        u: &mut [f64],
    ) -> Result<(), RhcError> {
        let (n, m) = (self.x_delta.len(), self.u_delta.len());
        for (what, expected, found) in [
            ("state", n, x.len()),
            ("input", m, u.len()),
            ("reference window rows", n, refs.nrows()),
        ] {
            if expected != found {
                return Err(RhcError::Length {
                    what,
                    expected,
                    found,
                });
            }
        }
        if refs.ncols() == 0 {
            return Err(RhcError::EmptyReference);
        }
        let r0 = refs.col(0);
        for i in 0..n {
            if !x[i].is_finite() {
                return Err(RhcError::NonFinite {
                    what: "state",
                    index: i,
                });
            }
            if !r0[i].is_finite() {
                return Err(RhcError::NonFinite {
                    what: "reference",
                    index: i,
                });
            }
            self.x_delta[i] = x[i] - r0[i];
        }
        if self.settings.reference_preview {
            // Every column the game reads is checked before any is written.
            for k in 1..refs.ncols().min(self.horizon() + 1) {
                if let Some(index) = (0..n).find(|&i| !refs[(i, k)].is_finite()) {
                    return Err(RhcError::NonFinite {
                        what: "reference",
                        index,
                    });
                }
            }
            let last = refs.ncols() - 1;
            for p in 0..self.players() {
                let mut r = self.solver.reference_mut(p)?;
                for k in 0..r.ncols() {
                    let rk = refs.col(k.min(last));
                    for i in 0..n {
                        r[(i, k)] = rk[i] - r0[i];
                    }
                }
            }
        }
        match self.settings.mode {
            SolveMode::Resolve => {
                self.solver.solve()?;
            }
            SolveMode::Cached => {
                if self.settings.reference_preview {
                    self.solver.update_feedforward()?;
                }
            }
        }
        self.solver
            .first_stage_input(&self.x_delta, &mut self.u_delta)?;
        for ((ui, ei), di) in u.iter_mut().zip(&self.u_eq).zip(&self.u_delta) {
            *ui = ei + di;
        }
        Ok(())
    }
}
