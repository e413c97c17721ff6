//! Speed of the model: one f(x, u, w) evaluation (target <= 1 us median), one RK4 control period
//! (20 sub-steps, 80 evaluations), the mass matrix alone, and one Dual64 directional evaluation.

use criterion::{Criterion, criterion_group, criterion_main};
use rollnash_model::index::*;
use rollnash_model::num_dual::Dual64;
use rollnash_model::{Model, NU, NX, Params, integrate::rk4, split_state};
use std::hint::black_box;

/// Near the Table 1 trim with some motion, so no branch is trivially zero.
fn state() -> ([f64; NX], [f64; NU], [f64; 3]) {
    let mut x = [0.0; NX];
    for i in 0..NX {
        x[i] = 0.01 * (i as f64 + 1.0).sin();
    }
    x[pos(BETA1)] = 0.8;
    x[pos(BETA2)] = 0.77;
    x[pos(THETA1)] = 0.15;
    x[pos(THETA2)] = -0.15;
    let u = [6.45, 0.001, -0.002, 0.0005, 6.46, -0.001, 0.002, 0.0];
    (x, u, [0.0, 0.5, 0.0])
}

fn benches(c: &mut Criterion) {
    let model = Model::new(Params::default(), 0.0).unwrap();
    let (x, u, w) = state();
    c.bench_function("dynamics f(x,u,w)", |b| {
        b.iter(|| model.dynamics(black_box(&x), black_box(&u), black_box(&w)))
    });
    c.bench_function("rk4 control period (20 substeps)", |b| {
        b.iter(|| rk4(|s| model.dynamics(s, &u, &w), black_box(&x), 1.0 / 50.0, 20))
    });
    let (q, _) = split_state(&x);
    c.bench_function("mass matrix G(q)", |b| {
        b.iter(|| model.mass_matrix(black_box(&q)))
    });
    let xd: [Dual64; NX] =
        std::array::from_fn(|i| Dual64::new(x[i], if i == 3 { 1.0 } else { 0.0 }));
    let ud: [Dual64; NU] = std::array::from_fn(|i| Dual64::from(u[i]));
    let wd = [Dual64::from(w[0]), Dual64::from(w[1]), Dual64::from(w[2])];
    c.bench_function("dynamics Dual64 (one Jacobian column)", |b| {
        b.iter(|| model.dynamics(black_box(&xd), black_box(&ud), black_box(&wd)))
    });
}

criterion_group!(model_benches, benches);
criterion_main!(model_benches);
