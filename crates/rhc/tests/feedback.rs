//! The rolling controller with the feedback Nash equilibrium: its law is the first stage of
//! dgame's feedback solution, the modes agree, preview works, one player gives the open-loop law.

use faer::Mat;
use rollnash_rhc::dgame::{Game, Player, Solver, SolverSettings};
use rollnash_rhc::{InformationStructure, RhcSettings, RollingNash, SolveMode};

const DT: f64 = 0.05;
const NX: usize = 6;

/// Three double integrators; input u drives coordinate u and, weakly, the next one (so that the
/// players' problems are coupled and the equilibria differ).
fn dynamics() -> (Mat<f64>, Mat<f64>) {
    let mut a = Mat::identity(NX, NX);
    let mut b = Mat::zeros(NX, 3);
    for c in 0..3 {
        a[(2 * c, 2 * c + 1)] = DT;
        b[(2 * c, c)] = 0.5 * DT * DT;
        b[(2 * c + 1, c)] = DT;
        b[(2 * ((c + 1) % 3) + 1, c)] += 0.4 * DT;
    }
    (a, b)
}

fn diag(d: impl Fn(usize) -> f64, n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { d(i) } else { 0.0 })
}

/// Players own input columns `split`; each weights the states differently and has a cross weight
/// on the others' inputs (which moves the feedback equilibrium, not the open-loop one).
fn game(split: &[std::ops::Range<usize>], preview: bool) -> Game {
    let (a, b) = dynamics();
    let horizon = 40;
    let mut builder = Game::builder(horizon).dynamics(a);
    for (p, cols) in split.iter().enumerate() {
        let q = diag(|i| 1.0 + ((i + 2 * p) % 3) as f64, NX);
        let mut player = Player::new(b.subcols(cols.start, cols.len()).to_owned())
            .state_weight(q.clone())
            .terminal_weight(q)
            .input_weight(diag(|i| 0.3 + (i + p) as f64, cols.len()));
        for (j, other) in split.iter().enumerate() {
            if j != p {
                player = player.cross_weight(j, diag(|_| 0.7, other.len()));
            }
        }
        if preview {
            player = player.reference(vec![faer::Col::zeros(NX); horizon + 1]);
        }
        builder = builder.player(player);
    }
    builder.build().unwrap()
}

const SPLIT: [std::ops::Range<usize>; 2] = [0..2, 2..3];

fn feedback(mode: SolveMode, preview: bool) -> RollingNash {
    let settings = RhcSettings::default()
        .with_mode(mode)
        .with_reference_preview(preview)
        .with_equilibrium(InformationStructure::Feedback);
    RollingNash::new(game(&SPLIT, preview), &[0.5, 0.0, -0.5], settings).unwrap()
}

fn state(seed: u64) -> [f64; NX] {
    std::array::from_fn(|i| ((seed as f64 + 1.0) * (i as f64 + 0.7)).sin())
}

fn control(c: &mut RollingNash, x: &[f64], refs: &Mat<f64>) -> [f64; 3] {
    let mut u = [0.0; 3];
    c.control(x, refs.as_ref(), &mut u).unwrap();
    u
}

#[test]
fn the_law_is_the_first_stage_of_the_feedback_solution() {
    let mut rhc = feedback(SolveMode::Resolve, false);
    assert_eq!(
        rhc.solver().equilibrium_kind(),
        InformationStructure::Feedback
    );
    let mut fb = Solver::new(game(&SPLIT, false), SolverSettings::feedback()).unwrap();
    fb.solve().unwrap();
    let k0 = fb.first_stage_gain().unwrap().to_owned();
    // The controller's gain is the solver's K[0], bit for bit (same game, same operations).
    assert_eq!(rhc.first_stage_gain(), k0.as_ref());
    let r = Mat::from_fn(NX, 1, |i, _| 0.1 * i as f64);
    for s in 0..5 {
        let x = state(s);
        let u = control(&mut rhc, &x, &r);
        for i in 0..3 {
            let mut expect = [0.5, 0.0, -0.5][i];
            for c in 0..NX {
                expect -= k0[(i, c)] * (x[c] - r[(c, 0)]);
            }
            // One matrix-vector product in a different order: rounding only.
            assert!(
                (u[i] - expect).abs() < 1e-13,
                "input {i}: {} vs {expect}",
                u[i]
            );
        }
    }
}

