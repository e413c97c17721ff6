//! The cost weights for N >= 2 drones (docs/conventions.md, section 7, "N drones"): the printed
//! `Q_1`, `Q_2`, `R_11`, `R_22` ([`Q1_DIAG`], [`Q2_DIAG`], [`R11_DIAG`], [`R22_DIAG`], defined here
//! and re-exported by [`crate::weights`]) generalized block by block, over the N-drone state order
//! of [`coord_index`].
//!
//! With `S_j = Q_j` and `R_ij = 0` for `i != j`:
//!
//! - **leader** (drone 1, tracking), [`leader_q_diag`]: position and velocity as in `Q_1`; its own
//!   attitude as `Q_1`'s drone-1 entries; every cable's `(alpha, beta)` as `Q_1`'s cable entries;
//!   every follower's attitude as `Q_1`'s drone-2 entries; `R_11 = rho_w1 diag(20, 100, 100, 100)`.
//! - **follower** j >= 2 (formation and payload), [`follower_q_diag`]: position and velocity as in
//!   `Q_2`; the leader's attitude as `Q_2`'s drone-1 entries; every cable's `(alpha, beta)` as
//!   `Q_2`'s cable entries; its own attitude as `Q_2`'s drone-2 entries; the other followers'
//!   attitudes 0; `R_jj = rho_wj diag(1, 1, 1, 1)`.
//!
//! Every "entry" is a coordinate's weight together with its rate's weight, as the printed diagonals
//! pair them (state `2c` is coordinate `c`, state `2c + 1` its rate). "Cable entries": cable 1 takes
//! the printed diagonals' `(alpha1, beta1)` entries and every cable j >= 2 their `(alpha2, beta2)`
//! entries (the printed `Q_1` and `Q_2` weight both cables alike, so this choice only makes N = 2
//! reproduce them term by term). For N = 2 the diagonals are exactly [`Q1_DIAG`] and [`Q2_DIAG`] and
//! the input weights exactly [`PaperWeights::new`]'s.
//!
//! The rolling Nash game of these weights, between the drones or coalitions of them, is built in
//! one place, [`FleetWeights::nash_game`], for the two-drone design as for the N-drone one.
//!
//! The centralized LQR baseline minimizes `x^T Q~ x + u^T R~ u` with `Q~ = sum_j Q_j` and
//! `R~ = blkdiag(R_11, ..., R_NN)` ([`FleetWeights::lqr_weights`]). Every follower weights every
//! cable, so the summed cable weights grow with N: compare Nash/LQR ratios within one N, not
//! across N.
//!
//! Drones are numbered 1..N here, as in the conventions and the state names (`alpha3`, `Fz3`).
//!
//! [`PaperWeights::new`]: crate::weights::PaperWeights::new

use dgame::{BuildError, CoalitionError, Game, Partition, Player};
use nalgebra::{DMatrix, DVector};
use rollnash_baselines::DareError;
use rollnash_linalg::{diagonal, to_faer};
use rollnash_model::NX;
use rollnash_model::index as idx;
use rollnash_scenario_file::q_scaling::QScaling;

/// Number of inputs of each drone (thrust and three moments).
pub const INPUTS_PER_DRONE: usize = 4;
const _: () = assert!(rollnash_model::NU == 2 * INPUTS_PER_DRONE);

/// Diagonal of `Q_1` (Drone 1: trajectory tracking), as printed in the paper.
pub const Q1_DIAG: [f64; NX] = [
    200.0, 16.66, 200.0, 16.66, 1000.0, 20.0, 1.63, 5.72, 1.63, 5.72, 1.63, 5.72, 2.86, 1.43, 2.86,
    1.43, 2.86, 1.43, 2.86, 1.43, 0.88, 5.72, 0.88, 5.72, 57.29, 5.72,
];

/// Diagonal of `Q_2` (Drone 2: formation keeping and payload stabilization), as printed in the paper.
pub const Q2_DIAG: [f64; NX] = [
    0.01, 0.002, 0.01, 0.002, 0.01, 0.002, 1.14, 0.57, 1.14, 0.57, 1.14, 0.57, 114.59, 5.72,
    286.47, 1.43, 114.59, 5.72, 286.47, 1.43, 57.29, 28.64, 57.29, 28.64, 57.29, 28.64,
];

/// Diagonal of `R_11 / rho_w1`.
pub const R11_DIAG: [f64; INPUTS_PER_DRONE] = [20.0, 100.0, 100.0, 100.0];

/// Diagonal of `R_22 / rho_w2`.
pub const R22_DIAG: [f64; INPUTS_PER_DRONE] = [1.0, 1.0, 1.0, 1.0];

/// The largest drone count accepted: the model's ([`rollnash_model::MAX_DRONES`]; the game's state
/// dimension `2 (3 + 5N)` is then far inside `dgame::limits::MAX_STATE_DIM`).
pub use rollnash_model::MAX_DRONES;
const _: () = assert!(2 * (3 + 5 * MAX_DRONES) <= dgame::limits::MAX_STATE_DIM);

