//! Tests of the time-varying finite-horizon LQR (`rollnash_baselines::tvlqr`): against an
//! independent nalgebra Riccati recursion, against the whole-horizon KKT system, the long-horizon
//! limit (the DARE gain of `Lqr::design`), and every input error.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::{Col, Mat, MatRef};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_baselines::{Lqr, MatrixName, StageVectors, Stages, TvLqr, TvLqrError, TvLqrProblem};
use rollnash_linalg::{to_faer, to_nalgebra};

/// A random time-varying problem, kept in nalgebra (the reference computations) and in faer (the
/// solver's input).
struct Data {
    n: usize,
    m: usize,
    nh: usize,
    a: Vec<DMatrix<f64>>,
    b: Vec<DMatrix<f64>>,
    q: Vec<DMatrix<f64>>,
    r: Vec<DMatrix<f64>>,
    s: DMatrix<f64>,
    c: Vec<DVector<f64>>,
    refs: Vec<DVector<f64>>,
    x0: DVector<f64>,
}

/// The faer copies of a [`Data`] (drift and references as n x N and n x (N + 1) matrices).
struct FaerData {
    a: Vec<Mat<f64>>,
    b: Vec<Mat<f64>>,
    q: Vec<Mat<f64>>,
    r: Vec<Mat<f64>>,
    s: Mat<f64>,
    c: Mat<f64>,
    refs: Mat<f64>,
}

impl FaerData {
    fn of(d: &Data) -> Self {
        let cols = |v: &[DVector<f64>]| Mat::from_fn(d.n, v.len(), |i, k| v[k][i]);
        Self {
            a: d.a.iter().map(to_faer).collect(),
            b: d.b.iter().map(to_faer).collect(),
            q: d.q.iter().map(to_faer).collect(),
            r: d.r.iter().map(to_faer).collect(),
            s: to_faer(&d.s),
            c: cols(&d.c),
            refs: cols(&d.refs),
        }
    }

    fn problem(&self, drift: bool, reference: bool) -> TvLqrProblem<'_, Mat<f64>> {
        let mut p = TvLqrProblem::new(
            Stages::Varying(&self.a),
            Stages::Varying(&self.b),
            Stages::Varying(&self.q),
            Stages::Varying(&self.r),
            &self.s,
        );
        if drift {
            p = p.with_drift(StageVectors::Varying(self.c.as_ref()));
        }
        if reference {
            p = p.with_reference(StageVectors::Varying(self.refs.as_ref()));
        }
        p
    }
}

fn gaussish(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| {
        (0..3).map(|_| rng.random_range(-1.0..1.0)).sum::<f64>()
    })
}

fn spd(rng: &mut ChaCha8Rng, n: usize, shift: f64) -> DMatrix<f64> {
    let g = gaussish(rng, n, n);
    let m = g.transpose() * &g * 0.2 + DMatrix::identity(n, n) * shift;
    0.5 * (&m + m.transpose())
}

/// Random data whose A[k] have spectral radius about 1. (With 1.2 / sqrt(n) instead of 1 / sqrt(n),
/// n = 9 and N = 40, the crate and the independent recursion below differ by 5e-9 at stage 0: the
/// random time-varying closed loops amplify rounding by about 1.5 per stage, in both. With this
/// scale they agree to 1e-14.)
fn random_data(seed: u64, n: usize, m: usize, nh: usize) -> Data {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scale = 1.0 / (n as f64).sqrt();
    Data {
        n,
        m,
        nh,
        a: (0..nh).map(|_| gaussish(&mut rng, n, n) * scale).collect(),
        b: (0..nh).map(|_| gaussish(&mut rng, n, m) * 0.5).collect(),
        q: (0..nh).map(|_| spd(&mut rng, n, 0.1)).collect(),
        r: (0..nh).map(|_| spd(&mut rng, m, 0.3)).collect(),
        s: spd(&mut rng, n, 0.5),
        c: (0..nh)
            .map(|_| DVector::from_fn(n, |_, _| rng.random_range(-0.5..0.5)))
            .collect(),
        refs: (0..=nh)
            .map(|_| DVector::from_fn(n, |_, _| rng.random_range(-2.0..2.0)))
            .collect(),
        x0: DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0)),
    }
}

