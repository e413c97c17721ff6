//! The Kalman filter against simulations of its own model (error covariance, NIS), the
//! time-varying filter against the steady one and against the textbook recursion, the drone
//! model's filter, and every error variant.

use nalgebra::{Cholesky, DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rollnash_baselines::{DareError, DareSettings, solve_dare};
use rollnash_estimation::{EstimationError, KalmanFilter, KalmanSettings};

fn normals(rng: &mut ChaCha8Rng, len: usize) -> DVector<f64> {
    let normal = Normal::new(0.0, 1.0).unwrap();
    DVector::from_fn(len, |_, _| normal.sample(rng))
}

fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    let normal = Normal::new(0.0, 1.0).unwrap();
    DMatrix::from_fn(rows, cols, |_, _| normal.sample(rng))
}

fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// A random n x n matrix scaled to spectral radius `radius`.
fn random_stable(rng: &mut ChaCha8Rng, n: usize, radius: f64) -> DMatrix<f64> {
    let a = random_matrix(rng, n, n);
    let rho = spectral_radius(&a);
    a * (radius / rho)
}

/// G G^T / n + shift I: symmetric positive definite.
fn random_spd(rng: &mut ChaCha8Rng, n: usize, shift: f64) -> DMatrix<f64> {
    let g = random_matrix(rng, n, n);
    let mut m = &g * g.transpose() / n as f64;
    for i in 0..n {
        m[(i, i)] += shift;
    }
    m
}

fn rel_frobenius(found: &DMatrix<f64>, reference: &DMatrix<f64>) -> f64 {
    (found - reference).norm() / reference.norm()
}

fn lower_factor(m: &DMatrix<f64>) -> DMatrix<f64> {
    Cholesky::new(m.clone()).expect("positive definite").l()
}

/// The rms of `||S_hat - P||_F` for the sample second moment `S_hat = (1/N) sum e e^T` of the
/// stationary Gaussian process `e[k+1] = F e[k] + noise` with `Cov(e) = P`: the autocovariance is
/// `G(h) = F^h P` for h >= 0 and `G(-h) = G(h)^T`, and for large N (Bartlett's formula)
/// `N Var(S_hat_ij) = sum_h G_ii(h) G_jj(h) + G_ij(h) G_ji(h)`.
fn sample_covariance_rms(f: &DMatrix<f64>, p: &DMatrix<f64>, steps: usize) -> f64 {
    let n = p.nrows();
    let term = |g: &DMatrix<f64>| {
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                s += g[(i, i)] * g[(j, j)] + g[(i, j)] * g[(j, i)];
            }
        }
        s
    };
    let mut total = term(p);
    let mut g = p.clone();
    for _ in 0..100_000 {
        g = f * &g;
        let t = term(&g);
        total += 2.0 * t;
        if g.norm() < 1e-14 * p.norm() {
            break;
        }
    }
    (total / steps as f64).sqrt()
}

/// The sample second moment of the posterior error and the filter's innovation statistics over
/// a simulated run of the filter's own model.
struct Run {
    error_covariance: DMatrix<f64>,
    mean_nis: f64,
    innovation_rms: Vec<f64>,
    innovation_mean: Vec<f64>,
}

/// Simulates `x[k+1] = A x + B v + w`, `y = C x + e` with seeded Gaussian noise of covariances
/// `Q`, `R` (sampled as `Q = Fq Fq^T` through `process`), inputs `v = input(z_post, rng)`, from
/// x[0] ~ N(0, P-) of the steady filter and z0 = 0 (so the error is stationary from step 0).
fn simulate(
    filter: &mut KalmanFilter,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    process: &dyn Fn(&mut ChaCha8Rng) -> DVector<f64>,
    measurement: &dyn Fn(&mut ChaCha8Rng) -> DVector<f64>,
    input: &dyn Fn(&DVector<f64>, &mut ChaCha8Rng) -> DVector<f64>,
    steps: usize,
    seed: u64,
) -> Run {
    let n = a.nrows();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = lower_factor(filter.covariance_prior()) * normals(&mut rng, n);
    filter.reset(&vec![0.0; n]).unwrap();
    let mut z = DVector::zeros(n);
    let mut sum = DMatrix::<f64>::zeros(n, n);
    for _ in 0..steps {
        let y = c * &x + measurement(&mut rng);
        filter.update(y.as_slice(), z.as_mut_slice()).unwrap();
        let e = &x - &z;
        sum.ger(1.0, &e, &e, 1.0);
        let v = input(&z, &mut rng);
        filter.predict(v.as_slice()).unwrap();
        x = a * &x + b * &v + process(&mut rng);
    }
    let stats = filter.innovation_stats();
    assert_eq!(stats.count, steps);
    Run {
        error_covariance: sum / steps as f64,
        mean_nis: stats.mean_nis,
        innovation_rms: stats.rms,
        innovation_mean: stats.mean,
    }
}

