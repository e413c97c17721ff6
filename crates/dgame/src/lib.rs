//! # dgame: open-loop and feedback Nash equilibria of N-player discrete-time linear-quadratic games
//!
//! Players i = 1..P (0-based `0..P` in the API) with inputs u_i in R^{m_i} share the dynamics
//!
//! x\[k+1\] = A\[k\] x\[k\] + sum_i B_i\[k\] u_i\[k\] + c\[k\],   x\[0\] given,  k = 0..N-1,
//!
//! and each minimizes its own cost
//!
//! Gamma_i = 1/2 (x\[N\]-r_i\[N\])^T S_i (x\[N\]-r_i\[N\])
//!         + 1/2 sum_{k<N} [ (x\[k\]-r_i\[k\])^T Q_i\[k\] (x\[k\]-r_i\[k\]) + sum_j u_j\[k\]^T R_ij\[k\] u_j\[k\] ].
//!
//! In the open-loop information structure (every player knows only x\[0\]) the equilibrium is found by
//! the backward recursion of the paper (Sec. "Nash game", P = 2), generalized to P players: from
//! P_i\[N\] = S_i, at every stage one stacked block system
//!
//! (R_ii + B_i^T P_i\[k+1\] B_i) H_i\[k\] + sum_{j != i} B_i^T P_i\[k+1\] B_j H_j\[k\] = B_i^T P_i\[k+1\] A,
//!
//! for all i at once, then P_i\[k\] = Q_i + A^T P_i\[k+1\] (A - sum_j B_j H_j\[k\]) (not symmetric in general,
//! and never symmetrized), and u_i\[k\] = -H_i\[k\] psi\[k\] x\[0\] with psi\[k+1\] = (A - sum_j B_j H_j) psi\[k\].
//! For P = 2 this is exactly the paper's G_i, E_i, F_i, H_ui formulas (block elimination of the same
//! system). The drift c and references r_i add feedforward terms h_i\[k\] (see [`Solution`]).
//! R_ij with i != j never enters the recursion: player i cannot influence u_j's cost term, so it only
//! changes the value of Gamma_i, never the open-loop equilibrium.
//!
//! The full derivation, existence conditions and the JSON formats are in `docs/dgame.md`.
//!
//! ## What it does
//! - [`Game`]: validated data (shapes, stage counts, symmetry; errors name the matrix, e.g. `B_2[3]`),
//!   time-invariant data stored once. Build it with [`Game::builder`] and one [`Player`] per player
//!   (named fields: dynamics, drift, B_i, Q_i, S_i, R_ii, R_ij, r_i), or from a [`GameSpec`] (the
//!   full data form, also what [`json`] reads).
//! - [`Solver`]: the one solver of every equilibrium ([`SolverSettings::equilibrium`], an
//!   [`InformationStructure`]: open-loop by default, or feedback); owns all buffers;
//!   [`Solver::solve`] (gains, P_i, feedforward, optional psi),
//!   [`Solver::reference_mut`] + [`Solver::update_feedforward`] (new references only),
//!   [`Solver::equilibrium`] (u_i, x, Gamma_i for an x\[0\]), [`Solver::first_stage_gain`] /
//!   [`Solver::first_stage_input`] (receding-horizon law). None of them allocates after
//!   [`Solver::new`]. A control is never computed from a stale feedforward: after a reference
//!   change the accessors return [`SolveError::FeedforwardStale`] until the feedforward is updated.
//! - [`decouple`]: a game that splits exactly into independent sub-games (block-diagonal data after a
//!   permutation, e.g. the longitudinal and lateral parts of a linearized vehicle) is solved block by
//!   block, with the same outputs and checks ([`SolverSettings::decouple`], on by default).
//! - Singular or ill-conditioned stage systems (no equilibrium of this form) are reported as
//!   [`SolveError::SingularStage`] with the stage and the players, never as NaN.
//! - [`limits`]: documented upper bounds on the horizon, the dimensions and the number of stored
//!   values, checked before anything of the game's size is allocated ([`BuildError::TooLarge`],
//!   [`BuildError::TooManyValues`]).
//! - A non-finite equilibrium (x\[0\] or data too large for f64) is
//!   [`SolveError::NonFiniteEquilibrium`] naming the quantity and the stage, never NaN output.
//! - [`certificate`]: per player, the best response to the others' equilibrium inputs (a standard LQ
//!   tracking problem) and the gap to the equilibrium.
//! - [`coalition`]: the game between coalitions of players ([`coalition_game`]): each coalition is
//!   one player minimizing its members' summed cost (inputs stacked in the listed order, Q and S
//!   summed, R block diagonal over the members), with typed errors for a bad partition or members
//!   with different references ([`CoalitionError`]).
//! - [`feedback`]: feedback (stagewise, Markov-perfect) Nash equilibria of the same games: the
//!   finite-horizon [`Solver`] with [`SolverSettings::feedback`] (affine laws
//!   u_i = -K_i\[k\] x - k_i\[k\] with the value functions in the same [`Solution`]; the cross
//!   weights R_ij do change this equilibrium; split into independent sub-games by
//!   [`feedback_decoupled_blocks`], where R_ij couple inputs too),
//!   [`stationary_feedback_nash`] (the coupled algebraic Riccati equations of a
//!   time-invariant game by Lyapunov iterations, the fixed-point iteration as their fallback,
//!   split like the finite-horizon solve, with the closed loop's spectral radius) and the
//!   best-response certificates [`certify_feedback`], [`certify_stationary`].
//! - `serde` feature (off by default: `features = ["serde"]`): the JSON form of a game and the
//!   size-limited reading of a game file (`json`), and serde derives on the certificates and
//!   [`InformationStructure`]. `bench-internals`
//!   feature: makes the stage-system kernel (`dgame::stage`) public for the `components` bench; not
//!   part of the supported API.
//!
//! ## What it does not do
//! Stackelberg games, feedback equilibria with nonlinear laws, constraints, nonlinear dynamics,
//! cooperative solution concepts beyond [`coalition`]'s (no bargaining, no side payments, no core).
//! No output formats of solutions (the CLI's JSON forms are in rollnash-viz). Nothing in it is
//! specific to any application.
//!
//! ## Quick start (dependency and example)
//! dgame is not published on crates.io. In a new Cargo project add one line to `Cargo.toml`,
//! with the path to this crate in a clone of the repository (inside this workspace
//! `dgame.workspace = true`):
//!
//! ```toml
//! [dependencies]
//! dgame = { path = "../rollnash/crates/dgame" }
//! ```
//!
//! dgame re-exports the faer it is built with ([`faer`], `dgame::faer::{Mat, Col, MatRef}`), so no
//! separate faer line is needed (and no version can disagree). A game with a drift and a reference
//! per player, built with [`Game::builder`], solved, and its gains and trajectories copied into
//! plain `Vec<Vec<f64>>` (rows) for code that does not use faer:
//!
//! ```
//! use dgame::faer::{Col, Mat, MatRef};
//! use dgame::{Game, Player, Solver, SolverSettings};
//! // One mass on a line (state [p, v], dt = 0.1) pushed by two players who want it at 1 and at 2.
//! let a = Mat::from_fn(2, 2, |i, j| [[1.0, 0.1], [0.0, 1.0]][i][j]);
//! let b = Mat::from_fn(2, 1, |i, _| [0.0, 0.1][i]);
//! let q = Mat::from_fn(2, 2, |i, j| if i == j { [1.0, 0.1][i] } else { 0.0 });
//! let player = |r_ii: f64, target: f64| Player::new(b.clone()).state_weight(q.clone())
//!     .terminal_weight(q.clone()).input_weight(Mat::from_fn(1, 1, |_, _| r_ii))
//!     .reference(Col::from_fn(2, |i| [target, 0.0][i])); // r_i, the same at every stage
//! let game = Game::builder(50).dynamics(a).drift(Col::from_fn(2, |i| [0.0, -0.05][i])) // c
//!     .player(player(0.1, 1.0)).player(player(0.2, 2.0)).build()?;
//! let mut solver = Solver::new(game, SolverSettings::default())?;
//! solver.solve()?;
//! // faer -> Vec<Vec<f64>>, one inner Vec per row (for nalgebra:
//! // DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])).
//! let rows = |m: MatRef<'_, f64>| -> Vec<Vec<f64>> {
//!     (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
//! };
//! let sol = solver.solution()?;
//! let gains: Vec<Vec<Vec<f64>>> = (0..2).map(|i| rows(sol.gain(i, 0))).collect(); // H_i[0]
//! let ff: Vec<Vec<f64>> = (0..2).map(|i| sol.feedforward(i, 0).iter().copied().collect()).collect();
//! println!("H_1[0] = {:?}, H_2[0] = {:?}, h[0] = {ff:?}", gains[0], gains[1]);
//! let eq = solver.equilibrium(&[0.0, 0.0])?; // u_i[0] = -H_i[0] x0 - h_i[0]
//! let u1: Vec<f64> = eq.input(0).row(0).iter().copied().collect(); // u_1[k], k = 0..N-1
//! let x: Vec<Vec<f64>> = rows(eq.states().transpose()); // row k = x[k], k = 0..N
//! println!("u_1[0] = {}, x[N] = {:?}, costs {:?}", u1[0], x[50], eq.costs());
//! assert_eq!((gains[0].len(), gains[0][0].len(), u1.len(), x.len()), (1, 2, 50, 51));
//! assert!((u1[0] + ff[0][0]).abs() < 1e-12); // x0 = 0: only the feedforward acts
//! # Ok::<(), dgame::DgameError>(())
//! ```
//!
//! ## Example (no drift, no references)
//! ```
//! use dgame::faer::Mat;
//! use dgame::{Game, Player, Solver, SolverSettings};
//! let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
//! let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
//! let eye = Mat::<f64>::identity(2, 2);
//! let r = |v: f64| Mat::from_fn(1, 1, |_, _| v);
//! let game = Game::builder(20)
//!     .dynamics(a)
//!     .player(Player::new(b.clone()).state_weight(eye.clone()).terminal_weight(eye.clone()).input_weight(r(1.0)))
//!     .player(Player::new(b).state_weight(eye.clone()).terminal_weight(eye).input_weight(r(2.0)))
//!     .build()?;
//! let mut solver = Solver::new(game, SolverSettings::default())?;
//! solver.solve()?;
//! let eq = solver.equilibrium(&[1.0, 0.0])?;
//! assert!(eq.costs()[0] > 0.0);
//! # Ok::<(), dgame::DgameError>(())
//! ```

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

