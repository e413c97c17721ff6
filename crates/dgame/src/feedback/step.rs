//! One stage of the feedback Nash recursion, shared by the finite-horizon solve
//! ([`crate::Solver::solve`], feedback) and the stationary iteration
//! ([`super::stationary_feedback_nash`]).
//!
//! Given Z_i = P_i\[k+1\], z_i = p_i\[k+1\] and the constants of V_i\[k+1\]:
//!
//! 1. T_i = B_i^T Z_i and one product T [B | A | c] = [T B | T A | T c];
//! 2. M = T B + blockdiag(R_ii), right-hand side [T A | T c - (B_i^T z_i)_i];
//! 3. factor M, check its conditioning, form M^{-1} ([`crate::stage`]);
//! 4. [K | k] = M^{-1} [T A | T c - B^T z] and [F | d] = [A | c] - B [K | k];
//! 5. with G = [F; K] and R_i = blockdiag_j R_ij, one product per player
//!    E_i = G^T [Z_i F, Z_i d - z_i; R_i K, R_i k] = [F^T Z_i F + sum_j K_j^T R_ij K_j | ...] (n x (n+1));
//!    P_i\[k\] = sym(Q_i + E_i\[:, :n\]) (from 20 states on only E_i's lower triangle is formed
//!    and mirrored), p_i\[k\] = Q_i r_i - E_i\[:, n\] and
//!    const_i\[k\] = const_i\[k+1\] + 1/2 r_i^T Q_i r_i + 1/2 sum_j k_j^T R_ij k_j + 1/2 d^T Z_i d - z_i^T d.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};

use crate::error::SolveError;
use crate::game::Game;
use crate::stage::{self, StageConditioning, StageFailure, StageNorms, StageTolerances};

/// From this many states on, a stage forms only the lower triangle of E_i's symmetric part
/// (faer's triangular product): faster on the dense 26-state game, slower on the paper game's
/// 12- and 14-state blocks (docs/performance.md, "Feedback Nash").
const TRIANGULAR_MIN_STATES: usize = 20;

/// The next stage's value functions V_i\[k+1\](x) = 1/2 x^T Z_i x - z_i^T x + const_i.
pub(crate) struct Next<'a> {
    /// [Z_1; ...; Z_P] ((P n) x n).
    pub(crate) p: MatRef<'a, f64>,
    /// [z_1 | ... | z_P] (n x P); ignored when the stage is not affine.
    pub(crate) lin: MatRef<'a, f64>,
    /// const_i\[k+1\] (P entries); ignored when the stage is not affine.
    pub(crate) consts: &'a [f64],
}

/// Where one stage writes its results.
pub(crate) struct Out<'a> {
    /// M^{-1} (M x M).
    pub(crate) kinv: MatMut<'a, f64>,
    /// [K | k] (M x (n+1)).
    pub(crate) gains: MatMut<'a, f64>,
    /// [F | d] (n x (n+1)).
    pub(crate) phi: MatMut<'a, f64>,
    /// [P_1\[k\]; ...; P_P\[k\]] ((P n) x n).
    pub(crate) p: MatMut<'a, f64>,
    /// [p_1\[k\] | ... | p_P\[k\]] (n x P); zero when the stage is not affine.
    pub(crate) lin: MatMut<'a, f64>,
    /// const_i\[k\] (P entries); zero when the stage is not affine.
    pub(crate) consts: &'a mut [f64],
}

/// Why a stage failed (the caller names the stage or the iteration).
pub(crate) enum StepError {
    /// The stage system is singular or ill-conditioned.
    Singular(StageFailure),
    /// The gains [K | k] are not finite although the system passed its checks.
    NonFiniteGains,
}

/// Work buffers of one stage (allocated once, sized by the game).
pub(crate) struct Step {
    /// T = [B_1^T Z_1; ...] (M x n).
    t: Mat<f64>,
    /// [T B | T A | T c], then the right-hand side in its last n + 1 columns.
    tk: Mat<f64>,
    /// M, then its LU factors.
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// G^T = [F^T | K^T] (n x (n+M)), stored so that the product reads contiguous columns.
    gt: Mat<f64>,
    /// X_i = [Z_i [F | d]; R_i [K | k]] ((n+M) x (n+1)), one player at a time.
    x: Mat<f64>,
    /// R_i = blockdiag_j R_ij\[k\] (M x M; zero blocks for absent R_ij).
    rblk: Mat<f64>,
    /// E_i (n x (n+1)).
    e: Mat<f64>,
    mem: MemBuffer,
}

impl Step {
    /// Buffers for `game`.
    pub(crate) fn new(game: &Game, par: Par) -> Self {
        let (n, mt) = (game.state_dim(), game.total_inputs());
        Step {
            t: Mat::zeros(mt, n),
            tk: Mat::zeros(mt, mt + n + 1),
            lu: Mat::zeros(mt, mt),
            perm: vec![0; mt],
            perm_inv: vec![0; mt],
            gt: Mat::zeros(n, n + mt),
            x: Mat::zeros(n + mt, n + 1),
            rblk: Mat::zeros(mt, mt),
            e: Mat::zeros(n, n + 1),
            mem: MemBuffer::new(stage::stage_scratch(mt, par)),
        }
    }

