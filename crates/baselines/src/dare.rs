//! Discrete algebraic Riccati equation (DARE) solver.
//!
//! Solves, for the stabilizing solution `P = P^T >= 0`,
//!
//! ```text
//! P = A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q,      K = (R + B^T P B)^{-1} B^T P A,
//! ```
//!
//! so that `u = -K x` minimises `sum_k x^T Q x + u^T R u` subject to `x[k+1] = A x[k] + B u[k]` and
//! `A - B K` is Schur stable (spectral radius < 1).
//!
//! Method:
//! 1. the structured doubling algorithm (SDA-1 of Chu, Fan and Lin, "A structure-preserving doubling
//!    algorithm for periodic discrete-time algebraic Riccati equations", 2005; E. K.-W. Chu et al.,
//!    Linear Algebra Appl. 396, 2005) with `A_0 = A`, `G_0 = B R^{-1} B^T`, `H_0 = Q`:
//!    `W_k = I + G_k H_k`, `A_{k+1} = A_k W_k^{-1} A_k`, `G_{k+1} = G_k + A_k W_k^{-1} G_k A_k^T`,
//!    `H_{k+1} = H_k + A_k^T H_k W_k^{-1} A_k`; `H_k -> P` quadratically when (A, B) is stabilizable
//!    and the symplectic pencil has no eigenvalue on the unit circle;
//! 2. up to [`DareSettings::newton_refinements`] Newton-Kleinman (Hewer 1971) steps: with
//!    `A_c = A - B K`, solve the Stein equation `P = A_c^T P A_c + Q + K^T R K` by Smith's doubling
//!    iteration and update `K`; a step is kept only if it lowers the residual (it removes the
//!    rounding accumulated by the doubling). Each step of a stabilizing gain is stabilizing
//!    (Hewer's theorem), so the refined closed loop is checked once, after the steps; should
//!    rounding break that, the doubling's solution is kept;
//! 3. the closed loop `A - B K` is checked to be Schur stable and the relative residual of the DARE
//!    is checked against [`DareSettings::residual_tolerance`].
//!
//! A DARE that splits exactly into independent smaller ones ([`DareSettings::decouple`]: the
//! connected components of the states and inputs that a nonzero entry of `A`, `B`, `Q` or `R`
//! links) is solved block by block by the same method, and the assembled `P`, `K` are accepted by
//! the full problem's residual; any block that fails sends the whole problem to the dense solve,
//! so that every error is the dense solve's. The paper's LQR splits into its longitudinal (12
//! states) and lateral (14 states) blocks.
//!
//! When no stabilizing solution is found, a Popov-Belevitch-Hautus test (`rank [A - lambda I, B] < n`
//! for an eigenvalue `|lambda| >= 1`) is run to tell an unstabilizable pair
//! ([`DareError::Unstabilizable`]) from other failures.

use nalgebra::linalg::{Cholesky, SVD, SymmetricEigen};
use nalgebra::{Complex, DMatrix};
use rollnash_linalg::{EigenError, symmetrize, symmetrize_dmatrix};
use serde::{Deserialize, Serialize};

/// Typed settings of [`solve_dare`]. `Default` gives values suited to systems of a few dozen states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DareSettings {
    /// Maximum number of doubling steps (each squares the convergence factor; 60 is plenty for any
    /// closed-loop spectral radius not within ~1e-15 of 1).
    pub max_iterations: usize,
    /// Doubling stops when `||H_{k+1} - H_k||_F <= tolerance * ||H_{k+1}||_F`.
    pub tolerance: f64,
    /// Maximum number of Newton-Kleinman refinement steps after the doubling (0 disables them).
    pub newton_refinements: usize,
    /// Maximum number of Smith doubling steps in each Stein-equation solve of a refinement step.
    pub stein_max_iterations: usize,
    /// Largest accepted relative residual (see [`DareSolution::residual`]).
    pub residual_tolerance: f64,
    /// The closed loop must satisfy `rho(A - B K) < 1 - stability_margin`.
    pub stability_margin: f64,
    /// Relative tolerance of the symmetry and semi-definiteness checks of `Q` and `R`.
    pub symmetry_tolerance: f64,
    /// Solve a DARE that splits exactly into independent smaller ones (no entry of `A`, `B`,
    /// `Q` or `R` couples their states and inputs) one block at a time ([`solve_dare`]). The
    /// same solution up to rounding.
    pub decouple: bool,
}

