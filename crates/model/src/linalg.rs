//! Allocation-free Cholesky factorization and solve on fixed-size arrays, generic over [`Scalar`]
//! so that dual numbers propagate derivatives through the solve.

use crate::Scalar;

/// Solves `a x = b` for symmetric positive definite `a` (only the lower triangle is read) by
/// Cholesky, `a = L L^T`. On failure returns `(pivot, value)`: the index whose pivot (real part)
/// was not > [`RELATIVE_PIVOT`] times the largest diagonal entry (or NaN), and that pivot.
/// A pivot at or below this fraction of the largest diagonal entry means the matrix is singular
/// to working precision (its condition number would exceed ~1e14).
pub(crate) const RELATIVE_PIVOT: f64 = 1e-14;

#[inline]
pub(crate) fn cholesky_solve<T: Scalar, const N: usize>(
    a: &[[T; N]; N],
    b: &[T; N],
) -> Result<[T; N], (usize, f64)> {
    let zero = T::from(0.0);
    let mut l = [[zero; N]; N];
    // inv_diag[j] = 1 / L[j][j]: one division per pivot instead of one per entry.
    let mut inv_diag = [zero; N];
    let scale = (0..N).fold(0.0_f64, |m, j| m.max(a[j][j].re().abs()));
    for j in 0..N {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        let dre = d.re();
        // Relative test: at a true singularity (gimbal lock, vertical cable) rounding leaves a
        // pivot of order 1e-32 of the scale, which must not pass as "positive". NaN too.
        if dre.is_nan() || dre <= RELATIVE_PIVOT * scale || !dre.is_finite() {
            return Err((j, dre));
        }
        let ljj = d.sqrt();
        let inv = ljj.recip();
        l[j][j] = ljj;
        inv_diag[j] = inv;
        for i in (j + 1)..N {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s * inv;
        }
    }
    // Forward substitution L y = b.
    let mut y = *b;
    for i in 0..N {
        let mut s = y[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s * inv_diag[i];
    }
    // Back substitution L^T x = y.
    let mut x = y;
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in (i + 1)..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s * inv_diag[i];
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_system() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let b = [1.0, -2.0, 0.5];
        let x = cholesky_solve(&a, &b).unwrap();
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-14, "residual {r}");
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let a = [[1.0, 2.0], [2.0, 1.0]];
        assert_eq!(cholesky_solve(&a, &[1.0, 1.0]).unwrap_err().0, 1);
        let a = [[f64::NAN, 0.0], [0.0, 1.0]];
        assert_eq!(cholesky_solve(&a, &[1.0, 1.0]).unwrap_err().0, 0);
    }
}
