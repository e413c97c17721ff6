//! The linear Kalman filter: steady-state (gain from the filter DARE) or time-varying
//! (covariance recursion with the Joseph-form update).

use crate::dense::{
    all_finite, cholesky_in_place, forward_in_place, mul_to, solve_columns_in_place, tr_mul_to,
    transpose_into,
};
use crate::error::EstimationError;
use crate::settings::KalmanSettings;
use nalgebra::{DMatrix, DVector, DVectorView};
use rollnash_baselines::solve_dare;
use rollnash_linalg::symmetrize_dmatrix;
use serde::Serialize;

/// The innovation statistics of the measurement updates since the last
/// [`KalmanFilter::reset`] (or construction), from running sums.
///
/// For a consistent filter (model, `Q` and `R` right) the innovations `nu[k] = y[k] - C z_prior[k]`
/// are zero-mean, white, with covariance `S[k]`, so the normalized innovation squared
/// `nu^T S^{-1} nu` is chi-square with m degrees of freedom: mean m, variance 2m, and the mean
/// over `count` independent steps has standard error `sqrt(2 m / count)` (Bar-Shalom, Li and
/// Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, section 5.4).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InnovationStats {
    /// Number of measurement updates counted.
    pub count: usize,
    /// Mean normalized innovation squared `(1/count) sum nu^T S^{-1} nu` (0 when count is 0).
    pub mean_nis: f64,
    /// Its expectation for a consistent filter: m, the number of measurements.
    pub expected_nis: f64,
    /// Root mean square of each innovation component (0 when count is 0), in the measurement's
    /// unit.
    pub rms: Vec<f64>,
    /// Mean of each innovation component (0 when count is 0).
    pub mean: Vec<f64>,
}

/// The covariance quantities that follow from one prior covariance `P-`.
#[derive(Clone, Debug)]
struct Covariances {
    /// `P-` (n x n).
    p_prior: DMatrix<f64>,
    /// The lower Cholesky factor G of `S = C P- C^T + R` (m x m; strict upper triangle unused).
    s_factor: DMatrix<f64>,
    /// `L^T = S^{-1} C P-` (m x n).
    lt: DMatrix<f64>,
    /// `L = P- C^T S^{-1}` (n x m).
    gain: DMatrix<f64>,
    /// `P+ = (I - L C) P- (I - L C)^T + L R L^T` (n x n).
    p_post: DMatrix<f64>,
}

impl Covariances {
    fn zeros(n: usize, m: usize) -> Self {
        Self {
            p_prior: DMatrix::zeros(n, n),
            s_factor: DMatrix::zeros(m, m),
            lt: DMatrix::zeros(m, n),
            gain: DMatrix::zeros(n, m),
            p_post: DMatrix::zeros(n, n),
        }
    }

    /// Copies every buffer from `other` (same shapes) without allocating.
    fn copy_from(&mut self, other: &Covariances) {
        self.p_prior.copy_from(&other.p_prior);
        self.s_factor.copy_from(&other.s_factor);
        self.lt.copy_from(&other.lt);
        self.gain.copy_from(&other.gain);
        self.p_post.copy_from(&other.p_post);
    }
}

/// Work buffers of [`refresh`] and of the covariance time update.
#[derive(Clone, Debug)]
struct Scratch {
    /// `C P-` (m x n).
    cp: DMatrix<f64>,
    /// `(I - L C)^T` (n x n).
    mt: DMatrix<f64>,
    /// An n x n product.
    t: DMatrix<f64>,
    /// `R L^T` (m x n).
    rx: DMatrix<f64>,
}

/// What only the time-varying filter keeps.
#[derive(Clone, Debug)]
struct TimeVarying {
    /// The covariances of `P0`, restored by [`KalmanFilter::reset`].
    initial: Covariances,
    /// Where a time update computes the next covariances before committing them.
    next: Covariances,
}

/// Whether the current estimate is the prior of the step or its posterior.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Prior,
    Posterior,
}

