//! Infinite-horizon discrete LQR: the paper's centralized baseline.
//!
//! For `x[k+1] = A_d x[k] + B_d u[k]` and the cost `sum_k x^T Q~ x + u^T R~ u` (the paper's
//! `Q~ = Q_1 + Q_2`, `R~ = blkdiag(R_11, R_22)`, see [`crate::centralized_weights`]), the optimal
//! stationary law is `u - u_eq = -K x_delta` with `K = (R~ + B_d^T P B_d)^{-1} B_d^T P A_d` and `P` the
//! stabilizing DARE solution ([`crate::dare`]). The sign is the paper's: the gain is applied with a
//! minus, as its `u_i = -H_ui x`.

use crate::dare::{DareError, DareSettings, solve_dare};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// A designed LQR controller `u - u_eq = -K x_delta`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Lqr {
    /// The gain `K` (m x n).
    pub k: DMatrix<f64>,
    /// The stabilizing DARE solution `P` (n x n).
    pub p: DMatrix<f64>,
    /// Spectral radius of the discrete closed loop `A_d - B_d K` (< 1).
    pub closed_loop_spectral_radius: f64,
    /// Relative DARE residual of `P` (see [`crate::DareSolution::residual`]).
    pub residual: f64,
    /// Doubling steps the DARE solver took.
    pub iterations: usize,
}

impl Lqr {
    /// Designs the LQR for `(A_d, B_d, Q, R)` with default [`DareSettings`].
    ///
    /// # Errors
    /// Any [`DareError`] of [`solve_dare`], in particular [`DareError::Unstabilizable`] when no
    /// stabilizing gain exists.
    pub fn design(
        a_d: &DMatrix<f64>,
        b_d: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<Self, DareError> {
        Self::design_with(a_d, b_d, q, r, &DareSettings::default())
    }

    /// As [`Lqr::design`] with explicit solver settings.
    ///
    /// # Errors
    /// As [`Lqr::design`].
    pub fn design_with(
        a_d: &DMatrix<f64>,
        b_d: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        settings: &DareSettings,
    ) -> Result<Self, DareError> {
        let sol = solve_dare(a_d, b_d, q, r, settings)?;
        Ok(Self {
            k: sol.k,
            p: sol.p,
            closed_loop_spectral_radius: sol.closed_loop_spectral_radius,
            residual: sol.residual,
            iterations: sol.iterations,
        })
    }

    /// Number of states n.
    pub fn n_states(&self) -> usize {
        self.k.ncols()
    }

    /// Number of inputs m.
    pub fn n_inputs(&self) -> usize {
        self.k.nrows()
    }

    /// `out = u_delta = -K x_delta`. Allocation-free.
    ///
    /// # Errors
    /// [`DareError::DimensionMismatch`] when `x_delta.len() != n` or `out.len() != m`.
    pub fn control(&self, x_delta: &[f64], out: &mut [f64]) -> Result<(), DareError> {
        self.check_len("x_delta", x_delta.len(), self.n_states())?;
        self.check_len("out", out.len(), self.n_inputs())?;
        // K is column-major: accumulate column by column over contiguous memory.
        out.fill(0.0);
        let m = self.n_inputs();
        if m > 0 {
            for (col, xj) in self.k.as_slice().chunks_exact(m).zip(x_delta) {
                for (o, kij) in out.iter_mut().zip(col) {
                    *o -= kij * xj;
                }
            }
        }
        Ok(())
    }

    /// `out = u = u_eq - K (x - x_ref)`, the absolute input. Allocation-free.
    ///
    /// # Errors
    /// [`DareError::DimensionMismatch`] when a slice has the wrong length.
    pub fn control_about(
        &self,
        x: &[f64],
        x_ref: &[f64],
        u_eq: &[f64],
        out: &mut [f64],
    ) -> Result<(), DareError> {
        let n = self.n_states();
        let m = self.n_inputs();
        self.check_len("x", x.len(), n)?;
        self.check_len("x_ref", x_ref.len(), n)?;
        self.check_len("u_eq", u_eq.len(), m)?;
        self.check_len("out", out.len(), m)?;
        out.copy_from_slice(u_eq);
        if m > 0 {
            for ((col, xj), rj) in self.k.as_slice().chunks_exact(m).zip(x).zip(x_ref) {
                let d = xj - rj;
                for (o, kij) in out.iter_mut().zip(col) {
                    *o -= kij * d;
                }
            }
        }
        Ok(())
    }

    fn check_len(
        &self,
        name: &'static str,
        found: usize,
        expected: usize,
    ) -> Result<(), DareError> {
        if found == expected {
            Ok(())
        } else {
            Err(DareError::DimensionMismatch {
                matrix: name,
                expected_rows: expected,
                expected_cols: 1,
                found_rows: found,
                found_cols: 1,
            })
        }
    }
}