/// Checks a run against the filter's covariances; returns (relative error, tolerance).
fn check_run(
    name: &str,
    filter: &KalmanFilter,
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    r: &DMatrix<f64>,
    run: &Run,
    steps: usize,
) -> (f64, f64) {
    let n = a.nrows();
    let m = c.nrows();
    let p_post = filter.covariance_posterior();
    let l = filter.gain();
    // The posterior error obeys e+[k+1] = (I - L C) A e+[k] + (I - L C) w[k] - L e[k+1].
    let f = (DMatrix::identity(n, n) - l * c) * a;
    let rms = sample_covariance_rms(&f, p_post, steps) / p_post.norm();
    // 4 rms: the squared Frobenius error is a positive sum with mean rms^2; even with a single
    // effective degree of freedom (chi-square 1) exceeding 16 times its mean has probability
    // 6e-5, and more degrees of freedom only shorten the tail.
    let tol = 4.0 * rms;
    let err = rel_frobenius(&run.error_covariance, p_post);
    // The optimal filter's innovations are white with covariance S, so the NIS values are
    // independent chi-square(m): their mean has standard error sqrt(2 m / N); 4 standard errors.
    let nis_se = (2.0 * m as f64 / steps as f64).sqrt();
    println!(
        "{name}: {steps} steps, rho((I - L C) A) = {:.6}, |Cov(x - z+) - P+|_F / |P+|_F = {err:.5} (predicted rms {rms:.5}, tolerance {tol:.5}); mean NIS = {:.5} (expected {m}, standard error {nis_se:.5})",
        spectral_radius(&f),
        run.mean_nis
    );
    assert!(err < tol, "{name}: {err} >= {tol}");
    assert!(
        (run.mean_nis - m as f64).abs() < 4.0 * nis_se,
        "{name}: NIS {} vs {m} +- {}",
        run.mean_nis,
        4.0 * nis_se
    );
    // Each innovation component: mean 0 with standard error sqrt(S_ii / N), mean square S_ii
    // with relative standard error sqrt(2 / N) (Gaussian); 4 standard errors each.
    let s = c * filter.covariance_prior() * c.transpose() + r;
    let mut worst_rms = 0.0_f64;
    for i in 0..m {
        let sii = s[(i, i)];
        let mean_se = (sii / steps as f64).sqrt();
        assert!(
            run.innovation_mean[i].abs() < 4.0 * mean_se,
            "{name}: innovation {i} mean {} vs 0 +- {}",
            run.innovation_mean[i],
            4.0 * mean_se
        );
        let ratio = run.innovation_rms[i].powi(2) / sii;
        worst_rms = worst_rms.max((ratio - 1.0).abs());
        assert!(
            (ratio - 1.0).abs() < 4.0 * (2.0 / steps as f64).sqrt(),
            "{name}: innovation {i} mean square / S_ii = {ratio}"
        );
    }
    println!(
        "{name}: worst |mean square / S_ii - 1| of the innovations = {worst_rms:.5} (tolerance {:.5})",
        4.0 * (2.0 / steps as f64).sqrt()
    );
    (err, tol)
}

/// A random stable 4-state, 2-input system with C = I or a random 2 x 4 C.
struct Random {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
}

fn random_system(seed: u64, c_identity: bool) -> Random {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = random_stable(&mut rng, 4, 0.95);
    let b = random_matrix(&mut rng, 4, 2);
    let c = if c_identity {
        DMatrix::identity(4, 4)
    } else {
        random_matrix(&mut rng, 2, 4)
    };
    let m = c.nrows();
    let q = random_spd(&mut rng, 4, 0.05);
    let r = random_spd(&mut rng, m, 0.1);
    Random { a, b, c, q, r }
}

