//! Rolling Nash controller on a synthetic 26-state model (13 double integrators, 8 inputs), split
//! between two or three players.

use faer::Mat;
use rollnash_rhc::dgame::{Game, Player};
use rollnash_rhc::{RhcError, RhcSettings, RollingNash, SolveMode};

const DT: f64 = 0.02;
const NX: usize = 26;
const NU: usize = 8;

/// 13 double integrators; input c drives the velocity of coordinate c (c < 8) and, weakly, the
/// next one, so that the game couples the players.
fn synthetic() -> (Mat<f64>, Mat<f64>) {
    let mut a = Mat::identity(NX, NX);
    let mut b = Mat::zeros(NX, NU);
    for c in 0..13 {
        a[(2 * c, 2 * c + 1)] = DT;
    }
    for u in 0..NU {
        let c = (u * 13) / NU;
        b[(2 * c, u)] = 0.5 * DT * DT;
        b[(2 * c + 1, u)] = DT;
        let c2 = (c + 1) % 13;
        b[(2 * c2 + 1, u)] = 0.3 * DT;
    }
    (a, b)
}

fn diag(d: impl Fn(usize) -> f64, n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { d(i) } else { 0.0 })
}

/// The game of the input columns `split` (one range per player), each player weighting the states
/// differently, with references when `preview`.
fn game(split: &[std::ops::Range<usize>], horizon: usize, preview: bool) -> Game {
    let (a, b) = synthetic();
    let mut builder = Game::builder(horizon).dynamics(a);
    for (p, cols) in split.iter().enumerate() {
        let q = diag(|i| 1.0 + ((i + 3 * p) % 5) as f64, NX);
        let mut player = Player::new(b.subcols(cols.start, cols.len()).to_owned())
            .state_weight(q.clone())
            .terminal_weight(q)
            .input_weight(diag(|i| 0.5 + (i + p) as f64, cols.len()));
        if preview {
            player = player.reference(vec![faer::Col::zeros(NX); horizon + 1]);
        }
        builder = builder.player(player);
    }
    builder.build().unwrap()
}

const TWO: [std::ops::Range<usize>; 2] = [0..4, 4..8];
const U_EQ: [f64; NU] = [6.0, 0.0, 0.0, 0.0, 6.0, 0.0, 0.0, 0.0];

fn controller(mode: SolveMode, preview: bool) -> RollingNash {
    let settings = RhcSettings::default()
        .with_mode(mode)
        .with_reference_preview(preview);
    RollingNash::new(game(&TWO, 40, preview), &U_EQ, settings).unwrap()
}

fn state(seed: u64) -> [f64; NX] {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    std::array::from_fn(|_| {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    })
}

/// A reference window of `len` samples, column k from `f(k)`.
fn window(len: usize, f: impl Fn(usize, usize) -> f64) -> Mat<f64> {
    Mat::from_fn(NX, len, f)
}

fn control(c: &mut RollingNash, x: &[f64], refs: &Mat<f64>) -> [f64; NU] {
    let mut u = [0.0; NU];
    c.control(x, refs.as_ref(), &mut u).unwrap();
    u
}

#[test]
fn cached_equals_resolve_and_the_first_stage_law() {
    let mut res = controller(SolveMode::Resolve, false);
    let mut cac = controller(SolveMode::Cached, false);
    let h = cac.first_stage_gain().to_owned();
    assert_eq!((h.nrows(), h.ncols()), (NU, NX));
    let r = window(1, |_, _| 0.1);
    for s in 0..20 {
        let x = state(s);
        let ur = control(&mut res, &x, &r);
        let uc = control(&mut cac, &x, &r);
        for i in 0..NU {
            assert!(
                (ur[i] - uc[i]).abs() <= 1e-12 * (1.0 + ur[i].abs()),
                "input {i}"
            );
            let mut expect = cac.u_eq()[i];
            for c in 0..NX {
                expect -= h[(i, c)] * (x[c] - 0.1);
            }
            assert!(
                (uc[i] - expect).abs() < 1e-12,
                "u = u_eq - H x_delta at {i}"
            );
        }
    }
    let (h1, h2) = (cac.player_gain(0).unwrap(), cac.player_gain(1).unwrap());
    assert_eq!((h1.nrows(), h1.ncols()), (4, NX));
    assert_eq!((h2.nrows(), h2.ncols()), (4, NX));
    assert_eq!(h1[(2, 5)], h[(2, 5)]);
    assert_eq!(h2[(1, 7)], h[(5, 7)]);
    assert!(cac.player_gain(2).is_none());
    assert_eq!(
        (
            cac.state_dim(),
            cac.input_dim(),
            cac.players(),
            cac.horizon()
        ),
        (NX, NU, 2, 40)
    );
}

#[test]
fn a_clone_controls_as_the_original_without_a_new_solve() {
    let mut original = controller(SolveMode::Resolve, true);
    let mut copy = original.try_clone().unwrap();
    let x = state(11);
    let moving = window(50, |i, k| if i == 0 { k as f64 * DT } else { 0.0 });
    assert_eq!(
        control(&mut original, &x, &moving),
        control(&mut copy, &x, &moving)
    );
    assert_eq!(original.first_stage_gain(), copy.first_stage_gain());
}

