//! rollnash-baselines: the centralized infinite-horizon discrete LQR baseline of the paper.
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
//! * [`centralized_weights`]: the paper's centralized weights `Q~ = Q_1 + Q_2`,
//!   `R~ = blkdiag(R_11, R_22)`, for any number of players (`Q~ = sum_i Q_i`,
//!   `R~ = blkdiag(R_11, ..., R_PP)`).
//!
//! What it does NOT do: it knows nothing about the quadrotor model, the trim or the paper's numeric
//! weights (those live in `rollnash-linearize` and `rollnash_scenarios::weights`), it does not simulate,
//! and it solves only time-invariant infinite-horizon problems (finite-horizon games are `dgame`'s).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod dare;
pub mod lqr;

pub use dare::{DareError, DareSettings, DareSolution, solve_dare};
pub use lqr::Lqr;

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