/// The textbook recursion, written independently of the crate (explicit inverse of G, the
/// `A^T P A - A^T P B G^{-1} B^T P A` form of P and the `A^T (P c + p) - A^T P B kff` form of p):
/// returns (K[k], kff[k]) for k = 0..N-1 and (P[k], p[k]) for k = 0..N.
#[allow(clippy::type_complexity)]
fn reference_recursion(
    d: &Data,
    drift: bool,
    reference: bool,
) -> (
    Vec<DMatrix<f64>>,
    Vec<DVector<f64>>,
    Vec<DMatrix<f64>>,
    Vec<DVector<f64>>,
) {
    let zero = DVector::zeros(d.n);
    let c = |k: usize| if drift { d.c[k].clone() } else { zero.clone() };
    let r = |k: usize| {
        if reference {
            d.refs[k].clone()
        } else {
            zero.clone()
        }
    };
    let mut ks = vec![DMatrix::zeros(d.m, d.n); d.nh];
    let mut kffs = vec![DVector::zeros(d.m); d.nh];
    let mut ps = vec![DMatrix::zeros(d.n, d.n); d.nh + 1];
    let mut pls = vec![DVector::zeros(d.n); d.nh + 1];
    ps[d.nh] = d.s.clone();
    pls[d.nh] = -(&d.s * r(d.nh));
    for k in (0..d.nh).rev() {
        let (a, b, q, rr) = (&d.a[k], &d.b[k], &d.q[k], &d.r[k]);
        let (p, pl) = (ps[k + 1].clone(), pls[k + 1].clone());
        let (p, pl) = (&p, &pl);
        let g = rr + b.transpose() * p * b;
        let g_inv = g.try_inverse().expect("G invertible");
        let bpa = b.transpose() * p * a;
        let w = p * c(k) + pl;
        ks[k] = &g_inv * &bpa;
        kffs[k] = &g_inv * (b.transpose() * &w);
        ps[k] = q + a.transpose() * p * a - bpa.transpose() * &g_inv * &bpa;
        pls[k] = a.transpose() * &w - a.transpose() * p * b * &kffs[k] - q * r(k);
    }
    (ks, kffs, ps, pls)
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(f64::MIN_POSITIVE)
}

fn col(v: faer::ColRef<'_, f64>) -> DVector<f64> {
    DVector::from_fn(v.nrows(), |i, _| v[i])
}

fn solve(d: &FaerData, n: usize, m: usize, nh: usize, drift: bool, refs: bool) -> TvLqr {
    let mut lqr = TvLqr::new(n, m, nh).unwrap();
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
    lqr.solve(&d.problem(drift, refs), MemStack::new(&mut mem))
        .unwrap();
    lqr
}

#[test]
fn matches_an_independent_riccati_recursion() {
    for (seed, n, m, nh) in [(1, 4, 2, 12), (2, 6, 3, 25), (3, 1, 1, 5), (4, 9, 4, 40)] {
        let d = random_data(seed, n, m, nh);
        let fd = FaerData::of(&d);
        for (drift, refs) in [(true, true), (false, false), (true, false), (false, true)] {
            let lqr = solve(&fd, n, m, nh, drift, refs);
            let (ks, kffs, ps, pls) = reference_recursion(&d, drift, refs);
            for k in 0..nh {
                let kk = to_nalgebra(lqr.gain(k).unwrap());
                let e = rel(&kk, &ks[k]);
                assert!(e < 1e-10, "seed {seed} stage {k}: K relative error {e:e}");
                let ff = col(lqr.feedforward(k).unwrap());
                if drift || refs {
                    let e = (&ff - &kffs[k]).norm() / kffs[k].norm();
                    assert!(e < 1e-10, "seed {seed} stage {k}: kff relative error {e:e}");
                } else {
                    assert_eq!(ff.norm(), 0.0, "no drift, no reference: kff = 0");
                }
            }
            for k in 0..=nh {
                let ctg = lqr.cost_to_go(k).unwrap();
                let e = rel(&to_nalgebra(ctg.quadratic), &ps[k]);
                assert!(e < 1e-10, "seed {seed} stage {k}: P relative error {e:e}");
                let pl = col(ctg.linear);
                let e = (&pl - &pls[k]).norm() / pls[k].norm().max(1.0);
                assert!(e < 1e-10, "seed {seed} stage {k}: p relative error {e:e}");
                // P[k] is exactly symmetric (symmetrized every stage).
                let p = ctg.quadratic;
                for j in 0..n {
                    for i in 0..n {
                        assert_eq!(p[(i, j)], p[(j, i)]);
                    }
                }
            }
        }
    }
}

/// The cost J of the module docs along a trajectory (x[0..=N], u[0..N]).
fn cost(d: &Data, xs: &[DVector<f64>], us: &[DVector<f64>]) -> f64 {
    let mut j = 0.0;
    for k in 0..d.nh {
        let e = &xs[k] - &d.refs[k];
        j +=
            (e.transpose() * &d.q[k] * &e)[(0, 0)] + (us[k].transpose() * &d.r[k] * &us[k])[(0, 0)];
    }
    let e = &xs[d.nh] - &d.refs[d.nh];
    j + (e.transpose() * &d.s * &e)[(0, 0)]
}

