//! Tests of the DARE solver and the LQR: closed forms, random stabilizable systems, the
//! unstabilizable case, input errors and the long-horizon limit of the finite-horizon recursion.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_baselines::{DareError, DareSettings, Lqr, centralized_weights, solve_dare};

/// Independent residual `||A^T P A - P - A^T P B (R + B^T P B)^{-1} B^T P A + Q||_F / ||P||_F`
/// (explicit inverse on purpose: a different route from the solver's Cholesky solve).
fn residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let s = r + b.transpose() * p * b;
    let s_inv = s.try_inverse().expect("R + B^T P B invertible in the test");
    let res = a.transpose() * p * a - p - a.transpose() * p * b * s_inv * b.transpose() * p * a + q;
    res.norm() / p.norm()
}

/// Spectral radius by nalgebra's Schur iteration (independent of the crate's faer eigenvalues).
fn independent_spectral_radius(m: &DMatrix<f64>) -> f64 {
    nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 100_000)
        .expect("nalgebra Schur converges on these generic matrices")
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The paper's open-loop game recursion for one player (P = 1): from `P[N] = S = Q`,
/// `G = R + B^T P B`, `F = B^T P A`, `H = G^{-1} F`, `P <- Q + A^T P (A - B H)`, iterated until the
/// change is below 1e-15 relative (the long-horizon limit). Returns (P, H).
fn finite_horizon_limit(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut p = q.clone();
    for _ in 0..200_000 {
        let g = r + b.transpose() * &p * b;
        let f = b.transpose() * &p * a;
        let h = g.lu().solve(&f).expect("G invertible");
        let mut p_next = q + a.transpose() * &p * (a - b * &h);
        p_next = 0.5 * (&p_next + p_next.transpose());
        let change = (&p_next - &p).norm() / p_next.norm();
        p = p_next;
        if change < 1e-15 {
            let g = r + b.transpose() * &p * b;
            let h = g
                .lu()
                .solve(&(b.transpose() * &p * a))
                .expect("G invertible");
            return (p, h);
        }
    }
    panic!("finite-horizon recursion did not converge in the test");
}

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

