//! Time-varying finite-horizon discrete LQR with drift and reference tracking.
//!
//! # Problem
//!
//! For a horizon of N stages, states `x[k]` in R^n and inputs `u[k]` in R^m,
//!
//! ```text
//! x[k+1] = A[k] x[k] + B[k] u[k] + c[k],                     k = 0..N-1,  x[0] given,
//! J = sum_{k=0}^{N-1} ( (x[k]-r[k])^T Q[k] (x[k]-r[k]) + u[k]^T R[k] u[k] )
//!     + (x[N]-r[N])^T S (x[N]-r[N]),
//! ```
//!
//! with the drift `c[k]` and the reference `r[k]` optional (zero when absent). There is no factor
//! 1/2 in J (dgame's costs have one; it does not change the minimizer, only J's value). Every matrix
//! and vector may be given once for all stages or per stage ([`Stages`], [`StageVectors`]).
//!
//! # Solution (as implemented)
//!
//! The optimal cost-to-go from stage k is a quadratic `V_k(x) = x^T P[k] x + 2 p[k]^T x + s[k]`.
//! Dynamic programming from `V_N(x) = (x - r[N])^T S (x - r[N])` gives
//!
//! ```text
//! P[N] = S,   p[N] = -S r[N],   s[N] = r[N]^T S r[N],
//! w[k]  = P[k+1] c[k] + p[k+1]
//! G[k]  = R[k] + B[k]^T P[k+1] B[k]
//! K[k]  = G[k]^{-1} B[k]^T P[k+1] A[k],       kff[k] = G[k]^{-1} B[k]^T w[k]
//! u[k]  = -K[k] x[k] - kff[k]
//! P[k]  = Q[k] + A[k]^T P[k+1] (A[k] - B[k] K[k])
//! p[k]  = (A[k] - B[k] K[k])^T w[k] - Q[k] r[k]
//! s[k]  = s[k+1] + r[k]^T Q[k] r[k] + c[k]^T (w[k] + p[k+1]) - kff[k]^T G[k] kff[k]
//! ```
//!
//! and the optimal cost `J* = V_0(x[0])` ([`TvLqr::optimal_cost`]).
//!
//! ## Derivation
//!
//! Assume `V_{k+1}(y) = y^T P y + 2 p^T y + s` with `P = P[k+1]` symmetric, `p = p[k+1]`,
//! `s = s[k+1]` (true at k + 1 = N: expanding `(x - r[N])^T S (x - r[N])` gives `P[N] = S`,
//! `p[N] = -S r[N]`, `s[N] = r[N]^T S r[N]`). Drop the stage index of A, B, c, Q, R, r. Then
//!
//! ```text
//! V_k(x) = min_u  (x - r)^T Q (x - r) + u^T R u + V_{k+1}(A x + B u + c).
//! ```
//!
//! The bracket is quadratic in u with Hessian `2 G`, `G = R + B^T P B`, and gradient
//! `2 R u + 2 B^T P (A x + B u + c) + 2 B^T p`. When G is positive definite the unique minimizer sets
//! the gradient to zero: `G u = -B^T P A x - B^T (P c + p)`, i.e. `u = -K x - kff` with
//! `K = G^{-1} B^T P A` and `kff = G^{-1} B^T w`, `w = P c + p`.
//!
//! Substitute `u`: the next state is `A_cl x + d` with `A_cl = A - B K` and `d = c - B kff`.
//!
//! * Quadratic term: `Q + K^T R K + A_cl^T P A_cl`. Expanding and using `G K = B^T P A` (so
//!   `K^T G K = K^T B^T P A = A^T P B K`): `K^T R K + A_cl^T P A_cl = A^T P A - 2 A^T P B K + K^T G K
//!   = A^T P A - A^T P B K = A^T P A_cl`. Hence `P[k] = Q + A^T P A_cl` (symmetric: it equals
//!   `Q + K^T R K + A_cl^T P A_cl`).
//! * Linear term (the coefficient of `2 x^T`): `-Q r + K^T R kff + A_cl^T P d + A_cl^T p`. With
//!   `d = c - B kff`: `K^T R kff - A_cl^T P B kff = K^T (R + B^T P B) kff - A^T P B kff
//!   = K^T G kff - A^T P B kff = 0` (`K^T G = A^T P B`), which leaves
//!   `p[k] = A_cl^T (P c + p) - Q r = A_cl^T w - Q r`.
//! * Constant: `r^T Q r + kff^T R kff + d^T P d + 2 p^T d + s`. With `e = B^T w = G kff`:
//!   `d^T P d + 2 p^T d = c^T P c + 2 p^T c - 2 kff^T e + kff^T B^T P B kff`, and adding
//!   `kff^T R kff` gives `c^T (P c + 2 p) + kff^T G kff - 2 kff^T G kff`, so
//!   `s[k] = s + r^T Q r + c^T (w + p) - kff^T G kff`.
//!
//! Positive definiteness of every `G[k]` is exactly what the recursion needs: the backward
//! recursion is a block elimination of the Hessian of J in `(u[0], ..., u[N-1])` (last stage first)
//! with pivots `G[N-1], ..., G[0]`, so J is strictly convex in the inputs if and only if every
//! `G[k]` is positive definite. It holds whenever `R[k]` is positive definite and `Q[k]`, `S` are
//! positive semi-definite; this module checks `R[k]` (Cholesky, [`TvLqrError::NotPositiveDefinite`])
//! and every `G[k]` (Cholesky, [`TvLqrError::NotConvex`]), and requires Q, R, S symmetric (the
//! formulas use them as they are) but does not require Q and S to be semi-definite.
//!
//! References: B. D. O. Anderson and J. B. Moore, *Optimal Control: Linear Quadratic Methods*,
//! Prentice Hall 1990 (Dover 2007), the finite-time regulator and the tracking problem;
//! D. P. Bertsekas, *Dynamic Programming and Optimal Control*, Vol. I, Athena Scientific, the
//! section "Linear Systems and Quadratic Cost". The signs here were checked against an independent
//! recursion and against the whole-horizon KKT system (`crates/baselines/tests/tvlqr.rs`).
//!
//! # Numerics
//!
//! Per stage (N - 1 down to 0), with faer's kernels ([`faer::linalg::matmul::matmul`], sequential):
//! `w`, `P B`, `G = R + B^T (P B)`, the right-hand side `[(P B)^T A | B^T w]` (m x (n + 1)), the
//! Cholesky factorization of G in place ([`faer::linalg::cholesky::llt::factor::cholesky_in_place`],
//! which reports a non-positive or NaN pivot instead of returning NaN), one solve for `[K | kff]`
//! ([`faer::linalg::cholesky::llt::solve::solve_in_place`]), `A_cl = A - B K`, `P A_cl`, then
//! `P[k] = Q + A^T (P A_cl)` followed by symmetrization `P[k] <- (P[k] + P[k]^T) / 2` (only rounding
//! separates the two triangles), `p[k]`, `s[k]`. About `4 n^3 + 6 n^2 m + 4 n m^2 + m^3 / 3` flops
//! per stage (a multiply-add counted as 2). Every stage result is checked to be finite ([`TvLqrError::NonFiniteSolution`]).
//!
//! # Buffers
//!
//! [`TvLqr::new`] allocates every buffer once (the gains, feedforwards, `P[k]`, `p[k]`, `s[k]` of
//! all stages and the stage work space). [`TvLqr::solve`] takes the scratch memory of the
//! factorization as a faer [`MemStack`] of at least [`TvLqr::solve_scratch`] bytes and allocates
//! nothing; neither do the accessors ([`TvLqr::gain`], [`TvLqr::feedforward`], [`TvLqr::input`],
//! [`TvLqr::first_input`], [`TvLqr::cost_to_go`], [`TvLqr::optimal_cost`]); a test counts the
//! allocations (`crates/baselines/tests/tvlqr_alloc.rs`).
//!
//! # Example
//!
//! ```
//! use faer::dyn_stack::{MemBuffer, MemStack};
//! use faer::{Col, Mat};
//! use rollnash_baselines::{Stages, StageVectors, TvLqr, TvLqrProblem};
//!
//! let (n, m, horizon) = (2, 1, 30);
//! // A double integrator whose input gain changes over the horizon, with a constant drift.
//! let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
//! let b: Vec<Mat<f64>> = (0..horizon)
//!     .map(|k| Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 + 0.001 * k as f64 } else { 0.0 }))
//!     .collect();
//! let q = Mat::<f64>::identity(2, 2);
//! let r = Mat::from_fn(1, 1, |_, _| 0.5);
//! let c = Col::from_fn(2, |i| if i == 1 { -0.01 } else { 0.0 });
//! let problem = TvLqrProblem::new(
//!     Stages::Invariant(&a),
//!     Stages::Varying(&b),
//!     Stages::Invariant(&q),
//!     Stages::Invariant(&r),
//!     &q,
//! )
//! .with_drift(StageVectors::Invariant(c.as_ref()));
//!
//! let mut lqr = TvLqr::new(n, m, horizon)?;
//! let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
//! lqr.solve(&problem, MemStack::new(&mut mem))?;
//! let mut u = [0.0];
//! lqr.first_input(&[1.0, 0.0], &mut u)?;
//! assert!(u[0] < 0.0);
//! assert_eq!(lqr.gain(0)?.ncols(), 2);
//! # Ok::<(), rollnash_baselines::TvLqrError>(())
//! ```