/// One generalized coordinate of the N-drone model (drones numbered 1..N).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Coord {
    /// Drone 1's x position (m).
    X,
    /// Drone 1's y position (m).
    Y,
    /// Drone 1's z position (m).
    Z,
    /// Drone j's roll phi_j (rad).
    Phi(usize),
    /// Drone j's pitch theta_j (rad).
    Theta(usize),
    /// Drone j's yaw psi_j (rad).
    Psi(usize),
    /// Cable j's azimuth angle alpha_j (rad).
    Alpha(usize),
    /// Cable j's elevation angle beta_j (rad).
    Beta(usize),
}

/// Why N-drone weights could not be formed. Drones are numbered 1..N in the fields and messages.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FleetWeightError {
    /// Fewer than two drones (the game has a leader and at least one follower).
    #[error(
        "{drones} drones: the N-drone weights need N >= 2 (a leader and at least one follower)"
    )]
    TooFewDrones {
        /// The drone count given.
        drones: usize,
    },
    /// More drones than [`MAX_DRONES`].
    #[error("{drones} drones exceed the limit {limit} (rollnash_model::MAX_DRONES)")]
    TooManyDrones {
        /// The drone count given.
        drones: usize,
        /// [`MAX_DRONES`].
        limit: usize,
    },
    /// A drone number outside 1..N (a coordinate's drone, or the follower asked for).
    #[error("{} {drone} does not exist (the {} are {}..{drones})", if *.follower { "follower" } else { "drone" }, if *.follower { "followers" } else { "drones" }, if *.follower { 2 } else { 1 })]
    DroneOutOfRange {
        /// The drone number given (1-based).
        drone: usize,
        /// The drone count N.
        drones: usize,
        /// True when a follower (2..N) was asked for.
        follower: bool,
    },
    /// A tuning factor rho_wj is not finite or not > 0.
    #[error("rho_w{drone} = {value} must be finite and > 0")]
    BadRho {
        /// The drone (1-based).
        drone: usize,
        /// The value given.
        value: f64,
    },
    /// A factor of `controller.q_scaling` is not finite or outside the weight-factor limits.
    #[error(
        "q_scaling.{field} = {}: must be finite and in [{}, {}] (WEIGHT_FACTOR_MIN, WEIGHT_FACTOR_MAX)",
        rollnash_model::fmt_num(*value),
        rollnash_model::fmt_num(rollnash_scenario_file::limits::WEIGHT_FACTOR_MIN),
        rollnash_model::fmt_num(rollnash_scenario_file::limits::WEIGHT_FACTOR_MAX)
    )]
    BadQScaling {
        /// The factor, as a scenario file names it (`"q2.cables"`).
        field: String,
        /// The value given.
        value: f64,
    },
    /// The number of tuning factors is not the number of drones.
    #[error("{found} tuning factors rho_w given for {drones} drones (one per drone)")]
    RhoCount {
        /// The drone count N.
        drones: usize,
        /// The number of factors given.
        found: usize,
    },
}

fn check_drones(drones: usize) -> Result<(), FleetWeightError> {
    if drones < 2 {
        return Err(FleetWeightError::TooFewDrones { drones });
    }
    if drones > MAX_DRONES {
        return Err(FleetWeightError::TooManyDrones {
            drones,
            limit: MAX_DRONES,
        });
    }
    Ok(())
}

/// Number of generalized coordinates, 3 + 5N.
///
/// # Errors
/// [`FleetWeightError::TooFewDrones`] for N < 2, [`FleetWeightError::TooManyDrones`] above
/// [`MAX_DRONES`].
pub fn coord_count(drones: usize) -> Result<usize, FleetWeightError> {
    check_drones(drones)?;
    Ok(3 + 5 * drones)
}

/// Number of states, 2 (3 + 5N) (each coordinate followed by its rate).
///
/// # Errors
/// As [`coord_count`].
pub fn state_count(drones: usize) -> Result<usize, FleetWeightError> {
    Ok(2 * coord_count(drones)?)
}

/// Index of a generalized coordinate in the N-drone q (the conventions' order, extending the
/// paper's):
///
/// q = [x1, y1, z1, phi1, theta1, psi1, alpha1, beta1, then for j = 2..N: alpha_j, beta_j, phi_j,
/// theta_j, psi_j],
///
/// so drone 1's coordinates are 0..8 and drone j >= 2's `(alpha_j, beta_j, phi_j, theta_j, psi_j)`
/// are `8 + 5 (j - 2) + (0, 1, 2, 3, 4)`. For N = 2 this is `rollnash_model::index` (`ALPHA2 = 8`,
/// ..., `PSI2 = 12`). The state index of coordinate c is `2c` and of its rate `2c + 1`
/// (`rollnash_model::index::pos`, `vel`).
///
/// # Errors
/// [`FleetWeightError::TooFewDrones`] / [`FleetWeightError::TooManyDrones`] for a bad N, and
/// [`FleetWeightError::DroneOutOfRange`] for a drone outside 1..N.
pub fn coord_index(drones: usize, coord: Coord) -> Result<usize, FleetWeightError> {
    check_drones(drones)?;
    let drone = match coord {
        Coord::X | Coord::Y | Coord::Z => 1,
        Coord::Phi(j) | Coord::Theta(j) | Coord::Psi(j) | Coord::Alpha(j) | Coord::Beta(j) => j,
    };
    if drone == 0 || drone > drones {
        return Err(FleetWeightError::DroneOutOfRange {
            drone,
            drones,
            follower: false,
        });
    }
    if drone == 1 {
        return Ok(match coord {
            Coord::X => idx::X1,
            Coord::Y => idx::Y1,
            Coord::Z => idx::Z1,
            Coord::Phi(_) => idx::PHI1,
            Coord::Theta(_) => idx::THETA1,
            Coord::Psi(_) => idx::PSI1,
            Coord::Alpha(_) => idx::ALPHA1,
            Coord::Beta(_) => idx::BETA1,
        });
    }
    let base = idx::ALPHA2 + 5 * (drone - 2);
    Ok(base
        + match coord {
            Coord::Alpha(_) => 0,
            Coord::Beta(_) => 1,
            Coord::Phi(_) => 2,
            Coord::Theta(_) => 3,
            // Psi; X, Y, Z are drone 1's.
            _ => 4,
        })
}

