//! The paper's cost weights (Section "Simulation", conventions.md "Controllers").
//!
//! The printed diagonals of `Q_1`, `Q_2` apply entry by entry to the state order of
//! `rollnash_model::index` (each coordinate of `q` followed by its rate); see conventions.md for why
//! that order, and not the paper's printed list of `x`, is the one consistent with its text.

use nalgebra::DMatrix;
use rollnash_model::NX;
use serde::{Deserialize, Serialize};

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
pub const R11_DIAG: [f64; 4] = [20.0, 100.0, 100.0, 100.0];

/// Diagonal of `R_22 / rho_w2`.
pub const R22_DIAG: [f64; 4] = [1.0, 1.0, 1.0, 1.0];

/// The weights of both players' costs
/// `Gamma_i = 1/2 x[N]^T S_i x[N] + 1/2 sum_k (x^T Q_i x + u_i^T R_ii u_i)` with `S_i = Q_i`,
/// `R_12 = R_21 = 0`, `R_11 = rho_w1 diag(20, 100, 100, 100)`, `R_22 = rho_w2 diag(1, 1, 1, 1)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperWeights {
    /// Diagonal of `Q_1` (and `S_1`).
    pub q1: [f64; NX],
    /// Diagonal of `Q_2` (and `S_2`).
    pub q2: [f64; NX],
    /// Diagonal of `R_11`.
    pub r11: [f64; 4],
    /// Diagonal of `R_22`.
    pub r22: [f64; 4],
}

impl PaperWeights {
    /// The paper's weights with the tuning factors `rho_w1` (scales `R_11`) and `rho_w2` (scales `R_22`).
    ///
    /// The factors are not validated here; [`crate::RollingNash::new`] rejects non-positive or
    /// non-finite weights with a typed error.
    pub fn new(rho_w1: f64, rho_w2: f64) -> Self {
        Self {
            q1: Q1_DIAG,
            q2: Q2_DIAG,
            r11: R11_DIAG.map(|r| rho_w1 * r),
            r22: R22_DIAG.map(|r| rho_w2 * r),
        }
    }

    /// `Q_1` as a dense matrix.
    pub fn q1_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.q1))
    }

    /// `Q_2` as a dense matrix.
    pub fn q2_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.q2))
    }

    /// `R_11` as a dense matrix.
    pub fn r11_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.r11))
    }

    /// `R_22` as a dense matrix.
    pub fn r22_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&self.r22))
    }

    /// Checks that every weight is finite, `Q_i` is non-negative and `R_ii` is positive.
    pub fn validate(&self) -> Result<(), String> {
        for (name, q) in [("Q_1", &self.q1), ("Q_2", &self.q2)] {
            if let Some(i) = q.iter().position(|v| !v.is_finite() || *v < 0.0) {
                return Err(format!("{name}[{i}] = {} must be finite and >= 0", q[i]));
            }
        }
        for (name, r) in [("R_11", &self.r11), ("R_22", &self.r22)] {
            if let Some(i) = r.iter().position(|v| !v.is_finite() || *v <= 0.0) {
                return Err(format!("{name}[{i}] = {} must be finite and > 0", r[i]));
            }
        }
        Ok(())
    }
}

impl Default for PaperWeights {
    fn default() -> Self {
        Self::new(1.0, 1.0)
    }
}
