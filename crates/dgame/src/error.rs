//! Error type of the crate and the names of the game's matrices used in its messages.

use core::fmt;

/// Which matrix (or vector) of a game an error is about, in the paper's notation.
///
/// Indices are 0-based in the fields; [`fmt::Display`] prints the paper's 1-based subscripts, so
/// `MatrixName { kind: MatrixKind::B, player: Some(0), .. }` prints as `B_1`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct MatrixName {
    /// Which kind of matrix.
    pub kind: MatrixKind,
    /// Player index i (0-based), when the matrix belongs to a player.
    pub player: Option<usize>,
    /// Second player index j (0-based) for R_ij.
    pub other: Option<usize>,
    /// Stage k, when the matrix is given per stage.
    pub stage: Option<usize>,
}

/// The kinds of data a game holds.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MatrixKind {
    /// State transition A\[k\] (n x n).
    A,
    /// Input matrix B_i\[k\] (n x m_i).
    B,
    /// Drift c\[k\] (n).
    C,
    /// Stage state weight Q_i\[k\] (n x n).
    Q,
    /// Terminal weight S_i (n x n).
    S,
    /// Input weight R_ij\[k\] (m_j x m_j).
    R,
    /// Reference r_i\[k\] (n), k = 0..N.
    Reference,
    /// Initial state x\[0\] (n).
    X0,
    /// Stacked input u\[k\] = (u_1\[k\], ..., u_P\[k\]) (sum m_i).
    U,
}

impl MatrixName {
    /// A name with only a kind.
    pub const fn new(kind: MatrixKind) -> Self {
        Self {
            kind,
            player: None,
            other: None,
            stage: None,
        }
    }
    /// The same name for player `i`.
    pub const fn player(mut self, i: usize) -> Self {
        self.player = Some(i);
        self
    }
    /// The same name for the pair (i, j) (used by R_ij).
    pub const fn pair(mut self, i: usize, j: usize) -> Self {
        self.player = Some(i);
        self.other = Some(j);
        self
    }
    /// The same name at stage `k`.
    pub const fn stage(mut self, k: usize) -> Self {
        self.stage = Some(k);
        self
    }
}

impl fmt::Display for MatrixName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self.kind {
            MatrixKind::A => "A",
            MatrixKind::B => "B",
            MatrixKind::C => "c",
            MatrixKind::Q => "Q",
            MatrixKind::S => "S",
            MatrixKind::R => "R",
            MatrixKind::Reference => "r",
            MatrixKind::X0 => "x0",
            MatrixKind::U => "u",
        };
        f.write_str(s)?;
        match (self.player, self.other) {
            (Some(i), Some(j)) => write!(f, "_{}{}", i + 1, j + 1)?,
            (Some(i), None) => write!(f, "_{}", i + 1)?,
            _ => {}
        }
        if let Some(k) = self.stage {
            write!(f, "[{k}]")?;
        }
        Ok(())
    }
}

/// Player indices (0-based) implicated in a singular stage system, printed 1-based.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Players(pub Vec<usize>);

impl fmt::Display for Players {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (c, i) in self.0.iter().enumerate() {
            if c > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{}", i + 1)?;
        }
        Ok(())
    }
}

/// A number printed readably in messages: `{}` for ordinary magnitudes, `{:e}` for very large or
/// very small ones (1e300 prints as `1e300`, not 301 digits). The crate's one number formatter.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if self.0.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

fn num(v: &f64) -> Num {
    Num(*v)
}

/// An estimate printed to three significant digits (`1.24e12`).
fn approx(v: f64) -> Num {
    Num(format!("{v:.2e}").parse().unwrap_or(v))
}

/// The way out of a [`SolveError::TooMuchWork`]: the largest iteration count that fits.
fn work_advice(limit: f64, per_iteration: f64) -> String {
    let fits = (limit / per_iteration).floor();
    if fits >= 1.0 {
        format!(
            "lower max_iterations to at most {} or shrink the game",
            Num(fits)
        )
    } else {
        "even one iteration is over it: shrink the game".into()
    }
}

