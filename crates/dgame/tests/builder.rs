//! The game builder: the same game as the full `GameSpec` form, and errors that name the player
//! and the field.

mod common;

use dgame::{BuildError, Game, GameSpec, MatrixKind, MatrixName, Player, StageData};
use faer::{Col, Mat};

fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

fn player(n: usize, m: usize) -> Player {
    Player::new(Mat::from_fn(n, m, |i, j| ((i + 2 * j) % 3) as f64 * 0.1))
        .state_weight(eye(n))
        .terminal_weight(eye(n) * 2.0)
        .input_weight(eye(m))
}

#[test]
fn builder_gives_the_same_game_as_the_spec() {
    // A time-varying affine random game, rebuilt field by field through the builder.
    let rg = common::random_game(5, 5, &[2, 1, 3], 7, true, true);
    let spec = rg.spec.clone();
    let np = spec.b.len();
    let mut builder = Game::builder(spec.horizon).dynamics(spec.a.clone());
    if let Some(c) = &spec.c {
        builder = builder.drift(c.clone());
    }
    for i in 0..np {
        let mut p = Player::new(spec.b[i].clone())
            .state_weight(spec.q[i].clone())
            .terminal_weight(spec.s[i].clone())
            .input_weight(spec.r[i][i].clone().unwrap());
        for j in (0..np).filter(|&j| j != i) {
            if let Some(rij) = &spec.r[i][j] {
                p = p.cross_weight(j, rij.clone());
            }
        }
        if let Some(Some(r)) = spec.references.get(i) {
            p = p.reference(r.clone());
        }
        builder = builder.player(p);
    }
    let built = builder.build().unwrap();
    assert_eq!(built.to_spec(), Game::new(spec).unwrap().to_spec());
}

#[test]
fn invariant_and_per_stage_values_convert() {
    let (n, h) = (3, 4);
    let game = Game::builder(h)
        .dynamics(vec![eye(n); h])
        .drift(Col::from_fn(n, |i| i as f64))
        .player(player(n, 1).reference(vec![Col::<f64>::ones(n); h + 1]))
        .player(player(n, 2).state_weight(vec![eye(n); h]))
        .build()
        .unwrap();
    assert!(!game.is_time_invariant());
    assert!(game.has_reference(0) && !game.has_reference(1));
    let spec = game.to_spec();
    assert!(matches!(spec.a, StageData::Varying(ref v) if v.len() == h));
    assert_eq!(
        spec.c,
        Some(StageData::Invariant(Col::from_fn(n, |i| i as f64)))
    );
}

#[test]
fn missing_fields_name_the_player_and_the_method() {
    let n = 2;
    let e = Game::builder(3).player(player(n, 1)).build().unwrap_err();
    assert_eq!(
        e,
        BuildError::MissingData {
            player: None,
            field: "A",
            method: "GameBuilder::dynamics"
        }
    );
    for (p, field, method) in [
        (
            Player::new(Mat::zeros(n, 1))
                .terminal_weight(eye(n))
                .input_weight(eye(1)),
            "Q_i",
            "Player::state_weight",
        ),
        (
            Player::new(Mat::zeros(n, 1))
                .state_weight(eye(n))
                .input_weight(eye(1)),
            "S_i",
            "Player::terminal_weight",
        ),
        (
            Player::new(Mat::zeros(n, 1))
                .state_weight(eye(n))
                .terminal_weight(eye(n)),
            "R_ii",
            "Player::input_weight",
        ),
    ] {
        let e = Game::builder(3)
            .dynamics(eye(n))
            .player(player(n, 1))
            .player(p)
            .build()
            .unwrap_err();
        assert_eq!(
            e,
            BuildError::MissingData {
                player: Some(1),
                field,
                method
            }
        );
        assert!(e.to_string().starts_with("player 2: "), "{e}");
        assert!(e.to_string().contains(method), "{e}");
    }
    let e = Game::builder(3)
        .dynamics(eye(n))
        .player(player(n, 1).cross_weight(4, eye(1)))
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        BuildError::PlayerIndex {
            player: 4,
            players: 1
        }
    );
}

#[test]
fn bad_shapes_name_the_player_and_the_field() {
    let n = 3;
    let base = || Game::builder(5).dynamics(eye(n)).player(player(n, 2));
    // Player 2's Q is 2 x 2, its reference has 2 entries, the drift has 4 entries.
    let cases: Vec<(dgame::GameBuilder, MatrixName, &str)> = vec![
        (
            base().player(player(n, 1).state_weight(eye(2))),
            MatrixName::new(MatrixKind::Q).player(1),
            "Q_2 is 2 x 2, expected 3 x 3",
        ),
        (
            base().player(player(n, 1).reference(Col::<f64>::zeros(2))),
            MatrixName::new(MatrixKind::Reference).player(1),
            "r_2 is 2 x 1, expected 3 x 1",
        ),
        (
            base().drift(Col::<f64>::zeros(4)).player(player(n, 1)),
            MatrixName::new(MatrixKind::C),
            "c is 4 x 1, expected 3 x 1",
        ),
        (
            base().player(player(n, 1).cross_weight(0, eye(1))),
            MatrixName::new(MatrixKind::R).pair(1, 0),
            "R_21 is 1 x 1, expected 2 x 2",
        ),
    ];
    for (b, name, msg) in cases {
        let e = b.build().unwrap_err();
        match &e {
            BuildError::Shape { matrix, .. } => assert_eq!(*matrix, name),
            other => panic!("expected Shape for {name}, got {other:?}"),
        }
        assert_eq!(e.to_string(), msg);
    }
    // A per-stage reference needs N + 1 entries.
    let e = base()
        .player(player(n, 1).reference(vec![Col::<f64>::zeros(n); 5]))
        .build()
        .unwrap_err();
    assert_eq!(
        e,
        BuildError::StageCount {
            matrix: MatrixName::new(MatrixKind::Reference).player(1),
            expected: 6,
            found: 5
        }
    );
}

#[test]
fn into_spec_is_the_full_form() {
    let spec: GameSpec = Game::builder(2)
        .dynamics(eye(2))
        .player(player(2, 1))
        .into_spec()
        .unwrap();
    assert_eq!(spec.horizon, 2);
    assert!(spec.references.is_empty() && spec.c.is_none());
    assert!(Game::new(spec).is_ok());
}
