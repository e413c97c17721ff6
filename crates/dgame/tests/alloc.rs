//! No allocation inside the hot path after setup, checked with a counting global allocator.
//! (One test in this binary, so no other test thread allocates while we count.)

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use dgame::{Game, Solver, SolverSettings};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ARMED: AtomicBool = AtomicBool::new(false);

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: forwarding to the system allocator with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.load(Ordering::SeqCst) {
            COUNT.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: forwarding to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.store(0, Ordering::SeqCst);
    ARMED.store(true, Ordering::SeqCst);
    let r = f();
    ARMED.store(false, Ordering::SeqCst);
    (r, COUNT.load(Ordering::SeqCst))
}

#[test]
fn hot_path_does_not_allocate() {
    // The counter works.
    let (v, c) = count(|| vec![1.0f64; 8]);
    assert_eq!((v.len(), c), (8, 1));
    // Paper-sized game (n = 26, m = 4 + 4, N = 100) and a 3-player time-varying affine game.
    for (n, m, nh, tv, affine) in [
        (26, vec![4, 4], 100, false, false),
        (12, vec![2, 3, 1], 30, true, true),
    ] {
        let rg = common::random_game(3, n, &m, nh, tv, affine);
        let settings = SolverSettings {
            compute_psi: true,
            ..Default::default()
        };
        let mut solver = Solver::new(Game::new(rg.spec).unwrap(), settings).unwrap();
        let mt: usize = m.iter().sum();
        let mut u0 = vec![0.0; mt];
        for rep in 0..3 {
            let (r, c) = count(|| solver.solve().map(|_| ()));
            r.unwrap();
            assert_eq!(
                c, 0,
                "solve() allocated {c} times (n {n}, repetition {rep})"
            );
            let (r, c) = count(|| {
                let mut refs = solver.game_mut().reference_mut(0).unwrap();
                refs[(0, 1)] = 0.1 * rep as f64;
                solver.update_feedforward().map(|_| ())
            });
            r.unwrap();
            assert_eq!(c, 0, "update_feedforward() allocated {c} times");
            let (r, c) = count(|| solver.equilibrium(&rg.x0).map(|_| ()));
            r.unwrap();
            assert_eq!(c, 0, "equilibrium() allocated {c} times");
            let (r, c) = count(|| solver.first_stage_input(&rg.x0, &mut u0));
            r.unwrap();
            assert_eq!(c, 0, "first_stage_input() allocated {c} times");
        }
    }
}
