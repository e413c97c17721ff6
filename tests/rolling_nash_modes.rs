//! The rolling Nash controller's two modes on the paper's scenario 1 (nonlinear closed loop):
//! re-solving the game at every sample (`resolve`, the paper's algorithm) and reusing the
//! first-stage gain (`cached`) must give the same controls, since the game data is time-invariant.

use rollnash::scenarios::builtin::paper_scenario1;
use rollnash::scenarios::config::ControllerMode;
use rollnash::scenarios::controllers::Design;
use rollnash::scenarios::run::run_with;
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
    for (a, b) in resolve.trajectory.u.iter().zip(&cached.trajectory.u) {
        worst = worst.max((a - b).abs() / (1.0 + a.abs()));
    }
    println!("max relative control difference resolve vs cached: {worst:e}");
    println!("resolve metrics: {:?}", resolve.metrics);
    assert!(worst <= 1e-10, "controls differ by {worst:e}");
}

/// The paper's game decouples exactly: the linearized two-drone model at the symmetric trim has a
/// longitudinal part (x, z, theta_i, beta_i and their rates; thrusts and pitch moments) and a
/// lateral one (y, phi_i, psi_i, alpha_i; roll and yaw moments), and the diagonal weights keep them
/// apart. The solver finds exactly these two blocks, and the decoupled solve gives the dense
/// solve's first-stage gain.
#[test]
fn the_paper_game_splits_into_longitudinal_and_lateral_blocks() {
    use rollnash::dgame::SolverSettings;
    use rollnash::model::index;
    use rollnash::rhc::RollingNash;
    let s = paper_scenario1();
    let d = Design::for_scenario(&s).unwrap();
    let build = |decouple| {
        let settings = d
            .rhc
            .with_solver(SolverSettings::default().with_decouple(decouple));
        let game = d.weights.nash_game(d.discrete(), d.horizon, false).unwrap();
        RollingNash::new(game, &d.gains.trim.u, settings).unwrap()
    };
    let (dec, dense) = (build(true), build(false));
    let blocks = dec.solver().blocks();
    assert_eq!(blocks.len(), 2);
    assert_eq!(dense.solver().blocks().len(), 1);
    let names = |b: &rollnash::dgame::Block| -> Vec<&str> {
        b.states().iter().map(|&i| index::STATE_NAMES[i]).collect()
    };
    let (lon, lat) = (names(&blocks[0]), names(&blocks[1]));
    println!("longitudinal {lon:?} inputs {:?}", blocks[0].inputs());
    println!("lateral {lat:?} inputs {:?}", blocks[1].inputs());
    assert_eq!(lon.len(), 12);
    assert_eq!(lat.len(), 14);
    for name in ["x1", "z1", "theta1", "beta1", "beta2", "theta2"] {
        assert!(lon.contains(&name), "{name} longitudinal");
    }
    for name in ["y1", "phi1", "psi1", "alpha1", "alpha2", "phi2", "psi2"] {
        assert!(lat.contains(&name), "{name} lateral");
    }
    // Thrust and pitch moment of each drone, then roll and yaw moments.
    let lon_u = [index::FZ1, index::MY1, index::FZ2, index::MY2];
    let lat_u = [index::MX1, index::MZ1, index::MX2, index::MZ2];
    assert_eq!(blocks[0].inputs(), &lon_u);
    assert_eq!(blocks[1].inputs(), &lat_u);
    let (hd, hn) = (dec.first_stage_gain(), dense.first_stage_gain());
    let worst = (hd - hn).norm_max() / hn.norm_max();
    println!("first-stage gain, decoupled vs dense: max relative difference {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}
