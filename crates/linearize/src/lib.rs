//! rollnash-linearize: the trim, the exact linearization and the zero-order-hold discretization of
//! the rollnash model (paper: "we linearize the model around an equilibrium point"; conventions.md,
//! "Equilibrium (trim)" and "Linear model and discretization").
//!
//! What it does:
//! - [`trim`](trim::trim): the equilibrium `(x_eq, u_eq)` for the model's alpha_F and a cable
//!   elevation beta, by Gauss-Newton with an exact (automatic-differentiation) Jacobian;
//! - [`linearize`]: the exact Jacobians
//!   `A = df/dx`, `B_u = df/du`, `B_w = df_w/dw` (26x26, 26x8, 26x3) of `dx = f(x, u) + f_w(w)` at
//!   the trim, by forward-mode automatic differentiation (num-dual `Dual64`, one pass per input
//!   direction) through the model's own generic [`Model::dynamics`], so
//!   `dx_delta = A x_delta + B_u u_delta + B_w w` with `x_delta = x - x_eq`, `u_delta = u - u_eq`;
//! - [`LinearModel::discretize`]: the exact zero-order hold at f_s,
//!   `x[k+1] = A_d x[k] + B_ud u[k] + B_wd w[k]`, through the matrix exponential ([`zoh`]);
//! - [`design_point`]: the three steps at once (trim, linearization, zero-order hold), what every
//!   two-drone design starts from;
//! - [`ad`]: the forward-mode Jacobian of any function written generically over the scalar type,
//!   which [`trim`](trim::trim) and [`linearize`] use;
//! - the partition `B_u = [B_u1 | B_u2]` by drone (columns 0..4 and 4..8);
//! - serde types whose matrices are written as arrays of rows ([`serde_rows`]);
//! - [`fleet`]: trim (closed form, smallest-norm tensions), exact linearization and ZOH of the
//!   N-drone model `rollnash_model::Fleet`;
//! - [`analysis`]: eigenvalues and the dimension of the reachable subspace of a linear model;
//! - [`report`]: the whole pipeline at one design point as a JSON object or a readable summary
//!   (what `cargo xtask linearize` prints).
//!
//! What it does NOT do: no finite differences (they appear only in its tests, as a cross-check),
//! no control design, no simulation, no time-varying linearization along a trajectory.

#![cfg_attr(not(test), warn(unused_crate_dependencies))]

pub mod ad;
pub mod analysis;
pub mod fleet;
pub mod report;
pub mod serde_rows;
pub mod trim;
pub mod zoh;

pub use fleet::{FleetLinear, FleetTrim, FleetTrimError, fleet_linearize, fleet_trim};
pub use trim::{Trim, TrimError, TrimSettings, TrimSpec, trim};

use nalgebra::DMatrix;
use num_dual::Dual64;
use rollnash_model::index::{DRONE1_INPUTS, DRONE2_INPUTS};
use rollnash_model::{Model, ModelError, NU, NW, NX};
use serde::{Deserialize, Serialize};

/// Errors of the linearization and discretization.
#[derive(Debug, thiserror::Error)]
pub enum LinearizeError {
    /// The trim failed (see [`TrimError`]).
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// The dynamics could not be evaluated at the trim.
    #[error("evaluating the dynamics at the trim failed: {0}")]
    Model(ModelError),
    /// The trim was computed for another formation angle than the model's.
    #[error(
        "trim is for alpha_F = {trim_alpha_f} rad but the model has alpha_F = {model_alpha_f} rad"
    )]
    AlphaFMismatch {
        /// The trim's alpha_F (rad).
        trim_alpha_f: f64,
        /// The model's alpha_F (rad).
        model_alpha_f: f64,
    },
    /// The sampling frequency is not finite and > 0.
    #[error("sampling frequency f_s = {f_s} Hz must be finite and > 0")]
    InvalidSampleRate {
        /// The value given.
        f_s: f64,
    },
    /// The sampling period is not finite and > 0.
    #[error("sampling period dt = {dt} s must be finite and > 0")]
    InvalidPeriod {
        /// The value given.
        dt: f64,
    },
    /// A matrix has the wrong shape.
    #[error("{matrix} is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Which matrix.
        matrix: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Actual rows.
        found_rows: usize,
        /// Actual columns.
        found_cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("{matrix}[{row}, {col}] is not finite")]
    NonFiniteMatrix {
        /// Which matrix.
        matrix: &'static str,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// The eigenvalue or singular-value iteration did not converge.
    #[error("the {what} computation did not converge")]
    NoConvergence {
        /// Which decomposition.
        what: &'static str,
    },
    /// A tolerance argument is not finite and >= 0.
    #[error("tolerance {value} must be finite and >= 0")]
    InvalidTolerance {
        /// The value given.
        value: f64,
    },
}

impl From<ModelError> for LinearizeError {
    fn from(e: ModelError) -> Self {
        LinearizeError::Model(e)
    }
}

