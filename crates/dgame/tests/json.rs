//! The game file's JSON form: the documented time-invariant form parses and solves, the
//! time-varying extension parses, round trips preserve the game, and malformed input gives typed
//! errors. (The output forms of solutions are the CLI's: rollnash-viz's `game_json` tests.)
#![cfg(feature = "serde")]

mod common;

use common::{random_game, rel_err};
use dgame::json::GameFile;
use dgame::{BuildError, Game, Solver, SolverSettings};

const ISSUE_FORM: &str = r#"{
  "horizon": 3,
  "A": [[1.0, 0.1], [0.0, 1.0]],
  "B": [[[0.0], [0.1]], [[0.05], [0.1]]],
  "Q": [[[1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]],
  "S": [[[2.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 2.0]]],
  "R": [[[[1.0]], null], [[[0.5]], [[2.0]]]],
  "x0": [1.0, -1.0]
}"#;

#[test]
fn issue_time_invariant_form_parses_and_solves() {
    let file: GameFile = serde_json::from_str(ISSUE_FORM).unwrap();
    let (game, x0) = file.to_game().unwrap();
    assert_eq!(
        (game.players(), game.state_dim(), game.horizon()),
        (2, 2, 3)
    );
    assert!(game.is_time_invariant() && !game.is_affine());
    assert!(game.r(0, 1, 0).is_none() && game.r(1, 0, 0).is_some());
    let x0 = x0.unwrap();
    let (u_ref, _) = common::kkt_solve(&game, &x0);
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    let eq = solver.equilibrium(&x0).unwrap().clone();
    assert!(rel_err(eq.inputs(), u_ref.as_ref()) < 1e-12);
}

#[test]
fn time_varying_extension_parses() {
    let text = r#"{
      "horizon": 2,
      "A": {"stages": [[[1.0]], [[0.9]]]},
      "B": [[[1.0]], {"stages": [[[0.5]], [[0.4]]]}],
      "Q": [[[1.0]], {"stages": [[[1.0]], [[2.0]]]}],
      "S": [[[1.0]], [[1.0]]],
      "R": [[[[1.0]], null], [null, {"stages": [[[1.0]], [[3.0]]]}]],
      "c": {"stages": [[0.1], [0.2]]},
      "r": [[0.5], {"stages": [[0.0], [1.0], [2.0]]}]
    }"#;
    let file: GameFile = serde_json::from_str(text).unwrap();
    let (game, x0) = file.to_game().unwrap();
    assert!(x0.is_none());
    assert!(!game.is_time_invariant() && game.is_affine());
    assert_eq!(game.a(1)[(0, 0)], 0.9);
    assert_eq!(game.b_i(1, 1)[(0, 0)], 0.4);
    assert_eq!(game.reference(1)[(0, 2)], 2.0);
    assert_eq!(game.reference(0)[(0, 1)], 0.5);
    assert_eq!(game.c(1).unwrap()[0], 0.2);
}

#[test]
fn round_trip_preserves_solution() {
    for (tv, affine) in [(false, false), (true, true)] {
        let rg = random_game(61, 5, &[2, 1, 2], 6, tv, affine);
        let game = Game::new(rg.spec).unwrap();
        let text = serde_json::to_string(&GameFile::from_game(&game, Some(&rg.x0))).unwrap();
        let (game2, x0) = serde_json::from_str::<GameFile>(&text)
            .unwrap()
            .to_game()
            .unwrap();
        let x0 = x0.unwrap();
        assert!(
            x0.iter()
                .zip(&rg.x0)
                .all(|(a, b)| (a - b).abs() <= 1e-15 * b.abs())
        );
        let mut s1 = Solver::new(game, SolverSettings::default()).unwrap();
        let mut s2 = Solver::new(game2, SolverSettings::default()).unwrap();
        s1.solve().unwrap();
        s2.solve().unwrap();
        // serde_json's default float parser may differ from the printed value by an ulp (its exact
        // parser is the `float_roundtrip` feature), so compare to rounding level.
        let u1 = s1.equilibrium(&rg.x0).unwrap().inputs().to_owned();
        let u2 = s2.equilibrium(&rg.x0).unwrap().inputs().to_owned();
        let e = rel_err(u1.as_ref(), u2.as_ref());
        assert!(
            e < 1e-13,
            "tv {tv} affine {affine}: round trip changed u by {e:e}"
        );
    }
}

#[test]
fn malformed_files_give_typed_errors() {
    let ragged = ISSUE_FORM.replace("[[1.0, 0.1], [0.0, 1.0]]", "[[1.0, 0.1], [0.0]]");
    let e = serde_json::from_str::<GameFile>(&ragged)
        .unwrap()
        .to_game()
        .unwrap_err();
    assert_eq!(e.to_string(), "A: row 1 has 1 entries, expected 2");
    let bad_b = ISSUE_FORM.replace(
        "[[[0.0], [0.1]], [[0.05], [0.1]]]",
        "[[[0.0], [0.1]], [[0.05]]]",
    );
    let e = serde_json::from_str::<GameFile>(&bad_b)
        .unwrap()
        .to_game()
        .unwrap_err();
    assert_eq!(e.to_string(), "B_2 is 1 x 1, expected 2 x 1");
    let bad_x0 = ISSUE_FORM.replace("[1.0, -1.0]", "[1.0]");
    let e = serde_json::from_str::<GameFile>(&bad_x0)
        .unwrap()
        .to_game()
        .unwrap_err();
    assert!(matches!(
        e,
        BuildError::Length {
            expected: 2,
            found: 1,
            ..
        }
    ));
    let no_own = ISSUE_FORM.replace("[[[[1.0]], null]", "[[null, null]");
    let e = serde_json::from_str::<GameFile>(&no_own)
        .unwrap()
        .to_game()
        .unwrap_err();
    assert_eq!(e, BuildError::MissingOwnWeight { player: 0 });
}

#[test]
fn unknown_keys_are_rejected_and_comments_allowed() {
    // A misspelled optional key would otherwise drop the data silently.
    let typo = ISSUE_FORM.replace("\"x0\"", "\"x_0\"");
    assert_ne!(typo, ISSUE_FORM);
    let e = serde_json::from_str::<GameFile>(&typo).unwrap_err();
    assert!(e.to_string().contains("unknown field `x_0`"), "{e}");
    let commented = ISSUE_FORM.replacen('{', "{\"_comment\": \"free text\",", 1);
    let gf = serde_json::from_str::<GameFile>(&commented).unwrap();
    assert_eq!(gf.comment.as_deref(), Some("free text"));
    gf.to_game().unwrap();
}

#[test]
fn shipped_example_game_parses_and_is_an_equilibrium() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/examples/two_player_game.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let (game, x0) = serde_json::from_str::<GameFile>(&text)
        .unwrap()
        .to_game()
        .unwrap();
    let x0 = x0.unwrap();
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    solver.solve().unwrap();
    let cert = solver.certificate(&x0).unwrap().into_open_loop().unwrap();
    assert!(cert.max_input_gap_rel() < 1e-9 && cert.max_cost_improvement_rel() < 1e-9);
}
