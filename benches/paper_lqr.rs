//! Criterion bench of the DARE / LQR design on the paper's problem (26 states, 8 inputs, the Table 1
//! ZOH model and the centralized weights).

use criterion::{Criterion, criterion_group, criterion_main};
use rollnash_baselines::{DareSettings, Lqr, solve_dare};
use rollnash_linearize::design_point;
use rollnash_model::{Model, Params};
use rollnash_scenarios::weights::PaperWeights;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let model = Model::new(Params::default(), 0.0).expect("Table 1 is valid");
    let (_, _, dis) = design_point(&model, 45f64.to_radians(), 50.0).expect("design point");
    let w = PaperWeights::new(1.0, 1.0);
    let (q, r) = w.lqr_weights().expect("finite weights");
    let settings = DareSettings::default();
    c.bench_function("solve_dare (paper LQR, 26x8)", |bch| {
        bch.iter(|| {
            solve_dare(black_box(&dis.a_d), black_box(&dis.b_ud), &q, &r, &settings).expect("dare")
        })
    });
    let lqr = Lqr::design(&dis.a_d, &dis.b_ud, &q, &r).expect("lqr");
    let x = [0.01; 26];
    let mut u = [0.0; 8];
    c.bench_function("Lqr::control (8x26)", |bch| {
        bch.iter(|| {
            lqr.control(black_box(&x), black_box(&mut u))
                .expect("lengths")
        })
    });
}

criterion_group!(dare_benches, benches);
criterion_main!(dare_benches);