/// Computes `S`, its factor, `L` and the Joseph-form `P+` from `cov.p_prior`.
fn refresh(
    cov: &mut Covariances,
    s: &mut Scratch,
    ct: &DMatrix<f64>,
    r: &DMatrix<f64>,
    step: Option<usize>,
) -> Result<(), EstimationError> {
    // C P- = (C^T)^T P-.
    tr_mul_to(&mut s.cp, ct, &cov.p_prior, 0.0);
    // S = (C P-) C^T + R, symmetrized so its factor sees an exactly symmetric matrix.
    mul_to(&mut cov.s_factor, &s.cp, ct);
    cov.s_factor += r;
    symmetrize_dmatrix(&mut cov.s_factor);
    cholesky_in_place(&mut cov.s_factor).map_err(|(pivot, value)| {
        EstimationError::NotPositiveDefinite {
            matrix: "S = C P C^T + R",
            step,
            pivot,
            value,
        }
    })?;
    // L^T = S^{-1} (C P-): two triangular solves per column.
    cov.lt.copy_from(&s.cp);
    solve_columns_in_place(&cov.s_factor, &mut cov.lt);
    transpose_into(&mut cov.gain, &cov.lt);
    // Joseph form (Bucy and Joseph 1968): P+ = M P- M^T + L R L^T with M = I - L C, valid for any
    // gain and positive semi-definite by construction, unlike (I - L C) P- under round-off.
    // M^T = I - C^T L^T.
    s.mt.fill_with_identity();
    for j in 0..s.mt.ncols() {
        s.mt.column_mut(j).gemv(-1.0, ct, &cov.lt.column(j), 1.0);
    }
    mul_to(&mut s.t, &cov.p_prior, &s.mt);
    tr_mul_to(&mut cov.p_post, &s.mt, &s.t, 0.0);
    mul_to(&mut s.rx, r, &cov.lt);
    tr_mul_to(&mut cov.p_post, &cov.lt, &s.rx, 1.0);
    symmetrize_dmatrix(&mut cov.p_post);
    if !(all_finite(cov.p_post.as_slice()) && all_finite(cov.gain.as_slice())) {
        return Err(EstimationError::NonFiniteResult {
            what: "posterior covariance",
            step: step.unwrap_or(0),
        });
    }
    Ok(())
}

fn check_matrix(
    matrix: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), EstimationError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(EstimationError::Shape {
            matrix,
            expected_rows: rows,
            expected_cols: cols,
            found_rows: m.nrows(),
            found_cols: m.ncols(),
        });
    }
    for c in 0..cols {
        for r in 0..rows {
            if !m[(r, c)].is_finite() {
                return Err(EstimationError::NonFiniteMatrix {
                    matrix,
                    row: r,
                    col: c,
                });
            }
        }
    }
    Ok(())
}

