//! The backward recursion of the open-loop Nash equilibrium, written once: [`Dense`] runs it on a
//! whole game (the dense path, and each sub-game of a decoupled one), [`feedforward`] reruns only
//! its affine part for new references, and both use the same steps for the costate offsets
//! ([`terminal_offset`], [`costate_step`]).
//!
//! From P_i\[N\] = S_i, alpha_i\[N\] = -S_i r_i\[N\], at every stage k = N-1..0:
//!
//! 1. T_i = B_i^T P_i\[k+1\] and one product T [B | A | c] = [T B | T A | T c];
//! 2. K = T B + blockdiag(R_ii), right-hand side [F | f] = [T A | T c + B_i^T alpha_i\[k+1\]];
//! 3. factor K, check its conditioning, form K^{-1} ([`crate::stage`]);
//! 4. [H | h] = K^{-1} [F | f] and [Phi | d] = [A | c] - B [H | h];
//! 5. Y_i = P_i\[k+1\] [Phi | d] + [0 | alpha_i\[k+1\]], P_i\[k\] = Q_i + A^T Y_i\[:, :n\] and
//!    alpha_i\[k\] = A^T Y_i\[:, n\] - Q_i r_i\[k\].

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::reborrow::{IntoConst, Reborrow, ReborrowMut};
use faer::{Accum, ColMut, ColRef, Mat, MatMut, Par, unzip, zip};

use crate::error::{BuildError, Players, SolveError};
use crate::game::Game;
use crate::settings::SolverSettings;
use crate::solution::{Diagnostics, Solution};
use crate::stage::{self, StageConditioning, StageTolerances};

/// Floating-point operations of one [`crate::Solver::solve`] (gains and feedforward, without psi),
/// counting a multiply-add as 2 flops. Per stage: 2 n^2 M (T_i = B_i^T P_i, all i), 2 n M^2 (K),
/// 2 M n^2 (F), (2/3) M^3 (LU), 2 M^3 (K^{-1} from the LU factors), 2 M^2 (n+1)
/// ([H | h] = K^{-1} [F | f]), 2 n M (n+1) (Phi) and P * 4 n^2 (n+1) (P_i and alpha_i).
pub fn solve_flops(n: usize, m_total: usize, players: usize, horizon: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    let per_stage = 2.0 * n * n * m
        + 2.0 * n * m * m
        + 2.0 * m * n * n
        + 2.0 / 3.0 * m * m * m
        + 2.0 * m * m * m
        + 2.0 * m * m * (n + 1.0)
        + 2.0 * n * m * (n + 1.0)
        + p * 4.0 * n * n * (n + 1.0);
    per_stage * horizon as f64
}

/// The work buffers of the dense recursion for one game (allocated once).
pub(crate) struct Dense {
    /// T = [B_1^T P_1\[k+1\]; ...; B_P^T P_P\[k+1\]] (M x n).
    t: Mat<f64>,
    /// For time-invariant A, B_i, Q_i: per player L_i = [A^T; (A B_i)^T] ((n + m_i) x n) and
    /// B_i^T Q_i (m_i x n). Since B_i^T P_i\[k\] = B_i^T Q_i + (A B_i)^T Y_i, the one product
    /// L_i Y_i gives both P_i\[k\] - Q_i and next stage's T_i (empty for time-varying games).
    fused_l: Vec<Mat<f64>>,
    fused_bq: Vec<Mat<f64>>,
    /// L_i Y_i, (n + max m_i) x n.
    z: Mat<f64>,
    /// [T B | T A | T c], then the right-hand side [F | f] in its last n + 1 columns.
    tk: Mat<f64>,
    /// K, then its LU factors (overwritten every stage) and their row permutation.
    lu: Mat<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// Y = [P_1\[k+1\]; ...; P_P\[k+1\]] [Phi | d] ((P n) x (n + 1)).
    y: Mat<f64>,
    mem: MemBuffer,
}

impl core::fmt::Debug for Dense {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Dense")
            .field("fused", &!self.fused_l.is_empty())
            .finish_non_exhaustive()
    }
}