/// What a [`SolveError::NonFiniteEquilibrium`] is about.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EquilibriumQuantity {
    /// Entry `row` (0-based) of the state x\[k\].
    State {
        /// The entry (0-based).
        row: usize,
    },
    /// Entry `row` (0-based) of player `player`'s input u_i\[k\].
    Input {
        /// The player (0-based).
        player: usize,
        /// The entry of u_i (0-based).
        row: usize,
    },
    /// Player `player`'s cost Gamma_i, summed up to and including stage k.
    Cost {
        /// The player (0-based).
        player: usize,
    },
}

impl EquilibriumQuantity {
    fn describe(&self, stage: usize) -> String {
        match *self {
            EquilibriumQuantity::State { row } => format!("state x[{stage}] (entry {row})"),
            EquilibriumQuantity::Input { player, row } => {
                format!("input u_{}[{stage}] (entry {row})", player + 1)
            }
            EquilibriumQuantity::Cost { player } => {
                format!("cost Gamma_{} (summed up to stage {stage})", player + 1)
            }
        }
    }
}

fn player_name(p: &Option<usize>) -> String {
    p.map_or_else(|| "the game".to_string(), |i| format!("player {}", i + 1))
}

fn count(v: &Option<usize>) -> String {
    v.map_or_else(|| "more than usize::MAX".to_string(), |v| v.to_string())
}

/// What can go wrong while building or editing a game or a solver: the data's shapes, stage
/// counts, finiteness and symmetry, the documented size limits of [`crate::limits`], the solver
/// settings, player and stage indices. Returned by [`crate::GameBuilder::build`], [`crate::Game::new`],
/// the game's edits ([`crate::Game::set_stage_dynamics`], [`crate::Game::reference_mut`]) and
/// [`crate::Solver::new`]; the solve phase reports the same checks on the data it is handed
/// (references, x\[0\], settings) as [`SolveError::Input`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A game needs at least one player.
    #[error("a game needs at least one player")]
    NoPlayers,
    /// The horizon N must be at least 1.
    #[error("the horizon N must be at least 1")]
    ZeroHorizon,
    /// The state dimension n must be at least 1.
    #[error("the state dimension n must be at least 1 (A is 0 x 0)")]
    ZeroState,
    /// Player `player` has no inputs (m_i = 0).
    #[error("player {} has no inputs (B_{} has zero columns)", player + 1, player + 1)]
    NoInputs {
        /// The player (0-based).
        player: usize,
    },
    /// A per-player list has the wrong length.
    #[error("{what} lists {found} entries, expected one per player ({expected})")]
    PlayerCount {
        /// Which list ("B", "Q", "S", "R", "R row i", "r").
        what: &'static str,
        /// Expected number of entries.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// A matrix has the wrong shape.
    #[error("{matrix} is {rows} x {cols}, expected {expected_rows} x {expected_cols}")]
    Shape {
        /// The offending matrix.
        matrix: MatrixName,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// Time-varying data has the wrong number of stages.
    #[error("{matrix} is given for {found} stages, expected {expected}")]
    StageCount {
        /// The offending data.
        matrix: MatrixName,
        /// Expected number of stages.
        expected: usize,
        /// Stages given.
        found: usize,
    },
    /// A matrix holds NaN or infinity.
    #[error("{matrix} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// The offending matrix.
        matrix: MatrixName,
        /// Row of the first non-finite entry.
        row: usize,
        /// Column of the first non-finite entry.
        col: usize,
    },
    /// A weight that must be symmetric (Q_i, S_i, R_ii) is not.
    #[error("{matrix} is not symmetric (max |M - M^T| = {})", num(.asymmetry))]
    NotSymmetric {
        /// The offending matrix.
        matrix: MatrixName,
        /// Largest entry of |M - M^T|.
        asymmetry: f64,
    },
    /// R_ii (a player's weight on its own input) is missing.
    #[error("R_{}{} (the weight of player {} on its own input) is required", player + 1, player + 1, player + 1)]
    MissingOwnWeight {
        /// The player (0-based).
        player: usize,
    },
    /// A solver setting is out of range.
    #[error("solver setting {field} = {} is invalid: {reason}", num(.value))]
    InvalidSetting {
        /// The setting's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A [`crate::GameBuilder`] lacks a required field: the dynamics A (`player` is `None`) or a
    /// player's Q_i, S_i or R_ii.
    #[error("{}: {field} is required (set it with {method})", player_name(.player))]
    MissingData {
        /// The player (0-based), `None` for game-wide data.
        player: Option<usize>,
        /// The field, in the paper's notation ("A", "Q_i", "S_i", "R_ii").
        field: &'static str,
        /// The builder method that sets it.
        method: &'static str,
    },
    /// Stage `stage`'s dynamics cannot be replaced (`Game::set_stage_dynamics`): the stage is out
    /// of range, the game stores A, B or c once for every stage, the drift is given to a game
    /// without one (or missing for a game with one), or the solver split the game into blocks.
    #[error("stage {stage}: cannot replace the dynamics: {reason}")]
    StageUpdate {
        /// The stage k (0-based).
        stage: usize,
        /// Why.
        reason: &'static str,
    },
    /// A player index is out of range.
    #[error("player index {player} is out of range (the game has {players} players)")]
    PlayerIndex {
        /// The index given (0-based).
        player: usize,
        /// The number of players.
        players: usize,
    },
    /// A matrix given as rows (JSON) has rows of different lengths.
    #[error("{matrix}: row {row} has {len} entries, expected {expected}")]
    Ragged {
        /// The offending matrix.
        matrix: MatrixName,
        /// The row (0-based).
        row: usize,
        /// Its length.
        len: usize,
        /// The first row's length.
        expected: usize,
    },
    /// A size of the game exceeds one of the documented limits of [`crate::limits`].
    #[error("{what} = {value} exceeds the limit {limit} (dgame::limits::{constant})")]
    TooLarge {
        /// Which size ("horizon N", "state dimension n", ...).
        what: &'static str,
        /// The size given.
        value: usize,
        /// The limit.
        limit: usize,
        /// The name of the limit's constant in [`crate::limits`].
        constant: &'static str,
    },
    /// The game's per-stage data and the solver's buffers would hold more f64 values than
    /// [`crate::limits::MAX_STORED_VALUES`] ([`crate::limits::stored_values`]).
    #[error(
        "the game and the solver's buffers would hold {} f64 values (horizon N = {horizon}, \
         n = {n}, sum m_i = {m_total}, P = {players}), over the limit {limit} \
         (dgame::limits::MAX_STORED_VALUES); shorten the horizon or shrink the game",
        count(.values)
    )]
    TooManyValues {
        /// The number of values (`None`: more than `usize::MAX`).
        values: Option<usize>,
        /// The limit.
        limit: usize,
        /// Horizon N.
        horizon: usize,
        /// State dimension n.
        n: usize,
        /// Total input dimension sum m_i.
        m_total: usize,
        /// Number of players P.
        players: usize,
    },
    /// A vector passed to the solver has the wrong length.
    #[error("{matrix} has length {found}, expected {expected}")]
    Length {
        /// The offending vector.
        matrix: MatrixName,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
}

