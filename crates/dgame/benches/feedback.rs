//! Feedback against open-loop solve at the paper's size (N = 100, n = 26, P = 2, m = 4 + 4, random
//! well-conditioned data as in the `dgame` bench), in the same run: criterion's wall-clock medians,
//! then the CPU time per solve of this thread (`/proc/thread-self/schedstat`, as the `cpu_time`
//! bench), which stays meaningful when other processes load the machine.
//!
//! `cargo bench -p dgame --bench feedback`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Duration;

use criterion::{Criterion, criterion_group};
use dgame::{FeedbackSettings, FeedbackSolver, Game, Solver, SolverSettings};

fn solvers(affine: bool) -> (Solver, FeedbackSolver) {
    let rg = common::random_game(7, 26, &[4, 4], 100, false, affine);
    let game = Game::new(rg.spec).expect("valid game");
    let mut ol = Solver::new(game.clone(), SolverSettings::default()).expect("settings");
    ol.solve().expect("solvable");
    let mut fb = FeedbackSolver::new(game, FeedbackSettings::default()).expect("settings");
    fb.solve().expect("solvable");
    (ol, fb)
}

fn paper(c: &mut Criterion) {
    let mut g = c.benchmark_group("feedback_vs_open_loop_N100_n26_P2_m4+4");
    g.sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for affine in [false, true] {
        let (mut ol, mut fb) = solvers(affine);
        let tag = if affine { "_affine" } else { "" };
        g.bench_function(format!("open_loop_solve{tag}"), |b| {
            b.iter(|| ol.solve().map(|_| ()).expect("solve"))
        });
        g.bench_function(format!("feedback_solve{tag}"), |b| {
            b.iter(|| fb.solve().map(|_| ()).expect("solve"))
        });
    }
    g.finish();
}

/// Nanoseconds this thread has run on a CPU (`None` off Linux).
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Median CPU seconds per call of `f` over 7 batches of 100 calls.
fn per_call(mut f: impl FnMut()) -> Option<f64> {
    for _ in 0..20 {
        f();
    }
    let mut batches = Vec::with_capacity(7);
    for _ in 0..7 {
        let t0 = cpu_ns()?;
        for _ in 0..100 {
            f();
        }
        batches.push((cpu_ns()? - t0) as f64 * 1e-9 / 100.0);
    }
    batches.sort_by(f64::total_cmp);
    Some(batches[batches.len() / 2])
}

fn cpu_times() {
    if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average: {}", l.trim());
    }
    for affine in [false, true] {
        let (mut ol, mut fb) = solvers(affine);
        let t_ol = per_call(|| {
            ol.solve().expect("solve");
        });
        let t_fb = per_call(|| {
            fb.solve().expect("solve");
        });
        match (t_ol, t_fb) {
            (Some(a), Some(b)) => println!(
                "CPU time per solve (affine {affine}): open-loop {:.1} us, feedback {:.1} us, ratio {:.3}",
                a * 1e6,
                b * 1e6,
                b / a
            ),
            _ => println!("(no /proc/thread-self/schedstat)"),
        }
    }
}

criterion_group!(benches, paper);

fn main() {
    cpu_times();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