/// The whole-horizon problem as one KKT system: unknowns z = [u[0..N-1]; x[1..N]] and multipliers
/// of the dynamics, solved with nalgebra's LU. Returns the optimal inputs and states.
fn kkt_solution(d: &Data) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let (n, m, nh) = (d.n, d.m, d.nh);
    let nu = nh * m;
    let nz = nu + nh * n;
    let dim = nz + nh * n;
    let ui = |k: usize| k * m; // u[k], k = 0..N-1
    let xi = |k: usize| nu + (k - 1) * n; // x[k], k = 1..N
    let li = |k: usize| nz + k * n; // multiplier of x[k+1] = A x[k] + B u[k] + c[k]
    let mut kkt = DMatrix::<f64>::zeros(dim, dim);
    let mut rhs = DVector::<f64>::zeros(dim);
    // Stationarity of z^T W z + 2 f^T z + 2 lambda^T (E z - e): W z + E^T lambda = -f.
    for k in 0..nh {
        kkt.view_mut((ui(k), ui(k)), (m, m)).copy_from(&d.r[k]);
    }
    for k in 1..=nh {
        let (w, r) = if k < nh {
            (&d.q[k], &d.refs[k])
        } else {
            (&d.s, &d.refs[nh])
        };
        kkt.view_mut((xi(k), xi(k)), (n, n)).copy_from(w);
        rhs.rows_mut(xi(k), n).copy_from(&(w * r));
    }
    // E z = e: x[k+1] - A[k] x[k] - B[k] u[k] = c[k] (+ A[0] x[0] for k = 0).
    let put = |kkt: &mut DMatrix<f64>, row: usize, col: usize, blk: &DMatrix<f64>| {
        kkt.view_mut((row, col), blk.shape()).copy_from(blk);
        kkt.view_mut((col, row), (blk.ncols(), blk.nrows()))
            .copy_from(&blk.transpose());
    };
    for k in 0..nh {
        put(&mut kkt, li(k), xi(k + 1), &DMatrix::identity(n, n));
        put(&mut kkt, li(k), ui(k), &(-&d.b[k]));
        if k > 0 {
            put(&mut kkt, li(k), xi(k), &(-&d.a[k]));
        }
        let mut e = d.c[k].clone();
        if k == 0 {
            e += &d.a[0] * &d.x0;
        }
        rhs.rows_mut(li(k), n).copy_from(&e);
    }
    let z = kkt.lu().solve(&rhs).expect("KKT system nonsingular");
    let us = (0..nh).map(|k| z.rows(ui(k), m).into_owned()).collect();
    let mut xs = vec![d.x0.clone()];
    xs.extend((1..=nh).map(|k| z.rows(xi(k), n).into_owned()));
    (us, xs)
}

#[test]
fn rollout_equals_the_whole_horizon_kkt_solution() {
    for (seed, n, m, nh) in [(11, 4, 2, 12), (12, 3, 1, 30), (13, 6, 3, 8)] {
        let d = random_data(seed, n, m, nh);
        let fd = FaerData::of(&d);
        let lqr = solve(&fd, n, m, nh, true, true);
        // Roll the recursion's law out through the true dynamics.
        let mut xs = vec![d.x0.clone()];
        let mut us = Vec::new();
        for k in 0..nh {
            let mut u = vec![0.0; m];
            lqr.input(k, xs[k].as_slice(), &mut u).unwrap();
            let u = DVector::from_vec(u);
            xs.push(&d.a[k] * &xs[k] + &d.b[k] * &u + &d.c[k]);
            us.push(u);
        }
        let (us_kkt, xs_kkt) = kkt_solution(&d);
        let scale = us_kkt.iter().map(|u| u.amax()).fold(1.0, f64::max);
        for k in 0..nh {
            let e = (&us[k] - &us_kkt[k]).amax() / scale;
            assert!(e < 1e-9, "seed {seed}: u[{k}] differs by {e:e} (relative)");
        }
        let (j_roll, j_kkt) = (cost(&d, &xs, &us), cost(&d, &xs_kkt, &us_kkt));
        let j_star = lqr.optimal_cost(d.x0.as_slice()).unwrap();
        assert!(
            ((j_roll - j_kkt) / j_kkt).abs() < 1e-9,
            "{j_roll} vs {j_kkt}"
        );
        assert!(
            ((j_star - j_kkt) / j_kkt).abs() < 1e-9,
            "{j_star} vs {j_kkt}"
        );
        // The cost-to-go at every visited state is the remaining cost of the rollout.
        for k in 0..=nh {
            let ctg = lqr.cost_to_go(k).unwrap();
            let (p, pl) = (to_nalgebra(ctg.quadratic), col(ctg.linear));
            let v = (xs[k].transpose() * &p * &xs[k])[(0, 0)] + 2.0 * pl.dot(&xs[k]) + ctg.constant;
            let mut tail = 0.0;
            for i in k..nh {
                let e = &xs[i] - &d.refs[i];
                tail += (e.transpose() * &d.q[i] * &e)[(0, 0)]
                    + (us[i].transpose() * &d.r[i] * &us[i])[(0, 0)];
            }
            let e = &xs[nh] - &d.refs[nh];
            tail += (e.transpose() * &d.s * &e)[(0, 0)];
            assert!(
                ((v - tail) / tail).abs() < 1e-9,
                "seed {seed} V_{k}: {v} vs {tail}"
            );
        }
        // first_input is input at stage 0.
        let (mut u0, mut u0b) = (vec![0.0; m], vec![0.0; m]);
        lqr.first_input(d.x0.as_slice(), &mut u0).unwrap();
        lqr.input(0, d.x0.as_slice(), &mut u0b).unwrap();
        assert_eq!(u0, u0b);
    }
}