/// Writes coordinate `to`'s (weight, rate weight) pair of the N-drone diagonal `d` from coordinate
/// `from` of a printed two-drone diagonal.
fn copy_pair(d: &mut [f64], to: usize, printed: &[f64; NX], from: usize) {
    d[idx::pos(to)] = printed[idx::pos(from)];
    d[idx::vel(to)] = printed[idx::vel(from)];
}

/// The blocks every drone's diagonal shares: position and velocity, and every cable.
fn common_blocks(drones: usize, printed: &[f64; NX]) -> Result<Vec<f64>, FleetWeightError> {
    let mut d = vec![0.0; state_count(drones)?];
    for c in [idx::X1, idx::Y1, idx::Z1] {
        copy_pair(&mut d, c, printed, c);
    }
    for j in 1..=drones {
        let (alpha, beta) = if j == 1 {
            (idx::ALPHA1, idx::BETA1)
        } else {
            (idx::ALPHA2, idx::BETA2)
        };
        copy_pair(
            &mut d,
            coord_index(drones, Coord::Alpha(j))?,
            printed,
            alpha,
        );
        copy_pair(&mut d, coord_index(drones, Coord::Beta(j))?, printed, beta);
    }
    Ok(d)
}

/// Writes drone j's attitude (phi_j, theta_j, psi_j) pairs from the printed attitude `from`
/// (`ATTITUDE1` or `ATTITUDE2`).
fn attitude(
    d: &mut [f64],
    drones: usize,
    j: usize,
    printed: &[f64; NX],
    from: [usize; 3],
) -> Result<(), FleetWeightError> {
    let to = [Coord::Phi(j), Coord::Theta(j), Coord::Psi(j)];
    for (c, f) in to.into_iter().zip(from) {
        copy_pair(d, coord_index(drones, c)?, printed, f);
    }
    Ok(())
}

/// Diagonal of the leader's `Q_1` (and `S_1`) for N drones, length 2 (3 + 5N): position and
/// velocity, drone 1's attitude and every cable from [`Q1_DIAG`]'s corresponding entries, every
/// follower's attitude from [`Q1_DIAG`]'s drone-2 attitude entries. For N = 2 it is [`Q1_DIAG`].
///
/// # Errors
/// [`FleetWeightError::TooFewDrones`] / [`FleetWeightError::TooManyDrones`] for a bad N.
pub fn leader_q_diag(drones: usize) -> Result<Vec<f64>, FleetWeightError> {
    let mut d = common_blocks(drones, &Q1_DIAG)?;
    attitude(&mut d, drones, 1, &Q1_DIAG, idx::ATTITUDE1)?;
    for j in 2..=drones {
        attitude(&mut d, drones, j, &Q1_DIAG, idx::ATTITUDE2)?;
    }
    Ok(d)
}

/// Diagonal of follower j's `Q_j` (and `S_j`) for N drones (j = 2..N), length 2 (3 + 5N): position
/// and velocity and every cable from [`Q2_DIAG`]'s corresponding entries, the leader's attitude
/// from [`Q2_DIAG`]'s drone-1 entries, its own attitude from [`Q2_DIAG`]'s drone-2 entries, and 0 on
/// the other followers' attitudes. For N = 2, follower 2's is [`Q2_DIAG`].
///
/// # Errors
/// [`FleetWeightError::TooFewDrones`] / [`FleetWeightError::TooManyDrones`] for a bad N;
/// [`FleetWeightError::DroneOutOfRange`] (with `follower: true`) for j outside 2..N.
pub fn follower_q_diag(drones: usize, follower: usize) -> Result<Vec<f64>, FleetWeightError> {
    check_drones(drones)?;
    if follower < 2 || follower > drones {
        return Err(FleetWeightError::DroneOutOfRange {
            drone: follower,
            drones,
            follower: true,
        });
    }
    let mut d = common_blocks(drones, &Q2_DIAG)?;
    attitude(&mut d, drones, 1, &Q2_DIAG, idx::ATTITUDE1)?;
    attitude(&mut d, drones, follower, &Q2_DIAG, idx::ATTITUDE2)?;
    Ok(d)
}

