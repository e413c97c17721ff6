//! ZOH discretization and matrix-exponential tests against closed forms and a Taylor series,
//! and the reachable-subspace computation on systems of known reachable dimension.

use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_linearize::LinearizeError;
use rollnash_linearize::analysis::{eigenvalues, reachable_subspace};
use rollnash_linearize::zoh::zoh;

#[test]
fn double_integrator_closed_form() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    for dt in [0.02, 0.5, 3.0] {
        let (ad, bd) = zoh(&a, &b, dt).expect("discretizes");
        let ad_exp = DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]);
        let bd_exp = DMatrix::from_row_slice(2, 1, &[dt * dt / 2.0, dt]);
        assert!((&ad - &ad_exp).amax() < 1e-15 * (1.0 + dt), "dt {dt}: {ad}");
        assert!(
            (&bd - &bd_exp).amax() < 1e-15 * (1.0 + dt * dt),
            "dt {dt}: {bd}"
        );
    }
}

#[test]
fn scalar_and_oscillator_closed_forms() {
    for &(a, b, dt) in &[(-2.0, 3.0, 0.1), (0.7, -1.0, 0.02), (-40.0, 1.0, 0.05)] {
        let (ad, bd) = zoh(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            dt,
        )
        .expect("ok");
        let e: f64 = (a * dt).exp();
        assert!((ad[(0, 0)] - e).abs() < 1e-14 * e.max(1.0));
        let bexp = (e - 1.0) / a * b;
        assert!(
            (bd[(0, 0)] - bexp).abs() < 1e-14 * bexp.abs().max(1.0),
            "{} vs {bexp}",
            bd[(0, 0)]
        );
    }
    // Undamped oscillator x'' = -w^2 x + u: A_d = [[c, s/w], [-w s, c]], B_d = [(1 - c)/w^2, s/w].
    let w: f64 = 3.0;
    let dt = 0.37;
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let (ad, bd) = zoh(&a, &b, dt).expect("ok");
    let (s, c) = (w * dt).sin_cos();
    let ad_exp = DMatrix::from_row_slice(2, 2, &[c, s / w, -w * s, c]);
    let bd_exp = DMatrix::from_row_slice(2, 1, &[(1.0 - c) / (w * w), s / w]);
    assert!((&ad - &ad_exp).amax() < 1e-14 && (&bd - &bd_exp).amax() < 1e-14);
}

/// exp(M) by its Taylor series with scaling and squaring done in the test itself.
fn expm_series(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let s = 6; // scale by 2^-6 so the series converges in a few dozen terms
    let ms = m / f64::powi(2.0, s);
    let mut sum = DMatrix::identity(n, n);
    let mut term = DMatrix::identity(n, n);
    for k in 1..40 {
        term = &term * &ms / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn expm_agrees_with_the_taylor_series() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for n in [3, 8, 20] {
        let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let b = DMatrix::from_fn(n, 2, |_, _| rng.random_range(-1.0..1.0));
        let dt = 0.3;
        let (ad, bd) = zoh(&a, &b, dt).expect("ok");
        let mut aug = DMatrix::zeros(n + 2, n + 2);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&a * dt));
        aug.view_mut((0, n), (n, 2)).copy_from(&(&b * dt));
        let e = expm_series(&aug);
        let ead = e.view((0, 0), (n, n)).into_owned();
        let ebd = e.view((0, n), (n, 2)).into_owned();
        assert!(
            (&ad - &ead).amax() < 1e-12 * ead.amax(),
            "n {n}: {:e}",
            (&ad - &ead).amax()
        );
        assert!((&bd - &ebd).amax() < 1e-12 * ebd.amax().max(1.0));
        // The lower block of the exponential is the identity (checks the series helper itself).
        assert!(
            (e.view((n, n), (2, 2)).into_owned() - DMatrix::<f64>::identity(2, 2)).amax() < 1e-13
        );
    }
}

#[test]
fn zoh_rejects_bad_inputs() {
    let a = DMatrix::<f64>::identity(2, 2);
    let b = DMatrix::<f64>::zeros(2, 1);
    for dt in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            zoh(&a, &b, dt),
            Err(LinearizeError::InvalidPeriod { .. })
        ));
    }
    assert!(matches!(
        zoh(&DMatrix::zeros(2, 3), &b, 0.1),
        Err(LinearizeError::DimensionMismatch { matrix: "A", .. })
    ));
    assert!(matches!(
        zoh(&a, &DMatrix::zeros(3, 1), 0.1),
        Err(LinearizeError::DimensionMismatch { matrix: "B", .. })
    ));
    let mut an = a.clone();
    an[(0, 1)] = f64::INFINITY;
    assert!(matches!(
        zoh(&an, &b, 0.1),
        Err(LinearizeError::NonFiniteMatrix {
            matrix: "A",
            row: 0,
            col: 1
        })
    ));
}

#[test]
fn reachable_dimension_of_known_systems() {
    // A chain of 4 integrators driven at the end: fully reachable.
    let mut a = DMatrix::zeros(4, 4);
    for i in 0..3 {
        a[(i, i + 1)] = 1.0;
    }
    let b = DMatrix::from_row_slice(4, 1, &[0.0, 0.0, 0.0, 1.0]);
    assert_eq!(reachable_subspace(&a, &b, 1e-10).expect("ok").dimension, 4);
    // Driven at the top of the chain: only that state is reachable.
    let b_top = DMatrix::from_row_slice(4, 1, &[1.0, 0.0, 0.0, 0.0]);
    assert_eq!(
        reachable_subspace(&a, &b_top, 1e-10).expect("ok").dimension,
        1
    );
    // A hidden block in rotated coordinates: 5 states, an uncontrollable 2-block, reachable dim 3.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut a5 = DMatrix::from_fn(5, 5, |_, _| rng.random_range(-1.0..1.0));
    for i in 3..5 {
        for j in 0..3 {
            a5[(i, j)] = 0.0; // lower-left zero: states 3, 4 are not driven by 0..3
        }
    }
    let mut b5 = DMatrix::from_fn(5, 2, |_, _| rng.random_range(-1.0..1.0));
    for j in 0..2 {
        b5[(3, j)] = 0.0;
        b5[(4, j)] = 0.0;
    }
    let q = DMatrix::from_fn(5, 5, |_, _| rng.random_range(-1.0..1.0))
        .qr()
        .q();
    let ar = &q * &a5 * q.transpose();
    let br = &q * &b5;
    let r = reachable_subspace(&ar, &br, 1e-10).expect("ok");
    assert_eq!(r.dimension, 3);
    assert!((r.basis.transpose() * &r.basis - DMatrix::<f64>::identity(3, 3)).amax() < 1e-12);
    assert!(matches!(
        reachable_subspace(&ar, &br, -1.0),
        Err(LinearizeError::InvalidTolerance { .. })
    ));
}

#[test]
fn eigenvalues_of_a_known_matrix() {
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, 0.0, 0.0, 0.0, 0.0, -1.5]);
    let e = eigenvalues("A", &a).expect("converges");
    assert_eq!(e.len(), 3);
    assert!((e[0].re + 1.5).abs() < 1e-14 && e[0].im.abs() < 1e-14);
    assert!(e[1].re.abs() < 1e-14 && (e[1].im + 2.0).abs() < 1e-14);
    assert!(e[2].re.abs() < 1e-14 && (e[2].im - 2.0).abs() < 1e-14);
}