    /// Stage `k` of `g` (see the module docs). Allocation-free. `affine`: compute the linear terms
    /// and constants (else they are written as zero and `next.lin`, `next.consts` are not read).
    pub(crate) fn run(
        &mut self,
        g: &Game,
        k: usize,
        affine: bool,
        next: Next<'_>,
        mut out: Out<'_>,
        tol: StageTolerances,
        par: Par,
    ) -> Result<(StageConditioning, StageNorms), StepError> {
        let (n, np, mt) = (g.state_dim(), g.players(), g.total_inputs());
        let bt = g.b_transpose(k);
        // 1. T_i = B_i^T Z_i.
        for i in 0..np {
            let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
            matmul(
                self.t.as_mut().subrows_mut(off, mi),
                Accum::Replace,
                bt.subrows(off, mi),
                next.p.subrows(i * n, n),
                1.0,
                par,
            );
        }
        // 2. [T B | T A | T c] in one product; M = T B + blockdiag(R_ii).
        matmul(
            self.tk.as_mut(),
            Accum::Replace,
            self.t.as_ref(),
            g.bac(k),
            1.0,
            par,
        );
        self.lu.copy_from(self.tk.as_ref().subcols(0, mt));
        for i in 0..np {
            let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
            // R_ii is required by Game::new; a missing one adds nothing (never reached).
            if let Some(rii) = g.r(i, i, k) {
                let mut blk = self.lu.as_mut().submatrix_mut(off, off, mi, mi);
                for cc in 0..mi {
                    for rr in 0..mi {
                        blk[(rr, cc)] += rii[(rr, cc)];
                    }
                }
            }
        }
        // Right-hand side of the feedforward: T c - B_i^T z_i.
        if affine {
            let mut rc = self.tk.as_mut().col_mut(mt + n);
            for i in 0..np {
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                matmul(
                    rc.rb_mut().subrows_mut(off, mi).as_mat_mut(),
                    Accum::Add,
                    bt.subrows(off, mi),
                    next.lin.col(i).as_mat(),
                    -1.0,
                    par,
                );
            }
        }
        // 3. Factor and certify M.
        let cond = stage::factor_and_invert(
            self.lu.as_mut(),
            out.kinv.rb_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            g.input_offsets(),
            g.input_dims(),
            tol,
            par,
            MemStack::new(&mut self.mem),
        )
        .map_err(StepError::Singular)?;
        // 4. [K | k] and [F | d].
        matmul(
            out.gains.rb_mut(),
            Accum::Replace,
            out.kinv.rb(),
            self.tk.as_ref().subcols(mt, n + 1),
            1.0,
            par,
        );
        if !out.gains.rb().is_all_finite() {
            return Err(StepError::NonFiniteGains);
        }
        if !affine {
            // Without drift and references the feedforward is exactly zero (T c = 0, z = 0).
            out.gains.rb_mut().col_mut(n).fill(0.0);
        }
        out.phi.copy_from(g.bac(k).subcols(mt, n + 1));
        matmul(
            out.phi.rb_mut(),
            Accum::Add,
            g.b(k),
            out.gains.rb(),
            -1.0,
            par,
        );
        // 5. G^T = [F^T | K^T]; per player X_i = [Z_i [F | d]; R_i [K | k]] (R_i = blockdiag_j R_ij)
        //    and E_i = G^T X_i: the quadratic, cross-weight and linear terms in one product.
        self.gt
            .as_mut()
            .subcols_mut(0, n)
            .copy_from(out.phi.rb().subcols(0, n).transpose());
        self.gt
            .as_mut()
            .subcols_mut(n, mt)
            .copy_from(out.gains.rb().subcols(0, n).transpose());
        for i in 0..np {
            let (mut xz, mut xw) = self.x.as_mut().split_at_row_mut(n);
            matmul(
                xz.rb_mut(),
                Accum::Replace,
                next.p.subrows(i * n, n),
                out.phi.rb(),
                1.0,
                par,
            );
            self.rblk.fill(0.0);
            for j in 0..np {
                if let Some(rij) = g.r(i, j, k) {
                    let (off, mj) = (g.input_offsets()[j], g.input_dims()[j]);
                    self.rblk
                        .as_mut()
                        .submatrix_mut(off, off, mj, mj)
                        .copy_from(rij);
                }
            }
            matmul(
                xw.rb_mut(),
                Accum::Replace,
                self.rblk.as_ref(),
                out.gains.rb(),
                1.0,
                par,
            );
            let mut cst = 0.0;
            if affine {
                // 1/2 d^T Z_i d - z_i^T d + 1/2 k^T R_i k, then X_i[:n, n] <- Z_i d - z_i.
                let d = out.phi.rb().col(n);
                let zl = next.lin.col(i);
                for r in 0..n {
                    cst += d[r] * (0.5 * xz[(r, n)] - zl[r]);
                    xz[(r, n)] -= zl[r];
                }
                let kf = out.gains.rb().col(n);
                for r in 0..mt {
                    cst += 0.5 * kf[r] * xw[(r, n)];
                }
            }
            // E_i's first n columns are symmetric up to rounding. From TRIANGULAR_MIN_STATES
            // states on, form only their lower triangle (faer's triangular product, about half
            // the flops) and the last column apart; below, the full product is faster.
            let q = g.q(i, k);
            let mut pk = out.p.rb_mut().subrows_mut(i * n, n);
            if n >= TRIANGULAR_MIN_STATES {
                let (mut e_sq, e_lin) = self.e.as_mut().split_at_col_mut(n);
                triangular::matmul(
                    e_sq.rb_mut(),
                    BlockStructure::TriangularLower,
                    Accum::Replace,
                    self.gt.as_ref(),
                    BlockStructure::Rectangular,
                    self.x.as_ref().subcols(0, n),
                    BlockStructure::Rectangular,
                    1.0,
                    par,
                );
                if affine {
                    matmul(
                        e_lin,
                        Accum::Replace,
                        self.gt.as_ref(),
                        self.x.as_ref().subcols(n, 1),
                        1.0,
                        par,
                    );
                }
                // P_i[k] = sym(Q_i) + E_i (lower triangle mirrored): exactly symmetric.
                for c in 0..n {
                    for r in c..n {
                        let v = 0.5 * (q[(r, c)] + q[(c, r)]) + self.e[(r, c)];
                        pk[(r, c)] = v;
                        pk[(c, r)] = v;
                    }
                }
            } else {
                matmul(
                    self.e.as_mut(),
                    Accum::Replace,
                    self.gt.as_ref(),
                    self.x.as_ref(),
                    1.0,
                    par,
                );
                // P_i[k] = sym(Q_i + E_i[:, :n]): exactly symmetric, whatever the rounding of E_i.
                for c in 0..n {
                    for r in c..n {
                        let v = 0.5 * (q[(r, c)] + q[(c, r)] + self.e[(r, c)] + self.e[(c, r)]);
                        pk[(r, c)] = v;
                        pk[(c, r)] = v;
                    }
                }
            }
            let mut lin = out.lin.rb_mut().col_mut(i);
            if affine {
                // p_i[k] = Q_i r_i - E_i[:, n]; const += 1/2 r^T Q r.
                for r in 0..n {
                    lin[r] = -self.e[(r, n)];
                }
                if g.has_reference(i) {
                    let rk = g.reference(i).col(k);
                    matmul(
                        lin.rb_mut().as_mat_mut(),
                        Accum::Add,
                        q,
                        rk.as_mat(),
                        1.0,
                        par,
                    );
                    let mut rqr = 0.0;
                    for c in 0..n {
                        for r in 0..n {
                            rqr += rk[r] * q[(r, c)] * rk[c];
                        }
                    }
                    cst += 0.5 * rqr;
                }
                out.consts[i] = next.consts[i] + cst;
            } else {
                lin.fill(0.0);
                out.consts[i] = 0.0;
            }
        }
        Ok(cond)
    }
}

