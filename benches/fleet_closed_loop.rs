//! Closed-loop cost of the paper's scenario 2 (1500 control samples, 30,000 RK4 steps, tensions,
//! recording and metrics) with N drones, `cached` rolling Nash (the first-stage gain), against the
//! two-drone paper pipeline measured in the same run (targets in docs/performance.md). For two
//! drones the loop integrates the closed-form model; `n_drone_model_2_drones` times the same loop
//! on the N-drone model.
//!
//! Designs are computed once outside the timed loop, as in `closed_loop`. A second group times
//! the scheduled designs of the time-varying scenarios.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rollnash_scenarios::config::ControllerMode;
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::fleet_scenario::{fleet_controller, prepare_fleet};
use rollnash_scenarios::fleet_sim::{Trajectory, run_fleet, run_plant};
use rollnash_scenarios::{SimOptions, paper_scenario2, simulate};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut s = paper_scenario2();
    s.controller.mode = ControllerMode::Cached;
    let opts = SimOptions::default();
    let mut group = c.benchmark_group("fleet_closed_loop_scenario2_cached");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));

    // The baseline: the two-drone paper pipeline.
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
    // Two drones on the N-drone model itself (what the loop integrated for every N before it took
    // the closed form for two drones): the price of the general model.
    {
        let mut s2 = s.clone();
        s2.drones = Some(2);
        let setup = prepare_fleet(&s2, &files, 2, &[]).expect("N-drone design");
        let mut traj = Trajectory::default();
        group.bench_function("n_drone_model_2_drones", |b| {
            b.iter(|| {
                let mut control = fleet_controller(&s2, &setup).expect("controller");
                let r = run_plant(
                    &setup.plant,
                    &setup.plant_trim,
                    &setup.design,
                    &mut control,
                    black_box(&setup.leader),
                    opts.substeps,
                    None,
                    Some(&mut traj),
                )
                .expect("sizes agree");
                assert!(r.metrics.flags.completed);
                black_box(r.metrics.pos_rmse_m)
            })
        });
    }
    for n in [2, 3, 4, 6] {
        let mut sn = s.clone();
        sn.drones = Some(n);
        let setup = prepare_fleet(&sn, &files, n, &[]).expect("N-drone design");
        let mut traj = Trajectory::default();
        group.bench_with_input(BenchmarkId::new("n_drones", n), &n, |b, _| {
            b.iter(|| {
                let mut control = fleet_controller(&sn, &setup).expect("controller");
                let r = run_fleet(
                    &setup.plant,
                    &setup.plant_trim,
                    &setup.design,
                    &mut control,
                    black_box(&setup.leader),
                    opts.substeps,
                    Some(&mut traj),
                )
                .expect("sizes agree");
                assert!(r.metrics.flags.completed);
                black_box(r.metrics.pos_rmse_m)
            })
        });
    }
    group.finish();

    // The scheduled designs of a run: every distinct scheduled point designed once
    // (trim, linearization, ZOH, Nash gain, DARE) for `frozen` and `ltv`. The pickup has 2 points;
    // the turning star one per distinct angle of its ramps.
    let mut group = c.benchmark_group("fleet_schedule_build");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for file in ["payload-pickup.toml", "turning-formation-star.toml"] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(file);
        let mut sc = rollnash_scenarios::Scenario::from_path(&path).expect("shipped scenario");
        sc.controller.adaptation = rollnash_scenarios::config::Adaptation::Frozen;
        let files = sc.load_files().expect("its files");
        let n = sc.drone_count().expect("an N-drone scenario");
        let points = prepare_fleet(&sc, &files, n, &[])
            .expect("designs")
            .schedule
            .map_or(0, |s| s.designs.len());
        group.bench_function(format!("{file} ({points} points)"), |b| {
            b.iter(|| {
                let setup = prepare_fleet(black_box(&sc), &files, n, &[]).expect("designs");
                black_box(setup.schedule.map_or(0, |s| s.designs.len()))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
