//! `reset`, `update`, `predict`, `set_model` and the matrix accessors allocate nothing after
//! construction, on success and on error, checked with a counting global allocator (as
//! crates/baselines/tests/tvlqr_alloc.rs). Only the counting thread's allocations are counted
//! (thread-local flag and counter), so the test harness's own threads cannot disturb the count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::DMatrix;
use rollnash_estimation::{EstimationError, KalmanFilter, KalmanSettings};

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
fn entry(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
}

fn spd(n: usize, shift: f64, seed: &mut u64) -> DMatrix<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| entry(seed));
    let mut m = &g * g.transpose();
    for i in 0..n {
        m[(i, i)] += shift;
    }
    m
}

#[test]
fn steps_and_accessors_do_not_allocate() {
    // The counter works.
    let (v, c) = count(|| vec![1.0f64; 8]);
    assert_eq!((v.len(), c), (8, 1));

    // The drone sizes (n = 26 and 46, C = I, 8 and 16 inputs; both above nalgebra's 5x5
    // threshold where its gemm allocates) and a 4-state, 2-measurement one.
    for (n, m, p) in [(26, 26, 8), (46, 46, 16), (4, 2, 2)] {
        let mut seed = 3 + n as u64;
        let a = DMatrix::from_fn(n, n, |i, j| {
            0.3 * entry(&mut seed) / (n as f64).sqrt() + if i == j { 0.95 } else { 0.0 }
        });
        let a2 = &a * 0.99;
        let b = DMatrix::from_fn(n, p, |_, _| entry(&mut seed));
        let c = if m == n {
            DMatrix::identity(n, n)
        } else {
            DMatrix::from_fn(m, n, |_, _| entry(&mut seed))
        };
        let q = spd(n, 0.01, &mut seed);
        let r = spd(m, 0.1, &mut seed);
        let settings = KalmanSettings::default();
        let steady = KalmanFilter::steady(&a, &b, &c, &q, &r, &settings).unwrap();
        let tv =
            KalmanFilter::time_varying(&a, &b, &c, &q, &r, &DMatrix::identity(n, n), &settings)
                .unwrap();
        let z0: Vec<f64> = (0..n).map(|_| entry(&mut seed)).collect();
        let y: Vec<f64> = (0..m).map(|_| entry(&mut seed)).collect();
        let v: Vec<f64> = (0..p).map(|_| entry(&mut seed)).collect();
        let bad_y = vec![f64::NAN; m];
        let mut z = vec![0.0; n];
        for mut f in [steady, tv] {
            let kind = if f.is_time_varying() {
                "time-varying"
            } else {
                "steady"
            };
            let (res, c) = count(|| -> Result<f64, EstimationError> {
                f.reset(&z0)?;
                let mut acc = 0.0;
                for k in 0..20 {
                    if f.is_time_varying() {
                        f.set_model(if k % 2 == 0 { &a } else { &a2 }, &b)?;
                    }
                    f.update(&y, &mut z)?;
                    acc += z[0] + f.gain()[(0, 0)];
                    acc += f.covariance_prior()[(0, 0)] + f.covariance_posterior()[(0, 0)];
                    acc += f.prior_estimate()[0] + f.posterior_estimate()[0];
                    f.predict(&v)?;
                }
                // Errors allocate nothing either.
                assert!(f.update(&bad_y, &mut z).is_err());
                assert!(f.predict(&bad_y).is_err());
                Ok(acc)
            });
            assert!(res.unwrap().is_finite());
            assert_eq!(c, 0, "{kind} filter, n = {n}: {c} allocations");
        }
    }
}
