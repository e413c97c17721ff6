//! Small allocation-free dense kernels on column-major `DMatrix` buffers.
//!
//! Why not nalgebra's own: `DMatrix * DMatrix`, `gemm` above 5x5 (through matrixmultiply's
//! packing buffers) and `Cholesky::new` allocate. `gemv` and `gemm_tr` (a dot product per output
//! entry, over contiguous columns) do not, so every product here is one of those.

use nalgebra::DMatrix;

/// `out = a * b` by one `gemv` per column of `b` (no allocation). Shapes are the caller's
/// invariant (buffers sized at construction).
pub(crate) fn mul_to(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>) {
    for j in 0..b.ncols() {
        out.column_mut(j).gemv(1.0, a, &b.column(j), 0.0);
    }
}

/// `out = a^T * b + beta * out` (nalgebra's `gemm_tr`: a dot product per entry, no allocation).
pub(crate) fn tr_mul_to(out: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, beta: f64) {
    out.gemm_tr(1.0, a, b, beta);
}

/// `out = m^T` (shapes: out is m.ncols() x m.nrows()).
pub(crate) fn transpose_into(out: &mut DMatrix<f64>, m: &DMatrix<f64>) {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            out[(c, r)] = m[(r, c)];
        }
    }
}

/// In-place Cholesky factorization `S = G G^T` (G lower triangular, written into the lower
/// triangle of `s`; the strict upper triangle is left as it was and never read).
///
/// # Errors
/// `(pivot, value)` of the first pivot that is not finite and > 0.
pub(crate) fn cholesky_in_place(s: &mut DMatrix<f64>) -> Result<(), (usize, f64)> {
    let n = s.nrows();
    for j in 0..n {
        let mut d = s[(j, j)];
        for k in 0..j {
            d -= s[(j, k)] * s[(j, k)];
        }
        // `!(d > 0)` also catches NaN.
        if !(d > 0.0 && d.is_finite()) {
            return Err((j, d));
        }
        let g = d.sqrt();
        s[(j, j)] = g;
        for i in (j + 1)..n {
            let mut v = s[(i, j)];
            for k in 0..j {
                v -= s[(i, k)] * s[(j, k)];
            }
            s[(i, j)] = v / g;
        }
    }
    Ok(())
}

/// Solves `G w = b` in place (`x` holds b on entry, w on exit), G the lower factor of
/// [`cholesky_in_place`].
pub(crate) fn forward_in_place(g: &DMatrix<f64>, x: &mut [f64]) {
    for i in 0..x.len() {
        let mut v = x[i];
        for k in 0..i {
            v -= g[(i, k)] * x[k];
        }
        x[i] = v / g[(i, i)];
    }
}

/// Solves `G^T w = b` in place, G as in [`forward_in_place`].
pub(crate) fn backward_in_place(g: &DMatrix<f64>, x: &mut [f64]) {
    for i in (0..x.len()).rev() {
        let mut v = x[i];
        // G^T[i, k] = G[k, i]: column i of G, contiguous.
        for k in (i + 1)..x.len() {
            v -= g[(k, i)] * x[k];
        }
        x[i] = v / g[(i, i)];
    }
}

/// Solves `S X = B` in place for every column of `x` (m x k), `S = G G^T`.
pub(crate) fn solve_columns_in_place(g: &DMatrix<f64>, x: &mut DMatrix<f64>) {
    let m = x.nrows();
    if m == 0 {
        return;
    }
    for col in x.as_mut_slice().chunks_exact_mut(m) {
        forward_in_place(g, col);
        backward_in_place(g, col);
    }
}

/// True when every entry is finite.
pub(crate) fn all_finite(m: &[f64]) -> bool {
    m.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_solves_match_nalgebra() {
        let s = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0]);
        let mut g = s.clone();
        cholesky_in_place(&mut g).unwrap();
        let reference = nalgebra::Cholesky::new(s.clone()).unwrap().l();
        for c in 0..3 {
            for r in c..3 {
                // Same algorithm order, so equal to round-off of a 3x3 (a few ulps).
                assert!((g[(r, c)] - reference[(r, c)]).abs() < 1e-14, "{r} {c}");
            }
        }
        let b = DMatrix::from_row_slice(3, 2, &[1.0, -1.0, 2.0, 0.5, 3.0, 0.0]);
        let mut x = b.clone();
        solve_columns_in_place(&g, &mut x);
        let residual = (&s * &x - &b).amax();
        assert!(residual < 1e-14, "{residual}");
    }

    #[test]
    fn cholesky_names_the_failing_pivot() {
        let mut s = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let (pivot, value) = cholesky_in_place(&mut s).unwrap_err();
        assert_eq!(pivot, 1);
        assert!((value + 3.0).abs() < 1e-15, "{value}");
        let mut s = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert_eq!(cholesky_in_place(&mut s).unwrap_err().0, 0);
    }
}
