//! The design of N drones' controllers at one design point: the rolling Nash game between the
//! drones (or between coalitions of them) and the centralized LQR, from the N-drone model, its trim
//! and its zero-order hold (docs/conventions.md, section 14; `cargo xtask gains --drones N`).
//!
//! - The game: player j is drone j with `Q_j = S_j` and `R_jj` of [`crate::fleet_weights`], no
//!   cross weights, over `horizon` steps of `x[k+1] = A_d x[k] + sum_j B_uj u_j[k]`
//!   ([`FleetWeights::nash_game`], the construction the two-drone design uses too). With a partition
//!   of the drones into coalitions, each coalition is one player minimizing its members' summed cost
//!   (`dgame::coalition`); all singletons is the Nash game, the grand coalition the centralized
//!   finite-horizon controller.
//! - The players are ordered by their smallest drone, and each coalition's inputs are its members'
//!   in drone order, so every gain's rows are that player's inputs in drone order.
//! - The LQR: the infinite-horizon DARE gain on `Q~ = sum_j Q_j`, `R~ = blkdiag(R_jj)`.
//!
//! [`FleetGains`] is the one design result of every N: [`fleet_gains`] builds it from the N-drone
//! model, and a two-drone scenario's [`crate::controllers::Design`] from the closed-form model
//! (Table 2's bits), both through [`FleetGains::of_game`]. For two drones the two models give the
//! same game to round-off (their linearizations differ in rounding; test
//! `two_drones_give_the_paper_gains`).

use crate::fleet_weights::{FleetWeightError, FleetWeights, NashGameError};
use dgame::{CoalitionError, DgameError, Game, Partition, Solver, SolverSettings};
use nalgebra::DMatrix;
use rollnash_baselines::{DareError, Lqr};
use rollnash_linalg::{EigenError, spectral_radius, to_nalgebra};
use rollnash_linearize::{DiscreteModel, FleetTrim, FleetTrimError, fleet_linearize, fleet_trim};
use rollnash_model::{Fleet, FleetError, FleetParams};
use rollnash_scenario_file::q_scaling::QScaling;

/// What an N-drone design is computed from.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetDesignSpec {
    /// Formation angle alpha_F (degrees).
    pub alpha_f_deg: f64,
    /// Cable elevation beta at the trim (degrees).
    pub beta_deg: f64,
    /// Horizon N of the game (steps).
    pub horizon: usize,
    /// rho_wj per drone (length N): `R_jj = rho_wj diag(...)`.
    pub rho_w: Vec<f64>,
    /// Per-block factors on the state weights `Q_j` (`q1` Drone 1's, `q2` every follower's;
    /// [`FleetWeights::scaled`]); every factor 1 is the printed weights.
    pub q_scaling: QScaling,
    /// The coalitions as lists of drones (1-based). Drones in no list play alone; empty: every
    /// drone alone (the Nash game).
    pub coalitions: Vec<Vec<usize>>,
    /// Give every player a reference over the horizon (zero at the design; a rolling controller
    /// with reference preview writes it at every sample). The gains do not depend on it.
    pub reference_preview: bool,
    /// The equilibrium of the Nash design: open-loop (the paper) or feedback.
    pub equilibrium: rollnash_rhc::InformationStructure,
}

impl FleetDesignSpec {
    /// The paper's design point for `drones` drones: alpha_F = 0, beta = 45 deg, horizon 100,
    /// every rho_wj = 1, every drone alone.
    pub fn paper(drones: usize) -> Self {
        Self {
            alpha_f_deg: 0.0,
            beta_deg: 45.0,
            horizon: 100,
            rho_w: vec![1.0; drones],
            q_scaling: QScaling::default(),
            coalitions: Vec::new(),
            reference_preview: false,
            equilibrium: rollnash_rhc::InformationStructure::OpenLoop,
        }
    }
}