/// Scalar DARE `b^2 P^2 + (r (1 - a^2) - q b^2) P - q r = 0`, positive root.
fn scalar_p(a: f64, b: f64, q: f64, r: f64) -> f64 {
    let c = r * (1.0 - a * a) - q * b * b;
    (-c + (c * c + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b)
}

#[test]
fn scalar_closed_form() {
    // a = 2, b = 1, q = r = 1: P = 2 + sqrt 5, K = 2 P / (1 + P), a - b K = 2 / (3 + sqrt 5).
    let sol = solve_dare(
        &m(1, 1, &[2.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &DareSettings::default(),
    )
    .expect("solvable");
    let p = 2.0 + 5f64.sqrt();
    assert!(
        (sol.p[(0, 0)] - p).abs() < 1e-13 * p,
        "P = {}",
        sol.p[(0, 0)]
    );
    assert!((sol.k[(0, 0)] - 2.0 * p / (1.0 + p)).abs() < 1e-13);
    assert!((sol.closed_loop_spectral_radius - 2.0 / (3.0 + 5f64.sqrt())).abs() < 1e-13);
    for &(a, b, q, r) in &[
        (0.5, 2.0, 3.0, 0.1),
        (-1.7, 0.3, 0.2, 5.0),
        (1.0, 1.0, 1.0, 1.0),
        (0.0, 1.0, 1.0, 1.0),
    ] {
        let sol = solve_dare(
            &m(1, 1, &[a]),
            &m(1, 1, &[b]),
            &m(1, 1, &[q]),
            &m(1, 1, &[r]),
            &DareSettings::default(),
        )
        .expect("solvable");
        let p = scalar_p(a, b, q, r);
        assert!(
            (sol.p[(0, 0)] - p).abs() < 1e-12 * p,
            "a={a}: P = {} vs {p}",
            sol.p[(0, 0)]
        );
        let k = b * p * a / (r + b * b * p);
        assert!((sol.k[(0, 0)] - k).abs() < 1e-12 * (1.0 + k.abs()));
    }
}

/// A 2x2 system that a change of coordinates `x = T z` decouples into two scalar problems:
/// `A = T diag(a_i) T^{-1}`, `B = T diag(b_i)`, `Q = T^{-T} diag(q_i) T^{-1}`, `R = diag(r_i)`, hence
/// `P = T^{-T} diag(p_i) T^{-1}` and `K = diag(k_i) T^{-1}` with the scalar closed forms.
#[test]
fn two_by_two_closed_form() {
    let t = m(2, 2, &[1.0, 0.5, -0.3, 1.0]);
    let ti = t.clone().try_inverse().expect("T invertible");
    let (a1, a2, b1, b2, q1, q2, r1, r2) = (1.3, -0.4, 0.7, 2.0, 2.0, 0.5, 1.0, 0.3);
    let a = &t * DMatrix::from_diagonal(&nalgebra::dvector![a1, a2]) * &ti;
    let b = &t * DMatrix::from_diagonal(&nalgebra::dvector![b1, b2]);
    let mut q = ti.transpose() * DMatrix::from_diagonal(&nalgebra::dvector![q1, q2]) * &ti;
    q = 0.5 * (&q + q.transpose());
    let r = DMatrix::from_diagonal(&nalgebra::dvector![r1, r2]);
    let (p1, p2) = (scalar_p(a1, b1, q1, r1), scalar_p(a2, b2, q2, r2));
    let p_expected = ti.transpose() * DMatrix::from_diagonal(&nalgebra::dvector![p1, p2]) * &ti;
    let k_expected = DMatrix::from_diagonal(&nalgebra::dvector![
        b1 * p1 * a1 / (r1 + b1 * b1 * p1),
        b2 * p2 * a2 / (r2 + b2 * b2 * p2)
    ]) * &ti;
    let sol = solve_dare(&a, &b, &q, &r, &DareSettings::default()).expect("solvable");
    assert!(
        (&sol.p - &p_expected).norm() < 1e-12 * p_expected.norm(),
        "P = {} expected {}",
        sol.p,
        p_expected
    );
    assert!((&sol.k - &k_expected).norm() < 1e-12 * k_expected.norm());
    // Double integrator with Q = I, R = 1: no closed form needed, the residual and stability tell.
    let a = m(2, 2, &[1.0, 0.1, 0.0, 1.0]);
    let b = m(2, 1, &[0.005, 0.1]);
    let q = DMatrix::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    let sol = solve_dare(&a, &b, &q, &r, &DareSettings::default()).expect("solvable");
    assert!(residual(&a, &b, &q, &r, &sol.p) < 1e-13);
    assert!(independent_spectral_radius(&(&a - &b * &sol.k)) < 1.0);
}

fn random_system(
    rng: &mut ChaCha8Rng,
    n: usize,
    mm: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    // Gaussian-ish entries from uniform sums; scale A so that some modes are unstable.
    let mut g = |r: usize, c: usize| {
        DMatrix::from_fn(r, c, |_, _| {
            (0..3).map(|_| rng.random_range(-1.0..1.0)).sum::<f64>()
        })
    };
    let a = g(n, n) * (1.3 / (n as f64).sqrt());
    let b = g(n, mm);
    let c = g(n, n);
    let q = c.transpose() * &c * 0.1 + DMatrix::identity(n, n) * 1e-3;
    let d = g(mm, mm);
    let r = d.transpose() * &d + DMatrix::identity(mm, mm) * 0.1;
    (a, b, 0.5 * (&q + q.transpose()), 0.5 * (&r + r.transpose()))
}

#[test]
fn random_stabilizable_systems() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut n_unstable_open_loop = 0;
    for (case, &(n, mm)) in [
        (2, 1),
        (3, 1),
        (4, 2),
        (6, 2),
        (8, 3),
        (12, 4),
        (26, 8),
        (26, 8),
    ]
    .iter()
    .enumerate()
    {
        let (a, b, q, r) = random_system(&mut rng, n, mm);
        if independent_spectral_radius(&a) > 1.0 {
            n_unstable_open_loop += 1;
        }
        let sol = solve_dare(&a, &b, &q, &r, &DareSettings::default())
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        let res = residual(&a, &b, &q, &r, &sol.p);
        assert!(res < 1e-11, "case {case}: residual {res}");
        assert!(sol.residual < 1e-11);
        let rho = independent_spectral_radius(&(&a - &b * &sol.k));
        assert!(rho < 1.0, "case {case}: closed loop not Schur, rho = {rho}");
        assert!(
            (rho - sol.closed_loop_spectral_radius).abs() < 1e-8,
            "case {case}: {rho} vs {}",
            sol.closed_loop_spectral_radius
        );
        // P symmetric positive semi-definite.
        assert!((&sol.p - sol.p.transpose()).norm() <= 1e-14 * sol.p.norm());
        let min_eig = sol.p.clone().symmetric_eigen().eigenvalues.min();
        assert!(
            min_eig > -1e-10 * sol.p.norm(),
            "case {case}: P has eigenvalue {min_eig}"
        );
        // Gain consistent with P.
        let s = &r + b.transpose() * &sol.p * &b;
        let k = s.try_inverse().expect("invertible") * b.transpose() * &sol.p * &a;
        assert!(
            (&k - &sol.k).norm() < 1e-9 * (1.0 + k.norm()),
            "case {case}"
        );
    }
    assert!(
        n_unstable_open_loop >= 3,
        "the random cases should include open-loop unstable systems"
    );
}

#[test]
fn agrees_with_long_horizon_limit_of_finite_horizon_recursion() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for &(n, mm) in &[(3, 1), (5, 2), (10, 3)] {
        let (a, b, q, r) = random_system(&mut rng, n, mm);
        let sol = solve_dare(&a, &b, &q, &r, &DareSettings::default()).expect("solvable");
        let (p_lim, h_lim) = finite_horizon_limit(&a, &b, &q, &r);
        assert!(
            (&sol.p - &p_lim).norm() < 1e-9 * p_lim.norm(),
            "n={n}: |P - P_lim| = {:e}",
            (&sol.p - &p_lim).norm()
        );
        assert!(
            (&sol.k - &h_lim).norm() < 1e-9 * (1.0 + h_lim.norm()),
            "n={n}"
        );
    }
}

#[test]
fn unstabilizable_pair_is_an_error() {
    // Mode 1.5 is not reachable from B.
    let a = m(2, 2, &[1.5, 0.0, 0.0, 0.5]);
    let b = m(2, 1, &[0.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    match solve_dare(&a, &b, &q, &r, &DareSettings::default()) {
        Err(DareError::Unstabilizable { re, im, modulus }) => {
            assert!((re - 1.5).abs() < 1e-9 && im.abs() < 1e-12 && (modulus - 1.5).abs() < 1e-9);
        }
        other => panic!("expected Unstabilizable, got {other:?}"),
    }
    assert!(matches!(
        Lqr::design(&a, &b, &q, &r),
        Err(DareError::Unstabilizable { .. })
    ));
    // An uncontrollable mode on the unit circle (lambda = 1), in a rotated basis.
    let t = m(2, 2, &[1.0, 1.0, 0.0, 1.0]);
    let ti = t.clone().try_inverse().expect("invertible");
    let a2 = &t * m(2, 2, &[1.0, 0.0, 0.0, 0.3]) * &ti;
    let b2 = &t * m(2, 1, &[0.0, 1.0]);
    match solve_dare(&a2, &b2, &q, &r, &DareSettings::default()) {
        Err(DareError::Unstabilizable { re, .. }) => assert!((re - 1.0).abs() < 1e-6),
        other => panic!("expected Unstabilizable, got {other:?}"),
    }
    // An unstable oscillatory uncontrollable pair (complex eigenvalues 1.1 e^{+-i 0.5}).
    let (c, s) = (1.1 * 0.5f64.cos(), 1.1 * 0.5f64.sin());
    let a3 = m(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.9]);
    let b3 = m(3, 1, &[0.0, 0.0, 1.0]);
    let q3 = DMatrix::identity(3, 3);
    match solve_dare(&a3, &b3, &q3, &r, &DareSettings::default()) {
        Err(DareError::Unstabilizable { modulus, im, .. }) => {
            assert!((modulus - 1.1).abs() < 1e-9 && (im.abs() - s).abs() < 1e-9)
        }
        other => panic!("expected Unstabilizable, got {other:?}"),
    }
}

#[test]
fn unobservable_marginal_mode_is_not_stabilizing() {
    // a = 1, q = 0: P = 0 satisfies the DARE but K = 0 leaves the closed loop at 1.
    let r = solve_dare(
        &m(1, 1, &[1.0]),
        &m(1, 1, &[1.0]),
        &m(1, 1, &[0.0]),
        &m(1, 1, &[1.0]),
        &DareSettings::default(),
    );
    match r {
        Err(DareError::NotStabilizing { spectral_radius }) => {
            assert!((spectral_radius - 1.0).abs() < 1e-12)
        }
        other => panic!("expected NotStabilizing, got {other:?}"),
    }
}

#[test]
fn iteration_limit_is_reported() {
    let a = m(2, 2, &[1.0, 0.1, 0.0, 1.0]);
    let b = m(2, 1, &[0.005, 0.1]);
    let q = DMatrix::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    let settings = DareSettings {
        max_iterations: 2,
        ..DareSettings::default()
    };
    assert!(matches!(
        solve_dare(&a, &b, &q, &r, &settings),
        Err(DareError::NotConverged { iterations: 2, .. })
    ));
}

#[test]
fn bad_inputs_are_named_errors() {
    let a = DMatrix::identity(2, 2) * 0.5;
    let b = m(2, 1, &[1.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    let r = m(1, 1, &[1.0]);
    let s = DareSettings::default();
    assert!(matches!(
        solve_dare(&m(2, 3, &[0.0; 6]), &b, &q, &r, &s),
        Err(DareError::DimensionMismatch { matrix: "A", .. })
    ));
    assert!(matches!(
        solve_dare(&a, &m(3, 1, &[0.0; 3]), &q, &r, &s),
        Err(DareError::DimensionMismatch { matrix: "B", .. })
    ));
    assert!(matches!(
        solve_dare(&a, &b, &m(1, 1, &[1.0]), &r, &s),
        Err(DareError::DimensionMismatch { matrix: "Q", .. })
    ));
    assert!(matches!(
        solve_dare(&a, &b, &q, &DMatrix::identity(2, 2), &s),
        Err(DareError::DimensionMismatch { matrix: "R", .. })
    ));
    let mut qn = q.clone();
    qn[(1, 0)] = f64::NAN;
    assert!(matches!(
        solve_dare(&a, &b, &qn, &r, &s),
        Err(DareError::NonFinite {
            matrix: "Q",
            row: 1,
            col: 0
        })
    ));
    let mut qa = q.clone();
    qa[(1, 0)] = 0.3;
    assert!(matches!(
        solve_dare(&a, &b, &qa, &r, &s),
        Err(DareError::NotSymmetric {
            matrix: "Q",
            row: 1,
            col: 0
        })
    ));
    let qi = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert!(matches!(
        solve_dare(&a, &b, &qi, &r, &s),
        Err(DareError::NotPositiveSemidefinite { matrix: "Q", .. })
    ));
    assert!(matches!(
        solve_dare(&a, &b, &q, &m(1, 1, &[0.0]), &s),
        Err(DareError::NotPositiveDefinite { matrix: "R" })
    ));
    let bad = DareSettings {
        tolerance: -1.0,
        ..DareSettings::default()
    };
    assert!(matches!(
        solve_dare(&a, &b, &q, &r, &bad),
        Err(DareError::InvalidSettings {
            field: "tolerance",
            ..
        })
    ));
}

#[test]
fn lqr_control_is_minus_k_x_and_checks_lengths() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (a, b, q, r) = random_system(&mut rng, 6, 2);
    let lqr = Lqr::design(&a, &b, &q, &r).expect("solvable");
    assert_eq!((lqr.n_states(), lqr.n_inputs()), (6, 2));
    let x: Vec<f64> = (0..6).map(|i| 0.1 * i as f64 - 0.2).collect();
    let mut u = [0.0; 2];
    lqr.control(&x, &mut u).expect("lengths match");
    let expected = -(&lqr.k * DMatrix::from_column_slice(6, 1, &x));
    for i in 0..2 {
        assert!((u[i] - expected[(i, 0)]).abs() < 1e-14);
    }
    let x_ref = [0.05; 6];
    let u_eq = [1.0, -2.0];
    let mut u_abs = [0.0; 2];
    lqr.control_about(&x, &x_ref, &u_eq, &mut u_abs)
        .expect("lengths match");
    let xd: Vec<f64> = x.iter().zip(&x_ref).map(|(a, b)| a - b).collect();
    lqr.control(&xd, &mut u).expect("lengths match");
    assert!((u_abs[0] - (1.0 + u[0])).abs() < 1e-14 && (u_abs[1] - (-2.0 + u[1])).abs() < 1e-14);
    assert!(matches!(
        lqr.control(&x[..5], &mut u),
        Err(DareError::DimensionMismatch {
            matrix: "x_delta",
            ..
        })
    ));
    assert!(matches!(
        lqr.control(&x, &mut [0.0; 3]),
        Err(DareError::DimensionMismatch { matrix: "out", .. })
    ));
    // The closed loop under the control law decays.
    let mut xs = x.clone();
    for _ in 0..2000 {
        lqr.control(&xs, &mut u).expect("lengths");
        let next =
            &a * DMatrix::from_column_slice(6, 1, &xs) + &b * DMatrix::from_column_slice(2, 1, &u);
        xs = next.iter().copied().collect();
    }
    assert!(xs.iter().map(|v| v.abs()).fold(0.0, f64::max) < 1e-6);
}

#[test]
fn centralized_weights_are_sum_and_block_diagonal() {
    let q1 = DMatrix::from_diagonal(&nalgebra::dvector![1.0, 2.0, 3.0]);
    let q2 = DMatrix::from_diagonal(&nalgebra::dvector![0.5, 0.5, 0.5]);
    let r11 = m(2, 2, &[20.0, 0.0, 0.0, 100.0]);
    let r22 = m(1, 1, &[1.0]);
    let (q, r) = centralized_weights(&[&q1, &q2], &[&r11, &r22]).expect("shapes fine");
    assert_eq!(
        q,
        DMatrix::from_diagonal(&nalgebra::dvector![1.5, 2.5, 3.5])
    );
    assert_eq!(
        r,
        DMatrix::from_diagonal(&nalgebra::dvector![20.0, 100.0, 1.0])
    );
    assert!(matches!(
        centralized_weights(&[&q1, &DMatrix::identity(2, 2)], &[&r11, &r22]),
        Err(DareError::PlayerWeightShape {
            player: 2,
            matrix: "Q_i",
            expected: 3,
            found_rows: 2,
            ..
        })
    ));
    assert!(matches!(
        centralized_weights(&[&q1, &q2], &[&r11, &m(2, 1, &[1.0, 2.0])]),
        Err(DareError::PlayerWeightShape {
            player: 2,
            matrix: "R_ii",
            ..
        })
    ));
    assert!(matches!(
        centralized_weights(&[], &[]),
        Err(DareError::PlayerCount { .. })
    ));
    assert!(matches!(
        centralized_weights(&[&q1, &q2], &[&r11]),
        Err(DareError::PlayerCount {
            state_weights: 2,
            input_weights: 1
        })
    ));
}

/// Three players: the sum of three state weights and a three-block diagonal input weight.
#[test]
fn centralized_weights_of_three_players() {
    let q = |v: f64| DMatrix::from_diagonal(&nalgebra::dvector![v, 2.0 * v]);
    let (q1, q2, q3) = (q(1.0), q(10.0), q(100.0));
    let (r1, r2, r3) = (
        m(1, 1, &[2.0]),
        m(2, 2, &[3.0, 0.5, 0.5, 4.0]),
        m(1, 1, &[5.0]),
    );
    let (qs, rs) = centralized_weights(&[&q1, &q2, &q3], &[&r1, &r2, &r3]).expect("shapes fine");
    assert_eq!(
        qs,
        DMatrix::from_diagonal(&nalgebra::dvector![111.0, 222.0])
    );
    let expect = m(
        4,
        4,
        &[
            2.0, 0.0, 0.0, 0.0, //
            0.0, 3.0, 0.5, 0.0, //
            0.0, 0.5, 4.0, 0.0, //
            0.0, 0.0, 0.0, 5.0,
        ],
    );
    assert_eq!(rs, expect);
}

/// A DARE that splits is solved block by block, with the dense solve's P and K to rounding: two
/// random blocks (4 states and 1 input, 5 states and 2 inputs) whose states and inputs interleave.
#[test]
fn a_split_dare_equals_the_dense_one() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (n, m) = (9, 3);
    // Block of each state and input: states 0, 2, 4, 6 and input 1 in block 0, the rest in 1.
    let state_block = |i: usize| usize::from(!(i.is_multiple_of(2) && i < 8));
    let input_block = |u: usize| usize::from(u != 1);
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, m);
    let mut w = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            if state_block(i) == state_block(j) {
                a[(i, j)] = 0.6 * rnd() + if i == j { 0.9 } else { 0.0 };
                w[(i, j)] = rnd();
            }
        }
        for u in 0..m {
            if state_block(i) == input_block(u) {
                b[(i, u)] = rnd();
            }
        }
    }
    let q = &w * w.transpose() + DMatrix::<f64>::identity(n, n) * 0.1;
    let r = DMatrix::from_fn(m, m, |u, v| if u == v { 1.0 + rnd().abs() } else { 0.0 });
    let split = solve_dare(&a, &b, &q, &r, &DareSettings::default()).unwrap();
    let dense_settings = DareSettings {
        decouple: false,
        ..DareSettings::default()
    };
    let dense = solve_dare(&a, &b, &q, &r, &dense_settings).unwrap();
    let rel = |x: &DMatrix<f64>, y: &DMatrix<f64>| (x - y).amax() / y.amax();
    let (ep, ek) = (rel(&split.p, &dense.p), rel(&split.k, &dense.k));
    let erho = (split.closed_loop_spectral_radius - dense.closed_loop_spectral_radius).abs();
    println!(
        "split vs dense: |P| {ep:.2e}, |K| {ek:.2e}, rho {:.9} vs {:.9}, residual {:.2e} vs {:.2e}",
        split.closed_loop_spectral_radius,
        dense.closed_loop_spectral_radius,
        split.residual,
        dense.residual
    );
    assert!(ep < 1e-10 && ek < 1e-10, "{ep:e} {ek:e}");
    assert!(erho < 1e-10, "{erho:e}");
    assert!(split.residual <= 1e-9);
    // Where the blocks do not meet, the split solve's K and P are exact zeros.
    for j in 0..n {
        for u in 0..m {
            if state_block(j) != input_block(u) {
                assert_eq!(split.k[(u, j)], 0.0);
            }
        }
        for i in 0..n {
            if state_block(i) != state_block(j) {
                assert_eq!(split.p[(i, j)], 0.0);
            }
        }
    }
    // A block that is not stabilizable sends the whole problem to the dense solve, whose error
    // is the one reported: block 1 loses its inputs and gets an unstable mode.
    let mut b2 = b.clone();
    let mut a2 = a.clone();
    for i in 0..n {
        if state_block(i) == 1 {
            for u in 0..m {
                b2[(i, u)] = 0.0;
            }
        }
    }
    a2[(1, 1)] = 1.5;
    let e_split = solve_dare(&a2, &b2, &q, &r, &DareSettings::default()).unwrap_err();
    let e_dense = solve_dare(&a2, &b2, &q, &r, &dense_settings).unwrap_err();
    assert_eq!(e_split, e_dense);
    println!("unstabilizable block: {e_split}");
}
