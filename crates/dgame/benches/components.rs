//! Wall time of the pieces of one stage of the backward recursion at the paper's size (n = 26,
//! P = 2, m = 4 + 4), each in a hot loop: the dense products (faer, `Par::Seq`) and the M x M stage
//! LU + inverse + condition check. docs/performance.md uses these figures to say where a solve's
//! time goes. Median over 7 batches; run on an idle machine.
//!
//! `cargo bench -p dgame --bench components`

use std::time::Instant;

use dgame::stage::{StageTolerances, factor_and_invert, stage_scratch};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Median nanoseconds per call of `f`.
fn per_call(mut f: impl FnMut()) -> f64 {
    for _ in 0..500 {
        f();
    }
    let calls = 2000;
    let mut batches: Vec<f64> = (0..7)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..calls {
                f();
            }
            t0.elapsed().as_nanos() as f64 / calls as f64
        })
        .collect();
    batches.sort_by(f64::total_cmp);
    batches[3]
}

fn filled(r: usize, c: usize, seed: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |i, j| {
        ((i * 31 + j * 17 + seed) % 97) as f64 / 97.0 - 0.5
    })
}

fn main() {
    let n = 26;
    let mt = 8;
    println!("product (m x k x n)                 ns/call  GFLOP/s");
    for (what, m, k, c) in [
        ("Y = [P_1; P_2] [Phi | d]", 2 * n, n, n + 1),
        ("L_i Y_i (per player)", n + 4, n, n),
        ("T [B | A | c]", mt, n, mt + n + 1),
        ("K^{-1} [F | f]", mt, mt, n + 1),
        ("B [H | h] (Phi)", n, mt, n + 1),
    ] {
        let a = filled(m, k, 1);
        let b = filled(k, c, 2);
        let mut out = Mat::zeros(m, c);
        let t = per_call(|| {
            matmul(
                out.as_mut(),
                Accum::Replace,
                a.as_ref(),
                b.as_ref(),
                1.0,
                Par::Seq,
            )
        });
        println!(
            "{what:26} {m:2}x{k:2}x{c:2} {t:9.0} {:8.1}",
            2.0 * (m * k * c) as f64 / t
        );
    }
    let k0 = Mat::from_fn(mt, mt, |i, j| {
        if i == j {
            3.0
        } else {
            (((i * 7 + j * 3) % 5) as f64 - 2.0) * 0.1
        }
    });
    let (mut lu, mut inv) = (k0.clone(), k0.clone());
    let (mut perm, mut perm_inv) = (vec![0usize; mt], vec![0usize; mt]);
    let mut mem = MemBuffer::new(stage_scratch(mt, Par::Seq));
    let tol = StageTolerances {
        pivot: 1e-14,
        rcond: 1e-12,
    };
    let t = per_call(|| {
        lu.copy_from(&k0);
        factor_and_invert(
            lu.as_mut(),
            inv.as_mut(),
            &mut perm,
            &mut perm_inv,
            &[0, 4],
            &[4, 4],
            tol,
            Par::Seq,
            MemStack::new(&mut mem),
        )
        .expect("well conditioned");
    });
    println!("stage K (8 x 8): copy + faer LU + K^{{-1}} + rcond  {t:9.0} ns");
    let t = per_call(|| {
        lu.copy_from(&k0);
        faer::linalg::lu::partial_pivoting::factor::lu_in_place(
            lu.as_mut(),
            &mut perm,
            &mut perm_inv,
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        );
    });
    println!("of which copy + faer LU alone                      {t:9.0} ns");
}