use core::fmt;

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::linalg::matmul::matmul;
use faer::mat::AsMatRef;
use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};
use faer::{Accum, Col, ColRef, Mat, MatRef, Par};
use rollnash_linalg::symmetrize;

/// Largest number of f64 values a [`TvLqr`] may store (all stages' gains, feedforwards, `P[k]`,
/// `p[k]`, `s[k]` and the stage work space, see [`TvLqr::new`]): 2^28 values, 2 GiB, the same
/// bound as `dgame::limits::MAX_STORED_VALUES`. An absurd size is then a typed error instead of an
/// integer overflow or an aborted allocation.
pub const MAX_STORED_VALUES: usize = 1 << 28;

/// Relative tolerance of the symmetry check of Q, R and S: `|M_ij - M_ji| <= 1e-10 max(1, max |M|)`
/// (dgame's), so that weights that went through decimal text pass.
const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// Matrix data of a [`TvLqrProblem`]: the same matrix at every stage, or one per stage.
///
/// `M` is any faer matrix type with f64 entries (`Mat<f64>`, `MatRef<'_, f64>`, `MatMut<'_, f64>`),
/// so a window of a longer schedule (`Stages::Varying(&models[j..j + n])`) is passed without a
/// copy. `Varying` must hold exactly N matrices (`[k]` is used at stage k = 0..N-1).
#[derive(Debug)]
#[non_exhaustive]
pub enum Stages<'a, M> {
    /// The same matrix at every stage k = 0..N-1.
    Invariant(&'a M),
    /// One matrix per stage, `values[k]` at stage k; exactly N of them.
    Varying(&'a [M]),
}

impl<M> Clone for Stages<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for Stages<'_, M> {}

impl<'a, M> Stages<'a, M> {
    /// The matrix used at stage `k` (the invariant one for every k); `None` when `k` is past the
    /// end of a `Varying` list.
    pub fn at(&self, k: usize) -> Option<&'a M> {
        match *self {
            Stages::Invariant(v) => Some(v),
            Stages::Varying(v) => v.get(k),
        }
    }

    /// True for [`Stages::Invariant`].
    pub fn is_invariant(&self) -> bool {
        matches!(self, Stages::Invariant(_))
    }

    /// The stored matrices with the stage each is named by in errors (`None` for the invariant one).
    fn entries(&self) -> impl Iterator<Item = (Option<usize>, &'a M)> + use<'a, M> {
        let (inv, var): (Option<&'a M>, &'a [M]) = match *self {
            Stages::Invariant(v) => (Some(v), &[]),
            Stages::Varying(v) => (None, v),
        };
        inv.into_iter()
            .map(|v| (None, v))
            .chain(var.iter().enumerate().map(|(k, v)| (Some(k), v)))
    }
}

/// Vector data of a [`TvLqrProblem`] (the drift `c[k]`, the reference `r[k]`): one vector for every
/// stage, or the columns of a matrix.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum StageVectors<'a> {
    /// The same vector (length n) at every stage.
    Invariant(ColRef<'a, f64>),
    /// Column k is the value at stage k: n x N for the drift (k = 0..N-1), n x (N + 1) for the
    /// reference (k = 0..N).
    Varying(MatRef<'a, f64>),
}

impl<'a> StageVectors<'a> {
    /// The vector at stage `k`; `None` when `k` is past the last column of a `Varying` matrix.
    pub fn at(&self, k: usize) -> Option<ColRef<'a, f64>> {
        match *self {
            StageVectors::Invariant(v) => Some(v),
            StageVectors::Varying(m) => (k < m.ncols()).then(|| m.col(k)),
        }
    }
}

/// The data of one finite-horizon problem (see the [module docs](self) for the math), borrowed:
/// building it allocates nothing, so a receding-horizon caller can build one per sample.
///
/// Shapes (checked by [`TvLqr::solve`] before any computation): `A[k]` n x n, `B[k]` n x m,
/// `Q[k]` n x n symmetric, `R[k]` m x m symmetric positive definite, `S` n x n symmetric, drift
/// `c[k]` length n (k = 0..N-1), reference `r[k]` length n (k = 0..N).
#[derive(Debug)]
pub struct TvLqrProblem<'a, M> {
    a: Stages<'a, M>,
    b: Stages<'a, M>,
    q: Stages<'a, M>,
    r: Stages<'a, M>,
    s: &'a M,
    c: Option<StageVectors<'a>>,
    reference: Option<StageVectors<'a>>,
}

