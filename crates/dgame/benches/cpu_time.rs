//! CPU time per call of the hot paths, from `/proc/thread-self/schedstat` (Linux): the time this
//! thread actually ran, so the figure stays meaningful when other processes load the machine and
//! inflate criterion's wall-clock medians. Median over 7 batches of at least 200 calls.
//!
//! Then the paper-size dense solve against this core's measured peak ([`peak`]), in the same
//! command.
//!
//! `cargo bench -p dgame --bench cpu_time` (add `-- scaling` for the N, n and P series).

#[path = "../tests/common/mod.rs"]
mod common;
mod peak;

use dgame::{Game, Solver, SolverSettings, solve_flops};

/// Nanoseconds this thread has run on a CPU (`None` off Linux).
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Median CPU seconds per call of `f`.
fn per_call(mut f: impl FnMut()) -> Option<f64> {
    for _ in 0..50 {
        f();
    }
    let calls = 200;
    let mut batches = Vec::with_capacity(7);
    for _ in 0..7 {
        let t0 = cpu_ns()?;
        for _ in 0..calls {
            f();
        }
        batches.push((cpu_ns()? - t0) as f64 * 1e-9 / calls as f64);
    }
    batches.sort_by(f64::total_cmp);
    Some(batches[batches.len() / 2])
}

fn solver(n: usize, m: &[usize], horizon: usize, affine: bool, psi: bool) -> (Solver, Vec<f64>) {
    let rg = common::random_game(7, n, m, horizon, false, affine);
    let settings = SolverSettings::default().with_compute_psi(psi);
    let mut s = Solver::new(Game::new(rg.spec).expect("valid game"), settings).expect("settings");
    s.solve().expect("solvable");
    (s, rg.x0)
}

fn report(name: &str, secs: Option<f64>, flops: Option<f64>) {
    match (secs, flops) {
        (Some(t), Some(f)) => {
            println!("{name:40} {:9.3} us  {:6.2} GFLOP/s", t * 1e6, f / t * 1e-9)
        }
        (Some(t), None) => println!("{name:40} {:9.3} us", t * 1e6),
        (None, _) => println!("{name:40} (no /proc/thread-self/schedstat)"),
    }
}

fn main() {
    let scaling = std::env::args().any(|a| a == "scaling");
    if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average: {}", l.trim());
    }
    let fl = solve_flops(26, 8, 2, 100);
    let (mut s, _) = solver(26, &[4, 4], 100, false, false);
    let dense = per_call(|| {
        s.solve().expect("solve");
    });
    report("paper solve", dense, Some(fl));
    // The dense solve against the core's peak (target: 75 %), measured in this run.
    match (peak::measure(), dense) {
        (Some(p), Some(t)) => println!(
            "measured peak {:.1} GFLOP/s ({}); the paper solve ({:.1} Mflop in {:.3} ms) runs at {:.1} % of it",
            p.gflops,
            p.what,
            fl * 1e-6,
            t * 1e3,
            fl / t * 1e-9 / p.gflops * 100.0
        ),
        _ => println!("measured peak: not available on this CPU"),
    }
    let (mut sa, x0a) = solver(26, &[4, 4], 100, true, false);
    report(
        "paper solve_affine",
        per_call(|| {
            sa.solve().expect("solve");
        }),
        None,
    );
    report(
        "paper update_feedforward",
        per_call(|| {
            sa.update_feedforward().expect("ff");
        }),
        None,
    );
    report(
        "paper equilibrium",
        per_call(|| {
            sa.equilibrium(&x0a).expect("eq");
        }),
        None,
    );
    let (mut sp, _) = solver(26, &[4, 4], 100, false, true);
    report(
        "paper solve_with_psi",
        per_call(|| {
            sp.solve().expect("solve");
        }),
        None,
    );
    if !scaling {
        return;
    }
    for nh in [25, 50, 100, 200, 400] {
        let (mut s, _) = solver(26, &[4, 4], nh, false, false);
        let fl = solve_flops(26, 8, 2, nh);
        report(
            &format!("N = {nh} (n 26, P 2)"),
            per_call(|| {
                s.solve().expect("solve");
            }),
            Some(fl),
        );
    }
    for n in [13, 26, 52] {
        let (mut s, _) = solver(n, &[4, 4], 100, false, false);
        let fl = solve_flops(n, 8, 2, 100);
        report(
            &format!("n = {n} (N 100, P 2)"),
            per_call(|| {
                s.solve().expect("solve");
            }),
            Some(fl),
        );
    }
    for p in [2usize, 3, 4] {
        let (mut s, _) = solver(26, &vec![4; p], 100, false, false);
        let fl = solve_flops(26, 4 * p, p, 100);
        report(
            &format!("P = {p} (N 100, n 26, m 4)"),
            per_call(|| {
                s.solve().expect("solve");
            }),
            Some(fl),
        );
    }
}
