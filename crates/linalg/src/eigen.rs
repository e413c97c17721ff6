//! Eigenvalues and the spectral radius of a real square matrix.
//!
//! faer's real Schur (QR) algorithm balances and deflates robustly; nalgebra's Schur iteration does
//! not converge on some of rollnash's matrices (the linearized model has many zero eigenvalues in
//! Jordan blocks). Both the linearization report and the closed-loop stability checks use this one
//! routine.

use nalgebra::{Complex, DMatrix};

/// Why the eigenvalues of a matrix could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EigenError {
    /// The matrix is not square.
    #[error("{matrix} is {rows}x{cols}, not square")]
    NotSquare {
        /// The caller's name for the matrix.
        matrix: &'static str,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{matrix}[{row}, {col}] is not finite")]
    NonFinite {
        /// The caller's name for the matrix.
        matrix: &'static str,
        /// Row of the first such entry (column-major order).
        row: usize,
        /// Its column.
        col: usize,
    },
    /// The QR iteration did not converge.
    #[error("the eigenvalues of {matrix} did not converge")]
    NoConvergence {
        /// The caller's name for the matrix.
        matrix: &'static str,
    },
}

/// The eigenvalues of the real square matrix `m` (named `matrix` in errors), sorted by real part,
/// then imaginary part. An empty matrix has none.
///
/// # Errors
/// [`EigenError::NotSquare`], [`EigenError::NonFinite`] (checked first, column by column), and
/// [`EigenError::NoConvergence`].
pub fn eigenvalues(
    matrix: &'static str,
    m: &DMatrix<f64>,
) -> Result<Vec<Complex<f64>>, EigenError> {
    let (rows, cols) = m.shape();
    if rows != cols {
        return Err(EigenError::NotSquare { matrix, rows, cols });
    }
    for col in 0..cols {
        for row in 0..rows {
            if !m[(row, col)].is_finite() {
                return Err(EigenError::NonFinite { matrix, row, col });
            }
        }
    }
    if rows == 0 {
        return Ok(Vec::new());
    }
    let mut e: Vec<Complex<f64>> = crate::to_faer(m)
        .eigenvalues()
        .map_err(|_| EigenError::NoConvergence { matrix })?
        .iter()
        .map(|z| Complex::new(z.re, z.im))
        .collect();
    e.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Ok(e)
}

/// The spectral radius `max_i |lambda_i(m)|` (0 for an empty matrix).
///
/// # Errors
/// As [`eigenvalues`].
pub fn spectral_radius(matrix: &'static str, m: &DMatrix<f64>) -> Result<f64, EigenError> {
    Ok(eigenvalues(matrix, m)?
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotation_and_a_jordan_block() {
        // 0.5 * rotation by 90 degrees: eigenvalues +-0.5 i, radius 0.5.
        let r = DMatrix::from_row_slice(2, 2, &[0.0, -0.5, 0.5, 0.0]);
        let e = eigenvalues("R", &r).unwrap();
        assert_eq!(e.len(), 2);
        assert!(e[0].re.abs() < 1e-15 && (e[0].im + 0.5).abs() < 1e-15);
        assert!(e[1].re.abs() < 1e-15 && (e[1].im - 0.5).abs() < 1e-15);
        assert!((spectral_radius("R", &r).unwrap() - 0.5).abs() < 1e-15);
        // A nilpotent Jordan block: all eigenvalues zero.
        let mut j = DMatrix::zeros(6, 6);
        for i in 0..5 {
            j[(i, i + 1)] = 1.0;
        }
        assert!(spectral_radius("J", &j).unwrap() < 1e-12);
        assert!(eigenvalues("E", &DMatrix::zeros(0, 0)).unwrap().is_empty());
    }

    #[test]
    fn bad_matrices_are_named() {
        assert_eq!(
            eigenvalues("M", &DMatrix::zeros(2, 3)),
            Err(EigenError::NotSquare {
                matrix: "M",
                rows: 2,
                cols: 3
            })
        );
        let mut m = DMatrix::zeros(3, 3);
        m[(2, 1)] = f64::NAN;
        assert_eq!(
            spectral_radius("A_cl", &m),
            Err(EigenError::NonFinite {
                matrix: "A_cl",
                row: 2,
                col: 1
            })
        );
    }
}
