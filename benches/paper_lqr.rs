//! Criterion bench of the DARE / LQR design on the paper's problem (26 states, 8 inputs, the Table 1
//! ZOH model and the centralized weights), then the same DARE against SciPy's
//! `solve_discrete_are` in the same command: the bench writes the matrices to a scratch file, runs
//! `benches/baselines/scipy_dare.py` with `$ROLLNASH_PYTHON` (default `python3`; it needs numpy
//! and scipy, single-threaded BLAS) and prints both medians and their ratio. Without such a
//! Python it says so and skips the comparison.
//!
//! `cargo bench --bench paper_lqr`

use criterion::{Criterion, criterion_group};
use nalgebra::DMatrix;
use rollnash_baselines::{DareSettings, Lqr, solve_dare};
use rollnash_linearize::design_point;
use rollnash_model::{Model, Params};
use rollnash_scenarios::weights::PaperWeights;
use std::hint::black_box;
use std::time::Instant;

/// The paper's DARE: the ZOH model at the design point and the centralized weights.
fn paper_dare() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let model = Model::new(Params::default(), 0.0).expect("Table 1 is valid");
    let (_, _, dis) = design_point(&model, 45f64.to_radians(), 50.0).expect("design point");
    let w = PaperWeights::new(1.0, 1.0);
    let (q, r) = w.lqr_weights().expect("finite weights");
    (dis.a_d, dis.b_ud, q, r)
}

fn benches(c: &mut Criterion) {
    let (a, b, q, r) = paper_dare();
    let settings = DareSettings::default();
    c.bench_function("solve_dare (paper LQR, 26x8)", |bch| {
        bch.iter(|| solve_dare(black_box(&a), black_box(&b), &q, &r, &settings).expect("dare"))
    });
    let dense = DareSettings {
        decouple: false,
        ..DareSettings::default()
    };
    c.bench_function(
        "solve_dare dense (paper LQR, 26x8, decouple = false)",
        |bch| bch.iter(|| solve_dare(black_box(&a), black_box(&b), &q, &r, &dense).expect("dare")),
    );
    let lqr = Lqr::design(&a, &b, &q, &r).expect("lqr");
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

/// Median seconds per call of `f` over 7 batches of 50 calls (the script's own protocol).
fn median_seconds(mut f: impl FnMut()) -> f64 {
    for _ in 0..50 {
        f();
    }
    let mut times: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..50 {
                f();
            }
            t.elapsed().as_secs_f64() / 50.0
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[3]
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// rollnash's DARE against SciPy's on the same matrices, in this command.
fn against_scipy() {
    let (a, b, q, r) = paper_dare();
    let settings = DareSettings::default();
    let ours = solve_dare(&a, &b, &q, &r, &settings).expect("dare");
    let dir = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => return println!("SciPy comparison skipped: no scratch directory ({e})"),
    };
    let file = dir.path().join("paper_dare.json");
    let json = serde_json::json!({"A": rows(&a), "B": rows(&b), "Q": rows(&q), "R": rows(&r)});
    if let Err(e) = std::fs::write(&file, json.to_string()) {
        return println!(
            "SciPy comparison skipped: cannot write {} ({e})",
            file.display()
        );
    }
    let python = std::env::var("ROLLNASH_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/baselines/scipy_dare.py"
    );
    let out = std::process::Command::new(&python)
        .arg(script)
        .arg(&file)
        .output();
    let text = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        Ok(o) => {
            return println!(
                "SciPy comparison skipped: {python} {script} failed (numpy and scipy installed? set ROLLNASH_PYTHON): {}",
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
        }
        Err(e) => return println!("SciPy comparison skipped: cannot run {python} ({e})"),
    };
    let value = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse::<f64>().ok())
    };
    let (Some(scipy_s), Some(p00)) = (value("scipy_dare_median_s"), value("scipy_dare_p00")) else {
        return println!("SciPy comparison skipped: unexpected output {text:?}");
    };
    let ours_s = median_seconds(|| {
        black_box(solve_dare(black_box(&a), &b, &q, &r, &settings).expect("dare"));
    });
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "DARE, paper LQR (26 x 8): rollnash solve_dare median {:.3} ms, SciPy solve_discrete_are median {:.3} ms (same matrices, P[0][0] {:.12e} vs {:.12e}): rollnash {:.1}x faster; load {}",
        ours_s * 1e3,
        scipy_s * 1e3,
        ours.p[(0, 0)],
        p00,
        scipy_s / ours_s,
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
}

fn main() {
    dare_benches();
    against_scipy();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