fn check_vector(argument: &'static str, v: &[f64], len: usize) -> Result<(), EstimationError> {
    if v.len() != len {
        return Err(EstimationError::Length {
            argument,
            expected: len,
            found: v.len(),
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(EstimationError::NonFiniteVector {
            argument,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Checks that a square, finite `m` is symmetric within `tol * max |m|` and returns its
/// symmetric part.
fn symmetric_part(
    matrix: &'static str,
    m: &DMatrix<f64>,
    tol: f64,
) -> Result<DMatrix<f64>, EstimationError> {
    let tolerance = tol * m.amax();
    for c in 0..m.ncols() {
        for r in (c + 1)..m.nrows() {
            let difference = (m[(r, c)] - m[(c, r)]).abs();
            if difference > tolerance {
                return Err(EstimationError::NotSymmetric {
                    matrix,
                    row: r,
                    col: c,
                    difference,
                    tolerance,
                });
            }
        }
    }
    let mut s = m.clone();
    symmetrize_dmatrix(&mut s);
    Ok(s)
}

/// Positive semi-definiteness to `tol`: `m + tol max|m| I` has a Cholesky factor.
fn check_psd(matrix: &'static str, m: &DMatrix<f64>, tol: f64) -> Result<(), EstimationError> {
    let shift = tol * m.amax();
    let mut f = m.clone();
    for i in 0..f.nrows() {
        f[(i, i)] += shift;
    }
    cholesky_in_place(&mut f).map_err(|(pivot, value)| EstimationError::NotPositiveSemidefinite {
        matrix,
        pivot,
        value,
        shift,
    })
}

/// The validated model of either constructor.
struct Model {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
}

fn validate_model(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &KalmanSettings,
) -> Result<Model, EstimationError> {
    settings.validate()?;
    let n = a.nrows();
    let m = c.nrows();
    check_matrix("A", a, n, n)?;
    check_matrix("B", b, n, b.ncols())?;
    check_matrix("C", c, m, n)?;
    if n == 0 || m == 0 {
        return Err(EstimationError::EmptyModel {
            states: n,
            measurements: m,
        });
    }
    check_matrix("Q", q, n, n)?;
    check_matrix("R", r, m, m)?;
    let tol = settings.symmetry_tolerance;
    let q = symmetric_part("Q", q, tol)?;
    check_psd("Q", &q, tol)?;
    let r = symmetric_part("R", r, tol)?;
    let mut f = r.clone();
    cholesky_in_place(&mut f).map_err(|(pivot, value)| EstimationError::NotPositiveDefinite {
        matrix: "R",
        step: None,
        pivot,
        value,
    })?;
    Ok(Model {
        a: a.clone(),
        b: b.clone(),
        c: c.clone(),
        q,
        r,
    })
}

/// A discrete linear Kalman filter for `z[k+1] = A z[k] + B v[k] + w[k]`,
/// `y[k] = C z[k] + e[k]`, `w ~ N(0, Q)`, `e ~ N(0, R)` white and independent (crate docs).
///
/// Per sample the closed loop calls [`KalmanFilter::update`] with the measurement `y[k]` (it
/// writes the posterior estimate the controller uses), then [`KalmanFilter::predict`] with the
/// input `v[k]` actually commanded. A step without a measurement (a lost packet) is a
/// [`KalmanFilter::predict`] alone: the prior is then propagated open loop.
///
/// Every buffer is sized at construction; `reset`, `update`, `predict`, `set_model` and the
/// accessors (except [`KalmanFilter::innovation_stats`], which returns vectors) allocate
/// nothing.
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    a: DMatrix<f64>,
    /// `A^T`, kept so that `A P A^T` is two allocation-free products.
    at: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    /// `C^T`.
    ct: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    cov: Covariances,
    scratch: Scratch,
    tv: Option<TimeVarying>,
    /// rho(A - A L C) of the steady filter, from the DARE.
    steady_radius: Option<f64>,
    z_prior: DVector<f64>,
    z_post: DVector<f64>,
    z_next: DVector<f64>,
    nu: DVector<f64>,
    /// `G^{-1} nu`, for the NIS.
    w: DVector<f64>,
    phase: Phase,
    step: usize,
    count: usize,
    sum_nis: f64,
    sum_nu: DVector<f64>,
    sum_nu2: DVector<f64>,
}

impl KalmanFilter {
    fn from_parts(
        model: Model,
        cov: Covariances,
        tv: Option<TimeVarying>,
        steady_radius: Option<f64>,
        scratch: Scratch,
    ) -> Self {
        let (n, m) = (model.a.nrows(), model.c.nrows());
        Self {
            at: model.a.transpose(),
            a: model.a,
            b: model.b,
            ct: model.c.transpose(),
            c: model.c,
            q: model.q,
            r: model.r,
            cov,
            scratch,
            tv,
            steady_radius,
            z_prior: DVector::zeros(n),
            z_post: DVector::zeros(n),
            z_next: DVector::zeros(n),
            nu: DVector::zeros(m),
            w: DVector::zeros(m),
            phase: Phase::Prior,
            step: 0,
            count: 0,
            sum_nis: 0.0,
            sum_nu: DVector::zeros(m),
            sum_nu2: DVector::zeros(m),
        }
    }

    fn scratch(n: usize, m: usize) -> Scratch {
        Scratch {
            cp: DMatrix::zeros(m, n),
            mt: DMatrix::zeros(n, n),
            t: DMatrix::zeros(n, n),
            rx: DMatrix::zeros(m, n),
        }
    }

    /// The steady-state filter: the prior covariance `P` is the stabilizing solution of the
    /// filter DARE
    /// `P = A P A^T - A P C^T (C P C^T + R)^{-1} C P A^T + Q`,
    /// solved by [`rollnash_baselines::solve_dare`] as the dual control problem
    /// `(A^T, C^T, Q, R)`; then `S = C P C^T + R`, `L = P C^T S^{-1}` and
    /// `P+ = (I - L C) P (I - L C)^T + L R L^T` (equal to `(I - L C) P` at this gain, kept in
    /// Joseph form for its round-off). The one-step predictor `A - A L C` is Schur stable
    /// ([`KalmanFilter::steady_spectral_radius`]). The estimate starts at z = 0 (the trim).
    ///
    /// Shapes: `a` n x n, `b` n x p, `c` m x n, `q` n x n symmetric positive semi-definite,
    /// `r` m x m symmetric positive definite; n, m >= 1, p >= 0.
    ///
    /// # Errors
    /// [`EstimationError::InvalidSettings`], [`EstimationError::Shape`],
    /// [`EstimationError::EmptyModel`], [`EstimationError::NonFiniteMatrix`],
    /// [`EstimationError::NotSymmetric`], [`EstimationError::NotPositiveSemidefinite`] (`Q`),
    /// [`EstimationError::NotPositiveDefinite`] (`R`, or `S`), [`EstimationError::Dare`] when
    /// `(A, C)` is not detectable, `(A, Q^{1/2})` has an unreachable mode on the unit circle or
    /// the DARE settings are invalid.
    pub fn steady(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        settings: &KalmanSettings,
    ) -> Result<Self, EstimationError> {
        let model = validate_model(a, b, c, q, r, settings)?;
        let (n, m) = (model.a.nrows(), model.c.nrows());
        let sol = solve_dare(
            &model.a.transpose(),
            &model.c.transpose(),
            &model.q,
            &model.r,
            &settings.dare,
        )
        .map_err(EstimationError::Dare)?;
        let mut cov = Covariances::zeros(n, m);
        cov.p_prior.copy_from(&sol.p);
        symmetrize_dmatrix(&mut cov.p_prior);
        let mut scratch = Self::scratch(n, m);
        refresh(&mut cov, &mut scratch, &model.c.transpose(), &model.r, None)?;
        Ok(Self::from_parts(
            model,
            cov,
            None,
            Some(sol.closed_loop_spectral_radius),
            scratch,
        ))
    }

    /// The time-varying filter from the prior covariance `p0` of step 0: each update uses
    /// `S = C P- C^T + R`, `L = P- C^T S^{-1}` and the Joseph form
    /// `P+ = (I - L C) P- (I - L C)^T + L R L^T`; each predict `P- = A P+ A^T + Q`; both are
    /// symmetrized. `S` is factored by an in-place Cholesky into preallocated storage (nalgebra's
    /// `Cholesky` allocates). [`KalmanFilter::set_model`] changes `A`, `B` before a predict.
    /// `settings.dare` is not used. The estimate starts at z = 0 (the trim).
    ///
    /// Shapes as [`KalmanFilter::steady`], and `p0` n x n symmetric positive semi-definite.
    ///
    /// # Errors
    /// As [`KalmanFilter::steady`] but [`EstimationError::Dare`], and
    /// [`EstimationError::NotPositiveSemidefinite`] also for `P0`.
    pub fn time_varying(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        p0: &DMatrix<f64>,
        settings: &KalmanSettings,
    ) -> Result<Self, EstimationError> {
        let model = validate_model(a, b, c, q, r, settings)?;
        let (n, m) = (model.a.nrows(), model.c.nrows());
        check_matrix("P0", p0, n, n)?;
        let tol = settings.symmetry_tolerance;
        let p0 = symmetric_part("P0", p0, tol)?;
        check_psd("P0", &p0, tol)?;
        let mut cov = Covariances::zeros(n, m);
        cov.p_prior.copy_from(&p0);
        let mut scratch = Self::scratch(n, m);
        refresh(&mut cov, &mut scratch, &model.c.transpose(), &model.r, None)?;
        let tv = TimeVarying {
            initial: cov.clone(),
            next: cov.clone(),
        };
        Ok(Self::from_parts(model, cov, Some(tv), None, scratch))
    }

    /// Replaces `A` and `B` of the time-varying filter (same shapes), for the next
    /// [`KalmanFilter::predict`]. Copies into the existing buffers (no allocation).
    ///
    /// # Errors
    /// [`EstimationError::Shape`], [`EstimationError::NonFiniteMatrix`] (the filter is unchanged);
    /// [`EstimationError::NotTimeVarying`] for a steady filter, whose gain belongs to the model
    /// it was built on.
    pub fn set_model(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(), EstimationError> {
        if self.tv.is_none() {
            return Err(EstimationError::NotTimeVarying);
        }
        let n = self.states();
        check_matrix("A", a, n, n)?;
        check_matrix("B", b, n, self.inputs())?;
        self.a.copy_from(a);
        transpose_into(&mut self.at, a);
        self.b.copy_from(b);
        Ok(())
    }

    /// Starts a run: `z0` is the estimate before the first measurement (the prior of step 0,
    /// in deviations from the trim). Clears the innovation statistics, sets the step to 0 and,
    /// for the time-varying filter, restores the prior covariance `P0` (the model set by
    /// [`KalmanFilter::set_model`] stays).
    ///
    /// # Errors
    /// [`EstimationError::Length`], [`EstimationError::NonFiniteVector`] (filter unchanged).
    pub fn reset(&mut self, z0: &[f64]) -> Result<(), EstimationError> {
        check_vector("z0", z0, self.states())?;
        self.z_prior.as_mut_slice().copy_from_slice(z0);
        self.z_post.fill(0.0);
        self.phase = Phase::Prior;
        self.step = 0;
        self.count = 0;
        self.sum_nis = 0.0;
        self.sum_nu.fill(0.0);
        self.sum_nu2.fill(0.0);
        if let Some(tv) = &self.tv {
            self.cov.copy_from(&tv.initial);
        }
        Ok(())
    }

    /// The measurement update with `y` (length m) at the current step: innovation
    /// `nu = y - C z_prior`, `S = C P- C^T + R`, posterior `z = z_prior + L nu`, written to
    /// `z_out` (length n). Adds `nu` and `nu^T S^{-1} nu` to the innovation statistics.
    ///
    /// # Errors
    /// [`EstimationError::Length`] (`y`, `z_out`), [`EstimationError::NonFiniteVector`] (`y`),
    /// [`EstimationError::AlreadyUpdated`] when this step was updated already,
    /// [`EstimationError::NonFiniteResult`] on overflow. The filter and `z_out` are unchanged.
    pub fn update(&mut self, y: &[f64], z_out: &mut [f64]) -> Result<(), EstimationError> {
        if self.phase == Phase::Posterior {
            return Err(EstimationError::AlreadyUpdated { step: self.step });
        }
        check_vector("y", y, self.measurements())?;
        if z_out.len() != self.states() {
            return Err(EstimationError::Length {
                argument: "z_out",
                expected: self.states(),
                found: z_out.len(),
            });
        }
        self.nu.as_mut_slice().copy_from_slice(y);
        self.nu.gemv(-1.0, &self.c, &self.z_prior, 1.0);
        self.z_next.copy_from(&self.z_prior);
        self.z_next.gemv(1.0, &self.cov.gain, &self.nu, 1.0);
        // NIS = |G^{-1} nu|^2 with S = G G^T.
        self.w.copy_from(&self.nu);
        forward_in_place(&self.cov.s_factor, self.w.as_mut_slice());
        let nis = self.w.norm_squared();
        if !(all_finite(self.z_next.as_slice()) && nis.is_finite()) {
            return Err(EstimationError::NonFiniteResult {
                what: "posterior estimate",
                step: self.step,
            });
        }
        std::mem::swap(&mut self.z_post, &mut self.z_next);
        self.count += 1;
        self.sum_nis += nis;
        for i in 0..self.nu.len() {
            self.sum_nu[i] += self.nu[i];
            self.sum_nu2[i] += self.nu[i] * self.nu[i];
        }
        self.phase = Phase::Posterior;
        z_out.copy_from_slice(self.z_post.as_slice());
        Ok(())
    }

    /// The time update with the input `v` (length p) commanded at this step:
    /// `z_prior = A z + B v` from the posterior `z` of this step's update, or from the prior when
    /// the step had no update (open-loop prediction); the time-varying filter also propagates
    /// `P- = A P A^T + Q` and computes the next step's `S`, `L`, `P+`. The steady filter's
    /// covariances stay the steady ones, so after steps without updates they understate the
    /// error. Advances the step.
    ///
    /// # Errors
    /// [`EstimationError::Length`], [`EstimationError::NonFiniteVector`] (`v`),
    /// [`EstimationError::NonFiniteResult`] on overflow,
    /// [`EstimationError::NotPositiveDefinite`] when the next `S` loses definiteness to
    /// round-off. The filter is unchanged.
    pub fn predict(&mut self, v: &[f64]) -> Result<(), EstimationError> {
        check_vector("v", v, self.inputs())?;
        let from_post = self.phase == Phase::Posterior;
        let z = if from_post {
            &self.z_post
        } else {
            &self.z_prior
        };
        self.z_next.gemv(1.0, &self.a, z, 0.0);
        let v = DVectorView::from_slice(v, v.len());
        self.z_next.gemv(1.0, &self.b, &v, 1.0);
        let next_step = self.step + 1;
        if !all_finite(self.z_next.as_slice()) {
            return Err(EstimationError::NonFiniteResult {
                what: "prior estimate",
                step: next_step,
            });
        }
        if let Some(tv) = &mut self.tv {
            let p = if from_post {
                &self.cov.p_post
            } else {
                &self.cov.p_prior
            };
            let s = &mut self.scratch;
            // P- = A P A^T + Q as (A^T)^T (P A^T): two allocation-free products.
            mul_to(&mut s.t, p, &self.at);
            tr_mul_to(&mut tv.next.p_prior, &self.at, &s.t, 0.0);
            tv.next.p_prior += &self.q;
            symmetrize_dmatrix(&mut tv.next.p_prior);
            if !all_finite(tv.next.p_prior.as_slice()) {
                return Err(EstimationError::NonFiniteResult {
                    what: "prior covariance",
                    step: next_step,
                });
            }
            refresh(&mut tv.next, s, &self.ct, &self.r, Some(next_step))?;
            std::mem::swap(&mut self.cov, &mut tv.next);
        }
        std::mem::swap(&mut self.z_prior, &mut self.z_next);
        self.phase = Phase::Prior;
        self.step = next_step;
        Ok(())
    }

    /// The gain `L = P- C^T S^{-1}` (n x m) of the current step's measurement update.
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.cov.gain
    }

    /// The prior covariance `P-` (n x n) of the current step: the covariance of
    /// `x - z_prior` for a consistent filter.
    pub fn covariance_prior(&self) -> &DMatrix<f64> {
        &self.cov.p_prior
    }

    /// The posterior covariance `P+` (n x n) of the current step's measurement update: the
    /// covariance of `x - z_post`.
    pub fn covariance_posterior(&self) -> &DMatrix<f64> {
        &self.cov.p_post
    }

    /// The prior estimate `z_prior` of the current step.
    pub fn prior_estimate(&self) -> &[f64] {
        self.z_prior.as_slice()
    }

    /// The posterior estimate of the last update (zeros before the first one after a reset).
    pub fn posterior_estimate(&self) -> &[f64] {
        self.z_post.as_slice()
    }

    /// The innovation statistics since the last reset (see [`InnovationStats`]).
    pub fn innovation_stats(&self) -> InnovationStats {
        let m = self.measurements();
        if self.count == 0 {
            return InnovationStats {
                count: 0,
                mean_nis: 0.0,
                expected_nis: m as f64,
                rms: vec![0.0; m],
                mean: vec![0.0; m],
            };
        }
        let k = self.count as f64;
        InnovationStats {
            count: self.count,
            mean_nis: self.sum_nis / k,
            expected_nis: m as f64,
            rms: self.sum_nu2.iter().map(|s| (s / k).sqrt()).collect(),
            mean: self.sum_nu.iter().map(|s| s / k).collect(),
        }
    }

    /// The spectral radius of the steady filter's predictor `A - A L C` (the DARE's closed
    /// loop `A^T - C^T K` has the same eigenvalues); `None` for the time-varying filter.
    pub fn steady_spectral_radius(&self) -> Option<f64> {
        self.steady_radius
    }

    /// True for a filter built by [`KalmanFilter::time_varying`].
    pub fn is_time_varying(&self) -> bool {
        self.tv.is_some()
    }

    /// The step: the number of predicts since the last reset.
    pub fn step(&self) -> usize {
        self.step
    }

    /// n, the number of states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }

    /// m, the number of measurements.
    pub fn measurements(&self) -> usize {
        self.c.nrows()
    }

    /// p, the number of inputs.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
}