impl Dense {
    /// Buffers for `game` (and the fused products when it is time-invariant).
    pub(crate) fn new(game: &Game, par: Par) -> Self {
        let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
        // Allocated in this order (stack memory, fused products, then the stage buffers), after the
        // solution: a different order moved the buffers' relative addresses and made the affine
        // paper-size solve several times slower (cache conflicts; cpu_time bench, 0.84 -> 4.8 ms).
        let mem = MemBuffer::new(stage::stage_scratch(mt, par));
        let (mut fused_l, mut fused_bq) = (Vec::new(), Vec::new());
        if game.is_time_invariant() {
            let at = game.a_transpose(0);
            for i in 0..np {
                let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
                let bt_i = game.b_transpose(0).subrows(off, mi);
                let mut l = Mat::zeros(n + mi, n);
                l.as_mut().subrows_mut(0, n).copy_from(at);
                // (A B_i)^T = B_i^T A^T.
                matmul(
                    l.as_mut().subrows_mut(n, mi),
                    Accum::Replace,
                    bt_i,
                    at,
                    1.0,
                    Par::Seq,
                );
                let mut bq = Mat::zeros(mi, n);
                matmul(
                    bq.as_mut(),
                    Accum::Replace,
                    bt_i,
                    game.q(i, 0),
                    1.0,
                    Par::Seq,
                );
                fused_l.push(l);
                fused_bq.push(bq);
            }
        }
        let m_max = game.input_dims().iter().copied().max().unwrap_or(0);
        Dense {
            t: Mat::zeros(mt, n),
            fused_l,
            fused_bq,
            z: Mat::zeros(n + m_max, n),
            tk: Mat::zeros(mt, mt + n + 1),
            lu: Mat::zeros(mt, mt),
            perm: vec![0; mt],
            perm_inv: vec![0; mt],
            y: Mat::zeros(np * n, n + 1),
            mem,
        }
    }

    /// The full backward recursion of `g` into `s` (see the module docs). Allocation-free.
    /// Fails with [`SolveError::SingularStage`] at the first (largest) stage k whose system is
    /// singular or ill-conditioned, and with [`SolveError::NonFiniteSolution`] on overflow.
    pub(crate) fn solve(
        &mut self,
        g: &Game,
        settings: &SolverSettings,
        s: &mut Solution,
    ) -> Result<(), SolveError> {
        let par = settings.par;
        let tol = StageTolerances {
            pivot: settings.pivot_tolerance,
            rcond: settings.rcond_tolerance,
        };
        let affine = g.is_affine();
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        for i in 0..np {
            if !affine {
                // Without drift and references every affine term is zero.
                s.alpha[i].fill(0.0);
            }
            s.p[nh].as_mut().subrows_mut(i * n, n).copy_from(g.s(i));
            terminal_offset(g, i, s.alpha[i].as_mut().col_mut(nh), par);
        }
        let mut diag = Diagnostics::none();
        for k in (0..nh).rev() {
            self.stage_system(g, s, k, affine, par)?;
            let cond = self.factor(g, s, k, tol, par)?;
            diag.record(k, cond);
            self.gains_and_transition(g, s, k, par)?;
            self.cost_to_go(g, s, k, affine, par);
        }
        // P_i[k+1] and alpha_i[k+1] enter K[k] and its right-hand side (checked through the gains);
        // those of stage 0 enter nothing, so they are checked here.
        if !s.p[0].as_ref().is_all_finite() {
            return Err(SolveError::NonFiniteSolution {
                quantity: "cost-to-go P_i",
                stage: 0,
            });
        }
        if affine && !s.alpha.iter().all(|a| a.col(0).as_mat().is_all_finite()) {
            return Err(SolveError::NonFiniteSolution {
                quantity: "costate offset alpha_i",
                stage: 0,
            });
        }
        if settings.compute_psi {
            state_transitions(s, par);
        }
        s.diagnostics = diag;
        Ok(())
    }