impl Default for DareSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-13,
            newton_refinements: 2,
            stein_max_iterations: 100,
            residual_tolerance: 1e-9,
            stability_margin: 1e-12,
            symmetry_tolerance: 1e-10,
            decouple: true,
        }
    }
}

/// The stabilizing solution of the DARE and its gain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DareSolution {
    /// The stabilizing solution `P` (n x n, symmetric positive semi-definite).
    pub p: DMatrix<f64>,
    /// The gain `K = (R + B^T P B)^{-1} B^T P A` (m x n); the optimal control is `u = -K x`.
    pub k: DMatrix<f64>,
    /// Relative residual `||Res(P)||_F / (||Q||_F + ||A^T P A||_F + ||P||_F)` with
    /// `Res(P) = A^T P A - P - A^T P B (R + B^T P B)^{-1} B^T P A + Q` (the plain norm if the
    /// denominator is 0).
    pub residual: f64,
    /// Number of doubling steps taken (of a split DARE: the most of any block).
    pub iterations: usize,
    /// Number of Newton-Kleinman refinement steps kept (of a split DARE: the most of any block).
    pub newton_steps: usize,
    /// Spectral radius of the closed loop `A - B K` (< 1).
    pub closed_loop_spectral_radius: f64,
}

/// Errors of the DARE solver and the LQR design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DareError {
    /// [`crate::centralized_weights`] got no players, or different numbers of state and input
    /// weights.
    #[error(
        "{state_weights} state weights and {input_weights} input weights: expected one of each per player, for at least one player"
    )]
    PlayerCount {
        /// Number of state weights `Q_i` given.
        state_weights: usize,
        /// Number of input weights `R_ii` given.
        input_weights: usize,
    },
    /// A player's weight in [`crate::centralized_weights`] has the wrong shape.
    #[error(
        "player {player}: {matrix} is {found_rows}x{found_cols}, expected {expected}x{expected}"
    )]
    PlayerWeightShape {
        /// The player, 1-based.
        player: usize,
        /// `"Q_i"` or `"R_ii"`.
        matrix: &'static str,
        /// The size it must have (square).
        expected: usize,
        /// Rows found.
        found_rows: usize,
        /// Columns found.
        found_cols: usize,
    },
    /// A matrix or vector has the wrong shape.
    #[error("{matrix} is {found_rows}x{found_cols}, expected {expected_rows}x{expected_cols}")]
    DimensionMismatch {
        /// Which argument.
        matrix: &'static str,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        found_rows: usize,
        /// Actual number of columns.
        found_cols: usize,
    },
    /// A matrix entry is NaN or infinite.
    #[error("{matrix}[{row}, {col}] is not finite")]
    NonFinite {
        /// Which argument.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// A weight matrix that must be symmetric is not.
    #[error("{matrix} is not symmetric: entries [{row}, {col}] and [{col}, {row}] differ")]
    NotSymmetric {
        /// Which argument.
        matrix: &'static str,
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
    /// The state weight has a negative eigenvalue.
    #[error("{matrix} is not positive semi-definite (smallest eigenvalue {min_eigenvalue:e})")]
    NotPositiveSemidefinite {
        /// Which argument.
        matrix: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// The input weight (or `R + B^T P B`) has no Cholesky factorization.
    #[error("{matrix} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        matrix: &'static str,
    },
    /// A setting is out of its range.
    #[error("invalid DARE setting {field}: {reason}")]
    InvalidSettings {
        /// Which field of [`DareSettings`].
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// (A, B) has an uncontrollable mode with `|lambda| >= 1`: no stabilizing gain exists.
    #[error(
        "(A, B) is not stabilizable: eigenvalue {re} + {im}i of A (modulus {modulus}) is uncontrollable (PBH test)"
    )]
    Unstabilizable {
        /// Real part of the uncontrollable eigenvalue.
        re: f64,
        /// Imaginary part of the uncontrollable eigenvalue.
        im: f64,
        /// Its modulus.
        modulus: f64,
    },
    /// The doubling iterates became non-finite.
    #[error(
        "the doubling iteration diverged (non-finite iterate at step {iteration}); no stabilizing solution found"
    )]
    Diverged {
        /// The doubling step at which it happened.
        iteration: usize,
    },
    /// The doubling did not converge within the iteration limit.
    #[error(
        "the doubling iteration did not converge in {iterations} steps (last relative change {relative_change:e})"
    )]
    NotConverged {
        /// Steps taken.
        iterations: usize,
        /// Last relative change of `H_k`.
        relative_change: f64,
    },
    /// A matrix to be inverted in the doubling step was singular.
    #[error("singular matrix I + G_k H_k at doubling step {iteration}")]
    Singular {
        /// The doubling step.
        iteration: usize,
    },
    /// The solution found does not stabilize the closed loop (e.g. an unobservable mode of (Q, A)
    /// on the unit circle).
    #[error(
        "the Riccati solution does not stabilize: spectral radius of A - B K is {spectral_radius}"
    )]
    NotStabilizing {
        /// Spectral radius of `A - B K`.
        spectral_radius: f64,
    },
    /// The solution's relative residual exceeds the tolerance.
    #[error("DARE residual {residual:e} exceeds the tolerance {tolerance:e}")]
    ResidualTooLarge {
        /// Relative residual reached.
        residual: f64,
        /// The tolerance of the settings.
        tolerance: f64,
    },
    /// The eigenvalue (Schur) iteration did not converge.
    #[error("the eigenvalue computation of {matrix} did not converge")]
    EigenvalueFailure {
        /// Which matrix.
        matrix: &'static str,
    },
}