/// Diagonal of drone j's `Q_j` (j = 1..N): [`leader_q_diag`] for j = 1, else [`follower_q_diag`].
///
/// # Errors
/// As those, and [`FleetWeightError::DroneOutOfRange`] for j = 0.
pub fn q_diag(drones: usize, drone: usize) -> Result<Vec<f64>, FleetWeightError> {
    match drone {
        1 => leader_q_diag(drones),
        0 => {
            check_drones(drones)?;
            Err(FleetWeightError::DroneOutOfRange {
                drone,
                drones,
                follower: false,
            })
        }
        j => follower_q_diag(drones, j),
    }
}

/// Diagonal of drone j's own input weight `R_jj = rho_wj diag(...)`: [`R11_DIAG`] for the leader
/// (j = 1), [`R22_DIAG`] for every follower (j >= 2). Does not check j against an N (any j >= 2 is a
/// follower).
///
/// # Errors
/// [`FleetWeightError::BadRho`] for a non-finite or non-positive `rho`;
/// [`FleetWeightError::DroneOutOfRange`] for j = 0.
pub fn r_diag(drone: usize, rho: f64) -> Result<[f64; INPUTS_PER_DRONE], FleetWeightError> {
    if drone == 0 {
        return Err(FleetWeightError::DroneOutOfRange {
            drone,
            drones: 0,
            follower: false,
        });
    }
    if !(rho.is_finite() && rho > 0.0) {
        return Err(FleetWeightError::BadRho { drone, value: rho });
    }
    Ok(r_diag_unchecked(drone, rho))
}

/// `R_jj = rho diag(...)` without checking `rho`: [`R11_DIAG`] scaled for the leader (j <= 1),
/// [`R22_DIAG`] for every follower. The one construction of an input weight: [`r_diag`] after
/// its checks, and [`crate::weights::PaperWeights::new`], whose weights are validated later
/// ([`crate::weights::PaperWeights::validate`]) so that a bad `rho_w1` is reported as the entry it
/// makes (`R_11[0] = -20`).
pub fn r_diag_unchecked(drone: usize, rho: f64) -> [f64; INPUTS_PER_DRONE] {
    let base = if drone <= 1 { R11_DIAG } else { R22_DIAG };
    base.map(|r| rho * r)
}

/// The diagonal weights of all N drones' costs.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetWeights {
    /// `q[j - 1]`: diagonal of drone j's `Q_j` (and `S_j`), length 2 (3 + 5N).
    pub q: Vec<Vec<f64>>,
    /// `r[j - 1]`: diagonal of drone j's `R_jj`.
    pub r: Vec<[f64; INPUTS_PER_DRONE]>,
}

