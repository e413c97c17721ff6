//! N-drone designs (`rollnash_scenarios::fleet_design`): for two drones the same gains as the
//! paper's pipeline; players and coalitions for three; errors.

use rollnash_model::{FleetParams, Params};
use rollnash_scenarios::builtin::paper_scenario1;
use rollnash_scenarios::config::{ControllerKind, ControllerMode};
use rollnash_scenarios::controllers::Design;
use rollnash_scenarios::fleet_design::{FleetDesignError, FleetDesignSpec, fleet_gains};

fn spec(rho_w: Vec<f64>, coalitions: Vec<Vec<usize>>) -> FleetDesignSpec {
    FleetDesignSpec {
        rho_w,
        coalitions,
        ..FleetDesignSpec::paper(0)
    }
}

#[test]
fn two_drones_give_the_paper_gains() {
    let p = Params::default();
    let g = fleet_gains(&FleetParams::regular(2, &p), &spec(vec![1.0, 1.0], vec![])).unwrap();
    let mut s = paper_scenario1();
    s.controller.mode = ControllerMode::Cached;
    let nash = Design::for_scenario(&s).unwrap();
    s.controller.kind = ControllerKind::Lqr;
    let lqr = Design::for_scenario(&s).unwrap();
    let rel = |a: f64, b: f64, scale: f64| (a - b).abs() / scale;
    let (mut eh, mut ek) = (0.0_f64, 0.0_f64);
    let hmax = nash
        .gain()
        .iter()
        .flatten()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    let kmax = lqr
        .gain()
        .iter()
        .flatten()
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    for r in 0..8 {
        for c in 0..26 {
            eh = eh.max(rel(g.nash[r / 4][(r % 4, c)], nash.gain()[r][c], hmax));
            ek = ek.max(rel(g.lqr[(r, c)], lqr.gain()[r][c], kmax));
        }
    }
    println!(
        "N = 2 from the N-drone model: Nash gain {eh:.1e}, LQR gain {ek:.1e} (relative to the largest entry); spectral radii {} / {} vs {} / {}",
        g.nash_spectral_radius,
        g.lqr_spectral_radius,
        nash.spectral_radius(),
        lqr.spectral_radius()
    );
    assert_eq!(g.players, vec![vec![1], vec![2]]);
    assert!(eh < 1e-9 && ek < 1e-9, "{eh:e} {ek:e}");
    assert!((g.nash_spectral_radius - nash.spectral_radius()).abs() < 1e-12);
    assert!((g.lqr_spectral_radius - lqr.spectral_radius()).abs() < 1e-12);
}

/// A two-drone design holds both controllers' gains: the Nash design's LQR is the LQR design's
/// gain, and the LQR design's Nash gain the Nash design's, bit for bit (one design path, whatever
/// controller the scenario runs).
#[test]
fn a_design_holds_both_controllers_bit_for_bit() {
    let mut s = paper_scenario1();
    s.controller.mode = ControllerMode::Cached;
    let nash = Design::for_scenario(&s).unwrap();
    s.controller.kind = ControllerKind::Lqr;
    let lqr = Design::for_scenario(&s).unwrap();
    let bits = |m: &nalgebra::DMatrix<f64>| -> Vec<u64> {
        (0..8)
            .flat_map(|r| (0..26).map(move |c| m[(r, c)].to_bits()))
            .collect()
    };
    let array_bits =
        |a: &[[f64; 26]; 8]| -> Vec<u64> { a.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&nash.gains.lqr), array_bits(lqr.gain()));
    assert_eq!(bits(&lqr.gains.nash_drone_order), array_bits(nash.gain()));
    assert_eq!(
        nash.gains.lqr_spectral_radius.to_bits(),
        lqr.spectral_radius().to_bits()
    );
    assert_eq!(
        lqr.gains.nash_spectral_radius.to_bits(),
        nash.spectral_radius().to_bits()
    );
    assert_eq!(nash.gains.players, vec![vec![1], vec![2]]);
    // The closed-form trim, as vectors.
    let model = s.design_model().unwrap();
    let (trim, _, _) = rollnash_linearize::design_point(&model, s.beta_rad(), s.f_s()).unwrap();
    assert_eq!(nash.gains.trim.x, trim.x.to_vec());
    assert_eq!(nash.gains.trim.u, trim.u.to_vec());
    assert_eq!(nash.gains.trim.tensions.len(), 2);
    assert!(nash.gains.trim.tensions.iter().all(|t| *t > 0.0));
}

