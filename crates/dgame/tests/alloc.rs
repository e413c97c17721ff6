//! No allocation inside the hot path after setup, checked with a counting global allocator.
//! Only allocations of the counting thread are counted (thread-local flag and counter), so the test
//! harness's own threads cannot disturb the count.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use dgame::{Game, Solver, SolverSettings};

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

#[test]
fn hot_path_does_not_allocate() {
    // The counter works.
    let (v, c) = count(|| vec![1.0f64; 8]);
    assert_eq!((v.len(), c), (8, 1));
    // Paper-sized game (n = 26, m = 4 + 4, N = 100), a 3-player time-varying affine game, and a
    // game that decouples into the paper's two blocks (12 + 14 states, 2 + 2 inputs each).
    let split = common::planted(
        3,
        &[(12, vec![2, 2]), (14, vec![2, 2])],
        100,
        &common::Opts::new(false, true),
    );
    for (n, m, nh, tv, affine, blocks) in [
        (26, vec![4, 4], 100, false, false, 1),
        (12, vec![2, 3, 1], 30, true, true, 1),
        (26, vec![4, 4], 100, false, true, 2),
    ] {
        let rg = if blocks == 1 {
            common::random_game(3, n, &m, nh, tv, affine)
        } else {
            common::RandomGame {
                spec: split.spec.clone(),
                x0: split.x0.clone(),
            }
        };
        let settings = SolverSettings::default().with_compute_psi(true);
        let mut solver = Solver::new(Game::new(rg.spec).unwrap(), settings).unwrap();
        assert_eq!(solver.blocks().len(), blocks);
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
                solver.reference_mut(0).unwrap()[(0, 2)] = 0.2 * rep as f64;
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

/// Replacing a stage's dynamics and solving again (the time-varying receding-horizon step)
/// allocates nothing.
#[test]
fn stage_update_does_not_allocate() {
    let rg = common::random_game(5, 8, &[2, 3], 20, true, true);
    let game = Game::new(rg.spec.clone()).unwrap();
    let mut solver = Solver::new(game, SolverSettings::default().with_decouple(false)).unwrap();
    solver.solve().unwrap();
    let a = rg.spec.a.at(3).clone();
    let mut b = faer::Mat::<f64>::zeros(8, 5);
    b.as_mut().subcols_mut(0, 2).copy_from(rg.spec.b[0].at(3));
    b.as_mut().subcols_mut(2, 3).copy_from(rg.spec.b[1].at(3));
    let c = rg.spec.c.as_ref().unwrap().at(3).clone();
    let mut u = vec![0.0; 5];
    let (r, n) = count(|| {
        for k in 0..20 {
            solver
                .set_stage_dynamics(k, a.as_ref(), b.as_ref(), Some(c.as_ref()))
                .unwrap();
        }
        solver.solve().unwrap();
        solver.first_stage_input(&rg.x0, &mut u)
    });
    r.unwrap();
    assert_eq!(n, 0, "{n} allocations");
}
