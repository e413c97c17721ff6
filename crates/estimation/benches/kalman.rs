//! One update + predict step of the steady and the time-varying filter on the design models
//! of N = 2 (n = 26) and N = 4 (n = 46) drones, C = I, the brief's Q and the sensor suite's R.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use rollnash_estimation::{KalmanFilter, KalmanSettings};
use rollnash_linearize::{fleet_linearize, fleet_trim};
use rollnash_model::{Fleet, FleetParams, Params};
use rollnash_scenarios::practical::{SensorGroups, state_group};
use std::hint::black_box;

/// (A_d, B_ud, Q, R) of N drones at the paper's design point.
fn model(drones: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let params = FleetParams::regular(drones, &Params::default());
    let f_s = params.f_s;
    let fleet = Fleet::new(params, 0.0).expect("Table 1 is valid");
    let trim = fleet_trim(&fleet, 45f64.to_radians()).expect("trim");
    let d = fleet_linearize(&fleet, &trim)
        .and_then(|l| l.discretize(f_s))
        .expect("design model");
    let n = d.a_d.nrows();
    let groups = SensorGroups::SUITE.named();
    let sig = state_group(&fleet.layout()).into_iter().map(|g| {
        let v = groups[g].1;
        if g >= 2 { v.to_radians() } else { v }
    });
    let r = DMatrix::from_diagonal(&DVector::from_iterator(n, sig.map(|s| s * s)));
    let q = &d.b_wd * d.b_wd.transpose() * (0.1f64.powi(2) + 0.25f64.powi(2))
        + DMatrix::identity(n, n) * 1e-8;
    (d.a_d, d.b_ud, q, r)
}

fn benches(c: &mut Criterion) {
    for drones in [2, 4] {
        let (a, b, q, r) = model(drones);
        let (n, p) = (a.nrows(), b.ncols());
        let cm = DMatrix::identity(n, n);
        let settings = KalmanSettings::default();
        let steady = KalmanFilter::steady(&a, &b, &cm, &q, &r, &settings).expect("steady");
        let tv =
            KalmanFilter::time_varying(&a, &b, &cm, &q, &r, steady.covariance_prior(), &settings)
                .expect("time-varying");
        let y: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64).sin()).collect();
        let v = vec![0.0; p];
        let mut z = vec![0.0; n];
        for (name, mut f) in [("steady", steady), ("time-varying", tv)] {
            c.bench_function(&format!("{name} update+predict, n = {n}"), |bench| {
                bench.iter(|| {
                    f.update(black_box(&y), &mut z).expect("update");
                    f.predict(black_box(&v)).expect("predict");
                    black_box(z[0])
                })
            });
        }
    }
}

criterion_group!(kalman_benches, benches);
criterion_main!(kalman_benches);