#[test]
fn three_drones_in_coalitions() {
    let fp = FleetParams::regular(3, &Params::default());
    let nash = fleet_gains(&fp, &spec(vec![1.0; 3], vec![])).unwrap();
    let c = fleet_gains(&fp, &spec(vec![1.0; 3], vec![vec![3, 1]])).unwrap();
    let grand = fleet_gains(&fp, &spec(vec![1.0; 3], vec![vec![1, 2, 3]])).unwrap();
    println!(
        "N = 3 closed-loop spectral radii: Nash {:.9}, {{1,3}} vs {{2}} {:.9}, grand coalition {:.9}, LQR {:.9}",
        nash.nash_spectral_radius,
        c.nash_spectral_radius,
        grand.nash_spectral_radius,
        nash.lqr_spectral_radius
    );
    assert_eq!(nash.players, vec![vec![1], vec![2], vec![3]]);
    assert_eq!(c.players, vec![vec![1, 3], vec![2]]);
    assert_eq!((c.nash[0].nrows(), c.nash[1].nrows()), (8, 4));
    assert_eq!(grand.players, vec![vec![1, 2, 3]]);
    assert_eq!(grand.nash[0].shape(), (12, 36));
    // The LQR does not depend on the coalitions.
    assert_eq!(nash.lqr, c.lqr);
    // The grand coalition is the centralized finite-horizon controller on the summed weights: over
    // a horizon of 100 steps at 50 Hz its gain is close to, but not, the infinite-horizon LQR's.
    let d = (&grand.nash[0] - &grand.lqr).amax() / grand.lqr.amax();
    println!("grand coalition vs LQR gain: {d:.2e} relative");
    assert!(d > 0.0);
}

#[test]
fn bad_designs_are_named() {
    let fp = FleetParams::regular(3, &Params::default());
    let e = fleet_gains(&fp, &spec(vec![1.0; 3], vec![vec![1, 4]])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "rolling Nash design: coalition 1 names drone 4, but the drones are 1..3"
    );
    let e = fleet_gains(&fp, &spec(vec![1.0; 3], vec![vec![0]])).unwrap_err();
    assert!(
        matches!(e, FleetDesignError::DroneOutOfRange { drone: 0, .. }),
        "{e}"
    );
    let e = fleet_gains(&fp, &spec(vec![1.0; 3], vec![vec![1, 2], vec![2, 3]])).unwrap_err();
    assert!(matches!(e, FleetDesignError::Coalition(_)), "{e}");
    assert!(e.to_string().contains("listed twice"), "{e}");
    let e = fleet_gains(&fp, &spec(vec![1.0; 2], vec![])).unwrap_err();
    assert!(matches!(e, FleetDesignError::Weights(_)), "{e}");
    let e = fleet_gains(&fp, &spec(vec![1.0, -1.0, 1.0], vec![])).unwrap_err();
    assert!(e.to_string().contains("rho_w2"), "{e}");
}

/// The N-drone games are Nash equilibria: every player's input is its best response to the others'
/// over the whole horizon (dgame's certificate: each player's own optimal control problem solved
/// with the others fixed), for three and four drones and for a coalition game.
#[test]
fn n_drone_equilibria_are_certified() {
    use rollnash_scenarios::fleet_design::fleet_game;
    for (n, coalitions) in [(3, vec![]), (4, vec![]), (3, vec![vec![2, 3]])] {
        let fp = FleetParams::regular(n, &Params::default());
        let g = fleet_game(&fp, &spec(vec![1.0; n], coalitions.clone())).unwrap();
        let mut solver = dgame::Solver::new(g.game, dgame::SolverSettings::default()).unwrap();
        solver.solve().unwrap();
        let x0: Vec<f64> = (0..solver.game().state_dim())
            .map(|i| 0.01 * ((i % 7) as f64 - 3.0))
            .collect();
        let c = solver.certificate(&x0).unwrap().into_open_loop().unwrap();
        println!(
            "N = {n}, coalitions {coalitions:?}: best-response input gap {:.1e}, cost improvement {:.1e}",
            c.max_input_gap_rel(),
            c.max_cost_improvement_rel()
        );
        assert!(c.max_input_gap_rel() < 1e-8, "{}", c.max_input_gap_rel());
        assert!(
            c.max_cost_improvement_rel() < 1e-10,
            "{}",
            c.max_cost_improvement_rel()
        );
    }
}

