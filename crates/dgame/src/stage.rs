//! The stacked stage system of the backward recursion: factor with partial-pivot LU and certify
//! that it is safely invertible.
//!
//! At stage k the gains of all players solve one block system K\[k\] H\[k\] = F\[k\], where
//! K\[k\]_ij = delta_ij R_ii\[k\] + B_i\[k\]^T P_i\[k+1\] B_j\[k\] and F\[k\]_i = B_i\[k\]^T P_i\[k+1\] A\[k\].
//! faer's LU does not report singularity, so [`factor_in_place`] checks the pivots of U and estimates
//! the reciprocal 1-norm condition number with Hager's method (Higham, *Accuracy and Stability of
//! Numerical Algorithms*, 2nd ed., Ch. 15), using two triangular solves per iteration.

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::perm::PermRef;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{ColMut, MatMut, MatRef, Par};

/// Conditioning of one factored stage system.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StageConditioning {
    /// Smallest |U_jj| divided by the largest |U_jj| (0 for an exactly singular system).
    pub pivot_ratio: f64,
    /// Estimate of 1 / (||K||_1 ||K^{-1}||_1); a lower bound on ||K^{-1}||_1 is used, so this
    /// over-estimates the true reciprocal condition number by at most a small factor in practice.
    pub rcond: f64,
}

/// Why a stage system was rejected.
#[derive(Clone, Debug, PartialEq)]
pub struct StageFailure {
    /// The conditioning measured (rcond is 0 when a pivot was zero or not finite).
    pub conditioning: StageConditioning,
    /// Players (0-based) with a non-negligible share of the (near) null vector.
    pub players: Vec<usize>,
}

/// Tolerances below which a stage system counts as singular.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StageTolerances {
    /// Minimum accepted smallest/largest |pivot|.
    pub pivot: f64,
    /// Minimum accepted reciprocal condition estimate.
    pub rcond: f64,
}

/// Memory needed by [`factor_in_place`] and [`solve_in_place`] for a `dim x dim` system with up to
/// `rhs_cols` right-hand sides.
pub fn stage_scratch(dim: usize, rhs_cols: usize, par: Par) -> StackReq {
    StackReq::any_of(&[
        factor::lu_in_place_scratch::<usize, f64>(dim, dim, par, Default::default()),
        solve::solve_in_place_scratch::<usize, f64>(dim, rhs_cols.max(1), par),
        solve::solve_transpose_in_place_scratch::<usize, f64>(dim, 1, par),
    ])
}

fn one_norm(k: MatRef<'_, f64>) -> f64 {
    let mut best = 0.0f64;
    for j in 0..k.ncols() {
        let mut s = 0.0;
        for i in 0..k.nrows() {
            s += k[(i, j)].abs();
        }
        // NaN must propagate: max() would drop it.
        if s > best || s.is_nan() {
            best = s;
        }
    }
    best
}

fn players_of(v: &[f64], offsets: &[usize], dims: &[usize]) -> Vec<usize> {
    let vmax = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut out = Vec::new();
    for (i, (&off, &m)) in offsets.iter().zip(dims).enumerate() {
        if v[off..off + m].iter().any(|x| x.abs() >= 1e-3 * vmax) {
            out.push(i);
        }
    }
    out
}