/// Checks that `m` is `rows x cols` and finite.
pub(crate) fn check_shape(
    name: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), DareError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(DareError::DimensionMismatch {
            matrix: name,
            expected_rows: rows,
            expected_cols: cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    for c in 0..cols {
        for r in 0..rows {
            if !m[(r, c)].is_finite() {
                return Err(DareError::NonFinite {
                    matrix: name,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

fn check_symmetric(name: &'static str, m: &DMatrix<f64>, tol: f64) -> Result<(), DareError> {
    let scale = m.amax().max(1.0);
    for c in 0..m.ncols() {
        for r in (c + 1)..m.nrows() {
            if (m[(r, c)] - m[(c, r)]).abs() > tol * scale {
                return Err(DareError::NotSymmetric {
                    matrix: name,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

fn check_settings(s: &DareSettings) -> Result<(), DareError> {
    let bad = |field, reason| Err(DareError::InvalidSettings { field, reason });
    if s.max_iterations == 0 {
        return bad("max_iterations", "must be at least 1");
    }
    if !(s.tolerance.is_finite() && s.tolerance > 0.0) {
        return bad("tolerance", "must be finite and > 0");
    }
    if s.newton_refinements > 0 && s.stein_max_iterations == 0 {
        return bad(
            "stein_max_iterations",
            "must be at least 1 when refinements are on",
        );
    }
    if !(s.residual_tolerance.is_finite() && s.residual_tolerance > 0.0) {
        return bad("residual_tolerance", "must be finite and > 0");
    }
    if !(s.stability_margin.is_finite() && (0.0..1.0).contains(&s.stability_margin)) {
        return bad("stability_margin", "must be in [0, 1)");
    }
    if !(s.symmetry_tolerance.is_finite() && s.symmetry_tolerance >= 0.0) {
        return bad("symmetry_tolerance", "must be finite and >= 0");
    }
    Ok(())
}

/// The spectral radius of a closed loop `A - B K` by the workspace's one eigenvalue routine
/// ([`rollnash_linalg::spectral_radius`]).
fn closed_loop_radius(m: &DMatrix<f64>) -> Result<f64, DareError> {
    rollnash_linalg::spectral_radius("A - B K", m).map_err(eigen_error)
}

fn eigen_error(e: EigenError) -> DareError {
    match e {
        EigenError::NonFinite { matrix, row, col } => DareError::NonFinite { matrix, row, col },
        EigenError::NotSquare { matrix, rows, cols } => DareError::DimensionMismatch {
            matrix,
            expected_rows: rows,
            expected_cols: rows,
            found_rows: rows,
            found_cols: cols,
        },
        EigenError::NoConvergence { matrix } => DareError::EigenvalueFailure { matrix },
        // EigenError is non-exhaustive; a new failure is still an eigenvalue failure.
        _ => DareError::EigenvalueFailure { matrix: "A - B K" },
    }
}

/// The dense kernels of the solve in faer, sequential (`Par::Seq`: faer's global default would
/// spread these small products over threads), the doubling steps on buffers allocated once; the
/// public surface and the input checks stay in nalgebra's `DMatrix`.
mod kernels {
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::linalg::lu::partial_pivoting::{factor, solve};
    use faer::linalg::matmul::matmul;
    use faer::linalg::solvers::Solve;
    use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
    use rollnash_linalg::symmetrize;

    /// `dst = lhs rhs` (`Accum::Replace`) or `dst += lhs rhs` (`Accum::Add`), sequential.
    pub(super) fn mul(
        dst: MatMut<'_, f64>,
        accum: Accum,
        lhs: MatRef<'_, f64>,
        rhs: MatRef<'_, f64>,
    ) {
        matmul(dst, accum, lhs, rhs, 1.0, Par::Seq);
    }

    /// `lhs rhs`, allocated.
    pub(super) fn product(lhs: MatRef<'_, f64>, rhs: MatRef<'_, f64>) -> Mat<f64> {
        let mut out = Mat::zeros(lhs.nrows(), rhs.ncols());
        mul(out.as_mut(), Accum::Replace, lhs, rhs);
        out
    }

    /// `(R + B^T P B)^{-1} B^T P A` (Cholesky); `None` when `R + B^T P B` is not positive
    /// definite.
    pub(super) fn gain(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        p: MatRef<'_, f64>,
    ) -> Option<Mat<f64>> {
        let btp = product(b.transpose(), p);
        let mut s = r.to_owned();
        mul(s.as_mut(), Accum::Add, btp.as_ref(), b);
        symmetrize(s.as_mut());
        let llt = s.llt(Side::Lower).ok()?;
        Some(llt.solve(product(btp.as_ref(), a)))
    }

    /// Relative DARE residual of `P` with gain `K` (see `DareSolution::residual`; Frobenius
    /// norms).
    pub(super) fn residual(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        p: MatRef<'_, f64>,
        k: MatRef<'_, f64>,
    ) -> f64 {
        // A^T P B (R + B^T P B)^{-1} B^T P A = (B^T P A)^T K.
        let pa = product(p, a);
        let atpa = product(a.transpose(), pa.as_ref());
        let btpa = product(b.transpose(), pa.as_ref());
        let mut res = &atpa - p + q;
        matmul(
            res.as_mut(),
            Accum::Add,
            btpa.transpose(),
            k,
            -1.0,
            Par::Seq,
        );
        let denom = q.norm_l2() + atpa.norm_l2() + p.norm_l2();
        if denom > 0.0 {
            res.norm_l2() / denom
        } else {
            res.norm_l2()
        }
    }

    /// Smith's doubling for the Stein equation `X = A_c^T X A_c + M` (A_c Schur stable).
    /// `None` if it does not converge (the caller then keeps its current iterate).
    pub(super) fn solve_stein(
        ac: MatRef<'_, f64>,
        m: MatRef<'_, f64>,
        max_iterations: usize,
    ) -> Option<Mat<f64>> {
        let n = ac.nrows();
        let mut x = m.to_owned();
        let mut ak = ac.to_owned();
        let (mut xa, mut incr, mut ak2) = (Mat::zeros(n, n), Mat::zeros(n, n), Mat::zeros(n, n));
        for _ in 0..max_iterations {
            mul(xa.as_mut(), Accum::Replace, x.as_ref(), ak.as_ref());
            mul(incr.as_mut(), Accum::Replace, ak.transpose(), xa.as_ref());
            x += &incr;
            if !x.is_all_finite() {
                return None;
            }
            if incr.norm_l2() <= f64::EPSILON * x.norm_l2() {
                symmetrize(x.as_mut());
                return Some(x);
            }
            mul(ak2.as_mut(), Accum::Replace, ak.as_ref(), ak.as_ref());
            core::mem::swap(&mut ak, &mut ak2);
        }
        None
    }

    /// Why a doubling step failed (the caller names the iteration).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub(super) enum SdaFailure {
        /// W = I + G H is singular: a zero or non-finite LU pivot.
        SingularW,
        /// The iterates overflowed f64.
        Overflow,
    }

    /// The structured doubling algorithm's iterates and buffers: with `W = I + G H`,
    /// `A' = A W^{-1} A`, `G' = G + A W^{-1} G A^T`, `H' = H + A^T H W^{-1} A`.
    pub(super) struct Sda {
        pub(super) a: Mat<f64>,
        pub(super) g: Mat<f64>,
        pub(super) h: Mat<f64>,
        a_next: Mat<f64>,
        g_next: Mat<f64>,
        h_next: Mat<f64>,
        w: Mat<f64>,
        /// `W^{-1} [A | G]`.
        rhs: Mat<f64>,
        tmp: Mat<f64>,
        perm: Vec<usize>,
        perm_inv: Vec<usize>,
        mem: MemBuffer,
    }

    impl Sda {
        /// The start `A_0 = a`, `G_0 = g`, `H_0 = h`.
        pub(super) fn new(a: Mat<f64>, g: Mat<f64>, h: Mat<f64>) -> Self {
            let n = a.nrows();
            let req = StackReq::any_of(&[
                factor::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, Default::default()),
                solve::solve_in_place_scratch::<usize, f64>(n, 2 * n, Par::Seq),
            ]);
            Sda {
                a_next: Mat::zeros(n, n),
                g_next: Mat::zeros(n, n),
                h_next: Mat::zeros(n, n),
                w: Mat::zeros(n, n),
                rhs: Mat::zeros(n, 2 * n),
                tmp: Mat::zeros(n, n),
                perm: vec![0; n],
                perm_inv: vec![0; n],
                mem: MemBuffer::new(req),
                a,
                g,
                h,
            }
        }

        /// One doubling step; its relative change `||H' - H||_F / ||H'||_F` (the plain norm when
        /// `H' = 0`), or why it failed. Allocation-free.
        pub(super) fn step(&mut self) -> Result<f64, SdaFailure> {
            let n = self.a.nrows();
            self.w.fill(0.0);
            for j in 0..n {
                self.w[(j, j)] = 1.0;
            }
            mul(
                self.w.as_mut(),
                Accum::Add,
                self.g.as_ref(),
                self.h.as_ref(),
            );
            let stack = MemStack::new(&mut self.mem);
            let (_, perm) = factor::lu_in_place(
                self.w.as_mut(),
                &mut self.perm,
                &mut self.perm_inv,
                Par::Seq,
                stack,
                Default::default(),
            );
            if (0..n).any(|j| {
                let d = self.w[(j, j)];
                d == 0.0 || !d.is_finite()
            }) {
                return Err(SdaFailure::SingularW);
            }
            self.rhs.as_mut().subcols_mut(0, n).copy_from(&self.a);
            self.rhs.as_mut().subcols_mut(n, n).copy_from(&self.g);
            let stack = MemStack::new(&mut self.mem);
            solve::solve_in_place(
                self.w.as_ref(),
                self.w.as_ref(),
                perm,
                self.rhs.as_mut(),
                Par::Seq,
                stack,
            );
            let (wa, wg) = (
                self.rhs.as_ref().subcols(0, n),
                self.rhs.as_ref().subcols(n, n),
            );
            // H' = H + A^T (H W^{-1} A).
            mul(self.tmp.as_mut(), Accum::Replace, self.h.as_ref(), wa);
            self.h_next.copy_from(&self.h);
            mul(
                self.h_next.as_mut(),
                Accum::Add,
                self.a.transpose(),
                self.tmp.as_ref(),
            );
            // G' = G + (A W^{-1} G) A^T.
            mul(self.tmp.as_mut(), Accum::Replace, self.a.as_ref(), wg);
            self.g_next.copy_from(&self.g);
            mul(
                self.g_next.as_mut(),
                Accum::Add,
                self.tmp.as_ref(),
                self.a.transpose(),
            );
            // A' = A W^{-1} A.
            mul(self.a_next.as_mut(), Accum::Replace, self.a.as_ref(), wa);
            symmetrize(self.h_next.as_mut());
            symmetrize(self.g_next.as_mut());
            if !(self.h_next.is_all_finite()
                && self.g_next.is_all_finite()
                && self.a_next.is_all_finite())
            {
                return Err(SdaFailure::Overflow);
            }
            let hn = self.h_next.norm_l2();
            self.h -= &self.h_next;
            let change = self.h.norm_l2();
            core::mem::swap(&mut self.h, &mut self.h_next);
            core::mem::swap(&mut self.g, &mut self.g_next);
            core::mem::swap(&mut self.a, &mut self.a_next);
            Ok(if hn > 0.0 { change / hn } else { change })
        }
    }
}

/// Popov-Belevitch-Hautus test: an eigenvalue of `A` with `|lambda| >= 1 - margin` at which
/// `[A - lambda I, B]` loses rank (relative smallest singular value below 1e-6), if any.
fn find_unstabilizable_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    margin: f64,
) -> Option<Complex<f64>> {
    let n = a.nrows();
    let m = b.ncols();
    let eigs = rollnash_linalg::eigenvalues("A", a).ok()?;
    let scale = (a.norm() + b.norm()).max(1.0);
    for lambda in eigs {
        if lambda.norm() < 1.0 - margin {
            continue;
        }
        let mut pbh = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for c in 0..n {
            for r in 0..n {
                pbh[(r, c)] = Complex::new(a[(r, c)], 0.0);
            }
            pbh[(c, c)] -= lambda;
        }
        for c in 0..m {
            for r in 0..n {
                pbh[(r, n + c)] = Complex::new(b[(r, c)], 0.0);
            }
        }
        let svd = SVD::try_new(pbh, false, false, f64::EPSILON, 10_000)?;
        let smin = svd
            .singular_values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if smin <= 1e-6 * scale {
            return Some(lambda);
        }
    }
    None
}

fn unstabilizable_or(a: &DMatrix<f64>, b: &DMatrix<f64>, margin: f64, e: DareError) -> DareError {
    match find_unstabilizable_mode(a, b, margin) {
        Some(l) => DareError::Unstabilizable {
            re: l.re,
            im: l.im,
            modulus: l.norm(),
        },
        None => e,
    }
}

/// Solves the DARE for its stabilizing solution (see the module docs for the method).
///
/// `a`: n x n, `b`: n x m, `q`: n x n symmetric positive semi-definite, `r`: m x m symmetric
/// positive definite.
///
/// # Errors
/// Shape/finiteness/symmetry/definiteness errors name the offending argument;
/// [`DareError::Unstabilizable`], [`DareError::Diverged`], [`DareError::NotConverged`],
/// [`DareError::NotStabilizing`] when no stabilizing solution is found;
/// [`DareError::ResidualTooLarge`] when the solution's residual exceeds the tolerance.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &DareSettings,
) -> Result<DareSolution, DareError> {
    check_settings(settings)?;
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    let m = b.ncols();
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    check_symmetric("Q", q, settings.symmetry_tolerance)?;
    check_symmetric("R", r, settings.symmetry_tolerance)?;
    if settings.decouple
        && let Some(split) = decoupled(a, b, q, r, settings)
    {
        return Ok(split);
    }
    solve_checked(a, b, q, r, settings)
}

/// The independent blocks of the DARE of `(a, b, q, r)`: the connected components of the graph
/// on the n states and m inputs with an edge for every nonzero `A_ij` or `Q_ij` (states i, j),
/// `B_iu` (state i, input u) and `R_uv` (inputs u, v); each as (its states, its inputs), sorted,
/// ordered by their first state.
fn dare_blocks(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Vec<(Vec<usize>, Vec<usize>)> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut parent: Vec<usize> = (0..n + m).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut join = |x: usize, y: usize| {
        let (rx, ry) = (root(&mut parent, x), root(&mut parent, y));
        if rx != ry {
            parent[rx.max(ry)] = rx.min(ry);
        }
    };
    for j in 0..n {
        for i in 0..n {
            if a[(i, j)] != 0.0 || q[(i, j)] != 0.0 {
                join(i, j);
            }
        }
    }
    for u in 0..m {
        for i in 0..n {
            if b[(i, u)] != 0.0 {
                join(i, n + u);
            }
        }
        for v in 0..m {
            if r[(u, v)] != 0.0 {
                join(n + u, n + v);
            }
        }
    }
    let mut blocks: Vec<(usize, Vec<usize>, Vec<usize>)> = Vec::new();
    for x in 0..n + m {
        let rx = root(&mut parent, x);
        let k = match blocks.iter().position(|(id, _, _)| *id == rx) {
            Some(k) => k,
            None => {
                blocks.push((rx, Vec::new(), Vec::new()));
                blocks.len() - 1
            }
        };
        if x < n {
            blocks[k].1.push(x);
        } else {
            blocks[k].2.push(x - n);
        }
    }
    blocks.into_iter().map(|(_, st, inp)| (st, inp)).collect()
}

/// [`solve_checked`] block by block ([`dare_blocks`]), assembled and accepted by the full
/// problem's residual; `None` when the DARE does not split into two or more blocks that each have
/// states and inputs, when a block fails, or when the assembled residual is over the tolerance (the
/// caller then solves densely, so that every error is the dense solve's).
fn decoupled(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &DareSettings,
) -> Option<DareSolution> {
    let blocks = dare_blocks(a, b, q, r);
    if blocks.len() < 2
        || blocks
            .iter()
            .any(|(st, inp)| st.is_empty() || inp.is_empty())
    {
        return None;
    }
    let (n, m) = (a.nrows(), b.ncols());
    let mut p = DMatrix::<f64>::zeros(n, n);
    let mut k = DMatrix::<f64>::zeros(m, n);
    let (mut iterations, mut newton_steps, mut rho) = (0, 0, 0.0f64);
    for (st, inp) in &blocks {
        let sub = |m: &DMatrix<f64>, rows: &[usize], cols: &[usize]| {
            DMatrix::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
        };
        let part = solve_checked(
            &sub(a, st, st),
            &sub(b, st, inp),
            &sub(q, st, st),
            &sub(r, inp, inp),
            settings,
        )
        .ok()?;
        for (j, &sj) in st.iter().enumerate() {
            for (i, &si) in st.iter().enumerate() {
                p[(si, sj)] = part.p[(i, j)];
            }
            for (u, &su) in inp.iter().enumerate() {
                k[(su, sj)] = part.k[(u, j)];
            }
        }
        iterations = iterations.max(part.iterations);
        newton_steps = newton_steps.max(part.newton_steps);
        rho = rho.max(part.closed_loop_spectral_radius);
    }
    let mut qs = q.clone();
    symmetrize_dmatrix(&mut qs);
    let f = rollnash_linalg::to_faer;
    let res = kernels::residual(
        f(a).as_ref(),
        f(b).as_ref(),
        f(&qs).as_ref(),
        f(&p).as_ref(),
        f(&k).as_ref(),
    );
    if res.is_nan() || res > settings.residual_tolerance {
        return None;
    }
    // The closed loop is block diagonal up to the order of the states: its spectral radius is
    // the largest of the blocks'.
    Some(DareSolution {
        p,
        k,
        residual: res,
        iterations,
        newton_steps,
        closed_loop_spectral_radius: rho,
    })
}

/// The dense solve (module docs) of inputs whose shapes, finiteness and symmetry are checked.
fn solve_checked(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &DareSettings,
) -> Result<DareSolution, DareError> {
    let n = a.nrows();
    let mut q = q.clone();
    symmetrize_dmatrix(&mut q);
    let mut r = r.clone();
    symmetrize_dmatrix(&mut r);
    if n > 0 {
        let eig = SymmetricEigen::try_new(q.clone(), f64::EPSILON, 10_000 * n)
            .ok_or(DareError::EigenvalueFailure { matrix: "Q" })?;
        let min_eig = eig.eigenvalues.min();
        if min_eig < -settings.symmetry_tolerance * q.amax().max(1.0) {
            return Err(DareError::NotPositiveSemidefinite {
                matrix: "Q",
                min_eigenvalue: min_eig,
            });
        }
    }
    let r_chol = Cholesky::new(r.clone()).ok_or(DareError::NotPositiveDefinite { matrix: "R" })?;

    // SDA: A_0 = A, G_0 = B R^{-1} B^T, H_0 = Q.
    let (af, bf) = (rollnash_linalg::to_faer(a), rollnash_linalg::to_faer(b));
    let (qf, rf) = (rollnash_linalg::to_faer(&q), rollnash_linalg::to_faer(&r));
    let rinv_bt = rollnash_linalg::to_faer(&r_chol.solve(&b.transpose()));
    let mut g0 = faer::Mat::zeros(n, n);
    kernels::mul(
        g0.as_mut(),
        faer::Accum::Replace,
        bf.as_ref(),
        rinv_bt.as_ref(),
    );
    symmetrize(g0.as_mut());
    let mut sda = kernels::Sda::new(af.clone(), g0, qf.clone());
    let mut iterations = 0;
    let mut relative_change = f64::INFINITY;
    let mut converged = false;
    while iterations < settings.max_iterations {
        iterations += 1;
        match sda.step() {
            Ok(change) => relative_change = change,
            Err(kernels::SdaFailure::SingularW) => {
                return Err(DareError::Singular {
                    iteration: iterations,
                });
            }
            Err(kernels::SdaFailure::Overflow) => {
                return Err(unstabilizable_or(
                    a,
                    b,
                    settings.stability_margin,
                    DareError::Diverged {
                        iteration: iterations,
                    },
                ));
            }
        }
        if relative_change <= settings.tolerance {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(unstabilizable_or(
            a,
            b,
            settings.stability_margin,
            DareError::NotConverged {
                iterations,
                relative_change,
            },
        ));
    }

    let not_pd = DareError::NotPositiveDefinite {
        matrix: "R + B^T P B",
    };
    let mut p = sda.h;
    let mut k = kernels::gain(af.as_ref(), bf.as_ref(), rf.as_ref(), p.as_ref()).ok_or(not_pd)?;
    let mut res = kernels::residual(
        af.as_ref(),
        bf.as_ref(),
        qf.as_ref(),
        p.as_ref(),
        k.as_ref(),
    );
    let closed_loop = |k: &faer::Mat<f64>| {
        let mut ac = af.clone();
        faer::linalg::matmul::matmul(
            ac.as_mut(),
            faer::Accum::Add,
            bf.as_ref(),
            k.as_ref(),
            -1.0,
            faer::Par::Seq,
        );
        ac
    };
    let mut rho = closed_loop_radius(&rollnash_linalg::to_nalgebra(closed_loop(&k).as_ref()))?;
    if rho >= 1.0 - settings.stability_margin {
        return Err(unstabilizable_or(
            a,
            b,
            settings.stability_margin,
            DareError::NotStabilizing {
                spectral_radius: rho,
            },
        ));
    }

    // Newton-Kleinman (Hewer) refinement from the stabilizing SDA gain.
    let sda_solution = (p.clone(), k.clone(), res);
    let mut newton_steps = 0;
    for _ in 0..settings.newton_refinements {
        let ac = closed_loop(&k);
        // Sequential, as every product here (faer's `*` would use its global parallelism).
        let rk = kernels::product(rf.as_ref(), k.as_ref());
        let mut mm = qf.clone();
        kernels::mul(mm.as_mut(), faer::Accum::Add, k.transpose(), rk.as_ref());
        symmetrize(mm.as_mut());
        let Some(p_new) =
            kernels::solve_stein(ac.as_ref(), mm.as_ref(), settings.stein_max_iterations)
        else {
            break;
        };
        let Some(k_new) = kernels::gain(af.as_ref(), bf.as_ref(), rf.as_ref(), p_new.as_ref())
        else {
            break;
        };
        let res_new = kernels::residual(
            af.as_ref(),
            bf.as_ref(),
            qf.as_ref(),
            p_new.as_ref(),
            k_new.as_ref(),
        );
        if res_new.is_nan() || res_new >= res {
            break;
        }
        p = p_new;
        k = k_new;
        res = res_new;
        newton_steps += 1;
    }
    // Each Newton-Kleinman step of a stabilizing gain is stabilizing (Hewer 1971), so the closed
    // loop is checked once, after the refinement; should rounding break that, the doubling's
    // solution is kept.
    if newton_steps > 0 {
        let refined = rollnash_linalg::to_nalgebra(closed_loop(&k).as_ref());
        match closed_loop_radius(&refined) {
            Ok(r) if r < 1.0 - settings.stability_margin => rho = r,
            _ => {
                (p, k, res) = sda_solution;
                newton_steps = 0;
            }
        }
    }
    let (p, k) = (
        rollnash_linalg::to_nalgebra(p.as_ref()),
        rollnash_linalg::to_nalgebra(k.as_ref()),
    );

    if res.is_nan() || res > settings.residual_tolerance {
        return Err(DareError::ResidualTooLarge {
            residual: res,
            tolerance: settings.residual_tolerance,
        });
    }
    Ok(DareSolution {
        p,
        k,
        residual: res,
        iterations,
        newton_steps,
        closed_loop_spectral_radius: rho,
    })
}
