//! Closed-loop cost of scenario 2 (1500 samples, 30,000 RK4 steps of the nonlinear model) with a
//! cheap fixed-gain test controller: u = u_eq - K (x - x_ref) with a dense 8x26 K (attitude PD and
//! altitude PD entries, zeros elsewhere, all 208 products evaluated). It measures the plant
//! simulation, tension evaluation, recording and metrics, i.e. everything but the controller design.
//! The divergence bounds are lifted so that the run always covers all 1500 samples (the test
//! controller does not hold the horizontal position against the disturbance). Target: <= 50 ms.
//! A second benchmark times the plant integration alone over the same 1500 periods (the floor).

use criterion::{Criterion, criterion_group, criterion_main};
use rollnash_model::index::{
    FZ1, FZ2, MX1, MX2, MY1, MY2, MZ1, MZ2, PHI1, PHI2, PSI1, PSI2, THETA1, THETA2, Z1, pos, vel,
};
use rollnash_model::integrate::rk4;
use rollnash_model::{NU, NX};
use rollnash_scenarios::{Controller, ControllerError, SimOptions, paper_scenario2, simulate};
use std::hint::black_box;

struct FixedGain {
    u_eq: [f64; NU],
    k: [[f64; NX]; NU],
}

impl FixedGain {
    fn new(u_eq: [f64; NU]) -> Self {
        let mut k = [[0.0; NX]; NU];
        let (kp, kd) = (0.05, 0.015);
        for (input, coord) in [
            (MX1, PHI1),
            (MY1, THETA1),
            (MZ1, PSI1),
            (MX2, PHI2),
            (MY2, THETA2),
            (MZ2, PSI2),
        ] {
            k[input][pos(coord)] = kp;
            k[input][vel(coord)] = kd;
        }
        for input in [FZ1, FZ2] {
            k[input][pos(Z1)] = 2.0;
            k[input][vel(Z1)] = 1.5;
        }
        Self { u_eq, k }
    }
}

impl Controller for FixedGain {
    fn name(&self) -> &str {
        "fixed-gain"
    }
    fn control(
        &mut self,
        _j: usize,
        x: &[f64; NX],
        refs: &[[f64; NX]],
    ) -> Result<[f64; NU], ControllerError> {
        let r = refs
            .first()
            .ok_or_else(|| ControllerError::InvalidInput("empty reference window".into()))?;
        let mut u = self.u_eq;
        for i in 0..NU {
            let mut s = 0.0;
            for k in 0..NX {
                s += self.k[i][k] * (x[k] - r[k]);
            }
            u[i] -= s;
        }
        Ok(u)
    }
}

fn bench(c: &mut Criterion) {
    let scenario = paper_scenario2();
    let prepared = match scenario.prepare() {
        Ok(p) => p,
        Err(e) => panic!("scenario 2 does not prepare: {e}"),
    };
    let opts = SimOptions {
        max_position_error_m: f64::INFINITY,
        ..SimOptions::default()
    };
    let mut ctrl = FixedGain::new(prepared.design_trim.u);
    let check = simulate(
        &prepared.plant_model,
        &prepared.realization,
        &mut ctrl,
        &opts,
    );
    assert!(
        check.metrics.flags.completed,
        "bench run stopped early: {:?}",
        check.metrics.flags
    );
    c.bench_function("scenario2_closed_loop_fixed_gain_1500_samples", |b| {
        b.iter(|| {
            let r = simulate(
                &prepared.plant_model,
                black_box(&prepared.realization),
                &mut ctrl,
                &opts,
            );
            black_box(r.metrics.pos_rmse_m)
        })
    });
    // The floor: the same 1500 control periods of plant integration alone (no controller, tensions,
    // recording or metrics), to show how much of the closed loop is the model's RK4.
    let u = prepared.design_trim.u;
    let w = prepared.realization.w.clone();
    let model = &prepared.plant_model;
    c.bench_function("scenario2_plant_rk4_only_1500_periods", |b| {
        b.iter(|| {
            let mut x = prepared.realization.x0;
            for wj in &w {
                x = match rk4(|s| model.dynamics(s, &u, wj), &x, 0.02, 20) {
                    Ok(next) => next,
                    Err(_) => break,
                };
            }
            black_box(x[0])
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
