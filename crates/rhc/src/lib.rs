//! # rollnash-rhc: the rolling (receding-horizon) open-loop Nash controller
//!
//! At every sample `j` the controller measures `x[j]`, forms `x_delta = x[j] - x_ref[j]` and solves
//! the two-player open-loop Nash game of the paper over `N` steps of the discrete linear model
//!
//! ```text
//! x[k+1] = A x[k] + B_1 u_1[k] + B_2 u_2[k],   x[0] = x_delta,
//! Gamma_i = 1/2 x[N]^T S_i x[N] + 1/2 sum_k ( x[k]^T Q_i x[k] + u_i[k]^T R_ii u_i[k] ),  S_i = Q_i,
//! ```
//!
//! with [`dgame`], then applies only the first equilibrium input:
//! `u_i[j] = u_eq,i + u_bar_i[0] = u_eq,i - H_ui[0] x_delta` (the paper's sign).
//!
//! Two modes give the same controls for a time-invariant model and weights ([`SolveMode`]):
//! - [`SolveMode::Resolve`]: the paper's algorithm, the full backward recursion at every sample
//!   (which dgame runs as two independent sub-games, longitudinal and lateral, since the paper's
//!   linearized model and diagonal weights decouple exactly: docs/dgame.md, "Decoupled games");
//! - [`SolveMode::Cached`]: the first-stage gain `H[0] = [H_u1[0]; H_u2[0]]` is state-independent, so
//!   it is computed once and every sample costs one 8x26 matrix-vector product.
//!
//! With [`RhcSettings::reference_preview`] the game tracks the reference over the horizon:
//! `r_i[k] = x_ref[j+k] - x_ref[j]` (in the shifted coordinates whose origin is `x_ref[j]`), which adds a
//! feedforward term; it is off by default, as in the paper.
//!
//! ## What it does not do
//! No nonlinear model, no simulation (see `rollnash-scenarios`), no constraints or input saturation,
//! no feedback-Nash equilibria. The model matrices come from the caller (e.g. `rollnash-linearize`).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod weights;

use dgame::{DgameError, Game, Player, Solver, SolverSettings};
use faer::{Col, Mat};
use nalgebra::DMatrix;
use rollnash_model::{NU, NX};
pub use weights::PaperWeights;

/// Number of inputs of each drone (thrust and three moments).
pub const INPUTS_PER_DRONE: usize = 4;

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

/// Settings of the rolling Nash controller.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RhcSettings {
    /// Prediction horizon N in samples (paper: 100, i.e. T_N = 2 s at 50 Hz).
    pub horizon: usize,
    /// [`SolveMode::Resolve`] (default) or [`SolveMode::Cached`].
    pub mode: SolveMode,
    /// Track the reference over the horizon (`r_i[k] = x_ref[j+k] - x_ref[j]`) instead of regulating
    /// `x_delta` to zero. Off by default (the paper).
    pub reference_preview: bool,
    /// Existence/conditioning tolerances of the game solver.
    #[serde(skip)]
    pub solver: SolverSettings,
}

impl Default for RhcSettings {
    fn default() -> Self {
        Self {
            horizon: 100,
            mode: SolveMode::Resolve,
            reference_preview: false,
            solver: SolverSettings::default(),
        }
    }
}

/// Errors of the rolling Nash controller.
#[derive(Debug, thiserror::Error)]
pub enum RhcError {
    /// A model matrix has the wrong shape.
    #[error("{name} has shape {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Which matrix (`A_d`, `B_ud`).
        name: &'static str,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
    },
    /// A weight is negative, zero where it must be positive, or not finite.
    #[error("invalid weights: {0}")]
    InvalidWeights(String),
    /// The horizon is zero.
    #[error("the horizon must be at least one step")]
    ZeroHorizon,
    /// The reference window passed to [`RollingNash::control`] is empty.
    #[error("the reference window is empty")]
    EmptyReference,
    /// The measured state or the reference has a non-finite entry.
    #[error("non-finite {what} at state index {index}")]
    NonFinite {
        /// `"state"` or `"reference"`.
        what: &'static str,
        /// Index of the offending entry.
        index: usize,
    },
    /// The game has no open-loop Nash solution of the recursive form at stage `stage`
    /// (a singular or ill-conditioned stacked stage system).
    #[error("no Nash solution at stage {stage} of the horizon: {error}")]
    NoNashSolution {
        /// Stage k of the horizon.
        stage: usize,
        /// The solver's error (part of the message, not a separate `source()`).
        error: DgameError,
    },
    /// Any other game-solver error (shapes, settings).
    #[error("game solver: {0}")]
    Game(DgameError),
}

impl From<DgameError> for RhcError {
    fn from(e: DgameError) -> Self {
        match e {
            DgameError::SingularStage { stage, .. } => RhcError::NoNashSolution { stage, error: e },
            other => RhcError::Game(other),
        }
    }
}

