//! Eigenvalues and reachability of a linear model (used by `cargo xtask linearize`).

use crate::{LinearizeError, check_matrix};
use nalgebra::linalg::{SVD, Schur};
use nalgebra::{Complex, DMatrix};

/// Eigenvalues of a real square matrix (nalgebra's real Schur form, iteration-limited), sorted by
/// real part then imaginary part.
///
/// # Errors
/// Shape/finiteness errors; [`LinearizeError::NoConvergence`] when the QR iteration does not
/// converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LinearizeError> {
    let n = m.nrows();
    check_matrix("M", m, n, n)?;
    if n == 0 {
        return Ok(Vec::new());
    }
    let schur = Schur::try_new(m.clone(), f64::EPSILON, 1000 * n.max(4))
        .ok_or(LinearizeError::NoConvergence { what: "Schur" })?;
    let mut e: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Ok(e)
}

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

/// Orthogonal basis columns of `z` whose singular values exceed `threshold`.
fn range_above(z: &DMatrix<f64>, threshold: f64) -> Result<DMatrix<f64>, LinearizeError> {
    if z.ncols() == 0 {
        return Ok(DMatrix::zeros(z.nrows(), 0));
    }
    let svd = SVD::try_new(z.clone(), true, false, f64::EPSILON, 10_000)
        .ok_or(LinearizeError::NoConvergence { what: "SVD" })?;
    let u = svd.u.ok_or(LinearizeError::NoConvergence { what: "SVD" })?;
    let keep: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > threshold)
        .collect();
    let mut out = DMatrix::zeros(z.nrows(), keep.len());
    for (j, &i) in keep.iter().enumerate() {
        out.set_column(j, &u.column(i));
    }
    Ok(out)
}

/// The reachable subspace of `(A, B)` by the orthogonal staircase (block Krylov with rank decisions):
/// `V_0 = range(B)`, `V_{k+1}` = the part of `A V_k` orthogonal to all previous blocks, each rank
/// decided by an SVD with the threshold `rel_tol * max(||A||_F, ||B||_F)`; stops when a block adds
/// nothing. (More reliable than the rank of the explicit controllability matrix, whose columns
/// `A^k B` lose all information below their largest powers.)
///
/// # Errors
/// Shape/finiteness errors; [`LinearizeError::InvalidTolerance`]; SVD non-convergence.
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
    let mut basis = range_above(b, threshold)?;
    let mut block = basis.clone();
    while block.ncols() > 0 && basis.ncols() < n {
        let mut z = a * &block;
        // Two passes of block Gram-Schmidt against the basis so far (re-orthogonalization).
        for _ in 0..2 {
            let proj = basis.transpose() * &z;
            z -= &basis * proj;
        }
        block = range_above(&z, threshold)?;
        if block.ncols() == 0 {
            break;
        }
        let mut next = DMatrix::zeros(n, basis.ncols() + block.ncols());
        next.columns_mut(0, basis.ncols()).copy_from(&basis);
        next.columns_mut(basis.ncols(), block.ncols())
            .copy_from(&block);
        basis = next;
    }
    Ok(Reachable {
        dimension: basis.ncols(),
        basis,
        threshold,
    })
}