    /// Steps 1-2: K (in `lu`) and the right-hand side [F | f] (in `tk`) of stage k.
    fn stage_system(
        &mut self,
        g: &Game,
        s: &Solution,
        k: usize,
        affine: bool,
        par: Par,
    ) -> Result<(), SolveError> {
        let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
        let mt = g.total_inputs();
        let bt = g.b_transpose(k);
        // T_i = B_i^T P_i[k+1] (already made by stage k+1 when fused).
        let t_ready = !self.fused_l.is_empty() && k + 1 < nh;
        for i in (0..np).filter(|_| !t_ready) {
            let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
            matmul(
                self.t.as_mut().subrows_mut(off, mi),
                Accum::Replace,
                bt.subrows(off, mi),
                s.p[k + 1].as_ref().subrows(i * n, n),
                1.0,
                par,
            );
        }
        // [T B | T A | T c] in one product.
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
            let rii = g
                .r(i, i, k)
                .ok_or(BuildError::MissingOwnWeight { player: i })?;
            let mut blk = self.lu.as_mut().submatrix_mut(off, off, mi, mi);
            for cc in 0..mi {
                for rr in 0..mi {
                    blk[(rr, cc)] += rii[(rr, cc)];
                }
            }
        }
        // f = T c + B_i^T alpha_i[k+1], in place in tk.
        if affine {
            let mut rc = self.tk.as_mut().col_mut(mt + n);
            for i in 0..np {
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                matmul(
                    rc.rb_mut().subrows_mut(off, mi).as_mat_mut(),
                    Accum::Add,
                    bt.subrows(off, mi),
                    s.alpha[i].col(k + 1).as_mat(),
                    1.0,
                    par,
                );
            }
        }
        Ok(())
    }

    /// Step 3: factors K, checks it and writes K^{-1}, its conditioning and norms into `s`.
    fn factor(
        &mut self,
        g: &Game,
        s: &mut Solution,
        k: usize,
        tol: StageTolerances,
        par: Par,
    ) -> Result<StageConditioning, SolveError> {
        let (cond, norms) = stage::factor_and_invert(
            self.lu.as_mut(),
            s.kinv[k].as_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            g.input_offsets(),
            g.input_dims(),
            tol,
            par,
            MemStack::new(&mut self.mem),
        )
        .map_err(|f| SolveError::SingularStage {
            stage: k,
            players: Players(f.players),
            pivot_ratio: f.conditioning.pivot_ratio,
            rcond: f.conditioning.rcond,
        })?;
        s.conditioning[k] = cond;
        s.norms[k] = norms;
        Ok(cond)
    }

    /// Step 4: [H | h] = K^{-1} [F | f] and [Phi | d] = [A | c] - B [H | h].
    fn gains_and_transition(
        &self,
        g: &Game,
        s: &mut Solution,
        k: usize,
        par: Par,
    ) -> Result<(), SolveError> {
        let (n, mt) = (g.state_dim(), g.total_inputs());
        matmul(
            s.gains[k].as_mut(),
            Accum::Replace,
            s.kinv[k].as_ref(),
            self.tk.as_ref().subcols(mt, n + 1),
            1.0,
            par,
        );
        // K passed its checks, but K^{-1} [F | f] can still overflow (F = T A with a large A).
        if !s.gains[k].as_ref().is_all_finite() {
            return Err(SolveError::NonFiniteSolution {
                quantity: "gains [H | h]",
                stage: k,
            });
        }
        let phi = &mut s.phi[k];
        phi.copy_from(g.bac(k).subcols(mt, n + 1));
        matmul(
            phi.as_mut(),
            Accum::Add,
            g.b(k),
            s.gains[k].as_ref(),
            -1.0,
            par,
        );
        Ok(())
    }

    /// Step 5: P_i\[k\] and alpha_i\[k\] from Y = [P_1\[k+1\]; ...] [Phi | d] (one product), and, when
    /// fused, next stage's T.
    fn cost_to_go(&mut self, g: &Game, s: &mut Solution, k: usize, affine: bool, par: Par) {
        let (n, np) = (g.state_dim(), g.players());
        let at = g.a_transpose(k);
        let fused = !self.fused_l.is_empty();
        let (lo, hi) = s.p.split_at_mut(k + 1);
        matmul(
            self.y.as_mut(),
            Accum::Replace,
            hi[0].as_ref(),
            s.phi[k].as_ref(),
            1.0,
            par,
        );
        let pk_all = &mut lo[k];
        for i in 0..np {
            let (al_k, al_next) = two_cols(s.alpha[i].as_mut(), k);
            let mut yi = self.y.as_mut().subrows_mut(i * n, n);
            if affine {
                let mut yc = yi.rb_mut().col_mut(n);
                for r in 0..n {
                    yc[r] += al_next[r];
                }
            }
            let yi = yi.into_const();
            // P_i[k] = Q_i + A^T Y_i[:, :n].
            let q = g.q(i, k);
            let mut pk = pk_all.as_mut().subrows_mut(i * n, n);
            if fused && k > 0 {
                // [P_i[k] - Q_i; B_i^T P_i[k] - B_i^T Q_i] = L_i Y_i[:, :n].
                let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
                let mut z = self.z.as_mut().subrows_mut(0, n + mi);
                matmul(
                    z.rb_mut(),
                    Accum::Replace,
                    self.fused_l[i].as_ref(),
                    yi.subcols(0, n),
                    1.0,
                    par,
                );
                let (zp, zt) = z.rb().split_at_row(n);
                zip!(pk.rb_mut(), q, zp).for_each(|unzip!(p, q, z)| *p = *q + *z);
                zip!(
                    self.t.as_mut().subrows_mut(off, mi),
                    self.fused_bq[i].as_ref(),
                    zt
                )
                .for_each(|unzip!(t, bq, z)| *t = *bq + *z);
            } else {
                pk.copy_from(q);
                matmul(pk.rb_mut(), Accum::Add, at, yi.subcols(0, n), 1.0, par);
            }
            if affine {
                costate_step(g, i, k, yi.col(n), al_k, par);
            }
        }
    }
}

