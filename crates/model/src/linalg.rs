//! Allocation-free LDL^T (square-root-free Cholesky) factorization and solve on fixed-size arrays, generic over [`Scalar`]
//! so that dual numbers propagate derivatives through the solve.

use crate::Scalar;

/// Relative pivot threshold: a pivot at or below this fraction of the largest diagonal entry means
/// the matrix is singular to working precision (its condition number would exceed ~1e14).
pub(crate) const RELATIVE_PIVOT: f64 = 1e-14;

/// Solves `a x = b` for symmetric positive definite `a` (only the lower triangle is read) by the
/// square-root-free factorization `a = L D L^T` (L unit lower triangular): one division per pivot
/// and no square root, whose latency dominated the Cholesky variant. The pivots D_j are the squared
/// Cholesky pivots, so the failure test is the same. On failure returns `(pivot, value)`: the index
/// whose pivot (real part) was not > [`RELATIVE_PIVOT`] times `scale` (or NaN), and that pivot.
#[inline(always)]
pub(crate) fn ldl_solve<T: Scalar, const N: usize>(
    a: &[[T; N]; N],
    b: &[T; N],
    scale: f64,
) -> Result<[T; N], (usize, f64)> {
    let zero = T::from(0.0);
    // l[i][k] for k < i; ld[i][k] = l[i][k] d[k] (kept to save a multiplication per term).
    let mut l = [[zero; N]; N];
    let mut ld = [[zero; N]; N];
    let mut inv_d = [zero; N];
    for j in 0..N {
        for k in 0..j {
            let mut s = a[j][k];
            for m in 0..k {
                s -= ld[j][m] * l[k][m];
            }
            ld[j][k] = s;
            l[j][k] = s * inv_d[k];
        }
        let mut d = a[j][j];
        for k in 0..j {
            d -= ld[j][k] * l[j][k];
        }
        check_pivot(j, d.re(), scale)?;
        inv_d[j] = d.recip();
    }
    // L y = b, then L^T x = D^-1 y.
    let mut y = *b;
    for i in 0..N {
        for k in 0..i {
            let yk = y[k];
            y[i] -= l[i][k] * yk;
        }
    }
    let mut x = y;
    for i in (0..N).rev() {
        let mut s = x[i] * inv_d[i];
        for k in (i + 1)..N {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
    }
    Ok(x)
}

/// The pivot test shared by every block solve: a pivot at or below [`RELATIVE_PIVOT`] of the
/// block's scale (its largest diagonal entry) means singular to working precision. Relative, because
/// at a true singularity (gimbal lock, vertical cable) rounding leaves a pivot of order 1e-32 of the
/// scale, which must not pass as "positive". NaN and infinity fail too.
#[inline(always)]
pub(crate) fn check_pivot(j: usize, d: f64, scale: f64) -> Result<(), (usize, f64)> {
    if d.is_nan() || d <= RELATIVE_PIVOT * scale || !d.is_finite() {
        return Err((j, d));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_system() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let b = [1.0, -2.0, 0.5];
        let x = ldl_solve(&a, &b, 4.0).unwrap();
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-14, "residual {r}");
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let a = [[1.0, 2.0], [2.0, 1.0]];
        assert_eq!(ldl_solve(&a, &[1.0, 1.0], 1.0).unwrap_err().0, 1);
        let a = [[f64::NAN, 0.0], [0.0, 1.0]];
        assert_eq!(ldl_solve(&a, &[1.0, 1.0], 1.0).unwrap_err().0, 0);
    }
}
