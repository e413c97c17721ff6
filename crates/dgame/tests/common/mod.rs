//! Shared helpers of the dgame integration tests: seeded random games and an independent
//! whole-horizon solve of the first-order conditions.
#![allow(dead_code)]

use dgame::{Game, GameSpec, StageData};
use faer::linalg::solvers::Solve;
use faer::{Col, Mat};
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn uniform(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
}

/// Symmetric positive semidefinite (rank `rank`) plus `shift * I`.
pub fn spd(rng: &mut ChaCha8Rng, n: usize, shift: f64) -> Mat<f64> {
    let l = uniform(rng, n, n);
    let mut m = &l * l.transpose() * (1.0 / n as f64);
    for i in 0..n {
        m[(i, i)] += shift;
    }
    // Exact symmetry (the product is symmetric up to rounding).
    Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// A with spectral radius around `rho` (random, scaled by 1/sqrt(n)).
pub fn dynamics(rng: &mut ChaCha8Rng, n: usize, rho: f64) -> Mat<f64> {
    uniform(rng, n, n) * (rho * (3.0 / n as f64).sqrt())
}

pub struct RandomGame {
    pub spec: GameSpec,
    pub x0: Vec<f64>,
}

/// Per-stage vectors (a drift or a reference).
pub type Vectors = StageData<Col<f64>>;

/// Drift c (time-varying when `tv`) and references r_i for every player but the second (so that
/// games mix players with and without references); none when not `affine`.
pub fn affine_terms(
    g: &mut ChaCha8Rng,
    n: usize,
    np: usize,
    horizon: usize,
    tv: bool,
    affine: bool,
) -> (Option<Vectors>, Vec<Option<Vectors>>) {
    if !affine {
        return (None, Vec::new());
    }
    let c = if tv {
        StageData::Varying(
            (0..horizon)
                .map(|_| Col::from_fn(n, |_| g.random_range(-0.5..0.5)))
                .collect(),
        )
    } else {
        StageData::Invariant(Col::from_fn(n, |_| g.random_range(-0.5..0.5)))
    };
    let refs = (0..np)
        .map(|i| {
            (i != 1).then(|| {
                StageData::Varying(
                    (0..=horizon)
                        .map(|_| Col::from_fn(n, |_| g.random_range(-1.0..1.0)))
                        .collect(),
                )
            })
        })
        .collect();
    (Some(c), refs)
}

/// A random game. `tv`: time-varying A, B, Q, R, c. `affine`: drift and references.
pub fn random_game(
    seed: u64,
    n: usize,
    m: &[usize],
    horizon: usize,
    tv: bool,
    affine: bool,
) -> RandomGame {
    let mut g = rng(seed);
    let np = m.len();
    let stage_mat = |g: &mut ChaCha8Rng, f: &dyn Fn(&mut ChaCha8Rng) -> Mat<f64>| {
        if tv {
            StageData::Varying((0..horizon).map(|_| f(g)).collect())
        } else {
            StageData::Invariant(f(g))
        }
    };
    let a = stage_mat(&mut g, &|g| dynamics(g, n, 0.9));
    let b = m
        .iter()
        .map(|&mi| stage_mat(&mut g, &|g| uniform(g, n, mi)))
        .collect();
    let q = (0..np)
        .map(|_| stage_mat(&mut g, &|g| spd(g, n, 0.1)))
        .collect();
    let s = (0..np).map(|_| spd(&mut g, n, 0.1)).collect();
    let r = (0..np)
        .map(|i| {
            (0..np)
                .map(|j| {
                    if i == j {
                        Some(stage_mat(&mut g, &|g| spd(g, m[j], 0.5)))
                    } else if (i + j) % 2 == 0 {
                        None
                    } else {
                        Some(stage_mat(&mut g, &|g| spd(g, m[j], 0.0)))
                    }
                })
                .collect()
        })
        .collect();
    let (c, references) = affine_terms(&mut g, n, np, horizon, tv, affine);
    let x0 = (0..n).map(|_| g.random_range(-1.0..1.0)).collect();
    RandomGame {
        spec: GameSpec {
            horizon,
            a,
            b,
            c,
            q,
            s,
            r,
            references,
        },
        x0,
    }
}

/// A planted game: `blocks[b] = (states, inputs per player)`. Block data are random and dense
/// (so each block is irreducible); a player with 0 inputs in a block has zero B columns there.
/// `r_cross` fills R_ij (i != j) densely across blocks (it must not matter to the equilibrium).
pub struct Planted {
    pub spec: GameSpec,
    pub x0: Vec<f64>,
    /// The blocks' (states, stacked inputs) in the permuted numbering, in block order.
    pub groups: Vec<(Vec<usize>, Vec<usize>)>,
}

pub struct Opts {
    pub tv: bool,
    pub affine: bool,
    /// Scale of each block's R_ii (1 by default).
    pub r_scale: Vec<f64>,
    /// R_ij (i != j) block diagonal like R_jj (so the feedback recursion decouples too) instead of
    /// dense across blocks (false by default).
    pub cross_in_blocks: bool,
}

impl Opts {
    /// R_ii unscaled in every block.
    pub fn new(tv: bool, affine: bool) -> Self {
        Self {
            tv,
            affine,
            r_scale: Vec::new(),
            cross_in_blocks: false,
        }
    }
}

pub fn planted(seed: u64, blocks: &[(usize, Vec<usize>)], horizon: usize, o: &Opts) -> Planted {
    let mut g = rng(seed);
    let np = blocks[0].1.len();
    let n: usize = blocks.iter().map(|b| b.0).sum();
    let m: Vec<usize> = (0..np)
        .map(|i| blocks.iter().map(|b| b.1[i]).sum())
        .collect();
    // Permutations: state s of the block layout goes to sp[s]; player i's input l to ip[i][l].
    let mut sp: Vec<usize> = (0..n).collect();
    sp.shuffle(&mut g);
    let ip: Vec<Vec<usize>> = m
        .iter()
        .map(|&mi| {
            let mut p: Vec<usize> = (0..mi).collect();
            p.shuffle(&mut g);
            p
        })
        .collect();
    let stages = if o.tv { horizon } else { 1 };
    let mut a = vec![Mat::<f64>::zeros(n, n); stages];
    let mut b: Vec<Vec<Mat<f64>>> = m
        .iter()
        .map(|&mi| vec![Mat::zeros(n, mi); stages])
        .collect();
    let mut q: Vec<Vec<Mat<f64>>> = (0..np).map(|_| vec![Mat::zeros(n, n); stages]).collect();
    let mut s: Vec<Mat<f64>> = (0..np).map(|_| Mat::zeros(n, n)).collect();
    let mut r: Vec<Vec<Mat<f64>>> = m
        .iter()
        .map(|&mi| vec![Mat::zeros(mi, mi); stages])
        .collect();
    let (mut s0, mut u0) = (0, vec![0usize; np]);
    let mut groups = Vec::new();
    // Player j's input columns in each block.
    let mut cols: Vec<Vec<Vec<usize>>> = Vec::new();
    for (bi, (nb, mb)) in blocks.iter().enumerate() {
        cols.push(
            (0..np)
                .map(|j| (0..mb[j]).map(|l| ip[j][u0[j] + l]).collect())
                .collect(),
        );
        let st: Vec<usize> = (s0..s0 + nb).map(|x| sp[x]).collect();
        let scale = o.r_scale.get(bi).copied().unwrap_or(1.0);
        for k in 0..stages {
            let ab = dynamics(&mut g, *nb, 0.9);
            for (r2, &sr) in st.iter().enumerate() {
                for (c2, &sc) in st.iter().enumerate() {
                    a[k][(sr, sc)] = ab[(r2, c2)];
                }
            }
            for i in 0..np {
                let qb = spd(&mut g, *nb, 0.1);
                for (r2, &sr) in st.iter().enumerate() {
                    for (c2, &sc) in st.iter().enumerate() {
                        q[i][k][(sr, sc)] = qb[(r2, c2)];
                    }
                }
                let bb = uniform(&mut g, *nb, mb[i]);
                let rb = spd(&mut g, mb[i], 0.5);
                for l in 0..mb[i] {
                    let col = ip[i][u0[i] + l];
                    for (r2, &sr) in st.iter().enumerate() {
                        b[i][k][(sr, col)] = bb[(r2, l)];
                    }
                    for l2 in 0..mb[i] {
                        r[i][k][(col, ip[i][u0[i] + l2])] = scale * rb[(l, l2)];
                    }
                }
            }
        }
        for si in s.iter_mut() {
            let sb = spd(&mut g, *nb, 0.1);
            for (r2, &sr) in st.iter().enumerate() {
                for (c2, &sc) in st.iter().enumerate() {
                    si[(sr, sc)] = sb[(r2, c2)];
                }
            }
        }
        let mut offs = 0;
        let mut inputs = Vec::new();
        for i in 0..np {
            inputs.extend((0..mb[i]).map(|l| offs + ip[i][u0[i] + l]));
            offs += m[i];
            u0[i] += mb[i];
        }
        let mut st = st;
        st.sort_unstable();
        inputs.sort_unstable();
        groups.push((st, inputs));
        s0 += nb;
    }
    let wrap = |v: Vec<Mat<f64>>| {
        if o.tv {
            StageData::Varying(v)
        } else {
            StageData::Invariant(v.into_iter().next().unwrap())
        }
    };
    let rr = (0..np)
        .map(|i| {
            (0..np)
                .map(|j| {
                    if i == j {
                        Some(wrap(r[i].clone()))
                    } else if o.cross_in_blocks {
                        let mut rij = Mat::<f64>::zeros(m[j], m[j]);
                        for cb in &cols {
                            let blk = spd(&mut g, cb[j].len(), 0.0);
                            for (a, &ca) in cb[j].iter().enumerate() {
                                for (b2, &cb2) in cb[j].iter().enumerate() {
                                    rij[(ca, cb2)] = blk[(a, b2)];
                                }
                            }
                        }
                        Some(StageData::Invariant(rij))
                    } else {
                        // Dense across blocks: R_ij (i != j) only changes the cost values.
                        Some(StageData::Invariant(spd(&mut g, m[j], 0.0)))
                    }
                })
                .collect()
        })
        .collect();
    let (c, references) = affine_terms(&mut g, n, np, horizon, o.tv, o.affine);
    let x0 = (0..n).map(|_| g.random_range(-1.0..1.0)).collect();
    Planted {
        spec: GameSpec {
            horizon,
            a: wrap(a),
            b: b.into_iter().map(wrap).collect(),
            c,
            q: q.into_iter().map(wrap).collect(),
            s,
            r: rr,
            references,
        },
        x0,
        groups,
    }
}

/// Whole-horizon solve of every player's first-order conditions as one dense linear system
/// (unknowns u[0..N-1], x[1..N], lambda_i[1..N]), independent of the recursion:
///   x[k+1] - A x[k] - B u[k] = c[k]
///   R_ii u_i[k] + B_i^T lambda_i[k+1] = 0
///   lambda_i[k] - Q_i x[k] - A^T lambda_i[k+1] = -Q_i r_i[k]   (k = 1..N-1)
///   lambda_i[N] - S_i x[N] = -S_i r_i[N]
/// Returns (u as M x N, x as n x (N+1)).
pub fn kkt_solve(game: &Game, x0: &[f64]) -> (Mat<f64>, Mat<f64>) {
    let n = game.state_dim();
    let np = game.players();
    let nh = game.horizon();
    let mt = game.total_inputs();
    let nu = nh * mt;
    let nx = nh * n;
    let dim = nu + nx + np * nh * n;
    let ui = |k: usize| k * mt; // u[k]
    let xi = |k: usize| nu + (k - 1) * n; // x[k], k >= 1
    let li = |i: usize, k: usize| nu + nx + (i * nh + (k - 1)) * n; // lambda_i[k], k >= 1
    let mut kk = Mat::<f64>::zeros(dim, dim);
    let mut rhs = Mat::<f64>::zeros(dim, 1);
    let mut row = 0;
    // Dynamics.
    for k in 0..nh {
        let a = game.a(k);
        let b = game.b(k);
        for r in 0..n {
            kk[(row + r, xi(k + 1) + r)] = 1.0;
            for c in 0..mt {
                kk[(row + r, ui(k) + c)] = -b[(r, c)];
            }
            let mut v = game.c(k).map_or(0.0, |c| c[r]);
            if k == 0 {
                for c in 0..n {
                    v += a[(r, c)] * x0[c];
                }
            } else {
                for c in 0..n {
                    kk[(row + r, xi(k) + c)] = -a[(r, c)];
                }
            }
            rhs[(row + r, 0)] = v;
        }
        row += n;
    }
    for i in 0..np {
        let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
        // Stationarity.
        for k in 0..nh {
            let rii = game.r(i, i, k).unwrap();
            let bi = game.b_i(i, k);
            for r in 0..mi {
                for c in 0..mi {
                    kk[(row + r, ui(k) + off + c)] = rii[(r, c)];
                }
                for c in 0..n {
                    kk[(row + r, li(i, k + 1) + c)] = bi[(c, r)];
                }
            }
            row += mi;
        }
        // Costate.
        for k in 1..=nh {
            let w = if k < nh { game.q(i, k) } else { game.s(i) };
            let rk = game.reference(i).col(k);
            for r in 0..n {
                kk[(row + r, li(i, k) + r)] += 1.0;
                let mut v = 0.0;
                for c in 0..n {
                    kk[(row + r, xi(k) + c)] -= w[(r, c)];
                    v -= w[(r, c)] * rk[c];
                }
                if k < nh {
                    let a = game.a(k);
                    for c in 0..n {
                        kk[(row + r, li(i, k + 1) + c)] -= a[(c, r)];
                    }
                }
                rhs[(row + r, 0)] = v;
            }
            row += n;
        }
    }
    assert_eq!(row, dim);
    let sol = kk.partial_piv_lu().solve(&rhs);
    let u = Mat::from_fn(mt, nh, |r, k| sol[(ui(k) + r, 0)]);
    let x = Mat::from_fn(
        n,
        nh + 1,
        |r, k| if k == 0 { x0[r] } else { sol[(xi(k) + r, 0)] },
    );
    (u, x)
}

/// max |a - b| / max(1, max |b|).
pub fn rel_err(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut d = 0.0f64;
    let mut s = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            d = d.max((a[(i, j)] - b[(i, j)]).abs());
            s = s.max(b[(i, j)].abs());
        }
    }
    d / s.max(1.0)
}