/// The faer version dgame's API uses (`Mat`, `Col`, `MatRef`, `Par`, ...).
pub use faer;

mod builder;
pub mod certificate;
pub mod coalition;
mod cost;
pub mod decouple;
mod engine;
mod equilibrium;
pub mod error;
pub mod feedback;
pub mod game;
mod information;
#[cfg(feature = "serde")]
pub mod json;
pub mod limits;
mod recursion;
mod settings;
mod solution;
mod solver;
#[cfg(feature = "bench-internals")]
pub mod stage;
#[cfg(not(feature = "bench-internals"))]
mod stage;

pub use builder::{GameBuilder, Player};
pub use certificate::{
    Certificate, DEFAULT_CERTIFICATE_TOLERANCE, NashCertificate, PlayerGap, certify,
};
pub use coalition::{CoalitionError, Partition, coalition_game, coalition_game_of};
pub use decouple::{Block, decoupled_blocks, feedback_decoupled_blocks};
pub use equilibrium::Equilibrium;
pub use error::{
    BuildError, DgameError, EquilibriumQuantity, MatrixKind, MatrixName, Num, Players, SolveError,
};
pub use feedback::{
    FeedbackCertificate, FeedbackPlayerGap, StationaryFeedback, certify_feedback,
    certify_stationary, stationary_feedback_nash,
};
pub use game::{Game, GameSpec, StageData};
pub use information::{InformationStructure, UnknownInformationStructure};
pub use recursion::solve_flops;
pub use settings::{MAX_ITERATIONS, SolverSettings, StationaryMethod, StationarySettings};
pub use solution::{Diagnostics, Solution};
pub use solver::Solver;
pub use stage::StageConditioning;