#[test]
fn long_time_invariant_horizon_converges_to_the_dare_gain() {
    // A double integrator (dt = 0.1) and two random systems, one of them open-loop unstable.
    let dt = 0.1;
    let di = (
        DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]),
        DMatrix::from_row_slice(2, 1, &[0.5 * dt * dt, dt]),
        DMatrix::identity(2, 2),
        DMatrix::from_element(1, 1, 0.1),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut systems = vec![di];
    for (n, m, radius) in [(3, 1, 1.2), (5, 2, 0.95)] {
        let a = gaussish(&mut rng, n, n);
        let a = &a * (radius / rollnash_linalg::spectral_radius("A", &a).unwrap());
        let b = gaussish(&mut rng, n, m);
        systems.push((a, b, spd(&mut rng, n, 0.1), spd(&mut rng, m, 0.3)));
    }
    let mut not_asymptotically_stable = 0;
    for (case, (a, b, q, r)) in systems.iter().enumerate() {
        let (n, m) = (a.nrows(), b.ncols());
        let lqr = Lqr::design(a, b, q, r).unwrap();
        if rollnash_linalg::spectral_radius("A", a).unwrap() >= 1.0 - 1e-12 {
            not_asymptotically_stable += 1;
        }
        // The recursion converges like rho(A - B K)^(2N): enough stages for 1e-16, plus margin.
        let rho = lqr.closed_loop_spectral_radius;
        let nh = ((1e-16f64).ln() / (2.0 * rho.ln())).ceil() as usize + 50;
        assert!(nh < 20_000, "case {case}: rho {rho}");
        let (fa, fb, fq, fr) = (to_faer(a), to_faer(b), to_faer(q), to_faer(r));
        let s = Mat::<f64>::zeros(n, n);
        let problem = TvLqrProblem::new(
            Stages::Invariant(&fa),
            Stages::Invariant(&fb),
            Stages::Invariant(&fq),
            Stages::Invariant(&fr),
            &s,
        );
        let mut tv = TvLqr::new(n, m, nh).unwrap();
        let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
        tv.solve(&problem, MemStack::new(&mut mem)).unwrap();
        let k0 = to_nalgebra(tv.gain(0).unwrap());
        let e = (&k0 - &lqr.k).amax() / lqr.k.amax();
        assert!(e < 1e-8, "case {case}: K[0] vs DARE gain {e:e}");
        let p0 = to_nalgebra(tv.cost_to_go(0).unwrap().quadratic);
        let e = (&p0 - &lqr.p).amax() / lqr.p.amax();
        assert!(e < 1e-8, "case {case}: P[0] vs DARE solution {e:e}");
        // No drift, no reference: the feedforward is zero.
        assert!(tv.feedforward(0).unwrap().iter().all(|v| *v == 0.0));
    }
    // The double integrator (spectral radius 1) and the first random system (1.2).
    assert_eq!(not_asymptotically_stable, 2);
}