#[test]
fn steady_filter_error_covariance_and_nis_match_a_simulation() {
    // 2e5 steps: the derived tolerance (4 rms of the sample covariance) is then a few percent.
    let steps = 200_000;
    for (seed, c_identity, name) in [(11, true, "C = I (4x4)"), (12, false, "C random 2x4")] {
        let sys = random_system(seed, c_identity);
        let mut filter = KalmanFilter::steady(
            &sys.a,
            &sys.b,
            &sys.c,
            &sys.q,
            &sys.r,
            &KalmanSettings::default(),
        )
        .unwrap();
        // The DARE's predictor radius is that of A - A L C, the same spectrum as (I - L C) A.
        let rho = filter.steady_spectral_radius().unwrap();
        let l = filter.gain().clone();
        let predictor = &sys.a - &sys.a * &l * &sys.c;
        assert!((rho - spectral_radius(&predictor)).abs() < 1e-9, "{rho}");
        assert!(rho < 1.0);
        let fq = lower_factor(&sys.q);
        let fr = lower_factor(&sys.r);
        let run = simulate(
            &mut filter,
            &sys.a,
            &sys.b,
            &sys.c,
            &|rng| &fq * normals(rng, 4),
            &|rng| &fr * normals(rng, fr.nrows()),
            &|_, rng| normals(rng, 2),
            steps,
            seed + 100,
        );
        let (_, tol) = check_run(name, &filter, &sys.a, &sys.c, &sys.r, &run, steps);
        // The test must be able to fail: the tolerance stays near the brief's 5 % for 2e5 steps.
        assert!(
            tol < 0.06,
            "{name}: tolerance {tol} too loose to test anything"
        );
    }
}

#[test]
fn steady_filter_satisfies_its_equations() {
    for (seed, c_identity) in [(21, true), (22, false)] {
        let sys = random_system(seed, c_identity);
        let f = KalmanFilter::steady(
            &sys.a,
            &sys.b,
            &sys.c,
            &sys.q,
            &sys.r,
            &KalmanSettings::default(),
        )
        .unwrap();
        let p = f.covariance_prior();
        let s = &sys.c * p * sys.c.transpose() + &sys.r;
        let l = p * sys.c.transpose() * s.clone().try_inverse().unwrap();
        let p_post = (DMatrix::identity(4, 4) - &l * &sys.c) * p;
        let p_next = &sys.a * &p_post * sys.a.transpose() + &sys.q;
        let gain_err = rel_frobenius(f.gain(), &l);
        let post_err = rel_frobenius(f.covariance_posterior(), &p_post);
        let fixed_point = rel_frobenius(&p_next, p);
        println!(
            "seed {seed}: |L - P C^T S^-1| rel {gain_err:.2e}, |P+ - (I - L C) P| rel {post_err:.2e}, |A P+ A^T + Q - P| rel {fixed_point:.2e}"
        );
        // Round-off of a few 4x4 products and one 4x4 (or 2x2) inverse: 1e-12.
        assert!(
            gain_err < 1e-12 && post_err < 1e-12,
            "{gain_err} {post_err}"
        );
        // The DARE's residual tolerance is 1e-9 (DareSettings::default); its solution does better.
        assert!(fixed_point < 1e-9, "{fixed_point}");
    }
}

#[test]
fn time_varying_filter_converges_to_the_steady_one() {
    for (seed, c_identity) in [(31, true), (32, false)] {
        let sys = random_system(seed, c_identity);
        let settings = KalmanSettings::default();
        let steady =
            KalmanFilter::steady(&sys.a, &sys.b, &sys.c, &sys.q, &sys.r, &settings).unwrap();
        let mut tv = KalmanFilter::time_varying(
            &sys.a,
            &sys.b,
            &sys.c,
            &sys.q,
            &sys.r,
            &DMatrix::identity(4, 4),
            &settings,
        )
        .unwrap();
        let m = sys.c.nrows();
        let mut z = vec![0.0; 4];
        let mut first_within = None;
        for k in 0..5000 {
            let e = rel_frobenius(tv.covariance_prior(), steady.covariance_prior());
            if e < 1e-9 && first_within.is_none() {
                first_within = Some(k);
            }
            tv.update(&vec![0.0; m], &mut z).unwrap();
            tv.predict(&[0.0, 0.0]).unwrap();
        }
        let p_err = rel_frobenius(tv.covariance_prior(), steady.covariance_prior());
        let post_err = rel_frobenius(tv.covariance_posterior(), steady.covariance_posterior());
        let gain_err = rel_frobenius(tv.gain(), steady.gain());
        println!(
            "seed {seed}: after 5000 steps from P0 = I: prior rel {p_err:.2e} (below 1e-9 from step {first_within:?}), posterior rel {post_err:.2e}, gain rel {gain_err:.2e}"
        );
        // 1e-9: the brief's tolerance, the DARE's residual tolerance.
        assert!(p_err < 1e-9 && post_err < 1e-9 && gain_err < 1e-9);
        assert!(
            first_within.is_some_and(|k| k > 0),
            "P0 = I is not the fixed point"
        );
    }
}

/// The textbook recursion, written with nalgebra's allocating operators and an explicit inverse.
struct Textbook {
    z: DVector<f64>,
    p: DMatrix<f64>,
}