#[test]
fn feedback_and_open_loop_gains_differ_on_a_coupled_game() {
    let ol = RollingNash::new(game(&SPLIT, false), &[0.0; 3], RhcSettings::default()).unwrap();
    let fb = feedback(SolveMode::Cached, false);
    let (a, b) = (ol.first_stage_gain(), fb.first_stage_gain());
    let mut diff = 0.0f64;
    for i in 0..3 {
        for c in 0..NX {
            diff = diff.max((a[(i, c)] - b[(i, c)]).abs());
        }
    }
    assert!(
        diff > 1e-3,
        "the two equilibria coincide: max gain difference {diff:e}"
    );
}

#[test]
fn one_player_feedback_equals_open_loop() {
    let one = [std::ops::Range { start: 0, end: 3 }];
    let ol = RollingNash::new(game(&one, false), &[0.0; 3], RhcSettings::default()).unwrap();
    let fb = RollingNash::new(
        game(&one, false),
        &[0.0; 3],
        RhcSettings::default().with_equilibrium(InformationStructure::Feedback),
    )
    .unwrap();
    let (a, b) = (ol.first_stage_gain(), fb.first_stage_gain());
    for i in 0..3 {
        for c in 0..NX {
            // Two Riccati recursions written differently (Schur-complement vs stage solve): the
            // gains agree to rounding.
            assert!(
                (a[(i, c)] - b[(i, c)]).abs() <= 1e-10 * (1.0 + a[(i, c)].abs()),
                "({i}, {c}): {} vs {}",
                a[(i, c)],
                b[(i, c)]
            );
        }
    }
}

#[test]
fn cached_equals_resolve_with_and_without_preview() {
    for preview in [false, true] {
        let mut res = feedback(SolveMode::Resolve, preview);
        let mut cac = feedback(SolveMode::Cached, preview);
        let moving = Mat::from_fn(NX, 60, |i, k| match i {
            0 => k as f64 * DT,
            1 => 1.0,
            _ => 0.0,
        });
        for s in 0..4 {
            let x = state(10 + s);
            let (ur, uc) = (
                control(&mut res, &x, &moving),
                control(&mut cac, &x, &moving),
            );
            for i in 0..3 {
                assert!(
                    (ur[i] - uc[i]).abs() <= 1e-11 * (1.0 + ur[i].abs()),
                    "preview {preview}, input {i}"
                );
            }
        }
    }
    // Preview of a moving reference changes the feedback controller's input.
    let mut plain = feedback(SolveMode::Cached, false);
    let mut prev = feedback(SolveMode::Cached, true);
    let moving = Mat::from_fn(NX, 60, |i, k| if i == 0 { k as f64 * DT } else { 0.0 });
    let x = state(2);
    let (a, b) = (
        control(&mut plain, &x, &moving),
        control(&mut prev, &x, &moving),
    );
    assert!((0..3).any(|i| (a[i] - b[i]).abs() > 1e-6));
}

#[test]
fn a_clone_controls_as_the_original() {
    let mut original = feedback(SolveMode::Resolve, true);
    let mut copy = original.try_clone().unwrap();
    let moving = Mat::from_fn(NX, 50, |i, k| if i == 2 { k as f64 * DT } else { 0.0 });
    let x = state(7);
    assert_eq!(
        control(&mut original, &x, &moving),
        control(&mut copy, &x, &moving)
    );
}

#[test]
fn a_singular_feedback_stage_is_named() {
    // Player 1 has no influence (B_1 = 0) and R_11 = 0: its row of the stage system is zero, at
    // the last stage first.
    let (a, b) = dynamics();
    let q = diag(|_| 1.0, NX);
    let game = Game::builder(5)
        .dynamics(a)
        .player(
            Player::new(Mat::zeros(NX, 1))
                .state_weight(q.clone())
                .terminal_weight(q.clone())
                .input_weight(faer::mat![[0.0]]),
        )
        .player(
            Player::new(b.subcols(1, 2).to_owned())
                .state_weight(q.clone())
                .terminal_weight(q)
                .input_weight(diag(|_| 1.0, 2)),
        )
        .build()
        .unwrap();
    let err = RollingNash::new(
        game,
        &[0.0; 3],
        RhcSettings::default().with_equilibrium(InformationStructure::Feedback),
    )
    .unwrap_err();
    assert!(
        matches!(err, rollnash_rhc::RhcError::NoNashSolution { stage: 4, .. }),
        "{err}"
    );
    assert!(
        err.to_string().contains("no Nash solution at stage 4"),
        "{err}"
    );
}

#[test]
fn names_round_trip() {
    for name in InformationStructure::NAMES {
        let e: InformationStructure = name.parse().unwrap();
        assert_eq!(e.to_string(), name);
    }
    assert!("closed-loop".parse::<InformationStructure>().is_err());
    assert_eq!(
        InformationStructure::default(),
        InformationStructure::OpenLoop
    );
}
