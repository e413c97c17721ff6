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
//!   `R~ = blkdiag(R_11, R_22)` from the two players' matrices.
//!
//! What it does NOT do: it knows nothing about the quadrotor model, the trim or the paper's numeric
//! weights (those live in `rollnash-linearize` and `rollnash-rhc::weights`), it does not simulate,
//! and it solves only time-invariant infinite-horizon problems (finite-horizon games are `dgame`'s).

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod dare;
pub mod lqr;

pub use dare::{DareError, DareSettings, DareSolution, eigenvalues, solve_dare, spectral_radius};
pub use lqr::Lqr;

use nalgebra::DMatrix;

/// The paper's centralized LQR weights from the two players' weights:
/// `Q~ = Q_1 + Q_2` (n x n) and `R~ = blkdiag(R_11, R_22)` ((m_1 + m_2) square).
///
/// # Errors
/// [`DareError::DimensionMismatch`] when `Q_1`, `Q_2` are not square of one size, or `R_11`, `R_22`
/// are not square.
pub fn centralized_weights(
    q1: &DMatrix<f64>,
    q2: &DMatrix<f64>,
    r11: &DMatrix<f64>,
    r22: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), DareError> {
    let n = q1.nrows();
    dare::check_shape("Q_1", q1, n, n)?;
    dare::check_shape("Q_2", q2, n, n)?;
    let m1 = r11.nrows();
    let m2 = r22.nrows();
    dare::check_shape("R_11", r11, m1, m1)?;
    dare::check_shape("R_22", r22, m2, m2)?;
    let q = q1 + q2;
    let mut r = DMatrix::zeros(m1 + m2, m1 + m2);
    r.view_mut((0, 0), (m1, m1)).copy_from(r11);
    r.view_mut((m1, m1), (m2, m2)).copy_from(r22);
    Ok((q, r))
}
