//! Zero-order-hold discretization through the matrix exponential.
//!
//! For `dx/dt = A x + B v` with `v` held constant over `[k dt, (k+1) dt)`, the exact discrete model is
//! `x[k+1] = A_d x[k] + B_d v[k]` with `A_d = e^{A dt}`, `B_d = int_0^dt e^{A s} ds B`. Both come from
//! one exponential of the augmented matrix (Van Loan):
//!
//! ```text
//! exp( [[A, B], [0, 0]] dt ) = [[A_d, B_d], [0, I]].
//! ```
//!
//! The exponential is nalgebra's scaling-and-squaring Pade approximant (Higham 2005), accurate to
//! rounding for the well-scaled matrices here.

use crate::LinearizeError;
use nalgebra::DMatrix;

/// `(A_d, B_d)` of the zero-order hold of `(A, B)` with period `dt` (seconds, finite and > 0).
///
/// # Errors
/// [`LinearizeError::InvalidPeriod`] for a bad `dt`; [`LinearizeError::DimensionMismatch`] when `A`
/// is not square or `B` has another number of rows; [`LinearizeError::NonFiniteMatrix`] for a
/// non-finite entry in the inputs or the result.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizeError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(LinearizeError::InvalidPeriod { dt });
    }
    let n = a.nrows();
    crate::check_matrix("A", a, n, n)?;
    let m = b.ncols();
    crate::check_matrix("B", b, n, m)?;
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = aug.exp();
    let a_d = e.view((0, 0), (n, n)).into_owned();
    let b_d = e.view((0, n), (n, m)).into_owned();
    crate::check_matrix("A_d", &a_d, n, n)?;
    crate::check_matrix("B_d", &b_d, n, m)?;
    Ok((a_d, b_d))
}
