//! The rolling Nash controller's two modes on the paper's scenario 1 (nonlinear closed loop):
//! re-solving the game at every sample (`resolve`, the paper's algorithm) and reusing the
//! first-stage gain (`cached`) must give the same controls, since the game data is time-invariant.

use rollnash::scenarios::builtin::paper_scenario1;
use rollnash::scenarios::config::ControllerMode;
use rollnash::scenarios::controllers::{Design, run_with};
use rollnash::scenarios::sim::SimOptions;

#[test]
fn resolve_and_cached_give_the_same_controls_on_scenario_1() {
    let mut s = paper_scenario1();
    s.controller.mode = ControllerMode::Resolve;
    let resolve = run_with(
        &s,
        &Design::for_scenario(&s).unwrap(),
        &SimOptions::default(),
    )
    .unwrap();
    s.controller.mode = ControllerMode::Cached;
    let cached = run_with(
        &s,
        &Design::for_scenario(&s).unwrap(),
        &SimOptions::default(),
    )
    .unwrap();
    assert!(resolve.metrics.flags.ok(), "{:?}", resolve.metrics.flags);
    assert_eq!(resolve.trajectory.len(), 400);
    assert_eq!(cached.trajectory.len(), 400);
    let mut worst = 0.0f64;
    for (ur, uc) in resolve.trajectory.u.iter().zip(&cached.trajectory.u) {
        for (a, b) in ur.iter().zip(uc) {
            worst = worst.max((a - b).abs() / (1.0 + a.abs()));
        }
    }
    println!("max relative control difference resolve vs cached: {worst:e}");
    println!("resolve metrics: {:?}", resolve.metrics);
    assert!(worst <= 1e-10, "controls differ by {worst:e}");
}
