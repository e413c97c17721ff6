//! Criterion bench of the N-drone rolling Nash game (issue 12): one full solve of the game of N
//! drones (horizon 100, n = 6 + 10N states, 4N inputs) for N = 2..8, dense and decoupled (dgame
//! splits it when it decouples), and the cached mode's per-sample cost (the first-stage input from a
//! solved game). A `resolve`-mode control call is one solve.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rollnash_model::{FleetParams, Params};
use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_game};
use std::hint::black_box;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("fleet_game_N100");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4));
    for n in [2usize, 3, 4, 5, 6, 8] {
        let spec = FleetDesignSpec::paper(n);
        let g =
            fleet_game(&FleetParams::regular(n, &Params::default()), &spec).expect("N-drone game");
        for decouple in [false, true] {
            let settings = dgame::SolverSettings::default().with_decouple(decouple);
            let mut solver = dgame::Solver::new(g.game.clone(), settings).expect("solver");
            solver.solve().expect("solves");
            let name = if decouple {
                "solve_decoupled"
            } else {
                "solve_dense"
            };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| solver.solve().map(|_| ()).expect("solve"))
            });
            if decouple {
                let x0 = vec![0.01; g.game.state_dim()];
                let mut u = vec![0.0; g.game.total_inputs()];
                group.bench_with_input(BenchmarkId::new("first_stage_input", n), &n, |b, _| {
                    b.iter(|| {
                        solver
                            .first_stage_input(black_box(&x0), &mut u)
                            .expect("solved")
                    })
                });
            }
        }
    }
    group.finish();
}

criterion_group!(fleet_benches, benches);
criterion_main!(fleet_benches);