/// Why an N-drone design failed; each variant names the step.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetDesignError {
    /// The model's parameters.
    #[error("N-drone model: {0}")]
    Model(FleetError),
    /// The trim, linearization or discretization.
    #[error("N-drone design model: {0}")]
    Trim(FleetTrimError),
    /// The weights (drone count, a bad rho_wj).
    #[error("rolling Nash design: {0}")]
    Weights(FleetWeightError),
    /// A coalition list is invalid (a drone out of range or listed twice, an empty coalition).
    #[error("rolling Nash design: coalitions: {0}")]
    Coalition(CoalitionError),
    /// A coalition names a drone the fleet does not have (drones are numbered 1..N).
    #[error(
        "rolling Nash design: coalition {coalition} names drone {drone}, but the drones are 1..{drones}"
    )]
    DroneOutOfRange {
        /// The coalition (1-based, in the order given).
        coalition: usize,
        /// The drone named.
        drone: usize,
        /// N.
        drones: usize,
    },
    /// The game could not be built or has no Nash solution.
    #[error("rolling Nash design: {0}")]
    Game(DgameError),
    /// The game could not be built for another reason than dgame's or the coalitions' (the
    /// discrete model does not have the weights' shape).
    #[error("rolling Nash design: {0}")]
    NashGame(NashGameError),
    /// The LQR design failed.
    #[error("LQR design: {0}")]
    Lqr(DareError),
    /// A closed loop's eigenvalues could not be computed.
    #[error("{controller} design: closed loop: {error}")]
    ClosedLoop {
        /// `"rolling Nash"` or `"LQR"`.
        controller: &'static str,
        /// The cause.
        error: EigenError,
    },
}

/// The design of N drones' controllers at one design point (N >= 2, any coalitions): the design
/// model, its trim and zero-order hold, the rolling Nash game and its first-stage gains, and the
/// LQR, with `u - u_eq = -gain x_delta` for every controller.
#[derive(Clone, Debug)]
pub struct FleetGains {
    /// The model it was designed on.
    pub fleet: Fleet,
    /// The players: each a list of drones (1-based, ascending), ordered by their smallest drone.
    pub players: Vec<Vec<usize>>,
    /// The trim.
    pub trim: FleetTrim,
    /// The discrete model.
    pub discrete: DiscreteModel,
    /// Per player, its first-stage gain `H_C[0]` (rows: its drones' inputs in drone order).
    pub nash: Vec<DMatrix<f64>>,
    /// The same gains stacked in drone order (4N x n): the feedback `u - u_eq = -H x_delta` of the
    /// closed loop.
    pub nash_drone_order: DMatrix<f64>,
    /// Spectral radius of `A_d - B_ud H[0]` (inputs scattered back to drone order).
    pub nash_spectral_radius: f64,
    /// The game the Nash gains solve (unsolved; for a rolling controller that re-solves it).
    pub game: Game,
    /// `game_input_rows[r]` is the drone-order input (0..4N) of the game's input r (players in
    /// the order of `players`, each player's drones in drone order).
    pub game_input_rows: Vec<usize>,
    /// The LQR gain K (4N x n).
    pub lqr: DMatrix<f64>,
    /// The LQR's weights `Q~ = sum_j Q_j` (n x n) and `R~ = blkdiag(R_jj)` (4N x 4N).
    pub lqr_weights: (DMatrix<f64>, DMatrix<f64>),
    /// Spectral radius of `A_d - B_ud K`.
    pub lqr_spectral_radius: f64,
}