impl<M> Clone for TvLqrProblem<'_, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<M> Copy for TvLqrProblem<'_, M> {}

impl<'a, M> TvLqrProblem<'a, M> {
    /// The problem `x[k+1] = A[k] x[k] + B[k] u[k]` with cost
    /// `sum_k x[k]^T Q[k] x[k] + u[k]^T R[k] u[k] + x[N]^T S x[N]` (no drift, zero reference).
    pub fn new(
        a: Stages<'a, M>,
        b: Stages<'a, M>,
        q: Stages<'a, M>,
        r: Stages<'a, M>,
        s: &'a M,
    ) -> Self {
        Self {
            a,
            b,
            q,
            r,
            s,
            c: None,
            reference: None,
        }
    }

    /// Adds the drift: `x[k+1] = A[k] x[k] + B[k] u[k] + c[k]` (`Varying`: n x N, column k is `c[k]`).
    pub fn with_drift(mut self, c: StageVectors<'a>) -> Self {
        self.c = Some(c);
        self
    }

    /// Adds the reference: the costs become `(x[k] - r[k])^T Q[k] (x[k] - r[k])` and
    /// `(x[N] - r[N])^T S (x[N] - r[N])` (`Varying`: n x (N + 1), column k is `r[k]`).
    pub fn with_reference(mut self, reference: StageVectors<'a>) -> Self {
        self.reference = Some(reference);
        self
    }
}

/// A matrix or vector of the problem as errors name it: `A[3]` for stage 3 of a per-stage list,
/// `A` for data given once for every stage (and for `S`).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct MatrixName {
    /// `"A"`, `"B"`, `"Q"`, `"R"`, `"S"`, `"c"`, `"r"` (reference), or `"x"` (a state given to
    /// [`TvLqr::input`] or [`TvLqr::optimal_cost`]).
    pub matrix: &'static str,
    /// The stage of a per-stage entry, `None` for data given once.
    pub stage: Option<usize>,
}

impl fmt::Display for MatrixName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.stage {
            Some(k) => write!(f, "{}[{k}]", self.matrix),
            None => f.write_str(self.matrix),
        }
    }
}

