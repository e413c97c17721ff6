//! `TvLqr::solve` and its accessors allocate nothing after `TvLqr::new`, checked with a counting
//! global allocator (as crates/scenarios/tests/no_alloc.rs and crates/dgame/tests/alloc.rs). Only the
//! counting thread's allocations are counted (thread-local flag and counter), so the test harness's
//! own threads cannot disturb the count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{Col, Mat};
use rollnash_baselines::{StageVectors, Stages, TvLqr, TvLqrError, TvLqrProblem};

struct Counting;

thread_local! {
    // Const-initialized: reading them never allocates, so they are safe inside the allocator.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    // try_with: the thread's locals may already be gone while it is being torn down.
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarding to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (r, COUNT.with(Cell::get))
}

/// Deterministic pseudo-random entries in [-0.5, 0.5) (no rng crate needed here).
fn entries(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

fn stage(v: &[Mat<f64>], varying: bool) -> Stages<'_, Mat<f64>> {
    if varying {
        Stages::Varying(v)
    } else {
        Stages::Invariant(&v[0])
    }
}

fn spd(n: usize, shift: f64, seed: &mut u64) -> Mat<f64> {
    let g = Mat::from_fn(n, n, |_, _| entries(seed));
    let mut m = &g * g.transpose();
    for i in 0..n {
        m[(i, i)] += shift;
    }
    Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

#[test]
fn solve_and_accessors_do_not_allocate() {
    // The counter works.
    let (v, c) = count(|| vec![1.0f64; 8]);
    assert_eq!((v.len(), c), (8, 1));

    // Paper size (n = 26, m = 8, N = 100), time-varying A and B, drift and references; and a small
    // time-invariant problem.
    for (n, m, nh, varying) in [(26, 8, 100, true), (3, 1, 20, false)] {
        let mut seed = 7u64 + n as u64;
        let stages = if varying { nh } else { 1 };
        let a: Vec<Mat<f64>> = (0..stages)
            .map(|_| {
                Mat::from_fn(n, n, |i, j| {
                    entries(&mut seed) / (n as f64).sqrt() + if i == j { 0.9 } else { 0.0 }
                })
            })
            .collect();
        let b: Vec<Mat<f64>> = (0..stages)
            .map(|_| Mat::from_fn(n, m, |_, _| entries(&mut seed)))
            .collect();
        let q = spd(n, 0.1, &mut seed);
        let r = spd(m, 0.5, &mut seed);
        let s = spd(n, 1.0, &mut seed);
        let c = Mat::from_fn(n, nh, |_, _| 0.1 * entries(&mut seed));
        let refs = Mat::from_fn(n, nh + 1, |_, _| entries(&mut seed));
        let c0 = Col::from_fn(n, |i| c[(i, 0)]);
        let problem = TvLqrProblem::new(
            stage(&a, varying),
            stage(&b, varying),
            Stages::Invariant(&q),
            Stages::Invariant(&r),
            &s,
        )
        .with_drift(if varying {
            StageVectors::Varying(c.as_ref())
        } else {
            StageVectors::Invariant(c0.as_ref())
        })
        .with_reference(StageVectors::Varying(refs.as_ref()));
        let bad_r = Mat::<f64>::zeros(m, m);
        let bad = TvLqrProblem::new(
            stage(&a, varying),
            stage(&b, varying),
            Stages::Invariant(&q),
            Stages::Invariant(&bad_r),
            &s,
        );

        let mut lqr = TvLqr::new(n, m, nh).unwrap();
        let mut mem = MemBuffer::new(TvLqr::solve_scratch(n, m));
        let x0: Vec<f64> = (0..n).map(|_| entries(&mut seed)).collect();
        let mut u = vec![0.0; m];
        for rep in 0..3 {
            let (res, c) = count(|| lqr.solve(&problem, MemStack::new(&mut mem)));
            res.unwrap();
            assert_eq!(c, 0, "solve allocated {c} times (n {n}, repetition {rep})");
            let (res, c) = count(|| {
                let mut acc = 0.0;
                for k in 0..nh {
                    acc += lqr.gain(k)?[(0, 0)] + lqr.feedforward(k)?[0];
                    lqr.input(k, &x0, &mut u)?;
                }
                acc += lqr.cost_to_go(nh)?.constant;
                lqr.first_input(&x0, &mut u)?;
                Ok::<f64, TvLqrError>(acc + lqr.optimal_cost(&x0)?)
            });
            assert!(res.unwrap().is_finite());
            assert_eq!(c, 0, "the accessors allocated {c} times (n {n})");
            // An error allocates nothing either.
            let (res, c) = count(|| lqr.solve(&bad, MemStack::new(&mut mem)));
            assert_eq!(res, Err(TvLqrError::NotPositiveDefinite { stage: 0 }));
            assert_eq!(c, 0, "a failed solve allocated {c} times (n {n})");
        }
    }
}