/// Checks shape and finiteness.
pub(crate) fn check_matrix(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LinearizeError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LinearizeError::DimensionMismatch {
            matrix: name,
            expected_rows: rows,
            expected_cols: cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    for c in 0..cols {
        for r in 0..rows {
            if !m[(r, c)].is_finite() {
                return Err(LinearizeError::NonFiniteMatrix {
                    matrix: name,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

/// The continuous-time linear model at a trim:
/// `dx_delta/dt = A x_delta + B_u u_delta + B_w w`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// The trim it was linearized at.
    pub trim: Trim,
    /// A = df/dx (26 x 26).
    #[serde(with = "serde_rows")]
    pub a: DMatrix<f64>,
    /// B_u = df/du (26 x 8), columns in input order `[Fz1, Mx1, My1, Mz1, Fz2, Mx2, My2, Mz2]`.
    #[serde(with = "serde_rows")]
    pub b_u: DMatrix<f64>,
    /// B_w = df_w/dw (26 x 3), columns `[FxP, FyP, FzP]`.
    #[serde(with = "serde_rows")]
    pub b_w: DMatrix<f64>,
}

/// The zero-order-hold discrete model `x[k+1] = A_d x[k] + B_ud u[k] + B_wd w[k]` (deviations from
/// the trim), of the two-drone model ([`LinearModel::discretize`]) or of N drones
/// ([`FleetLinear::discretize`]): n = 6 + 10N states, 4N inputs (drone by drone), 3 disturbances.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscreteModel {
    /// Sampling period 1/f_s (s).
    pub dt: f64,
    /// A_d = e^{A dt} (n x n; 26 x 26 for two drones).
    #[serde(with = "serde_rows")]
    pub a_d: DMatrix<f64>,
    /// B_ud = int_0^dt e^{A s} ds B_u (n x 4N; 26 x 8).
    #[serde(with = "serde_rows")]
    pub b_ud: DMatrix<f64>,
    /// B_wd = int_0^dt e^{A s} ds B_w (n x 3).
    #[serde(with = "serde_rows")]
    pub b_wd: DMatrix<f64>,
}

fn columns(m: &DMatrix<f64>, r: core::ops::Range<usize>) -> DMatrix<f64> {
    m.columns(r.start, r.end - r.start).into_owned()
}

impl LinearModel {
    /// The zero-order hold at sampling frequency `f_s` (Hz): one matrix exponential of
    /// `[[A, B_u, B_w], [0, 0, 0]] / f_s`.
    ///
    /// # Errors
    /// [`LinearizeError::InvalidSampleRate`] for a non-finite or non-positive `f_s`; the errors of
    /// [`zoh::zoh`].
    pub fn discretize(&self, f_s: f64) -> Result<DiscreteModel, LinearizeError> {
        if !(f_s.is_finite() && f_s > 0.0) {
            return Err(LinearizeError::InvalidSampleRate { f_s });
        }
        let dt = 1.0 / f_s;
        check_matrix("B_u", &self.b_u, NX, NU)?;
        check_matrix("B_w", &self.b_w, NX, NW)?;
        let mut b = DMatrix::zeros(NX, NU + NW);
        b.columns_mut(0, NU).copy_from(&self.b_u);
        b.columns_mut(NU, NW).copy_from(&self.b_w);
        let (a_d, bd) = zoh::zoh(&self.a, &b, dt)?;
        Ok(DiscreteModel {
            dt,
            a_d,
            b_ud: bd.columns(0, NU).into_owned(),
            b_wd: bd.columns(NU, NW).into_owned(),
        })
    }

    /// B_u1: Drone 1's input columns (26 x 4).
    pub fn b_u1(&self) -> DMatrix<f64> {
        columns(&self.b_u, DRONE1_INPUTS)
    }

    /// B_u2: Drone 2's input columns (26 x 4).
    pub fn b_u2(&self) -> DMatrix<f64> {
        columns(&self.b_u, DRONE2_INPUTS)
    }
}

impl DiscreteModel {
    /// B_1 of the paper's difference game: Drone 1's columns of B_ud (26 x 4).
    pub fn b_u1(&self) -> DMatrix<f64> {
        columns(&self.b_ud, DRONE1_INPUTS)
    }

    /// B_2 of the paper's difference game: Drone 2's columns of B_ud (26 x 4).
    pub fn b_u2(&self) -> DMatrix<f64> {
        columns(&self.b_ud, DRONE2_INPUTS)
    }
}

/// The exact Jacobians A, B_u, B_w of `model.dynamics` at `trim` (37 forward-mode AD passes).
///
/// # Errors
/// [`LinearizeError::AlphaFMismatch`] if the trim belongs to another alpha_F (it would not be an
/// equilibrium of this model); [`LinearizeError::Model`] if the dynamics cannot be evaluated.
pub fn linearize(model: &Model, trim: &Trim) -> Result<LinearModel, LinearizeError> {
    if (trim.alpha_f - model.alpha_f()).abs() > 1e-12 {
        return Err(LinearizeError::AlphaFMismatch {
            trim_alpha_f: trim.alpha_f,
            model_alpha_f: model.alpha_f(),
        });
    }
    let xd = ad::constant(&trim.x);
    let ud = ad::constant(&trim.u);
    let wd = ad::constant(&[0.0; NW]);
    let (a, _) = ad::jacobian(&trim.x, |x: &[Dual64; NX]| model.dynamics(x, &ud, &wd))?;
    let (b_u, _) = ad::jacobian(&trim.u, |u: &[Dual64; NU]| model.dynamics(&xd, u, &wd))?;
    let (b_w, _) = ad::jacobian(&[0.0; NW], |w: &[Dual64; NW]| model.dynamics(&xd, &ud, w))?;
    check_matrix("A", &a, NX, NX)?;
    check_matrix("B_u", &b_u, NX, NU)?;
    check_matrix("B_w", &b_w, NX, NW)?;
    Ok(LinearModel {
        trim: trim.clone(),
        a,
        b_u,
        b_w,
    })
}

/// Convenience: trim at `beta` (rad) for the model's alpha_F, linearize, discretize at `f_s` (Hz).
///
/// # Errors
/// Those of [`trim()`], [`linearize`] and [`LinearModel::discretize`].
pub fn design_point(
    model: &Model,
    beta: f64,
    f_s: f64,
) -> Result<(Trim, LinearModel, DiscreteModel), LinearizeError> {
    let t = trim::trim(model, beta)?;
    let lin = linearize(model, &t)?;
    let dis = lin.discretize(f_s)?;
    Ok((t, lin, dis))
}