/// The affine part of the recursion alone, for the current drift and references, reusing the
/// K\[k\]^{-1} and P_i\[k\] already in `s`: h\[k\] = K^{-1} f with f_i = B_i^T (P_i\[k+1\] c + alpha_i\[k+1\]),
/// d\[k\] = c - B h\[k\] and the costate offsets ([`costate_step`]). About 6 P n^2 flops per stage;
/// allocation-free (`vx` is n x 2, `vu` is M x 2). Fails with [`SolveError::NonFiniteSolution`]
/// when h or alpha_i overflow f64.
pub(crate) fn feedforward(
    g: &Game,
    s: &mut Solution,
    mut vx: MatMut<'_, f64>,
    mut vu: MatMut<'_, f64>,
    par: Par,
) -> Result<(), SolveError> {
    let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
    for i in 0..np {
        terminal_offset(g, i, s.alpha[i].as_mut().col_mut(nh), par);
    }
    for k in (0..nh).rev() {
        // f_i = B_i^T (P_i[k+1] c + alpha_i[k+1]).
        let (mut fk, mut hk) = vu.rb_mut().two_cols_mut(0, 1);
        for i in 0..np {
            let (off, mi) = (g.input_offsets()[i], g.input_dims()[i]);
            let mut w = vx.rb_mut().col_mut(0);
            w.copy_from(s.alpha[i].col(k + 1));
            if let Some(c) = g.c(k) {
                matmul(
                    w.rb_mut().as_mat_mut(),
                    Accum::Add,
                    s.p[k + 1].as_ref().subrows(i * n, n),
                    c.as_mat(),
                    1.0,
                    par,
                );
            }
            matmul(
                fk.rb_mut().subrows_mut(off, mi).as_mat_mut(),
                Accum::Replace,
                g.b_transpose(k).subrows(off, mi),
                w.as_mat(),
                1.0,
                par,
            );
        }
        matmul(
            hk.rb_mut().as_mat_mut(),
            Accum::Replace,
            s.kinv[k].as_ref(),
            fk.rb().as_mat(),
            1.0,
            par,
        );
        if !hk.rb().as_mat().is_all_finite() {
            return Err(SolveError::NonFiniteSolution {
                quantity: "gains [H | h]",
                stage: k,
            });
        }
        s.gains[k].as_mut().col_mut(n).copy_from(hk.rb());
        // d = c - B h.
        let mut d = s.phi[k].as_mut().col_mut(n);
        match g.c(k) {
            Some(c) => d.copy_from(c),
            None => d.fill(0.0),
        }
        matmul(
            d.rb_mut().as_mat_mut(),
            Accum::Add,
            g.b(k),
            hk.rb().as_mat(),
            -1.0,
            par,
        );
        for i in 0..np {
            // w = P_i[k+1] d + alpha_i[k+1].
            let mut w = vx.rb_mut().col_mut(1);
            w.copy_from(s.alpha[i].col(k + 1));
            matmul(
                w.rb_mut().as_mat_mut(),
                Accum::Add,
                s.p[k + 1].as_ref().subrows(i * n, n),
                s.phi[k].col(n).as_mat(),
                1.0,
                par,
            );
            let (al_k, _) = two_cols(s.alpha[i].as_mut(), k);
            costate_step(g, i, k, vx.rb().col(1), al_k, par);
        }
    }
    if !s.alpha.iter().all(|a| a.col(0).as_mat().is_all_finite()) {
        return Err(SolveError::NonFiniteSolution {
            quantity: "costate offset alpha_i",
            stage: 0,
        });
    }
    Ok(())
}