#[test]
fn invariant_data_equals_the_same_data_per_stage_and_views_work() {
    let d = random_data(31, 4, 2, 10);
    let fd = FaerData::of(&d);
    let (n, m, nh) = (4, 2, 10);
    let c0 = fd.c.col(0).to_owned();
    let r0 = fd.refs.col(0).to_owned();
    let invariant = TvLqrProblem::new(
        Stages::Invariant(&fd.a[0]),
        Stages::Invariant(&fd.b[0]),
        Stages::Invariant(&fd.q[0]),
        Stages::Invariant(&fd.r[0]),
        &fd.s,
    )
    .with_drift(StageVectors::Invariant(c0.as_ref()))
    .with_reference(StageVectors::Invariant(r0.as_ref()));
    let rep = |m: &Mat<f64>| vec![m.clone(); nh];
    let (a, b, q, r) = (rep(&fd.a[0]), rep(&fd.b[0]), rep(&fd.q[0]), rep(&fd.r[0]));
    let cs = Mat::from_fn(n, nh, |i, _| c0[i]);
    let rs = Mat::from_fn(n, nh + 1, |i, _| r0[i]);
    let varying = TvLqrProblem::new(
        Stages::Varying(&a),
        Stages::Varying(&b),
        Stages::Varying(&q),
        Stages::Varying(&r),
        &fd.s,
    )
    .with_drift(StageVectors::Varying(cs.as_ref()))
    .with_reference(StageVectors::Varying(rs.as_ref()));
    // The same data as views (MatRef), e.g. a window over a longer schedule.
    let av: Vec<MatRef<'_, f64>> = a.iter().map(|m| m.as_ref()).collect();
    let bv: Vec<MatRef<'_, f64>> = b.iter().map(|m| m.as_ref()).collect();
    let (qv, rv, sv) = (fd.q[0].as_ref(), fd.r[0].as_ref(), fd.s.as_ref());
    let views = TvLqrProblem::new(
        Stages::Varying(&av),
        Stages::Varying(&bv),
        Stages::Invariant(&qv),
        Stages::Invariant(&rv),
        &sv,
    )
    .with_drift(StageVectors::Varying(cs.as_ref()))
    .with_reference(StageVectors::Varying(rs.as_ref()));
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
    let mut x = TvLqr::new(n, m, nh).unwrap();
    let mut y = TvLqr::new(n, m, nh).unwrap();
    let mut z = TvLqr::new(n, m, nh).unwrap();
    x.solve(&invariant, MemStack::new(&mut mem)).unwrap();
    y.solve(&varying, MemStack::new(&mut mem)).unwrap();
    z.solve(&views, MemStack::new(&mut mem)).unwrap();
    for k in 0..nh {
        assert_eq!(x.gain(k).unwrap(), y.gain(k).unwrap());
        assert_eq!(x.gain(k).unwrap(), z.gain(k).unwrap());
        assert_eq!(x.feedforward(k).unwrap(), y.feedforward(k).unwrap());
        assert_eq!(x.feedforward(k).unwrap(), z.feedforward(k).unwrap());
    }
    assert_eq!(
        x.optimal_cost(d.x0.as_slice()).unwrap(),
        y.optimal_cost(d.x0.as_slice()).unwrap()
    );
}

#[test]
fn a_second_solve_replaces_the_first() {
    let (n, m, nh) = (3, 2, 7);
    let d1 = FaerData::of(&random_data(41, n, m, nh));
    let d2 = FaerData::of(&random_data(42, n, m, nh));
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
    let mut reused = TvLqr::new(n, m, nh).unwrap();
    reused
        .solve(&d1.problem(true, true), MemStack::new(&mut mem))
        .unwrap();
    reused
        .solve(&d2.problem(true, false), MemStack::new(&mut mem))
        .unwrap();
    let fresh = solve(&d2, n, m, nh, true, false);
    for k in 0..nh {
        assert_eq!(reused.gain(k).unwrap(), fresh.gain(k).unwrap());
        assert_eq!(
            reused.feedforward(k).unwrap(),
            fresh.feedforward(k).unwrap()
        );
    }
    for k in 0..=nh {
        let (a, b) = (reused.cost_to_go(k).unwrap(), fresh.cost_to_go(k).unwrap());
        assert_eq!(a.quadratic, b.quadratic);
        assert_eq!(a.linear, b.linear);
        assert_eq!(a.constant, b.constant);
    }
}

// ---------------------------------------------------------------------------------------------
// Errors

const N: usize = 4;
const M: usize = 2;
const NH: usize = 8;

fn err_of(p: &TvLqrProblem<'_, Mat<f64>>) -> TvLqrError {
    let mut lqr = TvLqr::new(N, M, NH).unwrap();
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(N, M));
    let e = lqr.solve(p, MemStack::new(&mut mem)).unwrap_err();
    assert!(!lqr.is_solved());
    assert_eq!(lqr.gain(0).unwrap_err(), TvLqrError::NotSolved);
    e
}

fn diag(n: usize, v: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { v } else { 0.0 })
}

