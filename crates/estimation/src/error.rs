//! The failure modes of the filter, each naming what failed.

use rollnash_baselines::DareError;

/// Why a filter could not be built or could not take a step. Every variant names the argument,
/// the entry or the step. After any error returned by [`crate::KalmanFilter::update`],
/// [`crate::KalmanFilter::predict`], [`crate::KalmanFilter::reset`] or
/// [`crate::KalmanFilter::set_model`] the filter is unchanged (each step computes into spare
/// buffers and commits only on success).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimationError {
    /// A matrix has the wrong shape for the model (sizes: n states from `A`, m measurements from
    /// the rows of `C`, p inputs from the columns of `B`).
    #[error("{matrix} is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Which matrix (`"A"`, `"B"`, `"C"`, `"Q"`, `"R"`, `"P0"`).
        matrix: &'static str,
        /// Rows it must have.
        expected_rows: usize,
        /// Columns it must have.
        expected_cols: usize,
        /// Rows it has.
        found_rows: usize,
        /// Columns it has.
        found_cols: usize,
    },
    /// The model has no state or no measurement (a filter needs n >= 1 and m >= 1).
    #[error(
        "a Kalman filter needs at least one state and one measurement; here A gives n = {states} and C gives m = {measurements}"
    )]
    EmptyModel {
        /// n, the rows of `A`.
        states: usize,
        /// m, the rows of `C`.
        measurements: usize,
    },
    /// A vector argument has the wrong length.
    #[error("{argument} has length {found}, expected {expected}")]
    Length {
        /// Which argument (`"z0"`, `"y"`, `"z_out"`, `"v"`).
        argument: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        found: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("{matrix}[{row}, {col}] is not finite")]
    NonFiniteMatrix {
        /// Which matrix.
        matrix: &'static str,
        /// Row of the entry (0-based).
        row: usize,
        /// Column of the entry (0-based).
        col: usize,
    },
    /// A vector entry is NaN or infinite.
    #[error("{argument}[{index}] is not finite ({value})")]
    NonFiniteVector {
        /// Which argument (`"z0"`, `"y"`, `"v"`).
        argument: &'static str,
        /// The entry (0-based).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A covariance that must be symmetric is not, beyond
    /// [`crate::KalmanSettings::symmetry_tolerance`] (relative to its largest entry).
    #[error(
        "{matrix} is not symmetric: entries [{row}, {col}] and [{col}, {row}] differ by {difference:e}, above {tolerance:e}"
    )]
    NotSymmetric {
        /// Which matrix (`"Q"`, `"R"`, `"P0"`).
        matrix: &'static str,
        /// Row of the entry (0-based).
        row: usize,
        /// Column of the entry (0-based).
        col: usize,
        /// `|M[row, col] - M[col, row]|`.
        difference: f64,
        /// The tolerance it exceeds (`symmetry_tolerance * max |M|`).
        tolerance: f64,
    },
    /// A covariance that must be positive semi-definite (`Q`, `P0`) is not: the Cholesky
    /// factorization of `M + delta I`, `delta = symmetry_tolerance * max |M|`, fails (so the
    /// smallest eigenvalue of `M` is below `-delta`, to round-off).
    #[error(
        "{matrix} is not positive semi-definite: the Cholesky pivot {pivot} of {matrix} + {shift:e} I is {value:e}"
    )]
    NotPositiveSemidefinite {
        /// Which matrix.
        matrix: &'static str,
        /// The failing pivot (0-based).
        pivot: usize,
        /// Its value (<= 0 or NaN).
        value: f64,
        /// The shift delta.
        shift: f64,
    },
    /// `R`, or the innovation covariance `S = C P C^T + R` of a step, has no Cholesky factor.
    /// For `S` with `R` positive definite this is round-off: `C P C^T` so large that `R` is lost
    /// next to it.
    #[error(
        "{matrix} is not positive definite {}: Cholesky pivot {pivot} is {value:e}",
        at_step(*step)
    )]
    NotPositiveDefinite {
        /// `"R"` or `"S = C P C^T + R"`.
        matrix: &'static str,
        /// The measurement update the matrix belongs to (0 for the first measurement after
        /// [`crate::KalmanFilter::reset`]); `None` at construction.
        step: Option<usize>,
        /// The failing pivot (0-based).
        pivot: usize,
        /// Its value (<= 0 or NaN).
        value: f64,
    },
    /// The steady-state filter's DARE (the dual control problem `(A^T, C^T, Q, R)`) has no
    /// stabilizing solution or its settings are invalid; the cause names which.
    #[error("filter DARE (A^T, C^T, Q, R): {0}")]
    Dare(#[source] DareError),
    /// A setting is out of its range.
    #[error("invalid Kalman setting {field} = {value}: {reason}")]
    InvalidSettings {
        /// Which field of [`crate::KalmanSettings`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        reason: &'static str,
    },
    /// [`crate::KalmanFilter::update`] was called twice for one step, without
    /// [`crate::KalmanFilter::predict`] in between (the steady gain holds for one measurement per
    /// step).
    #[error("update called twice at step {step}: call predict before the next measurement update")]
    AlreadyUpdated {
        /// The step (number of predicts since the last reset).
        step: usize,
    },
    /// [`crate::KalmanFilter::set_model`] on a steady filter: its gain solves the DARE of the model
    /// it was built on, so a new model needs a new filter (or the time-varying one).
    #[error(
        "set_model needs the time-varying filter: the steady filter's gain belongs to the model it was built on"
    )]
    NotTimeVarying,
    /// A step produced a NaN or infinite estimate or covariance from finite inputs (overflow:
    /// an unstable model run for long, or inputs near the largest f64).
    #[error("{what} of step {step} is not finite (overflow)")]
    NonFiniteResult {
        /// `"posterior estimate"`, `"prior estimate"` or `"prior covariance"`.
        what: &'static str,
        /// The step it belongs to.
        step: usize,
    },
}

fn at_step(step: Option<usize>) -> String {
    match step {
        Some(k) => format!("at step {k}"),
        None => "at construction".to_string(),
    }
}