/// The players of `coalitions` (1-based drones) for `drones` drones: the lists with their members
/// sorted, every drone not listed alone, ordered by smallest member; returned 0-based.
fn players(drones: usize, coalitions: &[Vec<usize>]) -> Result<Vec<Vec<usize>>, FleetDesignError> {
    let mut listed = Vec::new();
    for (c, list) in coalitions.iter().enumerate() {
        if let Some(&drone) = list.iter().find(|&&d| d == 0 || d > drones) {
            return Err(FleetDesignError::DroneOutOfRange {
                coalition: c + 1,
                drone,
                drones,
            });
        }
        listed.push(list.iter().map(|&d| d - 1).collect::<Vec<usize>>());
    }
    // Validate as given (duplicates, range, empty) before completing the partition.
    let mut all = listed.clone();
    let named: Vec<bool> = (0..drones)
        .map(|d| listed.iter().any(|c| c.contains(&d)))
        .collect();
    for (d, &n) in named.iter().enumerate() {
        if !n {
            all.push(vec![d]);
        }
    }
    Partition::new(drones, &all).map_err(FleetDesignError::Coalition)?;
    for c in &mut all {
        c.sort_unstable();
    }
    all.sort_by_key(|c| c[0]);
    Ok(all)
}

/// The game of an N-drone design and what it was built from: the model, trim, discrete model,
/// weights, players (0-based, sorted) and their partition. The game is between the coalitions when
/// `spec.coalitions` groups drones, else between the drones.
#[derive(Clone, Debug)]
pub struct FleetGame {
    /// The model it was designed on.
    pub fleet: Fleet,
    /// The game (not solved).
    pub game: Game,
    /// The trim.
    pub trim: FleetTrim,
    /// The discrete model.
    pub discrete: DiscreteModel,
    /// The drones' weights.
    pub weights: FleetWeights,
    /// The players, 0-based drone lists, sorted, ordered by smallest drone.
    pub players: Vec<Vec<usize>>,
    /// The same as a dgame partition of the drones.
    pub partition: Partition,
}

/// Builds the game of an N-drone design (see [`FleetGame`]).
///
/// # Errors
/// [`FleetDesignError`], naming the step that failed.
pub fn fleet_game(
    params: &FleetParams,
    spec: &FleetDesignSpec,
) -> Result<FleetGame, FleetDesignError> {
    let n = params.drones.len();
    let fleet = Fleet::new(params.clone(), spec.alpha_f_deg.to_radians())
        .map_err(FleetDesignError::Model)?;
    let weights = FleetWeights::with_drones(n, &spec.rho_w)
        .and_then(|w| w.scaled(&spec.q_scaling))
        .map_err(FleetDesignError::Weights)?;
    let players = players(n, &spec.coalitions)?;
    let trim = fleet_trim(&fleet, spec.beta_deg.to_radians()).map_err(FleetDesignError::Trim)?;
    let discrete = fleet_linearize(&fleet, &trim)
        .and_then(|l| l.discretize(params.f_s))
        .map_err(FleetDesignError::Trim)?;

    let partition = Partition::new(n, &players).map_err(FleetDesignError::Coalition)?;
    let game = weights
        .nash_game(
            &discrete.a_d,
            &discrete.b_ud,
            Some(&partition),
            spec.horizon,
            spec.reference_preview,
        )
        .map_err(|e| match e {
            NashGameError::Game(e) => FleetDesignError::Game(e.into()),
            NashGameError::Coalition(e) => FleetDesignError::Coalition(e),
            other => FleetDesignError::NashGame(other),
        })?;
    Ok(FleetGame {
        fleet,
        game,
        trim,
        discrete,
        weights,
        players,
        partition,
    })
}

/// The first-stage gain H\[0\] (stacked, game input order) of `game`'s open-loop or feedback Nash
/// equilibrium, with dgame's default settings (those of a rolling controller's first solve, so
/// the same bits as `rollnash_rhc::RollingNash::first_stage_gain`).
///
/// # Errors
/// [`DgameError`] when the game has no Nash solution.
pub fn first_stage_gain(
    game: &Game,
    equilibrium: rollnash_rhc::InformationStructure,
) -> Result<DMatrix<f64>, dgame::DgameError> {
    let settings = SolverSettings::default().with_equilibrium(equilibrium);
    let mut solver = Solver::new(game.clone(), settings)?;
    solver.solve()?;
    Ok(to_nalgebra(solver.first_stage_gain()?))
}