fn name(matrix: &'static str, stage: Option<usize>) -> MatrixName {
    MatrixName { matrix, stage }
}

#[test]
fn wrong_sizes_name_the_matrix_and_the_stage() {
    let d = FaerData::of(&random_data(51, N, M, NH));
    // B[3] with an extra column.
    let mut b = d.b.clone();
    b[3] = Mat::zeros(N, M + 1);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &d.s,
    );
    let e = err_of(&p);
    assert_eq!(
        e,
        TvLqrError::Shape {
            matrix: name("B", Some(3)),
            expected_rows: N,
            expected_cols: M,
            rows: N,
            cols: M + 1
        }
    );
    assert_eq!(e.to_string(), "B[3] is 4x3, expected 4x2");
    // A time-invariant Q of the wrong size.
    let q = Mat::<f64>::identity(N - 1, N - 1);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Invariant(&q),
        Stages::Varying(&d.r),
        &d.s,
    );
    assert_eq!(err_of(&p).to_string(), "Q is 3x3, expected 4x4");
    // R[5] of the wrong size, S of the wrong size.
    let mut r = d.r.clone();
    r[5] = Mat::identity(M + 1, M + 1);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&r),
        &d.s,
    );
    assert_eq!(err_of(&p).to_string(), "R[5] is 3x3, expected 2x2");
    let s = Mat::<f64>::identity(N, N + 1);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &s,
    );
    assert_eq!(err_of(&p).to_string(), "S is 4x5, expected 4x4");
    // Too few stages of A.
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a[..NH - 1]),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &d.s,
    );
    assert_eq!(
        err_of(&p),
        TvLqrError::StageCount {
            matrix: "A",
            expected: NH,
            found: NH - 1
        }
    );
    assert_eq!(
        err_of(&p).to_string(),
        "A is given for 7 stages, expected 8"
    );
    // The reference needs N + 1 columns, the drift N; an invariant drift has length n.
    let short_refs = d.refs.as_ref().subcols(0, NH);
    let p = d
        .problem(false, false)
        .with_reference(StageVectors::Varying(short_refs));
    assert_eq!(
        err_of(&p),
        TvLqrError::StageCount {
            matrix: "r",
            expected: NH + 1,
            found: NH
        }
    );
    let p = d
        .problem(false, false)
        .with_drift(StageVectors::Varying(d.refs.as_ref()));
    assert_eq!(
        err_of(&p),
        TvLqrError::StageCount {
            matrix: "c",
            expected: NH,
            found: NH + 1
        }
    );
    let c = Col::<f64>::zeros(N + 2);
    let p = d
        .problem(false, false)
        .with_drift(StageVectors::Invariant(c.as_ref()));
    assert_eq!(err_of(&p).to_string(), "c is 6x1, expected 4x1");
    let rr = Mat::<f64>::zeros(N - 1, NH + 1);
    let p = d
        .problem(true, false)
        .with_reference(StageVectors::Varying(rr.as_ref()));
    assert_eq!(err_of(&p).to_string(), "r[0] is 3x1, expected 4x1");
}

#[test]
fn non_finite_entries_name_the_matrix_the_stage_and_the_entry() {
    let d = FaerData::of(&random_data(52, N, M, NH));
    let mut q = d.q.clone();
    q[2][(1, 0)] = f64::NAN;
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&q),
        Stages::Varying(&d.r),
        &d.s,
    );
    let e = err_of(&p);
    assert_eq!(
        e,
        TvLqrError::NonFinite {
            matrix: name("Q", Some(2)),
            row: 1,
            col: 0
        }
    );
    assert_eq!(e.to_string(), "Q[2] has a non-finite entry at (1, 0)");
    let mut a = d.a.clone();
    a[7][(3, 2)] = f64::INFINITY;
    let p = TvLqrProblem::new(
        Stages::Varying(&a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &d.s,
    );
    assert_eq!(
        err_of(&p).to_string(),
        "A[7] has a non-finite entry at (3, 2)"
    );
    let mut c = d.c.clone();
    c[(2, 4)] = f64::NAN;
    let p = d
        .problem(false, true)
        .with_drift(StageVectors::Varying(c.as_ref()));
    assert_eq!(
        err_of(&p),
        TvLqrError::NonFinite {
            matrix: name("c", Some(4)),
            row: 2,
            col: 0
        }
    );
    let mut refs = d.refs.clone();
    refs[(0, NH)] = f64::NEG_INFINITY;
    let p = d
        .problem(true, false)
        .with_reference(StageVectors::Varying(refs.as_ref()));
    assert_eq!(
        err_of(&p).to_string(),
        "r[8] has a non-finite entry at (0, 0)"
    );
    let mut s = d.s.clone();
    s[(0, 3)] = f64::NAN;
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &s,
    );
    assert_eq!(err_of(&p).to_string(), "S has a non-finite entry at (0, 3)");
}

