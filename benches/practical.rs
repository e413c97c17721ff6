//! Closed-loop cost of the practical constraints (targets in docs/performance.md): the paper's
//! scenario 2 (1500 control samples, 30,000 RK4 steps) with rolling Nash's first-stage gain, on
//! the one closed loop with two drones (the closed-form plant; the N-drone model under wind),
//! against the two-drone paper pipeline measured in the same run.
//!
//! Designs, the Kalman filter's DARE and the wind field are computed once outside the timed loop
//! (each iteration runs on a fresh copy of the constraints, so that every run draws the same
//! noise).

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::fleet_scenario::{constraints_for, fleet_controller, prepare_fleet};
use rollnash_scenarios::fleet_sim::{Trajectory, run_fleet_with};
use rollnash_scenarios::practical::{
    ActuatorSpec, CommSpec, EstimatorKind, Intensity, SensorSpec, TurbulenceSpec, WindSpec,
};
use rollnash_scenarios::{Scenario, SimOptions, paper_scenario2, simulate};
use std::hint::black_box;
use std::time::Duration;

fn variants(s: &Scenario) -> Vec<(&'static str, Scenario)> {
    let with = |f: &dyn Fn(&mut Scenario)| {
        let mut v = s.clone();
        v.drones = Some(2);
        f(&mut v);
        v
    };
    let sensors = SensorSpec::default();
    let kalman = SensorSpec {
        estimator: EstimatorKind::Kalman,
        ..SensorSpec::default()
    };
    let comm = CommSpec {
        delay_samples: 5,
        loss: 0.1,
        ..CommSpec::default()
    };
    let wind = WindSpec {
        turbulence: Some(TurbulenceSpec::of(Intensity::Moderate)),
        ..WindSpec::default()
    };
    vec![
        ("n_drone_loop_no_constraints", with(&|_| {})),
        // A table at its neutral value: the links run (and cost) but delay and lose nothing.
        (
            "neutral_communication",
            with(&|v| v.communication = Some(CommSpec::default())),
        ),
        ("sensor_noise", with(&|v| v.sensors = Some(sensors.clone()))),
        (
            "sensor_noise_kalman",
            with(&|v| v.sensors = Some(kalman.clone())),
        ),
        (
            "delay5_loss0.1_distributed",
            with(&|v| v.communication = Some(comm.clone())),
        ),
        (
            "saturation",
            with(&|v| v.actuators = Some(ActuatorSpec::default())),
        ),
        ("dryden_moderate", with(&|v| v.wind = Some(wind.clone()))),
        (
            "all_on",
            with(&|v| {
                v.sensors = Some(kalman.clone());
                v.communication = Some(comm.clone());
                v.actuators = Some(ActuatorSpec::default());
                v.wind = Some(wind.clone());
            }),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let mut s = paper_scenario2();
    s.controller.mode = ControllerMode::Cached;
    let opts = SimOptions::default();
    let mut group = c.benchmark_group("practical_scenario2_cached");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));

    let prepared = s.prepare().expect("scenario 2 prepares");
    let design = Design::for_scenario(&s).expect("scenario 2 designs");
    group.bench_function("paper_pipeline_2_drones", |b| {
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

    let files = s.load_files().expect("no files");
    for (name, v) in variants(&s) {
        let setup = prepare_fleet(&v, &files, 2, &[]).expect("design");
        let constraints = constraints_for(&v, &setup).expect("constraints");
        let mut traj = Trajectory::default();
        group.bench_function(name, |b| {
            b.iter_batched(
                || {
                    (
                        fleet_controller(&v, &setup).expect("controller"),
                        constraints.clone(),
                    )
                },
                |(mut control, mut constraints)| {
                    let r = run_fleet_with(
                        &setup.plant,
                        &setup.plant_trim,
                        &setup.design,
                        &mut control,
                        black_box(&setup.leader),
                        opts.substeps,
                        Some(&mut constraints),
                        Some(&mut traj),
                    )
                    .expect("sizes agree");
                    black_box(r.metrics.pos_rmse_m)
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
