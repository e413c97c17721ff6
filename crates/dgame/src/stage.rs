//! The stacked stage system of the backward recursion: factor with partial-pivot LU and certify
//! that it is safely invertible.
//!
//! Internal: public only with the `bench-internals` feature (for the `components` bench);
//! [`StageConditioning`] is re-exported at the crate root.
//!
//! At stage k the gains of all players solve one block system K\[k\] H\[k\] = F\[k\], where
//! K\[k\]_ij = delta_ij R_ii\[k\] + B_i\[k\]^T P_i\[k+1\] B_j\[k\] and F\[k\]_i = B_i\[k\]^T P_i\[k+1\] A\[k\].
//! faer's LU does not report singularity, so [`factor_and_invert`] checks the pivots of U, forms
//! K^{-1} from the LU factors and rejects the stage when the reciprocal 1-norm condition number
//! 1 / (||K||_1 ||K^{-1}||_1) is too small. K is only M x M (M = sum m_i, 8 in the paper) while F has
//! n + 1 columns, so applying the explicit inverse (one M x M x (n+1) product) is cheaper than
//! M-column triangular solves, and ||K^{-1}||_1 is computed (up to the rounding of the inverse)
//! instead of estimated.

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{MatMut, MatRef, Par};

/// Conditioning of one factored stage system.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StageConditioning {
    /// Smallest |U_jj| divided by the largest |U_jj| (0 for an exactly singular system).
    pub pivot_ratio: f64,
    /// 1 / (||K||_1 ||K^{-1}||_1), with K^{-1} the inverse computed from the LU factors (exact up to
    /// the rounding of that inverse; 0 when a pivot was zero or not finite).
    pub rcond: f64,
}

/// The pieces of a stage's conditioning: enough to form the pivot ratio and rcond of a
/// block-diagonal system from those of its blocks (see [`crate::decouple`]).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct StageNorms {
    /// Smallest |U_jj|.
    pub pivot_min: f64,
    /// Largest |U_jj|.
    pub pivot_max: f64,
    /// ||K||_1.
    pub norm: f64,
    /// ||K^{-1}||_1 of the computed inverse.
    pub inv_norm: f64,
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
    /// Minimum accepted reciprocal 1-norm condition number.
    pub rcond: f64,
}

/// Memory needed by [`factor_and_invert`] for a `dim x dim` system.
pub fn stage_scratch(dim: usize, par: Par) -> StackReq {
    factor::lu_in_place_scratch::<usize, f64>(dim, dim, par, Default::default())
}

fn one_norm(k: MatRef<'_, f64>) -> f64 {
    largest_column(k).0
}

/// The largest column 1-norm of `k` (NaN propagates) and the first column that attains it.
pub(crate) fn largest_column(k: MatRef<'_, f64>) -> (f64, usize) {
    let (mut best, mut jbest) = (0.0f64, 0);
    for j in 0..k.ncols() {
        let mut s = 0.0;
        for i in 0..k.nrows() {
            s += k[(i, j)].abs();
        }
        // NaN must propagate: max() would drop it.
        if s > best || s.is_nan() {
            best = s;
            jbest = j;
        }
    }
    (best, jbest)
}

pub(crate) fn players_of(v: &[f64], offsets: &[usize], dims: &[usize]) -> Vec<usize> {
    let vmax = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut out = Vec::new();
    for (i, (&off, &m)) in offsets.iter().zip(dims).enumerate() {
        if v[off..off + m].iter().any(|x| x.abs() >= 1e-3 * vmax) {
            out.push(i);
        }
    }
    out
}