impl Textbook {
    fn update(&mut self, c: &DMatrix<f64>, r: &DMatrix<f64>, y: &DVector<f64>) {
        let s = c * &self.p * c.transpose() + r;
        let l = &self.p * c.transpose() * s.try_inverse().unwrap();
        self.z = &self.z + &l * (y - c * &self.z);
        let n = self.p.nrows();
        self.p = (DMatrix::identity(n, n) - &l * c) * &self.p;
    }
    fn predict(&mut self, a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, v: &DVector<f64>) {
        self.z = a * &self.z + b * v;
        self.p = a * &self.p * a.transpose() + q;
    }
}

#[test]
fn time_varying_filter_matches_the_textbook_recursion_with_switching_models() {
    let sys = random_system(41, false);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let a2 = random_stable(&mut rng, 4, 1.02);
    let b2 = random_matrix(&mut rng, 4, 2);
    let p0 = random_spd(&mut rng, 4, 0.5);
    let mut f = KalmanFilter::time_varying(
        &sys.a,
        &sys.b,
        &sys.c,
        &sys.q,
        &sys.r,
        &p0,
        &KalmanSettings::default(),
    )
    .unwrap();
    let z0 = normals(&mut rng, 4);
    f.reset(z0.as_slice()).unwrap();
    let mut reference = Textbook {
        z: z0,
        p: p0.clone(),
    };
    let mut z = vec![0.0; 4];
    let mut worst = (0.0_f64, 0.0_f64);
    for k in 0..60 {
        let (a, b) = if k % 3 == 2 {
            (&a2, &b2)
        } else {
            (&sys.a, &sys.b)
        };
        let y = normals(&mut rng, 2);
        let v = normals(&mut rng, 2);
        // Every 7th step has no measurement (open-loop prediction).
        if k % 7 != 6 {
            f.update(y.as_slice(), &mut z).unwrap();
            reference.update(&sys.c, &sys.r, &y);
            let ez = (DVector::from_column_slice(&z) - &reference.z).norm() / reference.z.norm();
            let ep = rel_frobenius(f.covariance_posterior(), &reference.p);
            worst = (worst.0.max(ez), worst.1.max(ep));
        }
        f.set_model(a, b).unwrap();
        f.predict(v.as_slice()).unwrap();
        reference.predict(a, b, &sys.q, &v);
        let ep = rel_frobenius(f.covariance_prior(), &reference.p);
        let ez = (DVector::from_column_slice(f.prior_estimate()) - &reference.z).norm()
            / reference.z.norm();
        worst = (worst.0.max(ez), worst.1.max(ep));
    }
    println!(
        "60 steps, models switching, every 7th measurement missing: worst relative difference to the textbook recursion: estimate {:.2e}, covariance {:.2e}",
        worst.0, worst.1
    );
    // Joseph form vs (I - L C) P and in-place Cholesky vs an explicit inverse agree to round-off
    // amplified over 60 steps of a model with spectral radius up to 1.02: 1e-10.
    assert!(worst.0 < 1e-10 && worst.1 < 1e-10, "{worst:?}");
    // Reset restores P0 and clears the statistics; the step counter restarts.
    assert_eq!(f.step(), 60);
    f.reset(&[0.0; 4]).unwrap();
    assert_eq!(f.step(), 0);
    assert_eq!(f.covariance_prior(), &p0);
    assert_eq!(f.innovation_stats().count, 0);
}

