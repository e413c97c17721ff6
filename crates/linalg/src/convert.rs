//! Copies between nalgebra's `DMatrix<f64>` and faer's `Mat<f64>`.
//!
//! Both libraries store dense matrices column-major; these functions copy entry by entry (no
//! arithmetic), so a round trip returns the same bits. They allocate: use them where a matrix
//! crosses a crate boundary once (a design), never in a control loop.

use faer::{Mat, MatRef};
use nalgebra::DMatrix;

/// The faer copy of a nalgebra matrix.
pub fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The nalgebra copy of a faer matrix (or view).
pub fn to_nalgebra(m: MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The square faer matrix `diag(d)`.
pub fn diagonal(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_keep_every_bit_and_the_shape() {
        let m = DMatrix::from_fn(3, 5, |i, j| (i as f64 + 1.0) / (j as f64 + 7.0) - 0.3);
        let f = to_faer(&m);
        assert_eq!((f.nrows(), f.ncols()), (3, 5));
        for i in 0..3 {
            for j in 0..5 {
                assert_eq!(f[(i, j)].to_bits(), m[(i, j)].to_bits());
            }
        }
        assert_eq!(to_nalgebra(f.as_ref()), m);
        // Views of part of a matrix convert too (strides are respected).
        let sub = to_nalgebra(f.as_ref().submatrix(1, 2, 2, 3));
        assert_eq!(sub, m.view((1, 2), (2, 3)).into_owned());
        let empty = DMatrix::<f64>::zeros(0, 4);
        assert_eq!(to_nalgebra(to_faer(&empty).as_ref()), empty);
    }

    #[test]
    fn diagonal_matrices() {
        let d = diagonal(&[1.0, -2.0, 3.5]);
        assert_eq!((d.nrows(), d.ncols()), (3, 3));
        assert_eq!(d[(1, 1)], -2.0);
        assert_eq!(d[(0, 2)], 0.0);
        assert_eq!(diagonal(&[]).nrows(), 0);
    }
}
