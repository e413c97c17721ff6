//! Criterion benches of the full linearization pipeline: trim (Gauss-Newton with AD Jacobian),
//! AD Jacobians A/B_u/B_w (37 Dual64 passes), ZOH discretization (34x34 matrix exponential),
//! each alone and all together (`design_point`).

use criterion::{Criterion, criterion_group, criterion_main};
use rollnash_linearize::{design_point, linearize, trim};
use rollnash_model::{Model, Params};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let model = Model::new(Params::default(), 0.0).expect("Table 1 is valid");
    let beta = 45f64.to_radians();
    let t = trim(&model, beta).expect("trim");
    let lin = linearize(&model, &t).expect("linearize");
    c.bench_function("trim (Table 1, beta 45 deg)", |b| {
        b.iter(|| trim(black_box(&model), black_box(beta)).expect("trim"))
    });
    c.bench_function("linearize (AD A, B_u, B_w)", |b| {
        b.iter(|| linearize(black_box(&model), black_box(&t)).expect("linearize"))
    });
    c.bench_function("discretize (ZOH expm, 50 Hz)", |b| {
        b.iter(|| black_box(&lin).discretize(black_box(50.0)).expect("zoh"))
    });
    c.bench_function("design_point (trim + AD + ZOH)", |b| {
        b.iter(|| {
            design_point(black_box(&model), black_box(beta), black_box(50.0)).expect("design")
        })
    });
}

criterion_group!(linearize_benches, benches);
criterion_main!(linearize_benches);