#[test]
fn runs_are_deterministic() {
    let sys = random_system(51, false);
    let run = || {
        let mut f = KalmanFilter::time_varying(
            &sys.a,
            &sys.b,
            &sys.c,
            &sys.q,
            &sys.r,
            &DMatrix::identity(4, 4),
            &KalmanSettings::default(),
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(52);
        let mut z = vec![0.0; 4];
        let mut out = Vec::new();
        for _ in 0..100 {
            f.update(normals(&mut rng, 2).as_slice(), &mut z).unwrap();
            f.predict(normals(&mut rng, 2).as_slice()).unwrap();
            out.extend(z.iter().map(|v| v.to_bits()));
        }
        (out, f.innovation_stats())
    };
    assert_eq!(run(), run());
}

mod drone {
    use super::*;
    use rollnash_linearize::{DiscreteModel, fleet_linearize, fleet_trim};
    use rollnash_model::{Fleet, FleetLayout, FleetParams, Params};
    use rollnash_scenarios::practical::{SensorGroups, state_group};

    /// The paper's design model for N drones (Table 1, alpha_F = 0, beta = 45 deg, 50 Hz).
    fn design_model(drones: usize) -> (DiscreteModel, FleetLayout) {
        let params = FleetParams::regular(drones, &Params::default());
        let f_s = params.f_s;
        let fleet = Fleet::new(params, 0.0).unwrap();
        let trim = fleet_trim(&fleet, 45f64.to_radians()).unwrap();
        let d = fleet_linearize(&fleet, &trim)
            .unwrap()
            .discretize(f_s)
            .unwrap();
        (d, fleet.layout())
    }

    /// Per-state measurement standard deviations of the sensor suite (angles in rad).
    fn suite_sigmas(layout: &FleetLayout) -> Vec<f64> {
        let groups = SensorGroups::SUITE.named();
        state_group(layout)
            .iter()
            .map(|&g| {
                let v = groups[g].1;
                // Groups 0, 1 are in m and m/s; 2..5 in deg and deg/s.
                if g >= 2 { v.to_radians() } else { v }
            })
            .collect()
    }

    /// Payload-force variance per axis (N^2): the paper's disturbance noise 0.1 N and a 0.25 N
    /// allowance for the unmodelled rest, as the brief gives it.
    const SIGMA_W2: f64 = 0.1 * 0.1 + 0.25 * 0.25;
    /// Process-noise floor per state (standard deviation): the integrators (positions, yaws) are
    /// not excited by the payload force, and the floor makes the DARE's (A, Q^{1/2}) have no
    /// unreachable mode on the unit circle.
    const Q_FLOOR: f64 = 1e-4;

    /// The brief's Q and R for the design model: Q = B_wd Sigma_w B_wd^T + q_floor^2 I,
    /// R = diag(sigma^2) of the suite; and the per-state sigmas.
    fn noise(d: &DiscreteModel, layout: &FleetLayout) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
        let n = d.a_d.nrows();
        let sig = suite_sigmas(layout);
        let q =
            &d.b_wd * d.b_wd.transpose() * SIGMA_W2 + DMatrix::identity(n, n) * (Q_FLOOR * Q_FLOOR);
        let r = DMatrix::from_diagonal(&DVector::from_iterator(n, sig.iter().map(|s| s * s)));
        (q, r, sig)
    }

    /// The steady filter of N = 2..4 drones exists and its predictor is stable.
    #[test]
    fn drone_model_filters_exist_for_two_to_four_drones() {
        for drones in 2..=4 {
            let (d, layout) = design_model(drones);
            let n = d.a_d.nrows();
            let (q, r, _) = noise(&d, &layout);
            let c = DMatrix::identity(n, n);
            let f = KalmanFilter::steady(&d.a_d, &d.b_ud, &c, &q, &r, &KalmanSettings::default())
                .unwrap();
            let rho = f.steady_spectral_radius().unwrap();
            let rho_check = spectral_radius(&(&d.a_d - &d.a_d * f.gain() * &c));
            println!(
                "drone N = {drones} (n = {n}): rho(A_d) = {:.6}, rho(A - A L C) = {rho:.6} (DARE), {rho_check:.6} (nalgebra eigenvalues)",
                spectral_radius(&d.a_d)
            );
            // Two eigenvalue routines on the same matrix: 1e-8.
            assert!(
                rho < 1.0 && (rho - rho_check).abs() < 1e-8,
                "{rho} {rho_check}"
            );
        }
    }

    #[test]
    fn drone_model_filter_matches_a_simulation() {
        let (d, layout) = design_model(2);
        let n = d.a_d.nrows();
        assert_eq!(n, 26);
        let (q, r, sig) = noise(&d, &layout);
        let c = DMatrix::identity(n, n);
        let mut filter =
            KalmanFilter::steady(&d.a_d, &d.b_ud, &c, &q, &r, &KalmanSettings::default()).unwrap();
        // Certainty-equivalent feedback keeps the simulated state bounded; the estimation error
        // does not depend on it (separation), it only exercises predict with real inputs.
        let lqr = solve_dare(
            &d.a_d,
            &d.b_ud,
            &DMatrix::identity(n, n),
            &DMatrix::identity(d.b_ud.ncols(), d.b_ud.ncols()),
            &DareSettings::default(),
        )
        .unwrap();
        let k = lqr.k;
        let sw = SIGMA_W2.sqrt();
        let steps = 200_000;
        let run = simulate(
            &mut filter,
            &d.a_d,
            &d.b_ud,
            &c,
            &|rng| &d.b_wd * (normals(rng, 3) * sw) + normals(rng, n) * Q_FLOOR,
            &|rng| DVector::from_iterator(n, normals(rng, n).iter().zip(&sig).map(|(e, s)| e * s)),
            &|z, _| -&k * z,
            steps,
            61,
        );
        let (err, tol) = check_run("drone N = 2", &filter, &d.a_d, &c, &r, &run, steps);
        println!(
            "drone N = 2: posterior std per state / sensor std: {:?}",
            (0..n)
                .map(|i| format!(
                    "{:.3}",
                    filter.covariance_posterior()[(i, i)].sqrt() / sig[i]
                ))
                .collect::<Vec<_>>()
        );
        assert!(err < tol);
    }
}

