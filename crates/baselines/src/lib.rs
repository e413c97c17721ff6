//! rollnash-baselines: the centralized LQR baselines of the paper, infinite-horizon and
//! time-varying finite-horizon.
//!
//! The paper compares its rolling Nash controller with "a centralized LQR controller designed by
//! combining cost functions: Q~ = Q_1 + Q_2 and R~ = diag(R_11, R_22)". This crate provides
//!
//! * [`dare`]: a solver of the discrete algebraic Riccati equation (DARE)
//!   `P = A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q` of its own: the structured doubling
//!   algorithm (SDA) followed by Newton-Kleinman (Hewer) refinement, a residual check, iteration
//!   limits and a typed error when no stabilizing solution exists;
//! * [`lqr`]: the infinite-horizon LQR gain `K = (R + B^T P B)^{-1} B^T P A` with the paper's sign
//!   `u - u_eq = -K x_delta`, the closed-loop spectral radius `rho(A - B K)` and an allocation-free
//!   control law;
//! * [`tvlqr`]: the time-varying finite-horizon LQR with drift and references,
//!   `x[k+1] = A[k] x[k] + B[k] u[k] + c[k]`, cost
//!   `sum_{k<N} (x[k]-r[k])^T Q[k] (x[k]-r[k]) + u[k]^T R[k] u[k] + (x[N]-r[N])^T S (x[N]-r[N])`,
//!   solved by the backward Riccati recursion with affine terms (`u[k] = -K[k] x[k] - kff[k]`):
//!   [`TvLqr`] allocates its buffers once and solves allocation-free with faer's Cholesky
//!   factorization, the data ([`TvLqrProblem`]) is borrowed and validated before the recursion, the
//!   errors ([`TvLqrError`]) name the matrix and the stage. It is the LQR counterpart of a rolling
//!   game over scheduled time-varying models (`adaptation = "ltv"`, docs/time-varying.md);
//! * [`centralized_weights`]: the paper's centralized weights `Q~ = Q_1 + Q_2`,
//!   `R~ = blkdiag(R_11, R_22)`, for any number of players (`Q~ = sum_i Q_i`,
//!   `R~ = blkdiag(R_11, ..., R_PP)`).
//!
//! The infinite-horizon part takes nalgebra `DMatrix<f64>`; [`tvlqr`] takes and returns faer
//! matrices (the workspace's `faer`, 0.24), like dgame.
//!
//! What it does NOT do: it knows nothing about the quadrotor model, the trim, the schedules or the
//! paper's numeric weights (those live in `rollnash-linearize` and `rollnash_scenarios::weights`),
//! it does not simulate, it has no constraints, and it solves no games (those are `dgame`'s). Its
//! finite-horizon problems are single-controller LQ problems; the infinite-horizon ones are
//! time-invariant.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod dare;
pub mod lqr;
pub mod tvlqr;

pub use dare::{DareError, DareSettings, DareSolution, solve_dare};
pub use lqr::Lqr;
pub use tvlqr::{CostToGo, MatrixName, StageVectors, Stages, TvLqr, TvLqrError, TvLqrProblem};

use nalgebra::DMatrix;

/// The centralized weights of an LQR that stands in for a game's `P` players (the paper's
/// baseline, for any `P`): `Q~ = Q_1 + ... + Q_P` (n x n) and
/// `R~ = blkdiag(R_11, ..., R_PP)` ((m_1 + ... + m_P) square), so that
/// `x^T Q~ x + u^T R~ u = sum_i (x^T Q_i x + u_i^T R_ii u_i)` with `u = [u_1; ...; u_P]`.
///
/// `state_weights[i]` is `Q_i` and `input_weights[i]` is `R_ii` of player `i + 1`.
///
/// # Errors
/// [`DareError::PlayerCount`] for no players or lists of different lengths;
/// [`DareError::PlayerWeightShape`] (naming the player, 1-based) when a `Q_i` is not square of the
/// first one's size or an `R_ii` is not square; [`DareError::NonFinite`] for a non-finite entry.
pub fn centralized_weights(
    state_weights: &[&DMatrix<f64>],
    input_weights: &[&DMatrix<f64>],
) -> Result<(DMatrix<f64>, DMatrix<f64>), DareError> {
    if state_weights.is_empty() || state_weights.len() != input_weights.len() {
        return Err(DareError::PlayerCount {
            state_weights: state_weights.len(),
            input_weights: input_weights.len(),
        });
    }
    let n = state_weights[0].nrows();
    let shape = |player: usize, matrix: &'static str, m: &DMatrix<f64>, expected: usize| {
        if m.nrows() == expected && m.ncols() == expected {
            dare::check_shape(matrix, m, expected, expected)
        } else {
            Err(DareError::PlayerWeightShape {
                player: player + 1,
                matrix,
                expected,
                found_rows: m.nrows(),
                found_cols: m.ncols(),
            })
        }
    };
    let mut q = DMatrix::zeros(n, n);
    for (i, qi) in state_weights.iter().enumerate() {
        shape(i, "Q_i", qi, n)?;
        q += *qi;
    }
    let mut m_total = 0;
    for (i, ri) in input_weights.iter().enumerate() {
        shape(i, "R_ii", ri, ri.nrows())?;
        m_total += ri.nrows();
    }
    let mut r = DMatrix::zeros(m_total, m_total);
    let mut off = 0;
    for ri in input_weights {
        let mi = ri.nrows();
        r.view_mut((off, off), (mi, mi)).copy_from(*ri);
        off += mi;
    }
    Ok((q, r))
}
