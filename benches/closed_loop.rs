//! Closed-loop cost of the paper's scenario 2 (1500 control samples, 30,000 RK4 steps of the
//! nonlinear model, tensions, recording and metrics) with the real controllers:
//! - rolling Nash in `cached` mode (first-stage gain computed once; target <= 50 ms),
//! - the LQR baseline (same cost structure),
//! - rolling Nash in `resolve` mode, the game re-solved at every sample (target <= 2 s),
//! - and the floor: the plant integration alone over the same 1500 periods.
//!
//! Designs (trim, linearization, ZOH, gains) are computed once outside the timed loop.

use criterion::{Criterion, criterion_group, criterion_main};
use rollnash_model::integrate::rk4;
use rollnash_scenarios::config::{ControllerKind, ControllerMode, Scenario};
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::{SimOptions, paper_scenario2, simulate};
use std::hint::black_box;
use std::time::Duration;

fn scenario(kind: ControllerKind, mode: ControllerMode) -> Scenario {
    let mut s = paper_scenario2();
    s.controller.kind = kind;
    s.controller.mode = mode;
    s
}

fn bench(c: &mut Criterion) {
    let opts = SimOptions::default();
    let cases = [
        (
            "scenario2_nash_cached_1500_samples",
            ControllerKind::Nash,
            ControllerMode::Cached,
        ),
        (
            "scenario2_lqr_1500_samples",
            ControllerKind::Lqr,
            ControllerMode::Cached,
        ),
        (
            "scenario2_nash_resolve_1500_samples",
            ControllerKind::Nash,
            ControllerMode::Resolve,
        ),
    ];
    let mut group = c.benchmark_group("closed_loop");
    for (name, kind, mode) in cases {
        let s = scenario(kind, mode);
        let prepared = s.prepare().expect("scenario 2 prepares");
        let design = Design::for_scenario(&s).expect("scenario 2 designs");
        if mode == ControllerMode::Resolve {
            group
                .sample_size(10)
                .measurement_time(Duration::from_secs(20));
        } else {
            group
                .sample_size(20)
                .measurement_time(Duration::from_secs(5));
        }
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut ctrl = design.controller().expect("controller builds");
                let r = simulate(
                    &prepared.plant_model,
                    black_box(&prepared.realization),
                    ctrl.as_mut(),
                    &opts,
                );
                assert!(r.metrics.flags.completed);
                black_box(r.metrics.pos_rmse_m)
            })
        });
    }
    group.finish();

    // The floor: the same 1500 control periods of plant integration alone (trim input held; no
    // controller, tensions, recording or metrics).
    let prepared = paper_scenario2().prepare().expect("scenario 2 prepares");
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

criterion_group!(benches, bench);
criterion_main!(benches);