/// alpha_i\[N\] = -S_i r_i\[N\] (zero without a reference).
pub(crate) fn terminal_offset(g: &Game, i: usize, mut a_n: ColMut<'_, f64>, par: Par) {
    a_n.fill(0.0);
    if g.has_reference(i) {
        matmul(
            a_n.as_mat_mut(),
            Accum::Replace,
            g.s(i),
            g.reference(i).col(g.horizon()).as_mat(),
            -1.0,
            par,
        );
    }
}

/// alpha_i\[k\] = A\[k\]^T w - Q_i\[k\] r_i\[k\] with w = P_i\[k+1\] d\[k\] + alpha_i\[k+1\].
pub(crate) fn costate_step(
    g: &Game,
    i: usize,
    k: usize,
    w: ColRef<'_, f64>,
    mut al_k: ColMut<'_, f64>,
    par: Par,
) {
    matmul(
        al_k.rb_mut().as_mat_mut(),
        Accum::Replace,
        g.a_transpose(k),
        w.as_mat(),
        1.0,
        par,
    );
    if g.has_reference(i) {
        matmul(
            al_k.as_mat_mut(),
            Accum::Add,
            g.q(i, k),
            g.reference(i).col(k).as_mat(),
            -1.0,
            par,
        );
    }
}

/// psi\[0\] = I, psi\[k+1\] = Phi\[k\] psi\[k\].
fn state_transitions(s: &mut Solution, par: Par) {
    let n = s.state_dim();
    s.psi[0].fill(0.0);
    for d in 0..n {
        s.psi[0][(d, d)] = 1.0;
    }
    for k in 0..s.horizon() {
        let (lo, hi) = s.psi.split_at_mut(k + 1);
        matmul(
            hi[0].as_mut(),
            Accum::Replace,
            s.phi[k].as_ref().subcols(0, n),
            lo[k].as_ref(),
            1.0,
            par,
        );
    }
}

/// Column k (writable) and column k+1 (read-only) of `m`.
fn two_cols(m: MatMut<'_, f64>, k: usize) -> (ColMut<'_, f64>, ColRef<'_, f64>) {
    let (lo, hi) = m.split_at_col_mut(k + 1);
    (lo.col_mut(k), hi.into_const().col(0))
}