/// What can go wrong while solving a game or asking for its equilibrium, certificate or control:
/// no (unique) Nash solution at a stage, overflow, a stationary iteration that does not converge or
/// would do too much work, a call out of order. Returned by [`crate::Solver::solve`] and the
/// solver's queries, [`crate::certify`], [`crate::certify_feedback`],
/// [`crate::stationary_feedback_nash`] and [`crate::certify_stationary`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    /// Data handed to the call (the references r_i, x\[0\], a state x, the settings) fail the
    /// checks of the build phase; the inner error names the matrix, its player and stage.
    #[error(transparent)]
    Input(#[from] BuildError),
    /// The stacked stage system sum_j (delta_ij R_ii + B_i^T P_i\[k+1\] B_j) H_j = B_i^T P_i\[k+1\] A
    /// is singular or too ill-conditioned at stage `stage`: no (unique) open-loop Nash equilibrium of
    /// the paper's form exists. For P = 2 this is the paper's condition that G_1, G_2 and the Schur
    /// complements G_1 - E_1 G_2^{-1} E_2, G_2 - E_2 G_1^{-1} E_1 are invertible.
    #[error(
        "stage system at stage {stage} is singular or ill-conditioned (players {players}): smallest/largest \
         |pivot| = {}, reciprocal condition number = {}",
        num(.pivot_ratio),
        num(.rcond)
    )]
    SingularStage {
        /// The stage k (0-based) whose system failed.
        stage: usize,
        /// The players (0-based) whose inputs span the (near) null space.
        players: Players,
        /// Smallest |U_jj| over largest |U_jj| of the LU factor.
        pivot_ratio: f64,
        /// 1 / (||K||_1 ||K^{-1}||_1) with the computed inverse (0 when a pivot is zero or not finite).
        rcond: f64,
    },
    /// A player's own LQ problem (others' inputs fixed) is not strictly convex at a stage, so the
    /// Nash certificate cannot be computed (R_ii + B_i^T V_i\[k+1\] B_i is not positive definite).
    #[error("player {}'s best-response problem is not strictly convex at stage {stage}", player + 1)]
    NotConvex {
        /// The player (0-based).
        player: usize,
        /// The stage.
        stage: usize,
    },
    /// An equilibrium or first-stage law was asked for before a successful `solve()`.
    #[error("the game has not been solved yet (call Solver::solve first)")]
    NotSolved,
    /// The references changed (through `Solver::reference_mut`, `Solver::clear_references` or
    /// `Solver::game_mut`) after the feedforward terms were computed: a control now would be the
    /// old references' control. Call `Solver::update_feedforward` (or `Solver::solve`) first.
    #[error(
        "the references changed since the feedforward terms were computed (call \
         Solver::update_feedforward or Solver::solve first)"
    )]
    FeedforwardStale,
    /// A quantity of one equilibrium was asked of a solution of another (e.g. the feedback value
    /// functions of an open-loop solution).
    #[error("{what} exist for the {needs} equilibrium only; this solution is {found}")]
    WrongEquilibrium {
        /// What was asked for.
        what: &'static str,
        /// The equilibrium that has it.
        needs: crate::InformationStructure,
        /// The solution's equilibrium.
        found: crate::InformationStructure,
    },
    /// The equilibrium for the given x\[0\] is not finite: a state, an input or a cost overflowed
    /// f64 (x\[0\] or the data too large for this horizon). `stage` is the first stage at which a
    /// value is NaN or infinite.
    #[error(
        "the equilibrium is not finite: {} is {}; x0 (largest |entry| {}) or the game data are too \
         large for f64 over this horizon",
        .quantity.describe(*.stage),
        num(.value),
        num(.x0_max)
    )]
    NonFiniteEquilibrium {
        /// The first non-finite quantity.
        quantity: EquilibriumQuantity,
        /// Its stage k.
        stage: usize,
        /// Its value (NaN or infinite).
        value: f64,
        /// The largest |x\[0\]| entry.
        x0_max: f64,
    },
    /// The backward recursion overflowed f64 although every stage system passed its checks
    /// (e.g. an unstable A over a long horizon): `quantity` at stage `stage` is not finite.
    #[error(
        "the backward recursion overflows f64: the {quantity} at stage {stage} are not finite (the \
         cost-to-go grows too fast over this horizon; shorten it or rescale the data)"
    )]
    NonFiniteSolution {
        /// What is not finite ("gains [H | h]", "cost-to-go P_i", "costate offset alpha_i").
        quantity: &'static str,
        /// The stage k.
        stage: usize,
    },
    /// The Nash certificate of player `player` is not finite (its best-response problem overflows
    /// f64, e.g. for a very large x\[0\]).
    #[error(
        "player {}'s certificate is not finite (best-response input gap {}, cost {}): the \
         best-response problem overflows f64",
        .player + 1,
        num(.input_gap),
        num(.cost_best_response)
    )]
    NonFiniteCertificate {
        /// The player (0-based).
        player: usize,
        /// The input gap found.
        input_gap: f64,
        /// The best response's cost found.
        cost_best_response: f64,
    },
    /// The stationary feedback solve ([`crate::stationary_feedback_nash`]) needs a time-invariant
    /// game: A, every B_i, Q_i and R_ij (and c) the same at every stage.
    #[error(
        "the stationary feedback equilibrium needs a time-invariant game (A, B_i, Q_i, R_ij and c \
         given once for every stage)"
    )]
    NotTimeInvariant,
    /// An iteration to a fixed point (the stationary feedback Nash gains, or a player's algebraic
    /// Riccati equation in [`crate::certify_stationary`]) did not reach its tolerance.
    #[error(
        "the stationary iteration did not converge: relative residual {} after {iterations} \
         iterations (tolerance {}; an infinite residual means the iterates overflowed, e.g. an \
         unstabilizable game); raise SolverSettings::stationary.max_iterations or check the game",
        num(.residual),
        num(.tolerance)
    )]
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// The last relative change max_i ||P_i^(t+1) - P_i^(t)||_max / max(1, ||P_i^(t+1)||_max)
        /// (infinite when the iterates overflowed f64).
        residual: f64,
        /// The tolerance asked for ([`crate::StationarySettings::tolerance`]).
        tolerance: f64,
    },
    /// The stationary feedback iteration ([`crate::stationary_feedback_nash`]) or its certificate
    /// ([`crate::certify_stationary`]) could do more floating-point operations than
    /// [`crate::feedback::MAX_STATIONARY_FLOPS`]: [`crate::StationarySettings::max_iterations`]
    /// times the flops of one iteration for a game of this size
    /// ([`crate::feedback::stationary_iteration_flops`],
    /// [`crate::feedback::stationary_certificate_iteration_flops`]). Checked before the first
    /// iteration, so a large game that does not converge is refused at once instead of running
    /// for minutes.
    #[error(
        "the {what} could take {} flops for a game with n = {n}, sum m_i = {m_total}, P = {players}: \
         up to max_iterations = {iterations} iterations of {} flops each, over \
         the limit {} flops (dgame::feedback::MAX_STATIONARY_FLOPS); {}",
        approx(*.flops),
        approx(*.per_iteration),
        num(.limit),
        work_advice(*.limit, *.per_iteration)
    )]
    TooMuchWork {
        /// Which iteration: "stationary feedback iteration" or "stationary feedback certificate".
        what: &'static str,
        /// State dimension n.
        n: usize,
        /// Total input dimension sum m_i.
        m_total: usize,
        /// Number of players P.
        players: usize,
        /// The iteration limit asked for ([`crate::StationarySettings::max_iterations`]).
        iterations: usize,
        /// Flops of one iteration.
        per_iteration: f64,
        /// `iterations * per_iteration`.
        flops: f64,
        /// The limit ([`crate::feedback::MAX_STATIONARY_FLOPS`]).
        limit: f64,
    },
    /// The stationary feedback gains were found, but the closed loop A - sum_j B_j H_j is not
    /// Schur stable (spectral radius at or above 1), so they are no infinite-horizon equilibrium.
    #[error(
        "the stationary feedback closed loop A - sum_j B_j H_j is not Schur stable (spectral \
         radius {} >= 1)",
        num(.spectral_radius)
    )]
    UnstableClosedLoop {
        /// Largest |eigenvalue| of the closed loop.
        spectral_radius: f64,
    },
    /// The stage system of iteration `iteration` (0-based) of the stationary feedback solve is
    /// singular or ill-conditioned (the same test as [`SolveError::SingularStage`]).
    #[error(
        "stationary feedback iteration {iteration}: the stage system is singular or \
         ill-conditioned (players {players}): smallest/largest |pivot| = {}, reciprocal condition \
         number = {}",
        num(.pivot_ratio),
        num(.rcond)
    )]
    SingularIteration {
        /// The iteration (0-based).
        iteration: usize,
        /// The players (0-based) whose inputs span the (near) null space.
        players: Players,
        /// Smallest |U_jj| over largest |U_jj| of the LU factor.
        pivot_ratio: f64,
        /// 1 / (||K||_1 ||K^{-1}||_1) (0 when a pivot is zero or not finite).
        rcond: f64,
    },
    /// faer's eigenvalue iteration failed on the closed-loop matrix (its spectral radius is unknown).
    #[error("the eigenvalues of the closed loop could not be computed (faer's iteration failed)")]
    EigenvaluesFailed,
    /// Player `player`'s feedback certificate (its best response to the others' laws) is not
    /// finite: its Riccati recursion overflows f64.
    #[error(
        "player {}'s feedback certificate is not finite (its best-response Riccati recursion \
         overflows f64)",
        .player + 1
    )]
    NonFiniteFeedbackCertificate {
        /// The player (0-based).
        player: usize,
    },
}

/// Either phase's error, for code that builds and solves in one function (`?` converts both).
/// Reading a game file has its own error (`json::ReadError`, with the `serde` feature).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DgameError {
    /// Building or editing a game or a solver failed.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// Solving a game, or a query of its solution, failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
}
