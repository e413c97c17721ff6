//! Exact Jacobians by forward-mode automatic differentiation (num-dual's `Dual64`).
//!
//! For `y = f(x)`, `f: R^N -> R^M` written generically over the scalar type, one evaluation with the
//! dual inputs `x_j + eps * e_k` gives column k of the Jacobian `dy/dx` exactly (to rounding) in the
//! dual parts. N passes give the full Jacobian; no step size, no truncation error.

use nalgebra::DMatrix;
use num_dual::Dual64;

/// The Jacobian `df/dx` (M x N) at `x0` and the value `f(x0)`, one forward pass per input direction.
///
/// # Errors
/// The first error `f` returns.
pub fn jacobian<const N: usize, const M: usize, E>(
    x0: &[f64; N],
    mut f: impl FnMut(&[Dual64; N]) -> Result<[Dual64; M], E>,
) -> Result<(DMatrix<f64>, [f64; M]), E> {
    let mut jac = DMatrix::zeros(M, N);
    let mut value = [0.0; M];
    for k in 0..N {
        let x: [Dual64; N] =
            core::array::from_fn(|j| Dual64::new(x0[j], if j == k { 1.0 } else { 0.0 }));
        let y = f(&x)?;
        for i in 0..M {
            jac[(i, k)] = y[i].eps;
        }
        if k == 0 {
            value = core::array::from_fn(|i| y[i].re);
        }
    }
    if N == 0 {
        let y = f(&[Dual64::new(0.0, 0.0); N])?;
        value = core::array::from_fn(|i| y[i].re);
    }
    Ok((jac, value))
}

/// Lifts an f64 array to constant duals (zero derivative part).
pub fn constant<const N: usize>(x: &[f64; N]) -> [Dual64; N] {
    core::array::from_fn(|i| Dual64::new(x[i], 0.0))
}