impl FleetWeights {
    /// The weights of N = `rho_w.len()` drones with the tuning factors `rho_w[j - 1]` = rho_wj.
    ///
    /// # Errors
    /// [`FleetWeightError::TooFewDrones`] / [`FleetWeightError::TooManyDrones`] for a bad N (the
    /// length of `rho_w`), [`FleetWeightError::BadRho`] naming the first drone with a bad factor.
    pub fn new(rho_w: &[f64]) -> Result<Self, FleetWeightError> {
        let drones = rho_w.len();
        check_drones(drones)?;
        let r = rho_w
            .iter()
            .enumerate()
            .map(|(j, &rho)| r_diag(j + 1, rho))
            .collect::<Result<Vec<_>, _>>()?;
        let q = (1..=drones)
            .map(|j| q_diag(drones, j))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { q, r })
    }

    /// The weights of `drones` drones with `rho_w` given for every drone (`rho_w.len() == drones`).
    ///
    /// # Errors
    /// [`FleetWeightError::RhoCount`] when the lengths differ, else as [`FleetWeights::new`].
    pub fn with_drones(drones: usize, rho_w: &[f64]) -> Result<Self, FleetWeightError> {
        check_drones(drones)?;
        if rho_w.len() != drones {
            return Err(FleetWeightError::RhoCount {
                drones,
                found: rho_w.len(),
            });
        }
        Self::new(rho_w)
    }

    /// These weights with every drone's `Q_j` multiplied entry by entry by `scaling`'s factors
    /// (`q1` for Drone 1, `q2` for every follower; [`QScaling::fleet_factors`]). With every
    /// factor 1 the result equals `self` bit for bit; for two drones it equals
    /// [`crate::weights::PaperWeights::scaled`]'s bit for bit.
    ///
    /// # Errors
    /// [`FleetWeightError::BadQScaling`] for the first factor outside
    /// [`rollnash_scenario_file::limits::WEIGHT_FACTOR_MIN`],
    /// [`rollnash_scenario_file::limits::WEIGHT_FACTOR_MAX`] or not finite.
    pub fn scaled(&self, scaling: &QScaling) -> Result<Self, FleetWeightError> {
        if let Some((field, value)) = scaling.first_invalid() {
            return Err(FleetWeightError::BadQScaling { field, value });
        }
        let drones = self.drones();
        let q = self
            .q
            .iter()
            .enumerate()
            .map(|(j, qj)| {
                let f = scaling.fleet_factors(drones, j + 1);
                qj.iter().zip(&f).map(|(q, f)| q * f).collect()
            })
            .collect();
        Ok(Self {
            q,
            r: self.r.clone(),
        })
    }

    /// The number of drones N.
    pub fn drones(&self) -> usize {
        self.q.len()
    }

    /// The centralized LQR weights `(Q~, R~) = (sum_j Q_j, blkdiag(R_11, ..., R_NN))`
    /// (2 (3 + 5N) square and 4N square), by `rollnash_baselines::centralized_weights`.
    ///
    /// # Errors
    /// [`DareError`] from `centralized_weights` (only for weights edited to be non-finite or of
    /// inconsistent lengths; the constructors give valid ones).
    pub fn lqr_weights(&self) -> Result<(DMatrix<f64>, DMatrix<f64>), DareError> {
        let d = |v: &[f64]| DMatrix::from_diagonal(&DVector::from_column_slice(v));
        let q: Vec<DMatrix<f64>> = self.q.iter().map(|v| d(v)).collect();
        let r: Vec<DMatrix<f64>> = self.r.iter().map(|v| d(v)).collect();
        let qr: Vec<&DMatrix<f64>> = q.iter().collect();
        let rr: Vec<&DMatrix<f64>> = r.iter().collect();
        rollnash_baselines::centralized_weights(&qr, &rr)
    }

    /// The rolling Nash game of these drones over `horizon` steps of the discrete model
    /// `x[k+1] = A_d x[k] + sum_j B_uj u_j[k]` (`B_ud = [B_u1 | ... | B_uN]`, four columns each):
    /// player j is drone j with `Q_j`, `S_j = Q_j` and `R_jj`, and no cross weights. With
    /// `preview` every player gets a reference over the horizon (zero here; a rolling controller
    /// writes it at every sample). With `coalitions`, a partition of the drones (0-based) that
    /// groups some of them, the game is between the coalitions, each minimizing its members'
    /// summed cost (`dgame::coalition_game_of`); `None`, or a partition into singletons, is the
    /// drones' game itself.
    ///
    /// The one construction of the game: the two-drone design ([`crate::weights::PaperWeights`])
    /// and the N-drone one ([`crate::fleet_design::fleet_game`]) both call it. dgame checks
    /// shapes beyond the two checked here and finiteness, not signs: validate the weights first.
    ///
    /// # Errors
    /// [`NashGameError::ModelShape`] when `A_d` is not n x n or `B_ud` not n x 4N (n = the
    /// weights' state count); [`NashGameError::Game`] when dgame refuses the game (a zero
    /// horizon, a non-finite entry); [`NashGameError::Coalition`] for a partition that does not
    /// fit the game.
    pub fn nash_game(
        &self,
        a_d: &DMatrix<f64>,
        b_ud: &DMatrix<f64>,
        coalitions: Option<&Partition>,
        horizon: usize,
        preview: bool,
    ) -> Result<Game, NashGameError> {
        let drones = self.drones();
        let nx = self.q.first().map_or(0, Vec::len);
        for (matrix, m, cols) in [("A_d", a_d, nx), ("B_ud", b_ud, INPUTS_PER_DRONE * drones)] {
            if m.shape() != (nx, cols) {
                return Err(NashGameError::ModelShape {
                    matrix,
                    rows: m.nrows(),
                    cols: m.ncols(),
                    expected_rows: nx,
                    expected_cols: cols,
                    drones,
                });
            }
        }
        let b = to_faer(b_ud);
        let mut builder = Game::builder(horizon).dynamics(to_faer(a_d));
        for (j, (q, r)) in self.q.iter().zip(&self.r).enumerate() {
            let player = Player::new(b.subcols(INPUTS_PER_DRONE * j, INPUTS_PER_DRONE).to_owned())
                .state_weight(diagonal(q))
                .terminal_weight(diagonal(q))
                .input_weight(diagonal(r));
            builder = builder.player(if preview {
                player.reference(vec![faer::Col::zeros(nx); horizon + 1])
            } else {
                player
            });
        }
        let game = builder.build().map_err(NashGameError::Game)?;
        match coalitions {
            // Every drone alone: the drones' game as built (no coalition reduction to round).
            Some(p) if !(p.players() == drones && p.len() == drones) => {
                dgame::coalition_game_of(&game, p).map_err(NashGameError::Coalition)
            }
            _ => Ok(game),
        }
    }
}

/// Why the rolling Nash game could not be built ([`FleetWeights::nash_game`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NashGameError {
    /// The discrete model does not have the weights' shape (`A_d` n x n, `B_ud` n x 4N).
    #[error(
        "{matrix} is {rows}x{cols}, expected {expected_rows}x{expected_cols} (the {} model)",
        model_name(*drones)
    )]
    ModelShape {
        /// `"A_d"` or `"B_ud"`.
        matrix: &'static str,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
        /// The drone count N of the weights.
        drones: usize,
    },
    /// dgame refused the game (e.g. a zero horizon or a non-finite entry).
    #[error("{0}")]
    Game(BuildError),
    /// The partition does not fit the drones' game.
    #[error("coalitions: {0}")]
    Coalition(CoalitionError),
}

