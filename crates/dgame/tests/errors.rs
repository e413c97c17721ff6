//! Existence and validation errors, and the irrelevance of R_ij (i != j) for the equilibrium.

mod common;

use common::random_game;
use dgame::{
    BuildError, DgameError, Game, MatrixKind, MatrixName, Player, Players, SolveError, Solver,
    SolverSettings, StageData,
};
use faer::Mat;

fn scalar(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

/// n = 1, A = B_1 = B_2 = S_i = 1, Q_i = 0, R_ii = eps: K[N-1] = [[1+eps, 1], [1, 1+eps]].
fn coupled_scalar_game(eps: f64, horizon: usize) -> Game {
    let player = || {
        Player::new(scalar(1.0))
            .state_weight(scalar(0.0))
            .terminal_weight(scalar(1.0))
            .input_weight(scalar(eps))
    };
    Game::builder(horizon)
        .dynamics(scalar(1.0))
        .player(player())
        .player(player())
        .build()
        .unwrap()
}

#[test]
fn singular_stage_system_gives_existence_error() {
    // G_1 = G_2 = 1 are invertible, but G_1 - E_1 G_2^{-1} E_2 = 0.
    let mut solver = Solver::new(coupled_scalar_game(0.0, 5), SolverSettings::default()).unwrap();
    match solver.solve() {
        Err(SolveError::SingularStage {
            stage,
            players,
            pivot_ratio,
            ..
        }) => {
            assert_eq!(stage, 4);
            assert_eq!(players, Players(vec![0, 1]));
            assert!(pivot_ratio < 1e-14);
        }
        other => panic!("expected SingularStage, got {other:?}"),
    }
    assert_eq!(solver.solution().unwrap_err(), SolveError::NotSolved);
    assert_eq!(
        solver.equilibrium(&[1.0]).unwrap_err(),
        SolveError::NotSolved
    );
}

#[test]
fn ill_conditioned_stage_system_gives_existence_error() {
    // Pivots pass (ratio ~2e-13) but the condition estimate (~1e13) exceeds the default 1e12.
    let mut solver = Solver::new(coupled_scalar_game(1e-13, 3), SolverSettings::default()).unwrap();
    match solver.solve() {
        Err(SolveError::SingularStage {
            stage,
            players,
            pivot_ratio,
            rcond,
        }) => {
            assert_eq!(stage, 2);
            assert_eq!(players, Players(vec![0, 1]));
            assert!(pivot_ratio > 1e-14, "{pivot_ratio:e}");
            assert!(rcond < 1e-12 && rcond > 0.0, "{rcond:e}");
        }
        other => panic!("expected SingularStage, got {other:?}"),
    }
    // A looser tolerance accepts it.
    let s = SolverSettings::default().with_rcond_tolerance(1e-15);
    let mut solver = Solver::new(coupled_scalar_game(1e-13, 3), s).unwrap();
    assert!(solver.solve().is_ok());
}

#[test]
fn condition_estimate_is_accurate_on_a_known_matrix() {
    // K = [[1+e, 1], [1, 1+e]]: ||K||_1 = 2+e, ||K^{-1}||_1 = (2+e)/(e(2+e)) * ... exactly 1/e.
    let e = 1e-3;
    let mut solver = Solver::new(coupled_scalar_game(e, 1), SolverSettings::default()).unwrap();
    let sol = solver.solve().unwrap();
    let rcond = sol.stage_conditioning(0).rcond;
    let exact = e / (2.0 + e);
    assert!(
        (rcond / exact - 1.0).abs() < 1e-9,
        "rcond {rcond:e} vs {exact:e}"
    );
}

#[test]
fn wrong_shapes_name_the_matrix() {
    let rg = random_game(1, 4, &[2, 3], 5, true, true);
    let mut spec = rg.spec.clone();
    spec.b[1] = StageData::Invariant(Mat::zeros(3, 3));
    let e = Game::new(spec).unwrap_err();
    assert_eq!(
        e,
        BuildError::Shape {
            matrix: MatrixName::new(MatrixKind::B).player(1),
            expected_rows: 4,
            expected_cols: 3,
            rows: 3,
            cols: 3
        }
    );
    assert_eq!(e.to_string(), "B_2 is 3 x 3, expected 4 x 3");
    let mut spec = rg.spec.clone();
    if let StageData::Varying(v) = &mut spec.q[0] {
        v[3] = Mat::zeros(4, 5);
    }
    let e = Game::new(spec).unwrap_err();
    assert_eq!(e.to_string(), "Q_1[3] is 4 x 5, expected 4 x 4");
    let mut spec = rg.spec.clone();
    spec.r[1][0] = Some(StageData::Invariant(Mat::zeros(3, 3)));
    assert_eq!(
        Game::new(spec).unwrap_err().to_string(),
        "R_21 is 3 x 3, expected 2 x 2"
    );
    let mut spec = rg.spec.clone();
    if let StageData::Varying(v) = &mut spec.a {
        v.pop();
    }
    assert!(matches!(
        Game::new(spec).unwrap_err(),
        BuildError::StageCount {
            expected: 5,
            found: 4,
            ..
        }
    ));
    let mut spec = rg.spec.clone();
    spec.r[0][0] = None;
    assert_eq!(
        Game::new(spec).unwrap_err(),
        BuildError::MissingOwnWeight { player: 0 }
    );
    let mut spec = rg.spec.clone();
    spec.s[1][(0, 1)] += 1.0;
    assert!(matches!(
        Game::new(spec).unwrap_err(),
        BuildError::NotSymmetric { .. }
    ));
    let mut spec = rg.spec.clone();
    spec.s[0][(2, 2)] = f64::NAN;
    assert!(matches!(
        Game::new(spec).unwrap_err(),
        BuildError::NonFinite { row: 2, col: 2, .. }
    ));
    let mut spec = rg.spec.clone();
    spec.q.pop();
    assert!(matches!(
        Game::new(spec).unwrap_err(),
        BuildError::PlayerCount { what: "Q", .. }
    ));
    let mut spec = rg.spec.clone();
    spec.horizon = 0;
    assert_eq!(Game::new(spec).unwrap_err(), BuildError::ZeroHorizon);
    let mut spec = rg.spec.clone();
    spec.references[0] = Some(StageData::Varying(vec![faer::Col::zeros(4); 5]));
    assert!(matches!(
        Game::new(spec).unwrap_err(),
        BuildError::StageCount {
            expected: 6,
            found: 5,
            ..
        }
    ));
    // Shape errors of solver inputs.
    let mut solver = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    assert!(matches!(
        solver.equilibrium(&[0.0; 3]),
        Err(SolveError::Input(BuildError::Length {
            expected: 4,
            found: 3,
            ..
        }))
    ));
    // A solve-phase call's bad input prints as the build-phase check it failed, and the umbrella
    // type keeps the phase.
    let e = solver.equilibrium(&[0.0; 3]).unwrap_err();
    assert_eq!(e.to_string(), "x0 has length 3, expected 4");
    assert!(matches!(
        DgameError::from(e),
        DgameError::Solve(SolveError::Input(BuildError::Length { .. }))
    ));
    let mut u = [0.0; 4];
    assert!(matches!(
        solver.first_stage_input(&[0.0; 4], &mut u),
        Err(SolveError::Input(BuildError::Length { expected: 5, .. }))
    ));
    assert!(matches!(
        solver.game_mut().reference_mut(2),
        Err(BuildError::PlayerIndex {
            player: 2,
            players: 2
        })
    ));
}

#[test]
fn invalid_settings_are_rejected() {
    let g = coupled_scalar_game(1.0, 2);
    for s in [
        SolverSettings::default().with_rcond_tolerance(-1.0),
        SolverSettings::default().with_pivot_tolerance(f64::NAN),
        SolverSettings::default().with_rcond_tolerance(1.0),
    ] {
        assert!(matches!(
            Solver::new(g.clone(), s),
            Err(BuildError::InvalidSetting { .. })
        ));
    }
}

#[test]
fn cross_input_weights_do_not_change_the_equilibrium() {
    for affine in [false, true] {
        let rg = random_game(77, 6, &[2, 3, 2], 8, true, affine);
        let mut spec2 = rg.spec.clone();
        for i in 0..3 {
            for j in 0..3 {
                if i != j {
                    let m = spec2.b[j].at(0).ncols();
                    let v = (i * 3 + j) as f64;
                    spec2.r[i][j] = Some(StageData::Invariant(Mat::from_fn(m, m, |a, b| {
                        if a == b { 10.0 + v } else { 0.0 }
                    })));
                }
            }
        }
        let mut s1 = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
        let mut s2 = Solver::new(Game::new(spec2).unwrap(), SolverSettings::default()).unwrap();
        s1.solve().unwrap();
        s2.solve().unwrap();
        let e1 = s1.equilibrium(&rg.x0).unwrap().clone();
        let e2 = s2.equilibrium(&rg.x0).unwrap().clone();
        // Bitwise identical: R_ij (i != j) never enters the recursion.
        assert_eq!(e1.inputs(), e2.inputs());
        assert_eq!(e1.states(), e2.states());
        // ... but it does change the players' cost values.
        for i in 0..3 {
            assert!((e1.costs()[i] - e2.costs()[i]).abs() > 1e-6);
        }
    }
}

#[test]
fn non_finite_reference_written_in_place_is_rejected() {
    let rg = random_game(4, 3, &[1, 1], 4, false, false);
    let mut solver = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    solver.game_mut().reference_mut(1).unwrap()[(2, 3)] = f64::NAN;
    let e = solver.update_feedforward().unwrap_err();
    assert_eq!(e.to_string(), "r_2[3] has a non-finite entry at (2, 0)");
    assert_eq!(solver.solve().unwrap_err(), e);
}