mod errors {
    use super::*;

    fn sys() -> Random {
        random_system(71, false)
    }

    fn steady(s: &Random) -> Result<KalmanFilter, EstimationError> {
        KalmanFilter::steady(&s.a, &s.b, &s.c, &s.q, &s.r, &KalmanSettings::default())
    }

    fn tv(s: &Random, p0: &DMatrix<f64>) -> Result<KalmanFilter, EstimationError> {
        KalmanFilter::time_varying(&s.a, &s.b, &s.c, &s.q, &s.r, p0, &KalmanSettings::default())
    }

    fn message(e: &EstimationError) -> String {
        let m = e.to_string();
        println!("{m}");
        m
    }

    #[test]
    fn shapes_name_the_matrix_and_sizes() {
        let s = sys();
        let mut bad = sys();
        bad.a = DMatrix::zeros(4, 3);
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Shape {
                    matrix: "A",
                    expected_rows: 4,
                    expected_cols: 4,
                    found_rows: 4,
                    found_cols: 3
                }
            ),
            "{e:?}"
        );
        assert_eq!(message(&e), "A is 4x3, expected 4x4");
        for (name, edit) in [
            (
                "B",
                &(|r: &mut Random| r.b = DMatrix::zeros(3, 2)) as &dyn Fn(&mut Random),
            ),
            ("C", &|r: &mut Random| r.c = DMatrix::zeros(2, 5)),
            ("Q", &|r: &mut Random| r.q = DMatrix::identity(3, 3)),
            ("R", &|r: &mut Random| r.r = DMatrix::identity(4, 4)),
        ] {
            let mut bad = sys();
            edit(&mut bad);
            let e = steady(&bad).unwrap_err();
            assert!(
                matches!(e, EstimationError::Shape { matrix, .. } if matrix == name),
                "{e:?}"
            );
            message(&e);
        }
        let e = tv(&s, &DMatrix::identity(3, 4)).unwrap_err();
        assert!(
            matches!(e, EstimationError::Shape { matrix: "P0", .. }),
            "{e:?}"
        );
        let mut f = tv(&s, &DMatrix::identity(4, 4)).unwrap();
        let e = f.set_model(&s.a, &DMatrix::zeros(4, 3)).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Shape {
                    matrix: "B",
                    found_cols: 3,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn empty_model() {
        let e = KalmanFilter::steady(
            &DMatrix::zeros(0, 0),
            &DMatrix::zeros(0, 0),
            &DMatrix::zeros(1, 0),
            &DMatrix::zeros(0, 0),
            &DMatrix::identity(1, 1),
            &KalmanSettings::default(),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::EmptyModel {
                    states: 0,
                    measurements: 1
                }
            ),
            "{e:?}"
        );
        let s = sys();
        let e = tv(
            &Random {
                c: DMatrix::zeros(0, 4),
                r: DMatrix::zeros(0, 0),
                ..s
            },
            &DMatrix::identity(4, 4),
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::EmptyModel {
                    states: 4,
                    measurements: 0
                }
            ),
            "{e:?}"
        );
        message(&e);
    }

    #[test]
    fn non_finite_entries_are_named() {
        let mut bad = sys();
        bad.q[(2, 1)] = f64::NAN;
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteMatrix {
                    matrix: "Q",
                    row: 2,
                    col: 1
                }
            ),
            "{e:?}"
        );
        assert_eq!(message(&e), "Q[2, 1] is not finite");
        let s = sys();
        let mut f = tv(&s, &DMatrix::identity(4, 4)).unwrap();
        let mut a = s.a.clone();
        a[(0, 3)] = f64::INFINITY;
        let e = f.set_model(&a, &s.b).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteMatrix {
                    matrix: "A",
                    row: 0,
                    col: 3
                }
            ),
            "{e:?}"
        );
        let mut z = [0.0; 4];
        let e = f.update(&[0.0, f64::NAN], &mut z).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteVector {
                    argument: "y",
                    index: 1,
                    ..
                }
            ),
            "{e:?}"
        );
        message(&e);
        let e = f.predict(&[f64::NEG_INFINITY, 0.0]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteVector {
                    argument: "v",
                    index: 0,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = f.reset(&[0.0, 0.0, 0.0, f64::NAN]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteVector {
                    argument: "z0",
                    index: 3,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn vector_lengths_are_checked() {
        let s = sys();
        let mut f = steady(&s).unwrap();
        let mut z = [0.0; 4];
        let e = f.update(&[0.0; 3], &mut z).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Length {
                    argument: "y",
                    expected: 2,
                    found: 3
                }
            ),
            "{e:?}"
        );
        assert_eq!(message(&e), "y has length 3, expected 2");
        let e = f.update(&[0.0; 2], &mut [0.0; 5]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Length {
                    argument: "z_out",
                    expected: 4,
                    found: 5
                }
            ),
            "{e:?}"
        );
        let e = f.predict(&[0.0]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Length {
                    argument: "v",
                    expected: 2,
                    found: 1
                }
            ),
            "{e:?}"
        );
        let e = f.reset(&[]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Length {
                    argument: "z0",
                    expected: 4,
                    found: 0
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn covariances_must_be_symmetric_and_definite() {
        let mut bad = sys();
        bad.r[(0, 1)] += 1e-3;
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NotSymmetric {
                    matrix: "R",
                    row: 1,
                    col: 0,
                    ..
                }
            ),
            "{e:?}"
        );
        message(&e);
        // Q with eigenvalue -0.01.
        let mut bad = sys();
        bad.q = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 0.5, -0.01, 1.0]));
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NotPositiveSemidefinite {
                    matrix: "Q",
                    pivot: 2,
                    ..
                }
            ),
            "{e:?}"
        );
        message(&e);
        // A singular positive semi-definite Q passes (within the tolerance).
        let mut ok = sys();
        ok.q = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 0.0, 1.0, 1.0]));
        assert!(steady(&ok).is_ok());
        let s = sys();
        let e = tv(&s, &(DMatrix::identity(4, 4) * -1.0)).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NotPositiveSemidefinite {
                    matrix: "P0",
                    pivot: 0,
                    ..
                }
            ),
            "{e:?}"
        );
        // R singular.
        let mut bad = sys();
        bad.r = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NotPositiveDefinite {
                    matrix: "R",
                    step: None,
                    pivot: 1,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(message(&e).contains("at construction"));
    }

    /// S = C P C^T + R loses definiteness to round-off when C P C^T is rank one and 2^100 times
    /// R: with Q = 2^100 the prior of step 1 is 2^100 + P+ = 2^100 exactly, so
    /// S = [[2^100 + 1, 2^100], [2^100, 2^100 + 1]] is 2^100 [[1, 1], [1, 1]] in floating point and
    /// its second Cholesky pivot is exactly 0.
    #[test]
    fn innovation_covariance_lost_to_round_off_names_the_step() {
        let c = DMatrix::from_column_slice(2, 1, &[1.0, 1.0]);
        let one = DMatrix::identity(1, 1);
        let q = &one * 2f64.powi(100);
        let mut f = KalmanFilter::time_varying(
            &one,
            &DMatrix::zeros(1, 0),
            &c,
            &q,
            &DMatrix::identity(2, 2),
            &one,
            &KalmanSettings::default(),
        )
        .unwrap();
        let mut z = [0.0];
        f.update(&[0.0, 0.0], &mut z).unwrap();
        let before = (
            f.covariance_prior().clone(),
            f.covariance_posterior().clone(),
            f.gain().clone(),
            f.step(),
            f.innovation_stats(),
        );
        let e = f.predict(&[]).unwrap_err();
        assert!(
            matches!(e, EstimationError::NotPositiveDefinite { step: Some(1), pivot: 1, value, .. } if value == 0.0),
            "{e:?}"
        );
        assert!(message(&e).contains("at step 1"));
        // The failed predict left the filter as it was.
        let after = (
            f.covariance_prior().clone(),
            f.covariance_posterior().clone(),
            f.gain().clone(),
            f.step(),
            f.innovation_stats(),
        );
        assert_eq!(after, before);
    }

    #[test]
    fn dare_failures_are_wrapped() {
        // An unstable mode no measurement sees: (A, C) is not detectable.
        let mut bad = sys();
        bad.a = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.5, 0.5, 0.5, 0.5]));
        bad.c = DMatrix::from_row_slice(2, 4, &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        let e = steady(&bad).unwrap_err();
        assert!(
            matches!(e, EstimationError::Dare(DareError::Unstabilizable { .. })),
            "{e:?}"
        );
        message(&e);
        let s = sys();
        let settings = KalmanSettings {
            dare: DareSettings {
                max_iterations: 0,
                ..DareSettings::default()
            },
            ..KalmanSettings::default()
        };
        let e = KalmanFilter::steady(&s.a, &s.b, &s.c, &s.q, &s.r, &settings).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::Dare(DareError::InvalidSettings {
                    field: "max_iterations",
                    ..
                })
            ),
            "{e:?}"
        );
    }

    #[test]
    fn settings_are_validated_and_deny_unknown_fields() {
        let s = sys();
        for t in [-1e-12, f64::NAN, 0.5] {
            let settings = KalmanSettings {
                symmetry_tolerance: t,
                ..KalmanSettings::default()
            };
            let e = KalmanFilter::steady(&s.a, &s.b, &s.c, &s.q, &s.r, &settings).unwrap_err();
            assert!(
                matches!(
                    e,
                    EstimationError::InvalidSettings {
                        field: "symmetry_tolerance",
                        ..
                    }
                ),
                "{e:?}"
            );
            message(&e);
        }
        use serde::Deserialize;
        use serde::de::value::{Error, MapDeserializer};
        let unknown =
            MapDeserializer::<_, Error>::new(vec![("symmetry_tolerence", 1e-9)].into_iter());
        let e = KalmanSettings::deserialize(unknown)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `symmetry_tolerence`"), "{e}");
        let known =
            MapDeserializer::<_, Error>::new(vec![("symmetry_tolerance", 1e-9)].into_iter());
        let k = KalmanSettings::deserialize(known).unwrap();
        assert_eq!(
            k,
            KalmanSettings {
                symmetry_tolerance: 1e-9,
                ..KalmanSettings::default()
            }
        );
    }

    #[test]
    fn update_twice_and_set_model_on_steady() {
        let s = sys();
        let mut f = steady(&s).unwrap();
        let mut z = [0.0; 4];
        f.update(&[0.1, 0.2], &mut z).unwrap();
        let e = f.update(&[0.1, 0.2], &mut z).unwrap_err();
        assert!(
            matches!(e, EstimationError::AlreadyUpdated { step: 0 }),
            "{e:?}"
        );
        message(&e);
        let e = f.set_model(&s.a, &s.b).unwrap_err();
        assert!(matches!(e, EstimationError::NotTimeVarying), "{e:?}");
        message(&e);
        // Both errors left the filter usable.
        f.predict(&[0.0, 0.0]).unwrap();
        f.update(&[0.1, 0.2], &mut z).unwrap();
        assert_eq!(f.innovation_stats().count, 2);
    }

    #[test]
    fn overflow_is_reported_not_propagated() {
        let s = sys();
        let mut f = steady(&s).unwrap();
        f.reset(&[1e300; 4]).unwrap();
        let mut z = [7.0; 4];
        // nu ~ 1e300: the NIS (|G^-1 nu|^2) overflows.
        let e = f.update(&[-1e300, 1e300], &mut z).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteResult {
                    what: "posterior estimate",
                    step: 0
                }
            ),
            "{e:?}"
        );
        assert_eq!(z, [7.0; 4], "z_out untouched on error");
        message(&e);
        let e = f.predict(&[1e308, 1e308]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteResult {
                    what: "prior estimate",
                    step: 1
                }
            ),
            "{e:?}"
        );
        assert_eq!(f.prior_estimate(), &[1e300; 4]);
        let mut f = tv(&s, &(DMatrix::identity(4, 4) * 1e300)).unwrap();
        f.set_model(&(&s.a * 1e10), &s.b).unwrap();
        let e = f.predict(&[0.0, 0.0]).unwrap_err();
        assert!(
            matches!(
                e,
                EstimationError::NonFiniteResult {
                    what: "prior covariance",
                    step: 1
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn no_inputs_and_one_state_work() {
        // p = 0 inputs, n = m = 1: a scalar random walk measured in noise has the closed-form
        // steady prior P = (Q + sqrt(Q^2 + 4 Q R)) / 2.
        let one = DMatrix::identity(1, 1);
        let (q, r) = (0.3, 2.0);
        let f = KalmanFilter::steady(
            &one,
            &DMatrix::zeros(1, 0),
            &one,
            &(&one * q),
            &(&one * r),
            &KalmanSettings::default(),
        )
        .unwrap();
        let p = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
        let err = (f.covariance_prior()[(0, 0)] - p).abs() / p;
        // The DARE's Newton-refined solution: round-off, 1e-12.
        assert!(err < 1e-12, "{err}");
        assert!((f.gain()[(0, 0)] - p / (p + r)).abs() < 1e-12);
    }
}
