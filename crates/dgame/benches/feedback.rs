//! Feedback against open-loop solve at the paper's size (N = 100, n = 26, P = 2, m = 4 + 4), in the
//! same run, on two games: the paper's own (`data/paper_game.json`, written by
//! `cargo xtask gains --export-game`; both solvers split it into its 12- and 14-state blocks) and a
//! random dense one (well-conditioned data as in the `dgame` bench; no split). Criterion's
//! wall-clock medians, then the CPU time per solve of this thread (`/proc/thread-self/schedstat`, as
//! the `cpu_time` bench), which stays meaningful when other processes load the machine, and the
//! stationary feedback solve of the paper game (iterations, time); then the stationary solve by each
//! method, split and dense (criterion); last, the paper game's split open-loop solve against the
//! same recursion in NumPy (`baselines/numpy_open_loop.py`, run with `$ROLLNASH_PYTHON`, default
//! `python3`, when it has numpy; same blocks, same protocol: median of 7 batches of 20 solves).
//!
//! `cargo bench -p dgame --bench feedback`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Duration;

use criterion::{Criterion, criterion_group};
use dgame::{Game, Solver, SolverSettings};

/// The paper's game (regulation: no references; `affine` adds a constant reference per player).
fn paper_game(affine: bool) -> Game {
    let file: dgame::json::GameFile =
        serde_json::from_str(include_str!("data/paper_game.json")).expect("paper game JSON");
    let mut game = file.to_game().expect("valid game").0;
    if affine {
        for i in 0..game.players() {
            let mut r = game.reference_mut(i).expect("player");
            for k in 0..r.ncols() {
                r[(0, k)] = 0.5 + 0.1 * i as f64;
                r[(4, k)] = -0.3;
            }
        }
    }
    game
}

/// The random dense game of the paper's size.
fn random_game(affine: bool) -> Game {
    let rg = common::random_game(7, 26, &[4, 4], 100, false, affine);
    Game::new(rg.spec).expect("valid game")
}

fn solvers(game: Game) -> (Solver, Solver) {
    let mut ol = Solver::new(game.clone(), SolverSettings::default()).expect("settings");
    ol.solve().expect("solvable");
    let mut fb = Solver::new(game, SolverSettings::feedback()).expect("settings");
    fb.solve().expect("solvable");
    (ol, fb)
}

fn paper(c: &mut Criterion) {
    let mut g = c.benchmark_group("feedback_vs_open_loop_N100_n26_P2_m4+4");
    g.sample_size(30)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for (name, affine) in [
        ("paper", false),
        ("paper", true),
        ("random", false),
        ("random", true),
    ] {
        let game = if name == "paper" {
            paper_game(affine)
        } else {
            random_game(affine)
        };
        let (mut ol, mut fb) = solvers(game);
        let tag = format!("_{name}{}", if affine { "_affine" } else { "" });
        g.bench_function(format!("open_loop_solve{tag}"), |b| {
            b.iter(|| ol.solve().map(|_| ()).expect("solve"))
        });
        g.bench_function(format!("feedback_solve{tag}"), |b| {
            b.iter(|| fb.solve().map(|_| ()).expect("solve"))
        });
    }
    g.finish();
}

/// The stationary feedback Nash solve of the paper game by each method, split into its two
/// blocks (the default) and dense: the dense fixed-point iteration is the solve as it was before
/// the Lyapunov iterations and the split.
fn stationary(c: &mut Criterion) {
    use dgame::StationaryMethod;
    let mut g = c.benchmark_group("stationary_feedback_paper_n26_P2");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let game = paper_game(false);
    for (name, method) in [
        ("lyapunov", StationaryMethod::Lyapunov),
        ("fixed_point", StationaryMethod::FixedPoint),
    ] {
        for (layout, decouple) in [("split", true), ("dense", false)] {
            let settings = SolverSettings::feedback()
                .with_stationary_method(method)
                .with_decouple(decouple);
            let st = dgame::stationary_feedback_nash(&game, settings).expect("converges");
            println!(
                "stationary {name} {layout}: {:?} after {} steps, residual {:.2e}",
                st.method, st.iterations, st.residual
            );
            g.bench_function(format!("{name}_{layout}"), |b| {
                b.iter(|| dgame::stationary_feedback_nash(&game, settings).expect("converges"))
            });
        }
    }
    g.finish();
}

/// Nanoseconds this thread has run on a CPU (`None` off Linux).
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// CPU seconds per call of `a` and of `b`: the fastest of 15 interleaved batches of 50 calls each
/// (the minimum, not the median: on a shared machine a batch can only be slowed down, by the
/// other processes' use of the caches and the core's other hyperthread).
fn per_call_pair(mut a: impl FnMut(), mut b: impl FnMut()) -> Option<(f64, f64)> {
    for _ in 0..20 {
        a();
        b();
    }
    let (mut ta, mut tb) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..15 {
        let t0 = cpu_ns()?;
        for _ in 0..50 {
            a();
        }
        let t1 = cpu_ns()?;
        for _ in 0..50 {
            b();
        }
        let t2 = cpu_ns()?;
        ta = ta.min((t1 - t0) as f64 * 1e-9 / 50.0);
        tb = tb.min((t2 - t1) as f64 * 1e-9 / 50.0);
    }
    Some((ta, tb))
}