/// Errors of [`TvLqr`]. Every input error names the matrix and the stage.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TvLqrError {
    /// [`TvLqr::new`] got a zero state dimension, input dimension or horizon.
    #[error("{what} must be at least 1")]
    ZeroDimension {
        /// `"state dimension n"`, `"input dimension m"` or `"horizon N"`.
        what: &'static str,
    },
    /// [`TvLqr::new`]: the buffers would hold more than [`MAX_STORED_VALUES`] values (or their
    /// count overflows `usize`: `values` is `None`).
    #[error(
        "n = {n}, m = {m}, N = {horizon} needs {values:?} stored values, more than MAX_STORED_VALUES = {limit}"
    )]
    TooLarge {
        /// State dimension asked for.
        n: usize,
        /// Input dimension asked for.
        m: usize,
        /// Horizon asked for.
        horizon: usize,
        /// Values the buffers would hold (`None`: the count overflows).
        values: Option<usize>,
        /// [`MAX_STORED_VALUES`].
        limit: usize,
    },
    /// A matrix or vector has the wrong shape.
    #[error("{matrix} is {rows}x{cols}, expected {expected_rows}x{expected_cols}")]
    Shape {
        /// Which matrix, at which stage.
        matrix: MatrixName,
        /// Rows it must have.
        expected_rows: usize,
        /// Columns it must have.
        expected_cols: usize,
        /// Rows found.
        rows: usize,
        /// Columns found.
        cols: usize,
    },
    /// A per-stage list has the wrong number of stages (N for A, B, Q, R and the drift, N + 1 for
    /// the reference).
    #[error("{matrix} is given for {found} stages, expected {expected}")]
    StageCount {
        /// `"A"`, `"B"`, `"Q"`, `"R"`, `"c"` or `"r"`.
        matrix: &'static str,
        /// Number of stages it must have.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{matrix} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which matrix, at which stage.
        matrix: MatrixName,
        /// Row of the entry.
        row: usize,
        /// Column of the entry (0 for a vector).
        col: usize,
    },
    /// Q, R or S is not symmetric (beyond a relative 1e-10 of its largest entry, at least 1).
    #[error("{matrix} is not symmetric: entries ({row}, {col}) and ({col}, {row}) differ")]
    NotSymmetric {
        /// Which matrix, at which stage.
        matrix: MatrixName,
        /// Row of the first offending entry (below the diagonal).
        row: usize,
        /// Its column.
        col: usize,
    },
    /// `R[k]` has no Cholesky factorization (it is not positive definite). For an `R` given once
    /// for every stage, `stage` is 0 (it fails at every stage).
    #[error("R[{stage}] is not positive definite")]
    NotPositiveDefinite {
        /// The first stage whose `R[k]` fails.
        stage: usize,
    },
    /// `G[k] = R[k] + B[k]^T P[k+1] B[k]` has no Cholesky factorization: the cost is not strictly
    /// convex in the inputs, so no unique minimizer exists. With `R[k]` positive definite (checked
    /// before) this needs an indefinite Q or S in exact arithmetic; in floating point it can also
    /// come from an `R[k]` negligible next to `B^T P B`.
    #[error(
        "R[{stage}] + B[{stage}]^T P[{stage}+1] B[{stage}] is not positive definite: the cost is not strictly convex in the inputs (is Q or S indefinite?)"
    )]
    NotConvex {
        /// The stage (the largest one, the recursion runs backward).
        stage: usize,
    },
    /// The recursion produced a NaN or an infinity (data too large for f64).
    #[error("the recursion overflowed: {quantity}[{stage}] is not finite")]
    NonFiniteSolution {
        /// `"K"`, `"kff"`, `"P"`, `"p"` or `"s"`.
        quantity: &'static str,
        /// The stage.
        stage: usize,
    },
    /// The [`MemStack`] given to [`TvLqr::solve`] is smaller than [`TvLqr::solve_scratch`].
    #[error(
        "the scratch memory holds {available_bytes} bytes, TvLqr::solve_scratch needs {required_bytes} (aligned to {align_bytes})"
    )]
    ScratchTooSmall {
        /// Bytes required.
        required_bytes: usize,
        /// Their alignment.
        align_bytes: usize,
        /// Bytes of the stack given.
        available_bytes: usize,
    },
    /// A stage index past the end: gains and feedforwards exist for k = 0..N-1, the cost-to-go for
    /// k = 0..N.
    #[error("stage {stage} is out of range 0..{end}")]
    StageOutOfRange {
        /// The stage asked for.
        stage: usize,
        /// One past the last valid stage.
        end: usize,
    },
    /// No solution is held: [`TvLqr::solve`] has not succeeded since construction or since its last
    /// failure.
    #[error(
        "no solution: TvLqr::solve has not succeeded since construction or since its last error"
    )]
    NotSolved,
    /// A state or input slice has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    Length {
        /// `"x"` or `"u"`.
        what: &'static str,
        /// Length it must have.
        expected: usize,
        /// Length given.
        found: usize,
    },
}

/// The optimal cost-to-go from stage k, `V_k(x) = x^T P[k] x + 2 p[k]^T x + s[k]` (the minimum of
/// the stage costs from k on plus the terminal cost, over `u[k..N-1]`, from `x[k] = x`).
#[derive(Clone, Copy, Debug)]
pub struct CostToGo<'a> {
    /// `P[k]` (n x n, symmetric).
    pub quadratic: MatRef<'a, f64>,
    /// `p[k]` (length n).
    pub linear: ColRef<'a, f64>,
    /// `s[k]`.
    pub constant: f64,
}

/// The time-varying finite-horizon LQR of fixed sizes (n states, m inputs, N stages): every buffer
/// allocated by [`TvLqr::new`], each [`TvLqr::solve`] overwrites the solution (see the
/// [module docs](self) for the recursion).
#[derive(Clone, Debug)]
pub struct TvLqr {
    n: usize,
    m: usize,
    horizon: usize,
    /// `[K[0] | K[1] | ... | K[N-1]]`, m x (N n).
    gains: Mat<f64>,
    /// Column k is `kff[k]`, m x N.
    feedforwards: Mat<f64>,
    /// `[P[0] | ... | P[N]]`, n x ((N + 1) n).
    p: Mat<f64>,
    /// Column k is `p[k]`, n x (N + 1).
    p_lin: Mat<f64>,
    /// `s[k]`, N + 1 values.
    p_const: Vec<f64>,
    /// Work: `P[k+1] B` (n x m).
    pb: Mat<f64>,
    /// Work: `G` and its Cholesky factor (m x m); also the `R[k]` check.
    g: Mat<f64>,
    /// Work: `[(P B)^T A | B^T w]`, then `[K | kff]` (m x (n + 1)).
    rhs: Mat<f64>,
    /// Work: `B^T w` (length m).
    e: Col<f64>,
    /// Work: `A - B K` (n x n).
    acl: Mat<f64>,
    /// Work: `P[k+1] (A - B K)` (n x n).
    pacl: Mat<f64>,
    /// Work: `w = P[k+1] c + p[k+1]` (length n).
    w: Col<f64>,
    /// Work: `Q r` (length n).
    qr: Col<f64>,
    solved: bool,
}