fn nalgebra_to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn diag_mat(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// The rolling open-loop Nash controller of the paper for the two-drone system.
///
/// Built once from the discrete model `(A_d, B_ud = [B_u1 | B_u2])`, the trim input `u_eq` and the
/// weights; [`RollingNash::control`] then allocates nothing.
#[derive(Debug)]
pub struct RollingNash {
    solver: Solver,
    u_eq: [f64; NU],
    settings: RhcSettings,
    /// First-stage stacked gain H[0] (8 x 26), kept for `Cached` mode and for inspection.
    h0: [[f64; NX]; NU],
    x_delta: [f64; NX],
    u_delta: [f64; NU],
}

impl RollingNash {
    /// Builds the controller and solves the game once (which checks that an equilibrium exists).
    ///
    /// `a_d` is 26x26 and `b_ud` 26x8 (columns 0..4 Drone 1, 4..8 Drone 2), the zero-order-hold
    /// discretization of the model linearized at the trim whose input is `u_eq`.
    pub fn new(
        a_d: &DMatrix<f64>,
        b_ud: &DMatrix<f64>,
        u_eq: &[f64; NU],
        weights: &PaperWeights,
        settings: RhcSettings,
    ) -> Result<Self, RhcError> {
        for (name, m, cols) in [("A_d", a_d, NX), ("B_ud", b_ud, NU)] {
            if m.nrows() != NX || m.ncols() != cols {
                return Err(RhcError::Shape {
                    name,
                    rows: m.nrows(),
                    cols: m.ncols(),
                    expected_rows: NX,
                    expected_cols: cols,
                });
            }
        }
        weights.validate().map_err(RhcError::InvalidWeights)?;
        if settings.horizon == 0 {
            return Err(RhcError::ZeroHorizon);
        }
        let b = nalgebra_to_faer(b_ud);
        let b1 = b.subcols(0, INPUTS_PER_DRONE).to_owned();
        let b2 = b.subcols(INPUTS_PER_DRONE, INPUTS_PER_DRONE).to_owned();
        let q1 = diag_mat(&weights.q1);
        let q2 = diag_mat(&weights.q2);
        // S_i = Q_i; with preview both players get references, overwritten at every sample.
        let player = |b: Mat<f64>, q: Mat<f64>, r: &[f64]| {
            let p = Player::new(b)
                .state_weight(q.clone())
                .terminal_weight(q)
                .input_weight(diag_mat(r));
            if settings.reference_preview {
                p.reference(vec![Col::zeros(NX); settings.horizon + 1])
            } else {
                p
            }
        };
        let game = Game::builder(settings.horizon)
            .dynamics(nalgebra_to_faer(a_d))
            .player(player(b1, q1, &weights.r11))
            .player(player(b2, q2, &weights.r22))
            .build()?;
        let mut solver = Solver::new(game, settings.solver)?;
        solver.solve()?;
        let mut h0 = [[0.0; NX]; NU];
        {
            let g = solver.first_stage_gain()?;
            for (r, row) in h0.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = g[(r, c)];
                }
            }
        }
        Ok(Self {
            solver,
            u_eq: *u_eq,
            settings,
            h0,
            x_delta: [0.0; NX],
            u_delta: [0.0; NU],
        })
    }

    /// The settings the controller was built with.
    pub fn settings(&self) -> &RhcSettings {
        &self.settings
    }

    /// The trim input `u_eq`.
    pub fn u_eq(&self) -> &[f64; NU] {
        &self.u_eq
    }

    /// The first-stage gains `(H_u1[0], H_u2[0])` (4x26 each) of the regulation game, with
    /// `u_i - u_eq,i = -H_ui[0] x_delta`.
    pub fn first_stage_gains(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let h = |r0: usize| DMatrix::from_fn(INPUTS_PER_DRONE, NX, |r, c| self.h0[r0 + r][c]);
        (h(0), h(INPUTS_PER_DRONE))
    }

    /// The stacked first-stage gain `H[0] = [H_u1[0]; H_u2[0]]` (8x26).
    pub fn first_stage_gain(&self) -> DMatrix<f64> {
        DMatrix::from_fn(NU, NX, |r, c| self.h0[r][c])
    }

    /// The underlying game solver (for diagnostics: conditioning, P_i, the equilibrium).
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// The input for measured state `x` and reference window `refs = [x_ref[j], x_ref[j+1], ...]`
    /// (at least one entry; past its end the last entry is repeated when previewing).
    ///
    /// Returns the absolute input `u = u_eq + u_bar[0]`. Allocation-free.
    pub fn control(&mut self, x: &[f64; NX], refs: &[[f64; NX]]) -> Result<[f64; NU], RhcError> {
        let r0 = refs.first().ok_or(RhcError::EmptyReference)?;
        for i in 0..NX {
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
        let n_h = self.settings.horizon;
        if self.settings.reference_preview {
            for p in 0..2 {
                let mut r = self.solver.reference_mut(p)?;
                for k in 0..=n_h {
                    let rk = refs.get(k).unwrap_or(&refs[refs.len() - 1]);
                    for i in 0..NX {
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
        let mut u = self.u_eq;
        for (ui, di) in u.iter_mut().zip(self.u_delta.iter()) {
            *ui += di;
        }
        Ok(u)
    }
}