#[test]
fn weights_must_be_symmetric_and_r_positive_definite() {
    let d = FaerData::of(&random_data(53, N, M, NH));
    let mut r = d.r.clone();
    r[1][(1, 0)] += 1e-3;
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&r),
        &d.s,
    );
    let e = err_of(&p);
    assert_eq!(
        e,
        TvLqrError::NotSymmetric {
            matrix: name("R", Some(1)),
            row: 1,
            col: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "R[1] is not symmetric: entries (1, 0) and (0, 1) differ"
    );
    let mut s = d.s.clone();
    s[(3, 1)] += 1.0;
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&d.r),
        &s,
    );
    assert_eq!(
        err_of(&p).to_string(),
        "S is not symmetric: entries (3, 1) and (1, 3) differ"
    );
    // A rounding-level asymmetry passes.
    let mut q = d.q.clone();
    q[0][(1, 0)] *= 1.0 + 1e-14;
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&q),
        Stages::Varying(&d.r),
        &d.s,
    );
    let mut lqr = TvLqr::new(N, M, NH).unwrap();
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(N, M));
    lqr.solve(&p, MemStack::new(&mut mem)).unwrap();

    // R[5] indefinite (symmetric), R[6] negative definite: the first failing stage is named.
    let mut r = d.r.clone();
    r[5] = Mat::from_fn(M, M, |i, j| {
        if i != j {
            0.0
        } else if i == 0 {
            1.0
        } else {
            -1.0
        }
    });
    r[6] = diag(M, -1.0);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Varying(&r),
        &d.s,
    );
    let e = err_of(&p);
    assert_eq!(e, TvLqrError::NotPositiveDefinite { stage: 5 });
    assert_eq!(e.to_string(), "R[5] is not positive definite");
    // A singular R given once: stage 0.
    let r0 = Mat::<f64>::zeros(M, M);
    let p = TvLqrProblem::new(
        Stages::Varying(&d.a),
        Stages::Varying(&d.b),
        Stages::Varying(&d.q),
        Stages::Invariant(&r0),
        &d.s,
    );
    assert_eq!(err_of(&p), TvLqrError::NotPositiveDefinite { stage: 0 });
}

#[test]
fn a_non_convex_stage_and_an_overflow_are_reported_not_returned_as_nan() {
    // S = -10 I, R = I, B = I: G[N-1] = I - 10 I is negative definite.
    let (n, m, nh) = (2, 2, 5);
    let a = Mat::<f64>::identity(n, n);
    let b = Mat::<f64>::identity(n, m);
    let q = Mat::<f64>::identity(n, n);
    let r = Mat::<f64>::identity(m, m);
    let s = diag(n, -10.0);
    let p = TvLqrProblem::new(
        Stages::Invariant(&a),
        Stages::Invariant(&b),
        Stages::Invariant(&q),
        Stages::Invariant(&r),
        &s,
    );
    let mut lqr = TvLqr::new(n, m, nh).unwrap();
    let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
    let e = lqr.solve(&p, MemStack::new(&mut mem)).unwrap_err();
    assert_eq!(e, TvLqrError::NotConvex { stage: nh - 1 });
    assert!(
        e.to_string()
            .starts_with("R[4] + B[4]^T P[4+1] B[4] is not positive definite")
    );
    assert!(!lqr.is_solved());
    // An indefinite but small S keeps every G positive definite: solvable (Q, S need not be PSD).
    let s = diag(n, -0.5);
    let p = TvLqrProblem::new(
        Stages::Invariant(&a),
        Stages::Invariant(&b),
        Stages::Invariant(&q),
        Stages::Invariant(&r),
        &s,
    );
    lqr.solve(&p, MemStack::new(&mut mem)).unwrap();

    // A = 1e160 I with a negligible B: P[N-1] ~ 1e320 overflows.
    let a = diag(n, 1e160);
    let b = diag(n, 1e-300);
    let s = Mat::<f64>::identity(n, n);
    let p = TvLqrProblem::new(
        Stages::Invariant(&a),
        Stages::Invariant(&b),
        Stages::Invariant(&q),
        Stages::Invariant(&r),
        &s,
    );
    let e = lqr.solve(&p, MemStack::new(&mut mem)).unwrap_err();
    assert_eq!(
        e,
        TvLqrError::NonFiniteSolution {
            quantity: "P",
            stage: nh - 1
        }
    );
    assert_eq!(
        e.to_string(),
        "the recursion overflowed: P[4] is not finite"
    );
}

