//! Criterion benches of the dgame solver: the paper's size and scaling in N, n and P.
//!
//! Throughput is reported in "elements" = floating-point operations of one solve
//! ([`dgame::solve_flops`]), so criterion's `Melem/s` reads as Mflop/s.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dgame::{Game, Solver, SolverSettings, solve_flops};

fn solver(n: usize, m: &[usize], horizon: usize, affine: bool) -> (Solver, Vec<f64>) {
    let rg = common::random_game(7, n, m, horizon, false, affine);
    let mut s = Solver::new(
        Game::new(rg.spec).expect("valid game"),
        SolverSettings::default(),
    )
    .expect("settings");
    s.solve().expect("solvable");
    (s, rg.x0)
}

fn paper(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_N100_n26_P2_m4+4");
    g.sample_size(50)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let (mut s, x0) = solver(26, &[4, 4], 100, false);
    g.throughput(Throughput::Elements(solve_flops(26, 8, 2, 100) as u64));
    g.bench_function("solve", |b| {
        b.iter(|| s.solve().map(|_| ()).expect("solve"))
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("equilibrium", |b| {
        b.iter(|| s.equilibrium(&x0).map(|_| ()).expect("eq"))
    });
    let (mut sa, x0a) = solver(26, &[4, 4], 100, true);
    g.bench_function("solve_affine", |b| {
        b.iter(|| sa.solve().map(|_| ()).expect("solve"))
    });
    g.bench_function("update_feedforward", |b| {
        b.iter(|| sa.update_feedforward().map(|_| ()).expect("ff"))
    });
    let mut u = vec![0.0; 8];
    g.bench_function("first_stage_input", |b| {
        b.iter(|| sa.first_stage_input(&x0a, &mut u).expect("u0"))
    });
    let rg = common::random_game(7, 26, &[4, 4], 100, false, false);
    let game = Game::new(rg.spec).expect("valid");
    let settings = SolverSettings::default().with_compute_psi(true);
    let mut sp = Solver::new(game, settings).expect("settings");
    g.bench_function("solve_with_psi", |b| {
        b.iter(|| sp.solve().map(|_| ()).expect("solve"))
    });
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling");
    g.sample_size(15)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_millis(800));
    for nh in [25, 50, 100, 200, 400] {
        let (mut s, _) = solver(26, &[4, 4], nh, false);
        g.throughput(Throughput::Elements(solve_flops(26, 8, 2, nh) as u64));
        g.bench_with_input(BenchmarkId::new("N_n26_P2", nh), &nh, |b, _| {
            b.iter(|| s.solve().map(|_| ()).expect("solve"))
        });
    }
    for n in [13, 26, 52] {
        let (mut s, _) = solver(n, &[4, 4], 100, false);
        g.throughput(Throughput::Elements(solve_flops(n, 8, 2, 100) as u64));
        g.bench_with_input(BenchmarkId::new("n_N100_P2", n), &n, |b, _| {
            b.iter(|| s.solve().map(|_| ()).expect("solve"))
        });
    }
    for p in [2usize, 3, 4] {
        let m = vec![4; p];
        let (mut s, _) = solver(26, &m, 100, false);
        g.throughput(Throughput::Elements(solve_flops(26, 4 * p, p, 100) as u64));
        g.bench_with_input(BenchmarkId::new("P_N100_n26_m4", p), &p, |b, _| {
            b.iter(|| s.solve().map(|_| ()).expect("solve"))
        });
    }
    g.finish();
}

/// A paper-sized game with the block structure of the paper's linearized two-drone model: a
/// longitudinal block (12 states, 2 + 2 inputs) and a lateral one (14 states, 2 + 2 inputs), hidden
/// by a random permutation. `decoupled` solves the two sub-games; `dense` the full recursion.
fn decoupled(c: &mut Criterion) {
    let mut g = c.benchmark_group("decoupled_N100_n12+14_P2_m2+2+2+2");
    g.sample_size(50)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let p = common::planted(
        7,
        &[(12, vec![2, 2]), (14, vec![2, 2])],
        100,
        &common::Opts::new(false, false),
    );
    for (name, decouple) in [("decoupled", true), ("dense", false)] {
        let settings = SolverSettings::default().with_decouple(decouple);
        let mut s = Solver::new(Game::new(p.spec.clone()).expect("valid"), settings).expect("ok");
        assert_eq!(s.blocks().len(), if decouple { 2 } else { 1 });
        g.bench_function(name, |b| b.iter(|| s.solve().map(|_| ()).expect("solve")));
    }
    g.finish();
}

criterion_group!(benches, paper, scaling, decoupled);
criterion_main!(benches);
