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
//!    rounding accumulated by the doubling);
//! 3. the closed loop `A - B K` is checked to be Schur stable and the relative residual of the DARE
//!    is checked against [`DareSettings::residual_tolerance`].
//!
//! When no stabilizing solution is found, a Popov-Belevitch-Hautus test (`rank [A - lambda I, B] < n`
//! for an eigenvalue `|lambda| >= 1`) is run to tell an unstabilizable pair
//! ([`DareError::Unstabilizable`]) from other failures.

use nalgebra::linalg::{Cholesky, SVD, SymmetricEigen};
use nalgebra::{Complex, DMatrix};
use rollnash_linalg::EigenError;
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
    /// Number of doubling steps taken.
    pub iterations: usize,
    /// Number of Newton-Kleinman refinement steps kept.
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

fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for c in 0..n {
        for r in (c + 1)..n {
            let v = 0.5 * (m[(r, c)] + m[(c, r)]);
            m[(r, c)] = v;
            m[(c, r)] = v;
        }
    }
}

fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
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

/// `(R + B^T P B)^{-1} B^T P A` and the Cholesky factor of `R + B^T P B`.
fn gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Result<DMatrix<f64>, DareError> {
    let btp = b.transpose() * p;
    let mut s = r + &btp * b;
    symmetrize(&mut s);
    let chol = Cholesky::new(s).ok_or(DareError::NotPositiveDefinite {
        matrix: "R + B^T P B",
    })?;
    Ok(chol.solve(&(&btp * a)))
}

/// Relative DARE residual of `P` with gain `K` (see [`DareSolution::residual`]).
fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> f64 {
    // A^T P B (R + B^T P B)^{-1} B^T P A = (B^T P A)^T K.
    let atpa = a.transpose() * p * a;
    let btpa = b.transpose() * p * a;
    let res = &atpa - p - btpa.transpose() * k + q;
    let denom = q.norm() + atpa.norm() + p.norm();
    if denom > 0.0 {
        res.norm() / denom
    } else {
        res.norm()
    }
}

/// Smith's doubling for the Stein equation `X = A_c^T X A_c + M` (A_c Schur stable).
/// Returns `None` if it does not converge (the caller then keeps its current iterate).
fn solve_stein(ac: &DMatrix<f64>, m: &DMatrix<f64>, max_iterations: usize) -> Option<DMatrix<f64>> {
    let mut x = m.clone();
    let mut ak = ac.clone();
    for _ in 0..max_iterations {
        let incr = ak.transpose() * &x * &ak;
        x += &incr;
        if !all_finite(&x) {
            return None;
        }
        if incr.norm() <= f64::EPSILON * x.norm() {
            symmetrize(&mut x);
            return Some(x);
        }
        ak = &ak * &ak;
    }
    None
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
    let mut q = q.clone();
    symmetrize(&mut q);
    let mut r = r.clone();
    symmetrize(&mut r);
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
    let mut ak = a.clone();
    let mut gk = b * r_chol.solve(&b.transpose());
    symmetrize(&mut gk);
    let mut hk = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut iterations = 0;
    let mut relative_change = f64::INFINITY;
    let mut converged = false;
    while iterations < settings.max_iterations {
        iterations += 1;
        let lu = (&eye + &gk * &hk).lu();
        let singular = DareError::Singular {
            iteration: iterations,
        };
        let wa = lu.solve(&ak).ok_or(singular.clone())?;
        let wg = lu.solve(&gk).ok_or(singular)?;
        let mut h_next = &hk + ak.transpose() * &hk * &wa;
        let mut g_next = &gk + &ak * &wg * ak.transpose();
        let a_next = &ak * &wa;
        symmetrize(&mut h_next);
        symmetrize(&mut g_next);
        if !(all_finite(&h_next) && all_finite(&g_next) && all_finite(&a_next)) {
            return Err(unstabilizable_or(
                a,
                b,
                settings.stability_margin,
                DareError::Diverged {
                    iteration: iterations,
                },
            ));
        }
        let hn = h_next.norm();
        let change = (&h_next - &hk).norm();
        relative_change = if hn > 0.0 { change / hn } else { change };
        hk = h_next;
        gk = g_next;
        ak = a_next;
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

    let mut p = hk;
    let mut k = gain(a, b, &r, &p)?;
    let mut res = residual(a, b, &q, &p, &k);
    let mut rho = closed_loop_radius(&(a - b * &k))?;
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
    let mut newton_steps = 0;
    for _ in 0..settings.newton_refinements {
        let ac = a - b * &k;
        let mut mm = &q + k.transpose() * &r * &k;
        symmetrize(&mut mm);
        let Some(p_new) = solve_stein(&ac, &mm, settings.stein_max_iterations) else {
            break;
        };
        let Ok(k_new) = gain(a, b, &r, &p_new) else {
            break;
        };
        let res_new = residual(a, b, &q, &p_new, &k_new);
        if res_new.is_nan() || res_new >= res {
            break;
        }
        let Ok(rho_new) = closed_loop_radius(&(a - b * &k_new)) else {
            break;
        };
        if rho_new >= 1.0 - settings.stability_margin {
            break;
        }
        p = p_new;
        k = k_new;
        res = res_new;
        rho = rho_new;
        newton_steps += 1;
    }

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
