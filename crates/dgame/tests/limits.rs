//! Size limits (checked before allocating, in the Rust API and the JSON path), non-finite results
//! as typed errors, and readable numbers in messages.

use dgame::limits::{
    MAX_HORIZON, MAX_PLAYERS, MAX_STATE_DIM, MAX_STORED_VALUES, MAX_TOTAL_INPUTS, stored_values,
};
use dgame::{
    BuildError, EquilibriumQuantity, Game, GameSpec, Num, Player, SolveError, Solver,
    SolverSettings,
};
use faer::Mat;

fn scalar(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

/// n = 1, one player, A = a, B = 1, Q = S = R = 1.
fn scalar_game(horizon: usize, a: f64) -> GameSpec {
    one_player(horizon, scalar(a), scalar(1.0), scalar(1.0), scalar(1.0))
}

/// One player with Q = S and R = 1, as a spec (the limits are checked by `Game::new`).
fn one_player(horizon: usize, a: Mat<f64>, b: Mat<f64>, q: Mat<f64>, r: Mat<f64>) -> GameSpec {
    Game::builder(horizon)
        .dynamics(a)
        .player(
            Player::new(b)
                .state_weight(q.clone())
                .terminal_weight(q)
                .input_weight(r),
        )
        .into_spec()
        .unwrap()
}

fn too_large(e: BuildError) -> (&'static str, usize, usize) {
    match e {
        BuildError::TooLarge {
            what, value, limit, ..
        } => (what, value, limit),
        other => panic!("expected TooLarge, got {other:?}"),
    }
}

#[test]
fn horizon_limit_is_checked_before_any_allocation() {
    for h in [
        usize::MAX,
        usize::MAX - 1,
        1 << 40,
        1_000_000_000_000,
        MAX_HORIZON + 1,
    ] {
        let e = Game::new(scalar_game(h, 0.5)).unwrap_err();
        assert_eq!(too_large(e.clone()), ("horizon N", h, MAX_HORIZON));
        let msg = e.to_string();
        assert!(
            msg.contains(&h.to_string()) && msg.contains("MAX_HORIZON"),
            "{msg}"
        );
    }
    // At the limit a scalar game is small enough to build and solve.
    let game = Game::new(scalar_game(MAX_HORIZON, 0.5)).unwrap();
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    assert!(solver.equilibrium(&[1.0]).unwrap().costs()[0].is_finite());
}

#[test]
fn dimension_and_player_limits() {
    let n = MAX_STATE_DIM + 1;
    let spec = one_player(
        1,
        Mat::zeros(n, n),
        Mat::zeros(n, 1),
        Mat::zeros(n, n),
        scalar(1.0),
    );
    assert_eq!(
        too_large(Game::new(spec).unwrap_err()),
        ("state dimension n", n, MAX_STATE_DIM)
    );
    let m = MAX_TOTAL_INPUTS + 1;
    let spec = one_player(
        1,
        scalar(1.0),
        Mat::zeros(1, m),
        scalar(1.0),
        Mat::identity(m, m),
    );
    assert_eq!(
        too_large(Game::new(spec).unwrap_err()),
        ("total input dimension sum m_i", m, MAX_TOTAL_INPUTS)
    );
    let p = MAX_PLAYERS + 1;
    let spec = (0..p)
        .fold(Game::builder(1).dynamics(scalar(1.0)), |g, _| {
            g.player(
                Player::new(scalar(1.0))
                    .state_weight(scalar(1.0))
                    .terminal_weight(scalar(1.0))
                    .input_weight(scalar(1.0)),
            )
        })
        .into_spec()
        .unwrap();
    assert_eq!(
        too_large(Game::new(spec).unwrap_err()),
        ("number of players P", p, MAX_PLAYERS)
    );
}

#[test]
fn stored_values_limit() {
    // The paper's size is far below the limit.
    let paper = stored_values(26, 8, 2, 100, false, true).unwrap();
    assert!(
        paper < 1_000_000 && paper * 100 < MAX_STORED_VALUES,
        "{paper}"
    );
    // Overflow is reported as None, not wrapped.
    assert_eq!(stored_values(usize::MAX, 1, 1, 1, false, false), None);
    assert_eq!(stored_values(1, 1, 1, usize::MAX, false, false), None);
    // n = 200 and N = 1e5 passes every single limit but not the total.
    let n = 200;
    let spec = one_player(
        100_000,
        Mat::identity(n, n),
        Mat::zeros(n, 1),
        Mat::identity(n, n),
        scalar(1.0),
    );
    match Game::new(spec).unwrap_err() {
        e @ BuildError::TooManyValues {
            values: Some(v),
            limit,
            horizon: 100_000,
            n: 200,
            ..
        } => {
            assert_eq!(limit, MAX_STORED_VALUES);
            assert_eq!(Some(v), stored_values(200, 1, 1, 100_000, false, false));
            assert!(v > limit);
            assert!(e.to_string().contains("MAX_STORED_VALUES"), "{e}");
        }
        other => panic!("expected TooManyValues, got {other:?}"),
    }
}

#[test]
fn psi_counts_towards_the_limit_in_solver_new() {
    // Passes Game::new (without psi) but not Solver::new with compute_psi.
    let n = 40;
    // About 3400 values per stage without psi, 1600 more with it.
    let h = MAX_STORED_VALUES / 4200;
    let spec = one_player(
        h,
        Mat::identity(n, n),
        Mat::zeros(n, 1),
        Mat::zeros(n, n),
        scalar(1.0),
    );
    let without = stored_values(n, 1, 1, h, false, false).unwrap();
    let with = stored_values(n, 1, 1, h, false, true).unwrap();
    assert!(without <= MAX_STORED_VALUES && with > MAX_STORED_VALUES);
    let game = Game::new(spec).unwrap();
    let settings = SolverSettings::default().with_compute_psi(true);
    assert!(matches!(
        Solver::new(game, settings).unwrap_err(),
        BuildError::TooManyValues { .. }
    ));
}

#[cfg(feature = "serde")]
#[test]
fn json_horizon_near_u64_max_is_an_error() {
    let text = r#"{"horizon": 18446744073709551615, "A": [[1.0]], "B": [[[1.0]]], "Q": [[[1.0]]],
                  "S": [[[1.0]]], "R": [[[[1.0]]]]}"#;
    let file: dgame::json::GameFile = serde_json::from_str(text).unwrap();
    let e = file.to_game().unwrap_err();
    assert_eq!(too_large(e), ("horizon N", usize::MAX, MAX_HORIZON));
}

