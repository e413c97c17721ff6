//! The step loop allocates nothing: with reused buffers, the number of heap allocations of a run does
//! not depend on its length (counted by a global allocator wrapper, per thread, so the test harness's
//! own threads cannot disturb the count).

mod common;

use common::{Constant, closed_form_trim};
use rollnash_scenarios::{SimOptions, Trajectory, paper_scenario2, simulate_into};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Const-initialized: reading it never allocates, so it is safe inside the allocator.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    // try_with: the thread's locals may already be gone while it is being torn down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCS.with(Cell::get)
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

#[test]
fn allocations_do_not_grow_with_the_run_length() {
    let s = paper_scenario2();
    let (x, u) = closed_form_trim(s.design_params().unwrap(), 0.0, s.beta_rad());
    let plant = s.plant_model().unwrap();
    let real = s.realize(&x, &u, &x).unwrap();
    let opts = SimOptions {
        max_position_error_m: f64::INFINITY,
        ..SimOptions::default()
    };
    let mut short = real.clone();
    short.samples = 50;
    let mut buffer = Trajectory::with_capacity(real.f_s, 2, real.samples);
    let count = |r: &rollnash_scenarios::Realization, buf: Trajectory| {
        let before = allocations();
        let res = simulate_into(&plant, r, &mut Constant(u), &opts, buf);
        let n = allocations() - before;
        assert!(res.metrics.flags.completed);
        (n, res.trajectory)
    };
    let (n_short, b) = count(&short, std::mem::take(&mut buffer));
    let (n_long, _) = count(&real, b);
    assert_eq!(
        n_short, n_long,
        "allocations: {n_short} for 50 samples, {n_long} for 1500"
    );
    assert!(n_long < 10, "{n_long} allocations per run");
}

/// The N-drone closed loop's per-sample work allocates nothing either: a run's allocation count does
/// not depend on its length.
#[test]
fn fleet_run_allocations_do_not_grow_with_the_run_length() {
    use rollnash_model::{Fleet, FleetParams, Params};
    use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
    use rollnash_scenarios::fleet_sim::{FleetControl, run_fleet};
    let s = paper_scenario2();
    let real = s.leader_samples(&s.load_files().unwrap()).unwrap();
    let fp = FleetParams::regular(3, &Params::default());
    let spec = FleetDesignSpec::paper(3);
    let g = fleet_gains(&fp, &spec).unwrap();
    let fleet = Fleet::new(fp, 0.0).unwrap();
    let count = |samples: usize| {
        let mut r = real.clone();
        r.samples = samples;
        let mut control = FleetControl::Feedback {
            gain: g.lqr.clone(),
        };
        let before = allocations();
        let run = run_fleet(&fleet, &g.trim, &g, &mut control, &r, 20, None).unwrap();
        assert!(run.metrics.flags.completed);
        allocations() - before
    };
    let (a50, a400) = (count(50), count(400));
    println!("N-drone run allocations: {a50} for 50 samples, {a400} for 400");
    assert_eq!(a50, a400);
}

/// The rolling Nash controller in `resolve` mode, recording a trajectory: the allocations of an
/// N-drone run do not grow with its length either (the buffers are sized once before the loop).
#[test]
fn fleet_resolve_run_with_trajectory_allocations_do_not_grow() {
    use rollnash_model::{FleetParams, Params};
    use rollnash_rhc::RhcSettings;
    use rollnash_scenarios::config::ControllerMode;
    use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
    use rollnash_scenarios::fleet_sim::{FleetControl, Trajectory, run_fleet};
    let s = paper_scenario2();
    let real = s.leader_samples(&s.load_files().unwrap()).unwrap();
    let fp = FleetParams::regular(3, &Params::default());
    // A short horizon keeps the re-solves quick; the allocation pattern does not depend on it.
    let spec = FleetDesignSpec {
        horizon: 10,
        ..FleetDesignSpec::paper(3)
    };
    let g = fleet_gains(&fp, &spec).unwrap();
    let count = |samples: usize| {
        let mut r = real.clone();
        r.samples = samples;
        let mut control = FleetControl::rolling(
            &g,
            RhcSettings::default().with_mode(ControllerMode::Resolve),
        )
        .unwrap();
        let mut traj = Trajectory::default();
        let before = allocations();
        let run = run_fleet(&g.fleet, &g.trim, &g, &mut control, &r, 20, Some(&mut traj)).unwrap();
        assert!(run.metrics.flags.completed);
        assert_eq!(traj.len(), samples);
        allocations() - before
    };
    let (a20, a200) = (count(20), count(200));
    println!("N-drone resolve run allocations: {a20} for 20 samples, {a200} for 200");
    assert_eq!(a20, a200);
}

/// The adaptive controllers (`frozen`, `ltv` for rolling Nash and the LQR) on a payload step,
/// recording the trajectory: the allocations of a run do not grow with its length (the window
/// shift, the re-solves and the plant's mass change allocate nothing).
#[test]
fn adaptive_runs_allocations_do_not_grow() {
    use rollnash_scenarios::config::{Adaptation, ControllerKind, ControllerMode};
    use rollnash_scenarios::fleet_scenario::{fleet_controller, prepare_fleet};
    use rollnash_scenarios::fleet_sim::{Trajectory, run_fleet};
    use rollnash_scenarios::schedule::{DesignSchedule, Schedule, ScheduleSet, ScheduleSpec};
    let mut s = rollnash_scenarios::paper_scenario1();
    s.drones = Some(2);
    s.duration_s = 6.0;
    s.controller.mode = ControllerMode::Resolve;
    // A short horizon keeps the re-solves quick; the step at 1 s is inside both runs' windows.
    s.controller.horizon_steps = 10;
    s.schedule = Some(ScheduleSpec {
        plant: ScheduleSet {
            payload_kg: Some(Schedule::new(vec![[0.0, 0.2], [1.0, 0.2], [1.0, 0.3]]).unwrap()),
            alpha_f_deg: None,
        },
        design: DesignSchedule::Plant,
        design_own: None,
    });
    for (kind, a) in [
        (ControllerKind::Nash, Adaptation::Frozen),
        (ControllerKind::Nash, Adaptation::Ltv),
        (ControllerKind::Lqr, Adaptation::Ltv),
    ] {
        let mut sc = s.clone();
        sc.controller.kind = kind;
        sc.controller.adaptation = a;
        let files = sc.load_files().unwrap();
        let setup = prepare_fleet(&sc, &files, 2, &[]).unwrap();
        let count = |samples: usize| {
            let mut leader = setup.leader.clone();
            leader.samples = samples;
            let mut control = fleet_controller(&sc, &setup).unwrap();
            let mut traj = Trajectory::default();
            let before = allocations();
            let run = run_fleet(
                &setup.plant,
                &setup.plant_trim,
                &setup.design,
                &mut control,
                &leader,
                20,
                Some(&mut traj),
            )
            .unwrap();
            assert!(run.metrics.flags.completed, "{:?}", run.metrics.flags);
            allocations() - before
        };
        let (a100, a300) = (count(100), count(300));
        println!("{kind:?} {a:?}: {a100} allocations for 100 samples, {a300} for 300");
        assert_eq!(a100, a300, "{kind:?} {a:?}");
    }
}