/// "two-drone" for N = 2 (the message the two-drone design always gave), else "N-drone".
fn model_name(drones: usize) -> String {
    if drones == 2 {
        "two-drone".to_string()
    } else {
        format!("{drones}-drone")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::weights::PaperWeights;

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// State index of coordinate `c` and of its rate.
    fn pair(d: &[f64], drones: usize, c: Coord) -> (f64, f64) {
        let i = coord_index(drones, c).unwrap();
        (d[2 * i], d[2 * i + 1])
    }

    #[test]
    fn index_extends_the_two_drone_order() {
        for (c, i) in [
            (Coord::X, idx::X1),
            (Coord::Y, idx::Y1),
            (Coord::Z, idx::Z1),
            (Coord::Phi(1), idx::PHI1),
            (Coord::Theta(1), idx::THETA1),
            (Coord::Psi(1), idx::PSI1),
            (Coord::Alpha(1), idx::ALPHA1),
            (Coord::Beta(1), idx::BETA1),
            (Coord::Alpha(2), idx::ALPHA2),
            (Coord::Beta(2), idx::BETA2),
            (Coord::Phi(2), idx::PHI2),
            (Coord::Theta(2), idx::THETA2),
            (Coord::Psi(2), idx::PSI2),
        ] {
            assert_eq!(coord_index(2, c), Ok(i), "{c:?}");
        }
        // N = 4, by hand: drone 3 at 13..18, drone 4 at 18..23.
        let n4 = |c| coord_index(4, c).unwrap();
        assert_eq!(
            [
                n4(Coord::Alpha(3)),
                n4(Coord::Beta(3)),
                n4(Coord::Phi(3)),
                n4(Coord::Theta(3))
            ],
            [13, 14, 15, 16]
        );
        assert_eq!(
            [n4(Coord::Psi(3)), n4(Coord::Alpha(4)), n4(Coord::Psi(4))],
            [17, 18, 22]
        );
        // Every coordinate exactly once.
        for drones in 2..=6 {
            let mut seen = vec![false; coord_count(drones).unwrap()];
            for c in [Coord::X, Coord::Y, Coord::Z] {
                seen[coord_index(drones, c).unwrap()] = true;
            }
            for j in 1..=drones {
                for c in [
                    Coord::Phi(j),
                    Coord::Theta(j),
                    Coord::Psi(j),
                    Coord::Alpha(j),
                    Coord::Beta(j),
                ] {
                    let i = coord_index(drones, c).unwrap();
                    assert!(!seen[i], "N {drones}: {c:?} at {i} twice");
                    seen[i] = true;
                }
            }
            assert!(seen.iter().all(|&s| s));
        }
        assert_eq!(
            coord_index(3, Coord::Phi(4)),
            Err(FleetWeightError::DroneOutOfRange {
                drone: 4,
                drones: 3,
                follower: false
            })
        );
        assert!(coord_index(3, Coord::Beta(0)).is_err());
        assert_eq!((coord_count(3), state_count(4)), (Ok(18), Ok(46)));
    }

    #[test]
    fn two_drones_are_the_printed_weights() {
        assert_eq!(bits(&leader_q_diag(2).unwrap()), bits(&Q1_DIAG));
        assert_eq!(bits(&follower_q_diag(2, 2).unwrap()), bits(&Q2_DIAG));
        let w = FleetWeights::new(&[1.7, 0.3]).unwrap();
        let p = PaperWeights::new(1.7, 0.3);
        assert_eq!(w.r, vec![p.r11, p.r22]);
        assert_eq!(bits(&w.q[0]), bits(&p.q1));
        assert_eq!(bits(&w.q[1]), bits(&p.q2));
        let (q, r) = w.lqr_weights().unwrap();
        let (pq, pr) = p.lqr_weights().unwrap();
        assert_eq!(q, pq);
        assert_eq!(r, pr);
        // The two-drone weights in the N-drone form are these weights, bit for bit.
        let f = p.fleet();
        assert_eq!(f.drones(), 2);
        assert_eq!(
            (bits(&f.q[0]), bits(&f.q[1])),
            (bits(&w.q[0]), bits(&w.q[1]))
        );
        assert_eq!(f.r, w.r);
        // One construction of R_jj: unchecked and checked agree where both apply.
        assert_eq!(r_diag_unchecked(1, 1.7), r_diag(1, 1.7).unwrap());
        assert_eq!(r_diag_unchecked(3, 0.3), r_diag(3, 0.3).unwrap());
    }

    #[test]
    fn the_game_checks_the_model_shape_and_the_partition() {
        let w = FleetWeights::new(&[1.0, 1.0]).unwrap();
        let a = DMatrix::zeros(NX, NX);
        let b = DMatrix::zeros(NX, 8);
        let e = w
            .nash_game(&DMatrix::zeros(3, 3), &b, None, 10, false)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "A_d is 3x3, expected 26x26 (the two-drone model)"
        );
        let w3 = FleetWeights::new(&[1.0; 3]).unwrap();
        let e = w3
            .nash_game(&DMatrix::zeros(36, 36), &b, None, 10, false)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "B_ud is 26x8, expected 36x12 (the 3-drone model)"
        );
        assert!(matches!(
            w.nash_game(&a, &b, None, 0, false),
            Err(NashGameError::Game(_))
        ));
        let g = w.nash_game(&a, &b, None, 10, true).unwrap();
        assert_eq!((g.players(), g.input_dims()), (2, &[4, 4][..]));
        let grand = Partition::new(2, &[vec![0, 1]]).unwrap();
        let g = w.nash_game(&a, &b, Some(&grand), 10, false).unwrap();
        assert_eq!(g.players(), 1);
        let too_big = Partition::new(3, &[vec![0, 1], vec![2]]).unwrap();
        assert!(matches!(
            w.nash_game(&a, &b, Some(&too_big), 10, false),
            Err(NashGameError::Coalition(_))
        ));
    }

    #[test]
    fn three_drones_block_by_block() {
        let l = leader_q_diag(3).unwrap();
        assert_eq!(l.len(), 36);
        // Position and velocity (Q_1's).
        assert_eq!(pair(&l, 3, Coord::X), (200.0, 16.66));
        assert_eq!(pair(&l, 3, Coord::Z), (1000.0, 20.0));
        // Own attitude (Q_1's drone-1 entries).
        assert_eq!(pair(&l, 3, Coord::Psi(1)), (1.63, 5.72));
        // Every cable (Q_1's cable entries).
        for j in 1..=3 {
            assert_eq!(pair(&l, 3, Coord::Alpha(j)), (2.86, 1.43));
            assert_eq!(pair(&l, 3, Coord::Beta(j)), (2.86, 1.43));
        }
        // Every follower's attitude (Q_1's drone-2 entries).
        for j in 2..=3 {
            assert_eq!(pair(&l, 3, Coord::Phi(j)), (0.88, 5.72));
            assert_eq!(pair(&l, 3, Coord::Theta(j)), (0.88, 5.72));
            assert_eq!(pair(&l, 3, Coord::Psi(j)), (57.29, 5.72));
        }
        // Drone 3's block by raw state index: alpha3 = coordinate 13 -> states 26, 27; phi3 = 15
        // -> 30, 31; psi3 = 17 -> 34, 35.
        assert_eq!(
            &l[26..36],
            &[2.86, 1.43, 2.86, 1.43, 0.88, 5.72, 0.88, 5.72, 57.29, 5.72]
        );

        for f in 2..=3 {
            let o = 5 - f; // the other follower
            let d = follower_q_diag(3, f).unwrap();
            assert_eq!(d.len(), 36);
            assert_eq!(pair(&d, 3, Coord::Y), (0.01, 0.002));
            assert_eq!(pair(&d, 3, Coord::Phi(1)), (1.14, 0.57));
            assert_eq!(pair(&d, 3, Coord::Psi(1)), (1.14, 0.57));
            for j in 1..=3 {
                assert_eq!(pair(&d, 3, Coord::Alpha(j)), (114.59, 5.72));
                assert_eq!(pair(&d, 3, Coord::Beta(j)), (286.47, 1.43));
            }
            assert_eq!(pair(&d, 3, Coord::Phi(f)), (57.29, 28.64));
            assert_eq!(pair(&d, 3, Coord::Theta(f)), (57.29, 28.64));
            assert_eq!(pair(&d, 3, Coord::Psi(f)), (57.29, 28.64));
            for c in [Coord::Phi(o), Coord::Theta(o), Coord::Psi(o)] {
                assert_eq!(pair(&d, 3, c), (0.0, 0.0), "follower {f} on {c:?}");
            }
        }
        // Follower 3 by raw index: own attitude at states 30..36, follower 2's (20..26) zero.
        let d3 = follower_q_diag(3, 3).unwrap();
        assert_eq!(&d3[30..36], &[57.29, 28.64, 57.29, 28.64, 57.29, 28.64]);
        assert_eq!(&d3[20..26], &[0.0; 6]);
        assert_eq!(&d3[26..30], &[114.59, 5.72, 286.47, 1.43]);
    }

    #[test]
    fn four_drones_block_by_block() {
        let l = leader_q_diag(4).unwrap();
        assert_eq!(l.len(), 46);
        // alpha4 = coordinate 18 -> states 36, 37; psi4 = 22 -> 44, 45.
        assert_eq!(
            &l[36..46],
            &[2.86, 1.43, 2.86, 1.43, 0.88, 5.72, 0.88, 5.72, 57.29, 5.72]
        );
        assert_eq!(&l[6..12], &[1.63, 5.72, 1.63, 5.72, 1.63, 5.72]);
        for f in 2..=4 {
            let d = follower_q_diag(4, f).unwrap();
            assert_eq!(d.len(), 46);
            assert_eq!(&d[0..6], &[0.01, 0.002, 0.01, 0.002, 0.01, 0.002]);
            assert_eq!(&d[6..12], &[1.14, 0.57, 1.14, 0.57, 1.14, 0.57]);
            for j in 1..=4 {
                assert_eq!(pair(&d, 4, Coord::Alpha(j)), (114.59, 5.72));
                assert_eq!(pair(&d, 4, Coord::Beta(j)), (286.47, 1.43));
                let att = [Coord::Phi(j), Coord::Theta(j), Coord::Psi(j)];
                for c in att {
                    let expected = match j {
                        1 => (1.14, 0.57),
                        j if j == f => (57.29, 28.64),
                        _ => (0.0, 0.0),
                    };
                    assert_eq!(pair(&d, 4, c), expected, "follower {f} on {c:?}");
                }
            }
        }
        // The sum over the four drones (LQR): every cable weighted by the leader and three followers.
        let w = FleetWeights::new(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        let (q, r) = w.lqr_weights().unwrap();
        assert_eq!((q.shape(), r.shape()), ((46, 46), (16, 16)));
        let a3 = 2 * coord_index(4, Coord::Alpha(3)).unwrap();
        assert_eq!(q[(a3, a3)], 2.86 + 114.59 + 114.59 + 114.59);
        let phi3 = 2 * coord_index(4, Coord::Phi(3)).unwrap();
        assert_eq!(q[(phi3, phi3)], 0.88 + 0.0 + 57.29 + 0.0);
        assert_eq!(q[(0, 1)], 0.0);
        assert_eq!(
            (r[(0, 0)], r[(1, 1)], r[(4, 4)], r[(15, 15)]),
            (20.0, 100.0, 2.0, 4.0)
        );
        assert_eq!(r[(3, 4)], 0.0);
    }

    #[test]
    fn bad_inputs_are_typed_errors_naming_the_drone() {
        for bad in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            let e = FleetWeights::new(&[1.0, 1.0, bad]).unwrap_err();
            assert!(
                matches!(e, FleetWeightError::BadRho { drone: 3, value } if value.to_bits() == bad.to_bits()),
                "{e:?}"
            );
            assert!(matches!(
                r_diag(2, bad),
                Err(FleetWeightError::BadRho { drone: 2, .. })
            ));
        }
        let e = FleetWeights::new(&[1.0, 1.0, -2.0]).unwrap_err();
        assert_eq!(
            e,
            FleetWeightError::BadRho {
                drone: 3,
                value: -2.0
            }
        );
        assert_eq!(e.to_string(), "rho_w3 = -2 must be finite and > 0");
        assert!(matches!(
            FleetWeights::new(&[f64::NAN, 1.0]),
            Err(FleetWeightError::BadRho { drone: 1, .. })
        ));
        assert_eq!(
            FleetWeights::new(&[1.0]).unwrap_err(),
            FleetWeightError::TooFewDrones { drones: 1 }
        );
        assert_eq!(
            leader_q_diag(0).unwrap_err(),
            FleetWeightError::TooFewDrones { drones: 0 }
        );
        assert_eq!(
            leader_q_diag(usize::MAX).unwrap_err(),
            FleetWeightError::TooManyDrones {
                drones: usize::MAX,
                limit: MAX_DRONES
            }
        );
        assert_eq!(state_count(MAX_DRONES).map(|n| n <= 4096), Ok(true));
        let e = follower_q_diag(3, 1).unwrap_err();
        assert_eq!(
            e,
            FleetWeightError::DroneOutOfRange {
                drone: 1,
                drones: 3,
                follower: true
            }
        );
        assert_eq!(
            e.to_string(),
            "follower 1 does not exist (the followers are 2..3)"
        );
        assert!(follower_q_diag(3, 4).is_err());
        assert!(q_diag(3, 0).is_err());
        assert!(r_diag(0, 1.0).is_err());
        assert_eq!(
            FleetWeights::with_drones(3, &[1.0, 1.0]).unwrap_err(),
            FleetWeightError::RhoCount {
                drones: 3,
                found: 2
            }
        );
        assert_eq!(FleetWeights::with_drones(3, &[1.0; 3]).unwrap().drones(), 3);
    }

    /// q_scaling on the N-drone weights: for two drones the paper's scaled weights bit for bit,
    /// identity leaves every bit, q2 scales every follower, and a bad factor is named.
    #[test]
    fn q_scaling_scales_the_fleet_weights() {
        use rollnash_scenario_file::q_scaling::BlockScaling;
        let b = |v: f64| BlockScaling {
            position: v,
            velocity: 0.5 * v,
            own_attitude: 3.0,
            cables: 0.25,
            others_attitude: 7.0,
        };
        let q = QScaling {
            q1: b(2.0),
            q2: b(9.0),
        };
        let fleet = FleetWeights::new(&[1.3, 0.7]).unwrap().scaled(&q).unwrap();
        let paper = crate::weights::PaperWeights::new(1.3, 0.7)
            .scaled(&q)
            .fleet();
        let bits = |w: &FleetWeights| -> Vec<u64> {
            w.q.iter()
                .flatten()
                .chain(w.r.iter().flatten())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&fleet), bits(&paper));
        let w3 = FleetWeights::new(&[1.0; 3]).unwrap();
        assert_eq!(bits(&w3.scaled(&QScaling::default()).unwrap()), bits(&w3));
        let s3 = w3.scaled(&q).unwrap();
        for j in 1..3 {
            let f = q.fleet_factors(3, j + 1);
            for (k, (&a, &b)) in s3.q[j].iter().zip(&w3.q[j]).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    (b * f[k]).to_bits(),
                    "drone {} state {k}",
                    j + 1
                );
            }
        }
        let mut bad = q;
        bad.q2.cables = 0.0;
        assert_eq!(
            w3.scaled(&bad).unwrap_err().to_string(),
            "q_scaling.q2.cables = 0: must be finite and in [1e-6, 1000000] (WEIGHT_FACTOR_MIN, WEIGHT_FACTOR_MAX)"
        );
    }
}