/// How the N-drone games split: two drones in line split into the longitudinal and lateral
/// sub-games (as the paper's game does); from three drones on the formation is not planar and the
/// game does not split (docs/performance.md, "N drones").
#[test]
fn which_n_drone_games_decouple() {
    use rollnash_scenarios::fleet_design::fleet_game;
    for (n, blocks) in [(2, 2), (3, 1), (4, 1)] {
        let fp = FleetParams::regular(n, &Params::default());
        let g = fleet_game(&fp, &spec(vec![1.0; n], vec![])).unwrap();
        let solver = dgame::Solver::new(g.game, dgame::SolverSettings::default()).unwrap();
        println!("N = {n}: {} independent sub-games", solver.blocks().len());
        assert_eq!(solver.blocks().len(), blocks, "N = {n}");
    }
}

/// `q_scaling` reaches the N-drone design: for two drones the N-drone model's design with the
/// scaling gives the paper pipeline's scaled gains (to the round-off of the two linearizations),
/// and the scaling moves them.
#[test]
fn q_scaling_reaches_the_n_drone_design() {
    let mut q = rollnash_scenarios::q_scaling::QScaling::default();
    q.q1.position = 2.0;
    q.q2.cables = 0.5;
    let mut s = paper_scenario1();
    s.controller.mode = ControllerMode::Cached;
    s.controller.q_scaling = q;
    let paper = Design::for_scenario(&s).unwrap();
    let params = FleetParams::regular(2, &Params::default());
    let mut scaled = spec(vec![1.0, 1.0], vec![]);
    scaled.q_scaling = q;
    let g = fleet_gains(&params, &scaled).unwrap();
    let plain = fleet_gains(&params, &spec(vec![1.0, 1.0], vec![])).unwrap();
    let rel = |a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>| {
        (a - b).abs().max() / b.abs().max()
    };
    let (eh, ek) = (
        rel(&g.nash_drone_order, &paper.gains.nash_drone_order),
        rel(&g.lqr, &paper.gains.lqr),
    );
    let (mh, mk) = (
        rel(&plain.nash_drone_order, &g.nash_drone_order),
        rel(&plain.lqr, &g.lqr),
    );
    println!(
        "scaled N-drone vs paper: {eh:.1e} {ek:.1e}; scaling moved the gains by {mh:.1e} {mk:.1e}"
    );
    assert!(eh < 1e-9 && ek < 1e-9, "{eh:e} {ek:e}");
    assert!(mh > 1e-3 && mk > 1e-3, "{mh:e} {mk:e}");
}

/// An LQR design turned into a Nash one runs the Nash first-stage gain it holds in `cached` mode,
/// and asks for the rolling controller (which only a Nash design builds) to re-solve.
#[test]
fn a_design_serves_either_kind_in_cached_mode() {
    use rollnash_scenarios::controllers::DesignError;
    let mut s = paper_scenario1();
    s.controller.mode = ControllerMode::Cached;
    let nash = Design::for_scenario(&s).unwrap();
    s.controller.kind = ControllerKind::Lqr;
    let mut d = Design::for_scenario(&s).unwrap();
    d.kind = ControllerKind::Nash;
    let bits =
        |g: &[[f64; 26]; 8]| -> Vec<u64> { g.iter().flatten().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(d.gain()), bits(nash.gain()));
    assert_eq!(
        d.spectral_radius().to_bits(),
        nash.spectral_radius().to_bits()
    );
    assert_eq!(d.controller().unwrap().name(), "nash");
    d.rhc = d.rhc.with_mode(rollnash_rhc::SolveMode::Resolve);
    assert!(matches!(
        d.controller().err(),
        Some(DesignError::NoController)
    ));
}