/// Factors the stage matrix `k` in place (P K = L U, faer's packed form) and certifies it.
///
/// `work` must be `dim x 3` (three work vectors). `offsets`/`dims` give each player's block of
/// columns so that a failure can name the players whose inputs span the near null space.
pub fn factor_in_place(
    mut k: MatMut<'_, f64>,
    perm: &mut [usize],
    perm_inv: &mut [usize],
    mut work: MatMut<'_, f64>,
    offsets: &[usize],
    dims: &[usize],
    tol: StageTolerances,
    par: Par,
    stack: &mut MemStack,
) -> Result<StageConditioning, StageFailure> {
    let dim = k.nrows();
    let norm1 = one_norm(k.rb());
    factor::lu_in_place(k.rb_mut(), perm, perm_inv, par, stack, Default::default());
    let (mut pmin, mut pmax, mut jmin) = (f64::INFINITY, 0.0f64, 0);
    let mut finite = norm1.is_finite();
    for j in 0..dim {
        let p = k[(j, j)].abs();
        finite &= p.is_finite();
        if p < pmin {
            pmin = p;
            jmin = j;
        }
        pmax = pmax.max(p);
    }
    let pivot_ratio = if finite && pmax > 0.0 {
        pmin / pmax
    } else {
        0.0
    };
    if pivot_ratio.is_nan() || pivot_ratio <= tol.pivot {
        // Null vector of U's leading j+1 columns: v_j = 1, v_l = 0 (l > j), U[0..j,0..j] v = -U[0..j, j].
        let mut players = Vec::new();
        if finite {
            let mut v = vec![0.0; dim];
            v[jmin] = 1.0;
            for l in (0..jmin).rev() {
                let mut s = -k[(l, jmin)];
                for t in l + 1..jmin {
                    s -= k[(l, t)] * v[t];
                }
                let d = k[(l, l)];
                v[l] = if d != 0.0 { s / d } else { 0.0 };
            }
            players = players_of(&v, offsets, dims);
        }
        if players.is_empty() {
            players = (0..offsets.len()).collect();
        }
        return Err(StageFailure {
            conditioning: StageConditioning {
                pivot_ratio,
                rcond: 0.0,
            },
            players,
        });
    }
    // Hager's estimate of ||K^{-1}||_1.
    let (mut x, mut rest) = work.rb_mut().split_at_col_mut(1);
    let mut x = x.rb_mut().col_mut(0);
    let (mut z, mut t) = rest.rb_mut().two_cols_mut(0, 1);
    x.fill(1.0 / dim as f64);
    let mut est = 0.0;
    // x_prev is uniform on the first pass and e_{jprev} afterwards, so z^T x_prev needs no copy.
    let mut jprev: Option<usize> = None;
    for iter in 0..5 {
        lu_solve_vec(k.rb(), perm, x.rb_mut(), t.rb_mut(), false);
        let mut s = 0.0;
        for i in 0..dim {
            s += x[i].abs();
        }
        est = s;
        for i in 0..dim {
            z[i] = if x[i] >= 0.0 { 1.0 } else { -1.0 };
        }
        lu_solve_vec(k.rb(), perm, z.rb_mut(), t.rb_mut(), true);
        let (mut jbest, mut zmax, mut zsum) = (0, 0.0f64, 0.0);
        for i in 0..dim {
            zsum += z[i];
            if z[i].abs() > zmax {
                zmax = z[i].abs();
                jbest = i;
            }
        }
        let ztx = match jprev {
            None => zsum / dim as f64,
            Some(j) => z[j],
        };
        if zmax <= ztx || jprev == Some(jbest) || iter == 4 {
            break;
        }
        x.fill(0.0);
        x[jbest] = 1.0;
        jprev = Some(jbest);
    }
    let rcond = if est > 0.0 && norm1 > 0.0 {
        1.0 / (norm1 * est)
    } else {
        0.0
    };
    let conditioning = StageConditioning { pivot_ratio, rcond };
    if rcond.is_nan() || rcond <= tol.rcond {
        // The last K^{-1} x is dominated by the near null direction.
        let xv: Vec<f64> = (0..dim).map(|i| x[i]).collect();
        let mut players = players_of(&xv, offsets, dims);
        if players.is_empty() {
            players = (0..offsets.len()).collect();
        }
        return Err(StageFailure {
            conditioning,
            players,
        });
    }
    Ok(conditioning)
}

/// Solves K v = b (`transpose`: K^T v = b) in place for one vector with the packed factors
/// K\[perm, :\] = L U; `t` is a work vector. Hand-written because the stage systems are small
/// (M = sum m_i) and a general solve's fixed per-call cost would dominate the condition estimate.
fn lu_solve_vec(
    lu: MatRef<'_, f64>,
    perm: &[usize],
    mut v: ColMut<'_, f64>,
    mut t: ColMut<'_, f64>,
    transpose: bool,
) {
    let n = lu.nrows();
    if !transpose {
        // L U v = b[perm].
        for i in 0..n {
            let mut s = v[perm[i]];
            for j in 0..i {
                s -= lu[(i, j)] * t[j];
            }
            t[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = t[i];
            for j in i + 1..n {
                s -= lu[(i, j)] * t[j];
            }
            t[i] = s / lu[(i, i)];
        }
        v.copy_from(t.rb());
    } else {
        // K^T = U^T L^T P: U^T w = b, L^T y = w, v[perm[i]] = y[i].
        for i in 0..n {
            let mut s = v[i];
            for j in 0..i {
                s -= lu[(j, i)] * t[j];
            }
            t[i] = s / lu[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = t[i];
            for j in i + 1..n {
                s -= lu[(j, i)] * t[j];
            }
            t[i] = s;
        }
        for i in 0..n {
            v[perm[i]] = t[i];
        }
    }
}

/// Solves K X = RHS in place with the factors from [`factor_in_place`].
pub fn solve_in_place(
    lu: MatRef<'_, f64>,
    perm: &[usize],
    perm_inv: &[usize],
    rhs: MatMut<'_, f64>,
    par: Par,
    stack: &mut MemStack,
) {
    let perm_ref = PermRef::new_checked(perm, perm_inv, lu.nrows());
    solve::solve_in_place(lu, lu, perm_ref, rhs, par, stack);
}