fn cpu_times() {
    if let Ok(l) = std::fs::read_to_string("/proc/loadavg") {
        println!("load average: {}", l.trim());
    }
    for (name, affine) in [
        ("paper", false),
        ("paper", true),
        ("random", false),
        ("random", true),
    ] {
        let game = if name == "paper" {
            paper_game(affine)
        } else {
            random_game(affine)
        };
        let (mut ol, mut fb) = solvers(game);
        let blocks = (ol.blocks().len(), fb.blocks().len());
        let t = per_call_pair(
            || {
                ol.solve().expect("solve");
            },
            || {
                fb.solve().expect("solve");
            },
        );
        match t {
            Some((a, b)) => println!(
                "CPU time per solve ({name}, affine {affine}, blocks open-loop/feedback {blocks:?}): open-loop {:.1} us, feedback {:.1} us, ratio {:.3}",
                a * 1e6,
                b * 1e6,
                b / a
            ),
            _ => println!("(no /proc/thread-self/schedstat)"),
        }
    }
    // The stationary feedback Nash gains of the paper game (coupled Riccati iteration).
    let game = paper_game(false);
    let st = dgame::stationary_feedback_nash(&game, SolverSettings::feedback()).expect("converges");
    let t = per_call_pair(
        || {},
        || {
            dgame::stationary_feedback_nash(&game, SolverSettings::feedback()).expect("converges");
        },
    )
    .map(|(_, t)| t);
    if let Some(t) = t {
        println!(
            "stationary feedback Nash (paper game): {} iterations, residual {:.2e}, spectral radius {:.6}, CPU {:.2} ms",
            st.iterations,
            st.residual,
            st.spectral_radius,
            t * 1e3
        );
    }
}

criterion_group!(benches, paper, stationary);

/// The paper game's split open-loop solve against NumPy's, in this command.
fn against_numpy() {
    let game = paper_game(false);
    let blocks = dgame::decoupled_blocks(&game);
    let (offs, dims) = (game.input_offsets().to_vec(), game.input_dims().to_vec());
    let spec: Vec<serde_json::Value> = blocks
        .iter()
        .map(|b| {
            let local: Vec<Vec<usize>> = (0..game.players())
                .map(|i| {
                    (b.inputs().iter())
                        .filter(|&&u| u >= offs[i] && u < offs[i] + dims[i])
                        .map(|&u| u - offs[i])
                        .collect()
                })
                .collect();
            serde_json::json!({"states": b.states(), "inputs": local})
        })
        .collect();
    let python = std::env::var("ROLLNASH_PYTHON").unwrap_or_else(|_| "python3".into());
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/benches");
    let out = std::process::Command::new(&python)
        .arg(format!("{dir}/baselines/numpy_open_loop.py"))
        .arg(format!("{dir}/data/paper_game.json"))
        .arg(serde_json::Value::from(spec).to_string())
        .output();
    let text = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            return println!(
                "NumPy comparison skipped: {python} failed (numpy installed? set ROLLNASH_PYTHON): {}",
                err.lines().last().unwrap_or("")
            );
        }
        Err(e) => return println!("NumPy comparison skipped: cannot run {python} ({e})"),
    };
    let value = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse::<f64>().ok())
    };
    let (Some(numpy_s), Some(numpy_h)) = (value("numpy_median_s"), value("numpy_first_gain"))
    else {
        return println!("NumPy comparison skipped: unexpected output {text:?}");
    };
    let mut ol = Solver::new(game, SolverSettings::default()).expect("settings");
    ol.solve().expect("solvable");
    let h = ol.first_stage_gain().expect("solved");
    let ours_h = (0..h.nrows())
        .flat_map(|r| (0..h.ncols()).map(move |c| (r, c)))
        .fold(0.0f64, |m, (r, c)| m.max(h[(r, c)].abs()));
    let mut times: Vec<f64> = (0..7)
        .map(|_| {
            let t = std::time::Instant::now();
            for _ in 0..20 {
                ol.solve().expect("solve");
            }
            t.elapsed().as_secs_f64() / 20.0
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let ours_s = times[3];
    println!(
        "open-loop solve, paper game split into {} blocks: dgame median {:.3} ms, NumPy median {:.3} ms (max |H[0]| {:.12e} vs {:.12e}): dgame {:.1}x faster",
        blocks.len(),
        ours_s * 1e3,
        numpy_s * 1e3,
        ours_h,
        numpy_h,
        numpy_s / ours_s
    );
}

fn main() {
    cpu_times();
    benches();
    against_numpy();
    Criterion::default().configure_from_args().final_summary();
}
