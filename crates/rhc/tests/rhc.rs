//! Rolling Nash controller on a synthetic 26-state model (13 double integrators, 8 inputs).

use nalgebra::DMatrix;
use rollnash_model::{NU, NX};
use rollnash_rhc::{PaperWeights, RhcError, RhcSettings, RollingNash, SolveMode};

const DT: f64 = 0.02;

/// 13 double integrators; input c drives the velocity of coordinate c (c < 8) and, weakly, the
/// next one, so that the game couples the players.
fn synthetic() -> (DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::identity(NX, NX);
    let mut b = DMatrix::zeros(NX, NU);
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

fn controller(mode: SolveMode, preview: bool) -> RollingNash {
    let (a, b) = synthetic();
    let u_eq = [6.0, 0.0, 0.0, 0.0, 6.0, 0.0, 0.0, 0.0];
    let settings = RhcSettings {
        horizon: 40,
        mode,
        reference_preview: preview,
        ..RhcSettings::default()
    };
    RollingNash::new(&a, &b, &u_eq, &PaperWeights::default(), settings).unwrap()
}

#[test]
fn cached_equals_resolve_and_the_first_stage_law() {
    let mut res = controller(SolveMode::Resolve, false);
    let mut cac = controller(SolveMode::Cached, false);
    let h = cac.first_stage_gain();
    let r = [[0.1; NX]];
    for s in 0..20 {
        let x = state(s);
        let ur = res.control(&x, &r).unwrap();
        let uc = cac.control(&x, &r).unwrap();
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
    let (h1, h2) = cac.first_stage_gains();
    assert_eq!(h1.shape(), (4, NX));
    assert_eq!(h2.shape(), (4, NX));
    assert_eq!(h1[(2, 5)], h[(2, 5)]);
    assert_eq!(h2[(1, 7)], h[(5, 7)]);
}

#[test]
fn preview_of_a_constant_reference_changes_nothing_and_a_moving_one_does() {
    let mut plain = controller(SolveMode::Cached, false);
    let mut prev_c = controller(SolveMode::Cached, true);
    let mut prev_r = controller(SolveMode::Resolve, true);
    let x = state(3);
    let constant = vec![[0.2; NX]; 10];
    let u0 = plain.control(&x, &constant).unwrap();
    let u1 = prev_c.control(&x, &constant).unwrap();
    for i in 0..NU {
        assert!((u0[i] - u1[i]).abs() < 1e-12);
    }
    // A reference moving along x1 at 1 m/s: the previewing controller leads it.
    let moving: Vec<[f64; NX]> = (0..60)
        .map(|k| {
            let mut r = [0.0; NX];
            r[0] = k as f64 * DT;
            r[1] = 1.0;
            r
        })
        .collect();
    let uc = prev_c.control(&x, &moving).unwrap();
    let ur = prev_r.control(&x, &moving).unwrap();
    let un = plain.control(&x, &moving).unwrap();
    let mut diff = 0.0f64;
    for i in 0..NU {
        assert!((uc[i] - ur[i]).abs() <= 1e-10 * (1.0 + ur[i].abs()));
        diff = diff.max((uc[i] - un[i]).abs());
    }
    assert!(diff > 1e-6, "preview had no effect: {diff}");
}

#[test]
fn bad_inputs_give_typed_errors() {
    let (a, b) = synthetic();
    let u_eq = [0.0; NU];
    let bad_b = DMatrix::zeros(NX, 7);
    assert!(matches!(
        RollingNash::new(
            &a,
            &bad_b,
            &u_eq,
            &PaperWeights::default(),
            RhcSettings::default()
        ),
        Err(RhcError::Shape {
            name: "B_ud",
            cols: 7,
            ..
        })
    ));
    assert!(matches!(
        RollingNash::new(
            &a,
            &b,
            &u_eq,
            &PaperWeights::new(-1.0, 1.0),
            RhcSettings::default()
        ),
        Err(RhcError::InvalidWeights(_))
    ));
    let zero = RhcSettings {
        horizon: 0,
        ..RhcSettings::default()
    };
    assert!(matches!(
        RollingNash::new(&a, &b, &u_eq, &PaperWeights::default(), zero),
        Err(RhcError::ZeroHorizon)
    ));
    let mut c = controller(SolveMode::Cached, false);
    assert!(matches!(
        c.control(&[0.0; NX], &[]),
        Err(RhcError::EmptyReference)
    ));
    let mut x = [0.0; NX];
    x[4] = f64::NAN;
    assert!(matches!(
        c.control(&x, &[[0.0; NX]]),
        Err(RhcError::NonFinite {
            what: "state",
            index: 4
        })
    ));
}