#[test]
fn huge_x0_gives_a_non_finite_equilibrium_error_with_the_stage() {
    let mut solver = Solver::new(
        Game::new(scalar_game(5, 1.0)).unwrap(),
        SolverSettings::default(),
    )
    .unwrap();
    solver.solve().unwrap();
    // x0 = 1e200: every state and input is finite, the cost 1/2 x0^2 overflows at stage 0.
    match solver.equilibrium(&[1e200]).unwrap_err() {
        e @ SolveError::NonFiniteEquilibrium {
            quantity: EquilibriumQuantity::Cost { player: 0 },
            stage: 0,
            ..
        } => {
            let msg = e.to_string();
            assert!(msg.contains("Gamma_1") && msg.contains("1e200"), "{msg}");
        }
        other => panic!("expected a cost overflow, got {other:?}"),
    }
    // x0 = f64::MAX: the input u[0] = -H x0 overflows... or the state x[1] does; either way the
    // first non-finite value is named with its stage 0 or 1, never later.
    match solver.equilibrium(&[f64::MAX]).unwrap_err() {
        SolveError::NonFiniteEquilibrium { stage, value, .. } => {
            assert!(stage <= 1 && !value.is_finite(), "{stage} {value}");
        }
        other => panic!("expected NonFiniteEquilibrium, got {other:?}"),
    }
    // And a reasonable x0 still works on the same solver.
    assert!(solver.equilibrium(&[1.0]).unwrap().costs()[0].is_finite());
}

#[cfg(feature = "serde")]
#[test]
fn unstable_long_horizon_is_a_non_finite_solution_error() {
    // The example game with A scaled by 10 over 400 stages: P_i grows like 100^k; every stage
    // system K passes its tests, but K^{-1} [F | f] overflows at stage 89 (dense and decoupled).
    let text = include_str!("../../../docs/examples/two_player_game.json");
    let mut file: dgame::json::GameFile = serde_json::from_str(text).unwrap();
    file.horizon = 400;
    if let dgame::json::StageJson::Invariant(a) = &mut file.a {
        a.iter_mut().flatten().for_each(|v| *v *= 10.0);
    }
    for decouple in [true, false] {
        let (game, _) = file.to_game().unwrap();
        let settings = SolverSettings::default().with_decouple(decouple);
        let mut solver = Solver::new(game, settings).unwrap();
        match solver.solve() {
            Err(e @ SolveError::NonFiniteSolution { stage: 89, .. }) => {
                assert!(e.to_string().contains("gains [H | h] at stage 89"), "{e}");
            }
            other => panic!("expected NonFiniteSolution at stage 89, got {other:?}"),
        }
        assert_eq!(solver.solution().unwrap_err(), SolveError::NotSolved);
        assert_eq!(
            solver.equilibrium(&[0.0; 4]).unwrap_err(),
            SolveError::NotSolved
        );
    }
    // The unscaled game over the same horizon is fine.
    let mut file: dgame::json::GameFile = serde_json::from_str(text).unwrap();
    file.horizon = 400;
    let (game, x0) = file.to_game().unwrap();
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    solver.equilibrium(&x0.unwrap()).unwrap();
}

#[test]
fn numbers_in_messages_are_readable() {
    assert_eq!(Num(1e300).to_string(), "1e300");
    assert_eq!(Num(-2.5e-9).to_string(), "-2.5e-9");
    assert_eq!(Num(0.25).to_string(), "0.25");
    assert_eq!(Num(12345.0).to_string(), "12345");
    assert_eq!(Num(f64::NAN).to_string(), "NaN");
    assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    let e = Solver::new(
        Game::new(scalar_game(3, 0.5)).unwrap(),
        SolverSettings::default().with_rcond_tolerance(1e300),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("rcond_tolerance = 1e300"), "{msg}");
    assert!(msg.len() < 120, "{msg}");
}