/// Values stored by [`TvLqr::new`] for these sizes; `None` on overflow.
fn stored_values(n: usize, m: usize, horizon: usize) -> Option<usize> {
    let add = |a: usize, b: usize| a.checked_add(b);
    let mul = |a: usize, b: usize| a.checked_mul(b);
    let nn = mul(n, n)?;
    let n1 = add(n, 1)?;
    // Per stage k = 0..N (N + 1 stages bound every per-stage buffer from above): K, kff, P, p, s.
    let per_stage = add(add(add(add(mul(m, n)?, m)?, nn)?, n)?, 1)?;
    let stages = add(horizon, 1)?;
    // Work: P B, G, [K | kff], e, A - B K, P (A - B K), w, Q r.
    let work = add(
        add(add(mul(n, m)?, mul(m, m)?)?, mul(m, n1)?)?,
        add(add(m, mul(2, nn)?)?, mul(2, n)?)?,
    )?;
    add(mul(stages, per_stage)?, work)
}

fn view<M: AsMatRef<T = f64, Rows = usize, Cols = usize>>(m: &M) -> MatRef<'_, f64> {
    m.as_mat_ref()
}

fn check_matrix(
    name: MatrixName,
    m: MatRef<'_, f64>,
    rows: usize,
    cols: usize,
) -> Result<(), TvLqrError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(TvLqrError::Shape {
            matrix: name,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            if !m[(i, j)].is_finite() {
                return Err(TvLqrError::NonFinite {
                    matrix: name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Symmetry of a finite square matrix, relative to its largest entry (at least 1).
fn check_symmetric(name: MatrixName, m: MatRef<'_, f64>) -> Result<(), TvLqrError> {
    let mut scale = 1.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            scale = scale.max(m[(i, j)].abs());
        }
    }
    for j in 0..m.ncols() {
        for i in j + 1..m.nrows() {
            if (m[(i, j)] - m[(j, i)]).abs() > SYMMETRY_TOLERANCE * scale {
                return Err(TvLqrError::NotSymmetric {
                    matrix: name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

fn check_count<M>(
    matrix: &'static str,
    s: &Stages<'_, M>,
    expected: usize,
) -> Result<(), TvLqrError> {
    match s {
        Stages::Varying(v) if v.len() != expected => Err(TvLqrError::StageCount {
            matrix,
            expected,
            found: v.len(),
        }),
        _ => Ok(()),
    }
}

/// Shapes, finiteness and (for weights) symmetry of every matrix of one [`Stages`].
fn check_stages<M: AsMatRef<T = f64, Rows = usize, Cols = usize>>(
    matrix: &'static str,
    s: &Stages<'_, M>,
    horizon: usize,
    rows: usize,
    cols: usize,
    symmetric: bool,
) -> Result<(), TvLqrError> {
    check_count(matrix, s, horizon)?;
    for (stage, v) in s.entries() {
        let name = MatrixName { matrix, stage };
        check_matrix(name, view(v), rows, cols)?;
        if symmetric {
            check_symmetric(name, view(v))?;
        }
    }
    Ok(())
}

/// Length, stage count and finiteness of a drift or reference.
fn check_vectors(
    matrix: &'static str,
    v: &StageVectors<'_>,
    stages: usize,
    n: usize,
) -> Result<(), TvLqrError> {
    match *v {
        StageVectors::Invariant(c) => check_matrix(
            MatrixName {
                matrix,
                stage: None,
            },
            c.as_mat(),
            n,
            1,
        ),
        StageVectors::Varying(m) => {
            if m.ncols() != stages {
                return Err(TvLqrError::StageCount {
                    matrix,
                    expected: stages,
                    found: m.ncols(),
                });
            }
            for k in 0..stages {
                let name = MatrixName {
                    matrix,
                    stage: Some(k),
                };
                check_matrix(name, m.col(k).as_mat(), n, 1)?;
            }
            Ok(())
        }
    }
}

fn all_finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

fn dot(a: ColRef<'_, f64>, b: ColRef<'_, f64>) -> f64 {
    let mut acc = 0.0;
    for i in 0..a.nrows() {
        acc += a[i] * b[i];
    }
    acc
}

/// The value at stage k of data that passed validation (so `k` is in range).
fn stage_matrix<'a, M: AsMatRef<T = f64, Rows = usize, Cols = usize>>(
    s: &Stages<'a, M>,
    k: usize,
) -> MatRef<'a, f64> {
    match *s {
        Stages::Invariant(v) => view(v),
        Stages::Varying(v) => view(&v[k]),
    }
}

fn stage_vector<'a>(v: Option<&StageVectors<'a>>, k: usize) -> Option<ColRef<'a, f64>> {
    v.and_then(|v| v.at(k))
}

const PAR: Par = Par::Seq;

impl TvLqr {
    /// The solver for `n` states, `m` inputs and horizon `horizon` (N stages): allocates the
    /// gains `K[k]` (m x n) and feedforwards `kff[k]` (m) for k = 0..N-1, the cost-to-go
    /// `P[k]`, `p[k]`, `s[k]` for k = 0..N, and the stage work space, about
    /// `(N + 1) (n^2 + n m + n + m + 1) + 2 n^2 + 2 n m + m^2 + 2 n + 2 m` values.
    ///
    /// # Errors
    /// [`TvLqrError::ZeroDimension`] for n, m or N equal to 0; [`TvLqrError::TooLarge`] when the
    /// buffers would hold more than [`MAX_STORED_VALUES`] values.
    pub fn new(n: usize, m: usize, horizon: usize) -> Result<Self, TvLqrError> {
        for (what, v) in [
            ("state dimension n", n),
            ("input dimension m", m),
            ("horizon N", horizon),
        ] {
            if v == 0 {
                return Err(TvLqrError::ZeroDimension { what });
            }
        }
        let values = stored_values(n, m, horizon);
        if !matches!(values, Some(v) if v <= MAX_STORED_VALUES) {
            return Err(TvLqrError::TooLarge {
                n,
                m,
                horizon,
                values,
                limit: MAX_STORED_VALUES,
            });
        }
        // Within the limit, every product below is at most `values`: no overflow.
        Ok(Self {
            n,
            m,
            horizon,
            gains: Mat::zeros(m, horizon * n),
            feedforwards: Mat::zeros(m, horizon),
            p: Mat::zeros(n, (horizon + 1) * n),
            p_lin: Mat::zeros(n, horizon + 1),
            p_const: vec![0.0; horizon + 1],
            pb: Mat::zeros(n, m),
            g: Mat::zeros(m, m),
            rhs: Mat::zeros(m, n + 1),
            e: Col::zeros(m),
            acl: Mat::zeros(n, n),
            pacl: Mat::zeros(n, n),
            w: Col::zeros(n),
            qr: Col::zeros(n),
            solved: false,
        })
    }

    /// The scratch memory [`TvLqr::solve`] needs for `m` inputs and `n` states: faer's in-place
    /// Cholesky factorization of the m x m matrix `G[k]` and its solve with n + 1 right-hand sides
    /// (`n` is accepted for the signature's sake; faer's solve needs no scratch today).
    pub fn solve_scratch(n: usize, m: usize) -> StackReq {
        llt::factor::cholesky_in_place_scratch::<f64>(m, PAR, Default::default()).or(
            llt::solve::solve_in_place_scratch::<f64>(m, n.saturating_add(1), PAR),
        )
    }

    /// Number of states n.
    pub fn state_dim(&self) -> usize {
        self.n
    }

    /// Number of inputs m.
    pub fn input_dim(&self) -> usize {
        self.m
    }

    /// Horizon N (number of stages).
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// True when the last [`TvLqr::solve`] succeeded (the accessors then return its solution).
    pub fn is_solved(&self) -> bool {
        self.solved
    }

    /// Solves `problem` by the backward Riccati recursion of the [module docs](self), overwriting
    /// the previous solution. Allocation-free.
    ///
    /// Everything is validated first, in this order, before any of the recursion runs: the size of
    /// `stack`; A (stage count N, each n x n, finite), B (n x m), Q (n x n, symmetric), R (m x m,
    /// symmetric), S (n x n, symmetric), the drift (n, N stages), the reference (n, N + 1 stages);
    /// then the Cholesky factorization of every `R[k]`. On any error no solution is held
    /// ([`TvLqr::is_solved`] is false, the accessors return [`TvLqrError::NotSolved`]).
    ///
    /// # Errors
    /// [`TvLqrError::ScratchTooSmall`]; [`TvLqrError::StageCount`], [`TvLqrError::Shape`],
    /// [`TvLqrError::NonFinite`], [`TvLqrError::NotSymmetric`] naming the matrix and the stage;
    /// [`TvLqrError::NotPositiveDefinite`] for the first stage with an `R[k]` that is not positive
    /// definite; [`TvLqrError::NotConvex`] for the stage whose `G[k]` is not positive definite;
    /// [`TvLqrError::NonFiniteSolution`] on overflow.
    pub fn solve<M>(
        &mut self,
        problem: &TvLqrProblem<'_, M>,
        stack: &mut MemStack,
    ) -> Result<(), TvLqrError>
    where
        M: AsMatRef<T = f64, Rows = usize, Cols = usize>,
    {
        self.solved = false;
        let req = Self::solve_scratch(self.n, self.m);
        if !stack.can_hold(req) {
            return Err(TvLqrError::ScratchTooSmall {
                required_bytes: req.size_bytes(),
                align_bytes: req.align_bytes(),
                available_bytes: stack.len_bytes(),
            });
        }
        self.validate(problem, stack)?;
        self.recursion(problem, stack)?;
        self.solved = true;
        Ok(())
    }

    fn validate<M>(
        &mut self,
        pb: &TvLqrProblem<'_, M>,
        stack: &mut MemStack,
    ) -> Result<(), TvLqrError>
    where
        M: AsMatRef<T = f64, Rows = usize, Cols = usize>,
    {
        let (n, m, nh) = (self.n, self.m, self.horizon);
        check_stages("A", &pb.a, nh, n, n, false)?;
        check_stages("B", &pb.b, nh, n, m, false)?;
        check_stages("Q", &pb.q, nh, n, n, true)?;
        check_stages("R", &pb.r, nh, m, m, true)?;
        let s_name = MatrixName {
            matrix: "S",
            stage: None,
        };
        check_matrix(s_name, view(pb.s), n, n)?;
        check_symmetric(s_name, view(pb.s))?;
        if let Some(c) = &pb.c {
            check_vectors("c", c, nh, n)?;
        }
        if let Some(r) = &pb.reference {
            check_vectors("r", r, nh + 1, n)?;
        }
        for (stage, r) in pb.r.entries() {
            self.g.copy_from(view(r));
            if llt::factor::cholesky_in_place(
                self.g.as_mut(),
                Default::default(),
                PAR,
                stack,
                Default::default(),
            )
            .is_err()
            {
                return Err(TvLqrError::NotPositiveDefinite {
                    stage: stage.unwrap_or(0),
                });
            }
        }
        Ok(())
    }

    /// The backward recursion on validated data.
    fn recursion<M>(
        &mut self,
        pb: &TvLqrProblem<'_, M>,
        stack: &mut MemStack,
    ) -> Result<(), TvLqrError>
    where
        M: AsMatRef<T = f64, Rows = usize, Cols = usize>,
    {
        let (n, nh) = (self.n, self.horizon);
        let Self {
            gains,
            feedforwards,
            p,
            p_lin,
            p_const,
            pb: pbuf,
            g,
            rhs,
            e,
            acl,
            pacl,
            w,
            qr,
            ..
        } = self;
        let nonfinite = |quantity, stage| TvLqrError::NonFiniteSolution { quantity, stage };

        // P[N] = S, p[N] = -S r[N], s[N] = r[N]^T S r[N] = -r[N]^T p[N].
        let s_mat = view(pb.s);
        p.as_mut().subcols_mut(nh * n, n).copy_from(s_mat);
        let mut pn_lin = p_lin.as_mut().col_mut(nh);
        match stage_vector(pb.reference.as_ref(), nh) {
            Some(rn) => {
                matmul(
                    pn_lin.rb_mut().as_mat_mut(),
                    Accum::Replace,
                    s_mat,
                    rn.as_mat(),
                    -1.0,
                    PAR,
                );
                p_const[nh] = -dot(rn, pn_lin.rb());
            }
            None => {
                pn_lin.fill(0.0);
                p_const[nh] = 0.0;
            }
        }
        if !all_finite(pn_lin.rb().as_mat()) {
            return Err(nonfinite("p", nh));
        }
        if !p_const[nh].is_finite() {
            return Err(nonfinite("s", nh));
        }

        for k in (0..nh).rev() {
            let a = stage_matrix(&pb.a, k);
            let b = stage_matrix(&pb.b, k);
            let q = stage_matrix(&pb.q, k);
            let r = stage_matrix(&pb.r, k);
            let c_k = stage_vector(pb.c.as_ref(), k);
            let r_k = stage_vector(pb.reference.as_ref(), k);

            let (p_head, p_tail) = p.as_mut().split_at_col_mut((k + 1) * n);
            let p_next = p_tail.into_const().subcols(0, n);
            let mut p_k = p_head.subcols_mut(k * n, n);
            let (lin_head, lin_tail) = p_lin.as_mut().split_at_col_mut(k + 1);
            let lin_next = lin_tail.into_const().col(0);
            let mut lin_k = lin_head.col_mut(k);

            // w = P[k+1] c + p[k+1].
            w.copy_from(lin_next);
            if let Some(c) = c_k {
                matmul(w.as_mat_mut(), Accum::Add, p_next, c.as_mat(), 1.0, PAR);
            }
            // P[k+1] B, G = R + B^T (P[k+1] B), rhs = [(P[k+1] B)^T A | B^T w].
            matmul(pbuf.as_mut(), Accum::Replace, p_next, b, 1.0, PAR);
            g.copy_from(r);
            matmul(
                g.as_mut(),
                Accum::Add,
                b.transpose(),
                pbuf.as_ref(),
                1.0,
                PAR,
            );
            matmul(
                rhs.as_mut().subcols_mut(0, n),
                Accum::Replace,
                pbuf.transpose(),
                a,
                1.0,
                PAR,
            );
            matmul(
                rhs.as_mut().col_mut(n).as_mat_mut(),
                Accum::Replace,
                b.transpose(),
                w.as_mat(),
                1.0,
                PAR,
            );
            e.copy_from(rhs.col(n));
            // [K | kff] = G^{-1} rhs (Cholesky: fails on a non-positive or NaN pivot).
            if llt::factor::cholesky_in_place(
                g.as_mut(),
                Default::default(),
                PAR,
                stack,
                Default::default(),
            )
            .is_err()
            {
                return Err(TvLqrError::NotConvex { stage: k });
            }
            llt::solve::solve_in_place(g.as_ref(), rhs.as_mut(), PAR, stack);
            let gain = rhs.as_ref().subcols(0, n);
            if !all_finite(gain) {
                return Err(nonfinite("K", k));
            }
            if !all_finite(rhs.as_ref().subcols(n, 1)) {
                return Err(nonfinite("kff", k));
            }
            gains.as_mut().subcols_mut(k * n, n).copy_from(gain);
            feedforwards.as_mut().col_mut(k).copy_from(rhs.col(n));

            // A_cl = A - B K, P[k] = Q + A^T (P[k+1] A_cl), symmetrized.
            acl.copy_from(a);
            matmul(acl.as_mut(), Accum::Add, b, gain, -1.0, PAR);
            matmul(
                pacl.as_mut(),
                Accum::Replace,
                p_next,
                acl.as_ref(),
                1.0,
                PAR,
            );
            p_k.copy_from(q);
            matmul(
                p_k.rb_mut(),
                Accum::Add,
                a.transpose(),
                pacl.as_ref(),
                1.0,
                PAR,
            );
            symmetrize(p_k.rb_mut());
            if !all_finite(p_k.rb()) {
                return Err(nonfinite("P", k));
            }

            // p[k] = A_cl^T w - Q r; s[k] = s[k+1] + r^T Q r + c^T (w + p[k+1]) - kff^T (B^T w).
            matmul(
                lin_k.rb_mut().as_mat_mut(),
                Accum::Replace,
                acl.transpose(),
                w.as_mat(),
                1.0,
                PAR,
            );
            let mut s_k = p_const[k + 1] - dot(rhs.col(n), e.as_ref());
            if let Some(c) = c_k {
                s_k += dot(c, w.as_ref()) + dot(c, lin_next);
            }
            if let Some(rk) = r_k {
                matmul(qr.as_mat_mut(), Accum::Replace, q, rk.as_mat(), 1.0, PAR);
                for i in 0..n {
                    lin_k[i] -= qr[i];
                }
                s_k += dot(rk, qr.as_ref());
            }
            if !all_finite(lin_k.rb().as_mat()) {
                return Err(nonfinite("p", k));
            }
            if !s_k.is_finite() {
                return Err(nonfinite("s", k));
            }
            p_const[k] = s_k;
        }
        Ok(())
    }

    fn check_solved(&self) -> Result<(), TvLqrError> {
        if self.solved {
            Ok(())
        } else {
            Err(TvLqrError::NotSolved)
        }
    }

    fn check_stage(&self, stage: usize, end: usize) -> Result<(), TvLqrError> {
        self.check_solved()?;
        if stage < end {
            Ok(())
        } else {
            Err(TvLqrError::StageOutOfRange { stage, end })
        }
    }

    /// The gain `K[k] = G[k]^{-1} B[k]^T P[k+1] A[k]` (m x n) of stage `k` in `0..N`, applied as
    /// `u[k] = -K[k] x[k] - kff[k]`.
    ///
    /// # Errors
    /// [`TvLqrError::NotSolved`], [`TvLqrError::StageOutOfRange`].
    pub fn gain(&self, k: usize) -> Result<MatRef<'_, f64>, TvLqrError> {
        self.check_stage(k, self.horizon)?;
        Ok(self.gains.as_ref().subcols(k * self.n, self.n))
    }

    /// The feedforward `kff[k] = G[k]^{-1} B[k]^T (P[k+1] c[k] + p[k+1])` (length m) of stage `k`
    /// in `0..N`, applied as `u[k] = -K[k] x[k] - kff[k]`.
    ///
    /// # Errors
    /// [`TvLqrError::NotSolved`], [`TvLqrError::StageOutOfRange`].
    pub fn feedforward(&self, k: usize) -> Result<ColRef<'_, f64>, TvLqrError> {
        self.check_stage(k, self.horizon)?;
        Ok(self.feedforwards.col(k))
    }

    /// The optimal cost-to-go from stage `k` in `0..=N`,
    /// `V_k(x) = x^T P[k] x + 2 p[k]^T x + s[k]` ([`CostToGo`]; `V_N` is the terminal cost).
    ///
    /// # Errors
    /// [`TvLqrError::NotSolved`], [`TvLqrError::StageOutOfRange`] for `k > N`.
    pub fn cost_to_go(&self, k: usize) -> Result<CostToGo<'_>, TvLqrError> {
        self.check_stage(k, self.horizon + 1)?;
        Ok(CostToGo {
            quadratic: self.p.as_ref().subcols(k * self.n, self.n),
            linear: self.p_lin.col(k),
            constant: self.p_const[k],
        })
    }

    /// Writes the optimal input of stage `k` in `0..N` at state `x`, `u = -K[k] x - kff[k]`.
    /// Allocation-free.
    ///
    /// # Errors
    /// [`TvLqrError::NotSolved`], [`TvLqrError::StageOutOfRange`], [`TvLqrError::Length`] for
    /// `x.len() != n` or `u.len() != m`, [`TvLqrError::NonFinite`] (matrix `"x"`) for a non-finite
    /// state entry.
    pub fn input(&self, k: usize, x: &[f64], u: &mut [f64]) -> Result<(), TvLqrError> {
        self.check_stage(k, self.horizon)?;
        self.check_state(x)?;
        if u.len() != self.m {
            return Err(TvLqrError::Length {
                what: "u",
                expected: self.m,
                found: u.len(),
            });
        }
        let gain = self.gains.as_ref().subcols(k * self.n, self.n);
        let kff = self.feedforwards.col(k);
        for (i, ui) in u.iter_mut().enumerate() {
            *ui = -kff[i];
        }
        for (j, &xj) in x.iter().enumerate() {
            for (i, ui) in u.iter_mut().enumerate() {
                *ui -= gain[(i, j)] * xj;
            }
        }
        Ok(())
    }

    /// The receding-horizon control law: [`TvLqr::input`] at stage 0, `u = -K[0] x0 - kff[0]`.
    ///
    /// # Errors
    /// As [`TvLqr::input`].
    pub fn first_input(&self, x0: &[f64], u: &mut [f64]) -> Result<(), TvLqrError> {
        self.input(0, x0, u)
    }

    /// The optimal cost `J* = V_0(x0) = x0^T P[0] x0 + 2 p[0]^T x0 + s[0]` (the cost J of the
    /// [module docs](self) along the optimal inputs from `x[0] = x0`).
    ///
    /// # Errors
    /// [`TvLqrError::NotSolved`], [`TvLqrError::Length`], [`TvLqrError::NonFinite`] as for
    /// [`TvLqr::input`].
    pub fn optimal_cost(&self, x0: &[f64]) -> Result<f64, TvLqrError> {
        self.check_solved()?;
        self.check_state(x0)?;
        let p0 = self.p.as_ref().subcols(0, self.n);
        let lin = self.p_lin.col(0);
        let mut v = self.p_const[0];
        for (j, &xj) in x0.iter().enumerate() {
            let mut col = 2.0 * lin[j];
            for (i, &xi) in x0.iter().enumerate() {
                col += p0[(i, j)] * xi;
            }
            v += col * xj;
        }
        Ok(v)
    }

    fn check_state(&self, x: &[f64]) -> Result<(), TvLqrError> {
        if x.len() != self.n {
            return Err(TvLqrError::Length {
                what: "x",
                expected: self.n,
                found: x.len(),
            });
        }
        if let Some(row) = x.iter().position(|v| !v.is_finite()) {
            return Err(TvLqrError::NonFinite {
                matrix: MatrixName {
                    matrix: "x",
                    stage: None,
                },
                row,
                col: 0,
            });
        }
        Ok(())
    }
}