/// The N-drone design of `params` (N = `params.drones.len()`) at `spec`: [`fleet_game`], solved
/// once for its first-stage gain, and the LQR ([`FleetGains::of_game`]).
///
/// # Errors
/// [`FleetDesignError`], naming the step that failed.
pub fn fleet_gains(
    params: &FleetParams,
    spec: &FleetDesignSpec,
) -> Result<FleetGains, FleetDesignError> {
    let game = fleet_game(params, spec)?;
    let h = first_stage_gain(&game.game, spec.equilibrium).map_err(FleetDesignError::Game)?;
    FleetGains::of_game(game, &h)
}

impl FleetGains {
    /// The design of `game` given the first-stage gain `h` (stacked, the game's input order) of
    /// its Nash equilibrium: the one assembly of every design, of any N and from either model
    /// (the N-drone model here, the closed-form two-drone model in
    /// [`crate::controllers::Design::for_scenario`]). It scatters `h` back to drone order, computes
    /// the spectral radius of `A_d - B_ud H[0]`, then the LQR gain `K` on `Q~ = sum_j Q_j`,
    /// `R~ = blkdiag(R_jj)` and the spectral radius of `A_d - B_ud K`, in that order.
    ///
    /// # Errors
    /// [`FleetDesignError::NashGame`] when `h` does not have the game's shape;
    /// [`FleetDesignError::Lqr`] when the DARE fails; [`FleetDesignError::ClosedLoop`] when a
    /// closed loop's eigenvalues cannot be computed.
    pub fn of_game(game: FleetGame, h: &DMatrix<f64>) -> Result<Self, FleetDesignError> {
        let FleetGame {
            fleet,
            game,
            trim,
            discrete,
            weights,
            players,
            partition,
        } = game;
        let n = players.iter().map(Vec::len).sum::<usize>();
        if h.shape() != (game.total_inputs(), game.state_dim()) {
            return Err(FleetDesignError::NashGame(NashGameError::ModelShape {
                matrix: "H[0]",
                rows: h.nrows(),
                cols: h.ncols(),
                expected_rows: game.total_inputs(),
                expected_cols: game.state_dim(),
                drones: n,
            }));
        }
        let g = &game;
        let nash: Vec<DMatrix<f64>> = (0..g.players())
            .map(|i| h.rows(g.input_offsets()[i], g.input_dims()[i]).into_owned())
            .collect();
        // Stacked coalition rows back to drone order for the closed loop.
        let rows = partition
            .input_rows(&vec![4; n])
            .unwrap_or_else(|| (0..4 * n).collect());
        let mut h_drones = DMatrix::zeros(4 * n, h.ncols());
        for (r, &orig) in rows.iter().enumerate() {
            h_drones.row_mut(orig).copy_from(&h.row(r));
        }
        let radius = |controller, k: &DMatrix<f64>| {
            spectral_radius("A_d - B_ud gain", &(&discrete.a_d - &discrete.b_ud * k))
                .map_err(|error| FleetDesignError::ClosedLoop { controller, error })
        };
        let nash_spectral_radius = radius("rolling Nash", &h_drones)?;
        let (q, r) = weights.lqr_weights().map_err(FleetDesignError::Lqr)?;
        let lqr = Lqr::design(&discrete.a_d, &discrete.b_ud, &q, &r)
            .map_err(FleetDesignError::Lqr)?
            .k;
        let lqr_weights = (q, r);
        let lqr_spectral_radius = radius("LQR", &lqr)?;
        Ok(FleetGains {
            fleet,
            players: players
                .iter()
                .map(|c| c.iter().map(|d| d + 1).collect())
                .collect(),
            trim,
            discrete,
            nash,
            nash_drone_order: h_drones,
            nash_spectral_radius,
            game,
            game_input_rows: rows,
            lqr,
            lqr_weights,
            lqr_spectral_radius,
        })
    }
}
