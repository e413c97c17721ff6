//! Eigenvalues and reachability of a linear model (used by `cargo xtask linearize`).

use crate::{LinearizeError, check_matrix};
use nalgebra::{DMatrix, DVector};

/// Eigenvalues and spectral radius: the workspace's one routine (faer's real Schur algorithm,
/// sorted by real then imaginary part), from `rollnash-linalg`.
pub use rollnash_linalg::{EigenError, eigenvalues, spectral_radius};

/// An orthonormal basis of the reachable (controllable) subspace
/// `span[B, A B, ..., A^{n-1} B]` of `(A, B)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Reachable {
    /// Dimension of the reachable subspace (the numerical rank of the controllability matrix).
    pub dimension: usize,
    /// Orthonormal basis (n x dimension).
    pub basis: DMatrix<f64>,
    /// The absolute singular-value threshold used: `rel_tol * max(||A||_F, ||B||_F)`.
    pub threshold: f64,
}

/// Extends the orthonormal `basis` by the part of `range(z)` orthogonal to it: Gram-Schmidt with
/// column pivoting (Businger-Golub rank-revealing QR). Each remaining column is orthogonalized
/// against everything accepted so far (twice, for numerical orthogonality), the largest is
/// accepted if its norm exceeds `threshold`, and the process repeats. Returns the new columns.
fn extend_basis(
    basis: &mut Vec<DVector<f64>>,
    z: &DMatrix<f64>,
    threshold: f64,
) -> Vec<DVector<f64>> {
    let mut cols: Vec<DVector<f64>> = z.column_iter().map(|c| c.into_owned()).collect();
    let mut added = Vec::new();
    let n = z.nrows();
    while !cols.is_empty() && basis.len() < n {
        for c in cols.iter_mut() {
            for _ in 0..2 {
                for q in basis.iter() {
                    let d = q.dot(c);
                    c.axpy(-d, q, 1.0);
                }
            }
        }
        let (best, norm) = cols
            .iter()
            .enumerate()
            .map(|(i, c)| (i, c.norm()))
            .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if norm.is_nan() || norm <= threshold {
            break;
        }
        let q = cols.swap_remove(best) / norm;
        basis.push(q.clone());
        added.push(q);
    }
    added
}

/// The reachable subspace of `(A, B)` by the orthogonal staircase (block Krylov with rank decisions):
/// `V_0 = range(B)`, `V_{k+1}` = the part of `A V_k` orthogonal to all previous blocks, each rank
/// decided by pivoted Gram-Schmidt with the threshold `rel_tol * max(||A||_F, ||B||_F)` on the
/// orthogonalized column norms; stops when a block adds nothing. (More reliable than the rank of the explicit controllability matrix, whose columns
/// `A^k B` lose all information below their largest powers.)
///
/// # Errors
/// Shape/finiteness errors; [`LinearizeError::InvalidTolerance`].
pub fn reachable_subspace(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    rel_tol: f64,
) -> Result<Reachable, LinearizeError> {
    let n = a.nrows();
    check_matrix("A", a, n, n)?;
    check_matrix("B", b, n, b.ncols())?;
    if !(rel_tol.is_finite() && rel_tol >= 0.0) {
        return Err(LinearizeError::InvalidTolerance { value: rel_tol });
    }
    let threshold = rel_tol * a.norm().max(b.norm());
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut block = extend_basis(&mut basis, b, threshold);
    while !block.is_empty() && basis.len() < n {
        let z = a * DMatrix::from_columns(&block);
        block = extend_basis(&mut basis, &z, threshold);
    }
    let basis = if basis.is_empty() {
        DMatrix::zeros(n, 0)
    } else {
        DMatrix::from_columns(&basis)
    };
    Ok(Reachable {
        dimension: basis.ncols(),
        basis,
        threshold,
    })
}