/// Factors the stage matrix `k` in place with faer's partial-pivot LU (P K = L U, faer's packed
/// form), certifies it and writes K^{-1} into `inv`.
///
/// `offsets`/`dims` give each player's block of columns so that a failure can name the players
/// whose inputs span the (near) null space. `inv` must be `dim x dim`; on failure its contents are
/// unspecified. Also returns the pivot extremes and both 1-norms ([`StageNorms`]).
pub fn factor_and_invert(
    mut k: MatMut<'_, f64>,
    mut inv: MatMut<'_, f64>,
    perm: &mut [usize],
    perm_inv: &mut [usize],
    offsets: &[usize],
    dims: &[usize],
    tol: StageTolerances,
    par: Par,
    stack: &mut MemStack,
) -> Result<(StageConditioning, StageNorms), StageFailure> {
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
    invert_from_lu(k.rb(), perm_inv, inv.rb_mut());
    let (inv_norm1, jbest) = largest_column(inv.rb());
    let rcond = if inv_norm1 > 0.0 && norm1 > 0.0 {
        1.0 / (norm1 * inv_norm1)
    } else {
        0.0
    };
    let conditioning = StageConditioning { pivot_ratio, rcond };
    if rcond.is_nan() || rcond <= tol.rcond {
        // K (K^{-1} e_j) = e_j: the column of K^{-1} with the largest 1-norm is the direction K
        // shrinks most, i.e. the near null vector.
        let xv: Vec<f64> = inv.rb().col(jbest).iter().copied().collect();
        let mut players = players_of(&xv, offsets, dims);
        if players.is_empty() {
            players = (0..offsets.len()).collect();
        }
        return Err(StageFailure {
            conditioning,
            players,
        });
    }
    let norms = StageNorms {
        pivot_min: pmin,
        pivot_max: pmax,
        norm: norm1,
        inv_norm: inv_norm1,
    };
    Ok((conditioning, norms))
}

