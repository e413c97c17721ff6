//! The players' costs Gamma_i, computed in one place for the equilibrium, its overflow report and
//! the Nash certificate.
//!
//! Gamma_i = 1/2 (x\[N\]-r_i\[N\])^T S_i (x\[N\]-r_i\[N\])
//!         + 1/2 sum_{k<N} [ (x\[k\]-r_i\[k\])^T Q_i\[k\] (x\[k\]-r_i\[k\]) + sum_j u_j\[k\]^T R_ij\[k\] u_j\[k\] ].

use faer::linalg::matmul::matmul;
use faer::reborrow::{IntoConst, ReborrowMut};
use faer::{Accum, ColMut, ColRef, Mat, MatMut, MatRef, Par};

use crate::game::Game;

/// Adds player i's stage-k term of Gamma_i to `total`: the state term
/// 1/2 (x\[k\]-r_i\[k\])^T W (x\[k\]-r_i\[k\]) (W = Q_i\[k\], or S_i at k = N), then for k < N the input
/// terms 1/2 u_j\[k\]^T R_ij\[k\] u_j\[k\] in the order j = 1..P. Allocation-free: `scratch_x` is
/// n x 2, `scratch_u` holds at least max m_j entries. `uk` (the stacked u\[k\]) is ignored at k = N.
pub(crate) fn add_stage_cost(
    total: &mut f64,
    game: &Game,
    i: usize,
    k: usize,
    xk: ColRef<'_, f64>,
    uk: ColRef<'_, f64>,
    mut scratch_x: MatMut<'_, f64>,
    mut scratch_u: ColMut<'_, f64>,
    par: Par,
) {
    let (n, nh) = (game.state_dim(), game.horizon());
    let mut e = scratch_x.rb_mut().col_mut(0);
    e.copy_from(xk);
    if game.has_reference(i) {
        for r in 0..n {
            e[r] -= game.reference(i)[(r, k)];
        }
    }
    let w = if k < nh { game.q(i, k) } else { game.s(i) };
    let (e, tmp) = scratch_x.two_cols_mut(0, 1);
    *total += 0.5 * quad(w, e.into_const(), tmp);
    if k == nh {
        return;
    }
    for j in 0..game.players() {
        if let Some(rij) = game.r(i, j, k) {
            let (off, mj) = (game.input_offsets()[j], game.input_dims()[j]);
            let uj = uk.subrows(off, mj);
            let mut tmp = scratch_u.rb_mut().subrows_mut(0, mj);
            matmul(
                tmp.rb_mut().as_mat_mut(),
                Accum::Replace,
                rij,
                uj.as_mat(),
                1.0,
                par,
            );
            let mut acc = 0.0;
            for r in 0..mj {
                acc += uj[r] * tmp[r];
            }
            *total += 0.5 * acc;
        }
    }
}

/// e^T W e, using `tmp` (length n) for W e.
fn quad(w: MatRef<'_, f64>, e: ColRef<'_, f64>, mut tmp: ColMut<'_, f64>) -> f64 {
    matmul(
        tmp.rb_mut().as_mat_mut(),
        Accum::Replace,
        w,
        e.as_mat(),
        1.0,
        Par::Seq,
    );
    let mut acc = 0.0;
    for r in 0..e.nrows() {
        acc += e[r] * tmp[r];
    }
    acc
}

/// Scratch space for [`add_stage_cost`] outside the solver's hot path.
pub(crate) struct CostScratch {
    x: Mat<f64>,
    u: Mat<f64>,
}

impl CostScratch {
    /// Buffers for `game`.
    pub(crate) fn new(game: &Game) -> Self {
        let m_max = game.input_dims().iter().copied().max().unwrap_or(0);
        Self {
            x: Mat::zeros(game.state_dim(), 2),
            u: Mat::zeros(m_max, 1),
        }
    }
    /// Adds player i's stage-k term of `x`, `u` (states k = 0..N and stacked inputs k = 0..N-1 as
    /// columns) to `total`, as the solver's forward pass does (sequential kernels).
    pub(crate) fn add(
        &mut self,
        total: &mut f64,
        game: &Game,
        i: usize,
        k: usize,
        x: MatRef<'_, f64>,
        u: MatRef<'_, f64>,
    ) {
        let uk = u.col(k.min(u.ncols().saturating_sub(1)));
        add_stage_cost(
            total,
            game,
            i,
            k,
            x.col(k),
            uk,
            self.x.as_mut(),
            self.u.as_mut().col_mut(0),
            Par::Seq,
        );
    }
}

/// Gamma_i of the stacked inputs `u` (columns k = 0..N-1) and states `x` (columns k = 0..N), with
/// the 1/2 factors of the paper. Allocates its scratch space (a diagnostic, not a hot path); the
/// equilibrium's costs ([`crate::Equilibrium::costs`]) are the same sums, term by term.
pub fn cost(game: &Game, i: usize, x: MatRef<'_, f64>, u: MatRef<'_, f64>) -> f64 {
    let mut scratch = CostScratch::new(game);
    let mut total = 0.0;
    for k in 0..=game.horizon() {
        scratch.add(&mut total, game, i, k, x, u);
    }
    total
}