#[test]
fn sizes_scratch_accessors_and_slices_are_checked() {
    for (args, what) in [
        ((0, 1, 1), "state dimension n"),
        ((1, 0, 1), "input dimension m"),
        ((1, 1, 0), "horizon N"),
    ] {
        assert_eq!(
            TvLqr::new(args.0, args.1, args.2).unwrap_err(),
            TvLqrError::ZeroDimension { what }
        );
    }
    assert!(matches!(
        TvLqr::new(1 << 20, 1, 1).unwrap_err(),
        TvLqrError::TooLarge {
            values: Some(_),
            ..
        }
    ));
    assert!(matches!(
        TvLqr::new(usize::MAX, 1, 1).unwrap_err(),
        TvLqrError::TooLarge { values: None, .. }
    ));
    assert!(matches!(
        TvLqr::new(4, 4, usize::MAX).unwrap_err(),
        TvLqrError::TooLarge { values: None, .. }
    ));

    let d = FaerData::of(&random_data(54, N, M, NH));
    let mut lqr = TvLqr::new(N, M, NH).unwrap();
    assert_eq!(
        (lqr.state_dim(), lqr.input_dim(), lqr.horizon()),
        (N, M, NH)
    );
    assert_eq!(lqr.gain(0).unwrap_err(), TvLqrError::NotSolved);
    assert_eq!(lqr.feedforward(0).unwrap_err(), TvLqrError::NotSolved);
    assert_eq!(lqr.cost_to_go(0).unwrap_err(), TvLqrError::NotSolved);
    assert_eq!(
        lqr.first_input(&[0.0; N], &mut [0.0; M]).unwrap_err(),
        TvLqrError::NotSolved
    );
    assert_eq!(
        lqr.optimal_cost(&[0.0; N]).unwrap_err(),
        TvLqrError::NotSolved
    );

    // A stack too small is an error, not a panic.
    let req = TvLqr::solve_scratch(N, M);
    assert!(req.size_bytes() > 0);
    let mut small = MemBuffer::new(StackReq::EMPTY);
    let e = lqr
        .solve(&d.problem(true, true), MemStack::new(&mut small))
        .unwrap_err();
    assert!(
        matches!(
            e,
            TvLqrError::ScratchTooSmall {
                available_bytes: 0,
                ..
            }
        ),
        "{e:?}"
    );

    let mut mem = MemBuffer::new(req);
    lqr.solve(&d.problem(true, true), MemStack::new(&mut mem))
        .unwrap();
    assert!(lqr.is_solved());
    assert_eq!(
        lqr.gain(NH).unwrap_err(),
        TvLqrError::StageOutOfRange { stage: NH, end: NH }
    );
    assert_eq!(
        lqr.feedforward(NH).unwrap_err().to_string(),
        "stage 8 is out of range 0..8"
    );
    assert!(lqr.cost_to_go(NH).is_ok());
    assert_eq!(
        lqr.cost_to_go(NH + 1).unwrap_err(),
        TvLqrError::StageOutOfRange {
            stage: NH + 1,
            end: NH + 1
        }
    );
    assert_eq!(
        lqr.input(NH, &[0.0; N], &mut [0.0; M]).unwrap_err(),
        TvLqrError::StageOutOfRange { stage: NH, end: NH }
    );
    let e = lqr.first_input(&[0.0; N - 1], &mut [0.0; M]).unwrap_err();
    assert_eq!(e.to_string(), "x has length 3, expected 4");
    let e = lqr.first_input(&[0.0; N], &mut [0.0; M + 1]).unwrap_err();
    assert_eq!(
        e,
        TvLqrError::Length {
            what: "u",
            expected: M,
            found: M + 1
        }
    );
    let mut x = [0.0; N];
    x[2] = f64::NAN;
    assert_eq!(
        lqr.optimal_cost(&x).unwrap_err(),
        TvLqrError::NonFinite {
            matrix: name("x", None),
            row: 2,
            col: 0
        }
    );
    // u = -K[0] x0 - kff[0] by hand.
    let x0 = [0.3, -0.2, 0.5, 1.0];
    let mut u = [0.0; M];
    lqr.first_input(&x0, &mut u).unwrap();
    let (k0, f0) = (lqr.gain(0).unwrap(), lqr.feedforward(0).unwrap());
    for i in 0..M {
        let mut v = -f0[i];
        for j in 0..N {
            v -= k0[(i, j)] * x0[j];
        }
        assert!((u[i] - v).abs() <= 1e-14 * v.abs().max(1.0));
    }
}