/// K^{-1} from the packed factors K\[perm, :\] = L U: X = U^{-1} L^{-1} Pi with Pi e_j =
/// e_{perm_inv\[j\]}. All columns of X advance together (for each pivot c, every column gets its
/// update), so the updates of different columns are independent and no division sits on a
/// dependency chain (the reciprocal pivots are formed once).
fn invert_from_lu(lu: MatRef<'_, f64>, perm_inv: &[usize], mut inv: MatMut<'_, f64>) {
    let dim = lu.nrows();
    inv.fill(0.0);
    for j in 0..dim {
        inv[(perm_inv[j], j)] = 1.0;
    }
    match (lu.try_as_col_major(), inv.rb_mut().try_as_col_major_mut()) {
        (Some(lu), Some(mut x)) => {
            // Unit lower triangular L: X[c+1.., :] -= L[c+1.., c] X[c, :].
            for c in 0..dim {
                let l = &lu.col(c).as_slice()[c + 1..];
                for j in 0..dim {
                    let xj = x.rb_mut().col_mut(j).as_slice_mut();
                    let xc = xj[c];
                    if xc != 0.0 {
                        for (xr, lr) in xj[c + 1..].iter_mut().zip(l) {
                            *xr -= lr * xc;
                        }
                    }
                }
            }
            // Upper triangular U: X[c, :] /= U[c, c]; X[..c, :] -= U[..c, c] X[c, :].
            for c in (0..dim).rev() {
                let ucol = lu.col(c).as_slice();
                let d = 1.0 / ucol[c];
                let u = &ucol[..c];
                for j in 0..dim {
                    let xj = x.rb_mut().col_mut(j).as_slice_mut();
                    let xc = xj[c] * d;
                    xj[c] = xc;
                    for (xr, ur) in xj[..c].iter_mut().zip(u) {
                        *xr -= ur * xc;
                    }
                }
            }
        }
        _ => {
            for c in 0..dim {
                for j in 0..dim {
                    let xc = inv[(c, j)];
                    for r in c + 1..dim {
                        inv[(r, j)] -= lu[(r, c)] * xc;
                    }
                }
            }
            for c in (0..dim).rev() {
                let d = 1.0 / lu[(c, c)];
                for j in 0..dim {
                    let xc = inv[(c, j)] * d;
                    inv[(c, j)] = xc;
                    for r in 0..c {
                        inv[(r, j)] -= lu[(r, c)] * xc;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use faer::dyn_stack::MemBuffer;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const TOL: StageTolerances = StageTolerances {
        pivot: 1e-14,
        rcond: 1e-12,
    };

    fn random(rng: &mut ChaCha8Rng, dim: usize) -> Mat<f64> {
        // Diagonally weighted so that every draw is comfortably invertible.
        Mat::from_fn(dim, dim, |i, j| {
            rng.random_range(-1.0..1.0) + if i == j { 2.0 } else { 0.0 }
        })
    }

    /// Factors and inverts `k` (given as a view, so a transposed view takes the strided path).
    fn invert(k: MatMut<'_, f64>, dims: &[usize]) -> (Mat<f64>, StageConditioning) {
        let dim = k.nrows();
        let mut inv = Mat::zeros(dim, dim);
        let (mut perm, mut perm_inv) = (vec![0; dim], vec![0; dim]);
        let offsets: Vec<usize> = dims
            .iter()
            .scan(0, |acc, &d| {
                let o = *acc;
                *acc += d;
                Some(o)
            })
            .collect();
        let mut mem = MemBuffer::new(stage_scratch(dim, Par::Seq));
        let cond = factor_and_invert(
            k,
            inv.as_mut(),
            &mut perm,
            &mut perm_inv,
            &offsets,
            dims,
            TOL,
            Par::Seq,
            MemStack::new(&mut mem),
        )
        .expect("invertible")
        .0;
        (inv, cond)
    }

    #[test]
    fn inverse_times_matrix_is_the_identity() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for dim in 1..=12 {
            for _ in 0..20 {
                let k = random(&mut rng, dim);
                let (inv, cond) = invert(k.clone().as_mut(), &[dim]);
                let prod = &k * &inv;
                let mut worst = 0.0f64;
                for j in 0..dim {
                    for i in 0..dim {
                        let e = if i == j { 1.0 } else { 0.0 };
                        worst = worst.max((prod[(i, j)] - e).abs());
                    }
                }
                assert!(worst < 1e-12, "dim {dim}: |K K^-1 - I| = {worst:e}");
                // rcond is 1 / (||K||_1 ||K^{-1}||_1) of this very inverse.
                let expect = 1.0 / (one_norm(k.as_ref()) * one_norm(inv.as_ref()));
                assert_eq!(cond.rcond, expect);
                assert!(cond.pivot_ratio > 0.0 && cond.pivot_ratio <= 1.0);
            }
        }
    }

    #[test]
    fn strided_views_take_the_indexed_path_with_the_same_result() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for dim in [1, 2, 5, 8, 11] {
            let k = random(&mut rng, dim);
            // Row-major storage of K, seen through a transposed (row-stride != 1) view.
            let mut kt = k.transpose().to_owned();
            let (inv, _) = invert(kt.as_mut().transpose_mut(), &[dim]);
            let prod = &k * &inv;
            for j in 0..dim {
                for i in 0..dim {
                    let e = if i == j { 1.0 } else { 0.0 };
                    assert!((prod[(i, j)] - e).abs() < 1e-12, "dim {dim} ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn ill_conditioned_block_names_its_players() {
        // K = blockdiag(2, [[1, 1], [1, 1 + 1e-13]]), one input per player: the pivots pass
        // (ratio 5e-14 > 1e-14) but rcond ~ 2.5e-14 fails, and the near null vector (0, 1, -1)
        // involves players 1 and 2 only.
        let mut k = Mat::<f64>::zeros(3, 3);
        k[(0, 0)] = 2.0;
        k[(1, 1)] = 1.0;
        k[(1, 2)] = 1.0;
        k[(2, 1)] = 1.0;
        k[(2, 2)] = 1.0 + 1e-13;
        let mut inv = Mat::zeros(3, 3);
        let (mut perm, mut perm_inv) = (vec![0; 3], vec![0; 3]);
        let mut mem = MemBuffer::new(stage_scratch(3, Par::Seq));
        let f = factor_and_invert(
            k.as_mut(),
            inv.as_mut(),
            &mut perm,
            &mut perm_inv,
            &[0, 1, 2],
            &[1, 1, 1],
            TOL,
            Par::Seq,
            MemStack::new(&mut mem),
        )
        .unwrap_err();
        assert!(
            f.conditioning.pivot_ratio > TOL.pivot,
            "{:?}",
            f.conditioning
        );
        assert!(f.conditioning.rcond > 0.0 && f.conditioning.rcond <= TOL.rcond);
        assert_eq!(f.players, vec![1, 2]);
    }
}
