//! The recursion equals a whole-horizon solve of all players' first-order conditions.

mod common;

use common::{kkt_solve, random_game, rel_err};
use dgame::{Game, Solver, SolverSettings};

fn check(seed: u64, n: usize, m: &[usize], horizon: usize, tv: bool, affine: bool) {
    let rg = random_game(seed, n, m, horizon, tv, affine);
    let game = Game::new(rg.spec).expect("valid random game");
    assert_eq!(game.is_affine(), affine);
    assert_eq!(game.is_time_invariant(), !tv);
    let (u_ref, x_ref) = kkt_solve(&game, &rg.x0);
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    let eq = solver.equilibrium(&rg.x0).unwrap();
    let eu = rel_err(eq.inputs(), u_ref.as_ref());
    let ex = rel_err(eq.states(), x_ref.as_ref());
    assert!(
        eu < 1e-9,
        "seed {seed} n {n} m {m:?} N {horizon} tv {tv} affine {affine}: u rel err {eu:e}"
    );
    assert!(
        ex < 1e-9,
        "seed {seed} n {n} m {m:?} N {horizon} tv {tv} affine {affine}: x rel err {ex:e}"
    );
}

#[test]
fn recursion_equals_whole_horizon_first_order_conditions() {
    let cases: &[(usize, &[usize], usize)] = &[
        (3, &[2], 6),
        (8, &[3], 10),
        (5, &[1, 2], 7),
        (12, &[4, 3], 8),
        (30, &[5, 4], 5),
        (10, &[2, 1, 3], 6),
        (20, &[5, 5, 2], 4),
        (7, &[1, 2, 1, 3], 6),
        (30, &[5, 3, 4, 5], 3),
    ];
    let mut seed = 1;
    for &(n, m, horizon) in cases {
        for tv in [false, true] {
            for affine in [false, true] {
                check(seed, n, m, horizon, tv, affine);
                seed += 1;
            }
        }
    }
}

#[test]
fn update_feedforward_matches_full_solve_after_reference_change() {
    let rg = random_game(99, 9, &[2, 3], 12, false, true);
    let game = Game::new(rg.spec).unwrap();
    let mut solver = Solver::new(game.clone(), SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    // New references, then the cheap update.
    let mut g2 = game.clone();
    for i in 0..2 {
        let mut r = solver.game_mut().reference_mut(i).unwrap();
        for k in 0..r.ncols() {
            for j in 0..r.nrows() {
                r[(j, k)] = ((i + 1) * (j + 2) * (k + 3)) as f64 * 1e-2 - 0.3;
            }
        }
        g2.reference_mut(i)
            .unwrap()
            .copy_from(solver.game().reference(i));
    }
    solver.update_feedforward().unwrap();
    let u_fast = solver.equilibrium(&rg.x0).unwrap().inputs().to_owned();
    let (u_ref, _) = kkt_solve(&g2, &rg.x0);
    let e = rel_err(u_fast.as_ref(), u_ref.as_ref());
    assert!(e < 1e-9, "feedforward update rel err {e:e}");
    let mut full = Solver::new(g2, SolverSettings::default()).unwrap();
    full.solve().unwrap();
    let u_full = full.equilibrium(&rg.x0).unwrap().inputs().to_owned();
    assert!(rel_err(u_fast.as_ref(), u_full.as_ref()) < 1e-12);
}

#[test]
fn first_stage_input_is_first_equilibrium_input() {
    let rg = random_game(5, 6, &[2, 2], 9, false, true);
    let mut solver = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    let mut u0 = vec![0.0; 4];
    solver.first_stage_input(&rg.x0, &mut u0).unwrap();
    let eq = solver.equilibrium(&rg.x0).unwrap();
    for r in 0..4 {
        assert!((u0[r] - eq.inputs()[(r, 0)]).abs() < 1e-13);
    }
    let h0 = solver.first_stage_gain().unwrap();
    assert_eq!((h0.nrows(), h0.ncols()), (4, 6));
}

#[test]
fn certificate_rejects_a_nonconvex_player() {
    // Player 1 rewards its own input (R_11 = -I): the stage system can be invertible while the
    // player's problem has no minimum; the certificate says so.
    let mut rg = random_game(8, 4, &[1, 2], 6, false, false);
    rg.spec.r[0][0] = Some(dgame::StageData::Invariant(faer::Mat::from_fn(
        1,
        1,
        |_, _| -5.0,
    )));
    let mut solver = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    match solver.certificate(&rg.x0) {
        Err(dgame::SolveError::NotConvex { player: 0, .. }) => {}
        other => panic!("expected NotConvex for player 0, got {other:?}"),
    }
}