#[test]
fn preview_of_a_constant_reference_changes_nothing_and_a_moving_one_does() {
    let mut plain = controller(SolveMode::Cached, false);
    let mut prev_c = controller(SolveMode::Cached, true);
    let mut prev_r = controller(SolveMode::Resolve, true);
    let x = state(3);
    let constant = window(10, |_, _| 0.2);
    let u0 = control(&mut plain, &x, &constant);
    let u1 = control(&mut prev_c, &x, &constant);
    for i in 0..NU {
        assert!((u0[i] - u1[i]).abs() < 1e-12);
    }
    // A reference moving along x1 at 1 m/s: the previewing controller leads it.
    let moving = window(60, |i, k| match i {
        0 => k as f64 * DT,
        1 => 1.0,
        _ => 0.0,
    });
    let uc = control(&mut prev_c, &x, &moving);
    let ur = control(&mut prev_r, &x, &moving);
    let un = control(&mut plain, &x, &moving);
    let mut diff = 0.0f64;
    for i in 0..NU {
        assert!((uc[i] - ur[i]).abs() <= 1e-10 * (1.0 + ur[i].abs()));
        diff = diff.max((uc[i] - un[i]).abs());
    }
    assert!(diff > 1e-6, "preview had no effect: {diff}");
}

/// Three players (inputs 3 + 3 + 2): the sizes are the game's, and the two modes still agree.
#[test]
fn three_players() {
    let split = [0..3, 3..6, 6..8];
    let build = |mode| {
        RollingNash::new(
            game(&split, 30, false),
            &[0.0; NU],
            RhcSettings::default().with_mode(mode),
        )
        .unwrap()
    };
    let (mut res, mut cac) = (build(SolveMode::Resolve), build(SolveMode::Cached));
    assert_eq!(res.players(), 3);
    assert_eq!(res.player_gain(2).unwrap().nrows(), 2);
    let r = window(1, |_, _| 0.0);
    for s in 0..5 {
        let x = state(100 + s);
        let (ur, uc) = (control(&mut res, &x, &r), control(&mut cac, &x, &r));
        for i in 0..NU {
            assert!((ur[i] - uc[i]).abs() <= 1e-12 * (1.0 + ur[i].abs()));
        }
    }
}

#[test]
fn bad_inputs_give_typed_errors() {
    assert!(matches!(
        RollingNash::new(game(&TWO, 10, false), &[0.0; 7], RhcSettings::default()),
        Err(RhcError::Length {
            what: "u_eq",
            expected: 8,
            found: 7
        })
    ));
    let mut bad_u = U_EQ;
    bad_u[3] = f64::INFINITY;
    assert!(matches!(
        RollingNash::new(game(&TWO, 10, false), &bad_u, RhcSettings::default()),
        Err(RhcError::NonFinite {
            what: "u_eq",
            index: 3
        })
    ));
    assert!(matches!(
        RollingNash::new(
            game(&TWO, 10, false),
            &U_EQ,
            RhcSettings::default().with_reference_preview(true)
        ),
        Err(RhcError::PreviewWithoutReference { player: 0 })
    ));
    let mut c = controller(SolveMode::Cached, false);
    let mut u = [0.0; NU];
    assert!(matches!(
        c.control(&[0.0; NX], Mat::<f64>::zeros(NX, 0).as_ref(), &mut u),
        Err(RhcError::EmptyReference)
    ));
    assert!(matches!(
        c.control(&[0.0; NX], Mat::<f64>::zeros(NX - 1, 1).as_ref(), &mut u),
        Err(RhcError::Length {
            what: "reference window rows",
            ..
        })
    ));
    assert!(matches!(
        c.control(&[0.0; NX - 1], window(1, |_, _| 0.0).as_ref(), &mut u),
        Err(RhcError::Length { what: "state", .. })
    ));
    assert!(matches!(
        c.control(&[0.0; NX], window(1, |_, _| 0.0).as_ref(), &mut [0.0; 3]),
        Err(RhcError::Length { what: "input", .. })
    ));
    let mut x = [0.0; NX];
    x[4] = f64::NAN;
    assert!(matches!(
        c.control(&x, window(1, |_, _| 0.0).as_ref(), &mut u),
        Err(RhcError::NonFinite {
            what: "state",
            index: 4
        })
    ));
    assert!(matches!(
        c.control(
            &[0.0; NX],
            window(1, |i, _| if i == 9 { f64::NAN } else { 0.0 }).as_ref(),
            &mut u
        ),
        Err(RhcError::NonFinite {
            what: "reference",
            index: 9
        })
    ));
    // With preview, a non-finite entry in a later column of the window is refused too.
    let mut p = controller(SolveMode::Cached, true);
    assert!(matches!(
        p.control(
            &[0.0; NX],
            window(5, |i, k| if (i, k) == (3, 4) { f64::NAN } else { 0.0 }).as_ref(),
            &mut u
        ),
        Err(RhcError::NonFinite {
            what: "reference",
            index: 3
        })
    ));
}