/// The terminal value functions V_i\[N\](x) = 1/2 (x - r_i\[N\])^T S_i (x - r_i\[N\]):
/// P_i\[N\] = S_i, p_i\[N\] = S_i r_i\[N\], const_i\[N\] = 1/2 r_i\[N\]^T S_i r_i\[N\].
pub(crate) fn terminal(
    g: &Game,
    mut p: MatMut<'_, f64>,
    mut lin: MatMut<'_, f64>,
    consts: &mut [f64],
    par: Par,
) {
    let (n, nh) = (g.state_dim(), g.horizon());
    for i in 0..g.players() {
        let s = g.s(i);
        p.rb_mut().subrows_mut(i * n, n).copy_from(s);
        let mut l = lin.rb_mut().col_mut(i);
        l.fill(0.0);
        consts[i] = 0.0;
        if g.has_reference(i) {
            let rn = g.reference(i).col(nh);
            matmul(
                l.rb_mut().as_mat_mut(),
                Accum::Replace,
                s,
                rn.as_mat(),
                1.0,
                par,
            );
            let mut v = 0.0;
            for r in 0..n {
                v += rn[r] * l[r];
            }
            consts[i] = 0.5 * v;
        }
    }
}

/// The error of a failed stage: [`SolveError::SingularStage`] at `stage`, or
/// [`SolveError::NonFiniteSolution`].
pub(crate) fn stage_error(e: StepError, stage: usize) -> SolveError {
    match e {
        StepError::Singular(f) => SolveError::SingularStage {
            stage,
            players: crate::error::Players(f.players),
            pivot_ratio: f.conditioning.pivot_ratio,
            rcond: f.conditioning.rcond,
        },
        StepError::NonFiniteGains => SolveError::NonFiniteSolution {
            quantity: "feedback gains [K | k]",
            stage,
        },
    }
}
