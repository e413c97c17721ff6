//! The linear delay margin (`rollnash_scenarios::delay_margin`): d = 0 is the undelayed loop; a
//! scalar loop against its characteristic polynomial and the closed-form stability bound of the
//! delayed integrator; identities of the ownership; the matrix against the delays simulated as
//! written; errors; and the margins of the paper's two-drone design.

use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_linalg::{eigenvalues, spectral_radius};
use rollnash_model::{FleetLayout, FleetParams, Params};
use rollnash_scenarios::delay_margin::{
    DelayMarginError, LoopExecution, MAX_MARGIN_DELAY, delay_margin, delayed_closed_loop,
    delayed_spectral_radius,
};
use rollnash_scenarios::fleet_design::{FleetDesignSpec, fleet_gains};
use rollnash_scenarios::practical::{Station, state_owner};

const DIST: LoopExecution = LoopExecution::Distributed;
const DRONE1: LoopExecution = LoopExecution::Central(Station::Drone1);
const GROUND: LoopExecution = LoopExecution::Central(Station::Ground);
const ALL: [LoopExecution; 3] = [DIST, DRONE1, GROUND];

fn random(rows: usize, cols: usize, scale: f64, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| scale * (2.0 * rng.random::<f64>() - 1.0))
}

/// A two-drone toy: 7 states (drone 1 owns 4, drone 2 owns 3), 2 inputs per drone.
struct Toy {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    k: DMatrix<f64>,
    owner: Vec<usize>,
    input_owner: Vec<usize>,
}

fn toy(seed: u64) -> Toy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = 7;
    Toy {
        a: DMatrix::identity(n, n) * 0.9 + random(n, n, 0.15, &mut rng),
        b: random(n, 4, 0.3, &mut rng),
        k: random(4, n, 0.6, &mut rng),
        owner: vec![0, 1, 0, 0, 1, 0, 1],
        input_owner: vec![0, 0, 1, 1],
    }
}

#[test]
fn no_delay_is_the_undelayed_loop() {
    let t = toy(1);
    let want = spectral_radius("A - BK", &(&t.a - &t.b * &t.k)).unwrap();
    for exec in ALL {
        let m = delayed_closed_loop(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, exec, 0).unwrap();
        // The same matrix up to the order of the subtractions (entries O(1)): round-off.
        let diff = (&m - (&t.a - &t.b * &t.k)).amax();
        assert!(diff < 1e-15, "{exec:?}: {diff:e}");
        let r =
            delayed_spectral_radius(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, exec, 0).unwrap();
        // The same matrix up to the order of the subtractions: round-off of the eigenvalues.
        assert!((r - want).abs() < 1e-13, "{exec:?}: {r} vs {want}");
    }
}

/// Roots of z^{q+1} - a z^q + c by an independent route: the companion matrix of the polynomial.
fn companion_radius(a: f64, c: f64, q: usize) -> f64 {
    // Monic p(z) = z^{q+1} + p_q z^q + ... + p_0, p_q = -a, p_0 = c (p_0 = c - a when q = 0).
    let deg = q + 1;
    let mut coef = vec![0.0; deg]; // p_0 .. p_q
    coef[q] -= a;
    coef[0] += c;
    let mut m = DMatrix::zeros(deg, deg);
    for i in 1..deg {
        m[(i, i - 1)] = 1.0;
    }
    for i in 0..deg {
        m[(i, deg - 1)] = -coef[i];
    }
    spectral_radius("companion", &m).unwrap()
}

#[test]
fn scalar_loop_matches_its_characteristic_polynomial() {
    // x[k+1] = a x[k] - b k x[k-d]: the state is drone 1's, the input drone 2's, so the
    // distributed loop and the one central on drone 1 both see a lag of d; the ground sees 2d.
    let (a_, b_, k_) = (1.02, 0.5, 0.8);
    let (a, b, k) = (
        DMatrix::from_element(1, 1, a_),
        DMatrix::from_element(1, 1, b_),
        DMatrix::from_element(1, 1, k_),
    );
    let (owner, input_owner) = ([0], [1]);
    let mut worst = 0.0_f64;
    for d in 0..=12 {
        let want = companion_radius(a_, b_ * k_, d);
        let want2 = companion_radius(a_, b_ * k_, 2 * d);
        for (exec, w) in [(DIST, want), (DRONE1, want), (GROUND, want2)] {
            let r = delayed_spectral_radius(&a, &b, &k, &owner, &input_owner, exec, d).unwrap();
            worst = worst.max((r - w).abs());
            // Every eigenvalue of the stacked matrix (size D + 1 for a scalar) is a root of its
            // characteristic polynomial z^{D+1} - a z^D + b k z^{D-L}, L the gain's lag (the
            // stack of the loop central on drone 1 is 2d deep for a lag of d).
            let m = delayed_closed_loop(&a, &b, &k, &owner, &input_owner, exec, d).unwrap();
            let big_d = exec.largest_lag(d) as u32;
            let lag = if exec == GROUND { 2 * d } else { d } as u32;
            assert_eq!(m.nrows(), big_d as usize + 1);
            for z in eigenvalues("stack", &m).unwrap() {
                let p = z.powu(big_d + 1) - z.powu(big_d) * a_ + z.powu(big_d - lag) * (b_ * k_);
                // Roots of modulus ~1 of a degree <= 25 polynomial with O(1) coefficients:
                // |p(z)| at a computed root is a few hundred ulps at most.
                assert!(p.norm() < 1e-12, "{exec:?} d = {d}: p({z}) = {p}");
            }
        }
    }
    // d = 1 by hand: z^2 - a z + b k, complex pair of modulus sqrt(b k) since a^2 < 4 b k.
    let r1 = delayed_spectral_radius(&a, &b, &k, &owner, &input_owner, DIST, 1).unwrap();
    assert!(a_ * a_ < 4.0 * b_ * k_);
    assert!((r1 - (b_ * k_).sqrt()).abs() < 1e-14, "{r1}");
    println!("scalar loop: largest radius difference to the companion matrix {worst:.1e}");
    // Two eigenvalue computations of small well-conditioned problems: round-off.
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn delayed_integrator_meets_its_closed_form_bound() {
    // x[k+1] = x[k] - g x[k-d] is stable iff 0 < g < 2 sin(pi / (2 (2d + 1)))
    // (S. A. Levin, R. M. May, Theor. Popul. Biol. 9 (1976) 178-187; S. A. Kuruklis, J. Math.
    // Anal. Appl. 188 (1994) 719-731).
    let one = DMatrix::from_element(1, 1, 1.0);
    let bound = |d: usize| 2.0 * (std::f64::consts::PI / (2.0 * (2.0 * d as f64 + 1.0))).sin();
    for g in [1.5, 0.9, 0.5, 0.3, 0.2, 0.1, 0.05] {
        let k = DMatrix::from_element(1, 1, g);
        let dm = delay_margin(&one, &one, &k, &[0], &[1], DIST, 40).unwrap();
        let want = (0..=40).take_while(|&d| g < bound(d)).last();
        // g is never within 1e-4 of a bound (checked), and no radius within 1e-9 of 1 (the
        // radii are exact to ~1e-13), so the stable/unstable decision is not round-off.
        for d in 0..=40 {
            assert!(
                (g - bound(d)).abs() > 1e-4,
                "g = {g} too close to the bound at d = {d}"
            );
            assert!(
                (dm.radius[d] - 1.0).abs() > 1e-9,
                "g = {g}, d = {d}: {}",
                dm.radius[d]
            );
        }
        println!(
            "g = {g}: delay margin {:?} (closed form {:?})",
            dm.margin, want
        );
        assert_eq!(dm.margin, want, "g = {g}: radii {:?}", dm.radius);
        assert_eq!(dm.radius.len(), 41);
    }
    // Unstable without delay: no margin.
    let k = DMatrix::from_element(1, 1, 2.5);
    assert_eq!(
        delay_margin(&one, &one, &k, &[0], &[1], DIST, 3)
            .unwrap()
            .margin,
        None
    );
}

#[test]
fn gains_on_owned_states_are_delay_independent() {
    // Distributed: a gain that only reads each drone's own states never waits for a packet.
    let mut t = toy(2);
    for r in 0..4 {
        for s in 0..7 {
            if t.owner[s] != t.input_owner[r] {
                t.k[(r, s)] = 0.0;
            }
        }
    }
    let r0 = delayed_spectral_radius(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, DIST, 0).unwrap();
    for d in [1, 5, 30] {
        let r =
            delayed_spectral_radius(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, DIST, d).unwrap();
        assert_eq!(r, r0, "d = {d}");
    }
    // The stack has the same spectrum plus zeros (a nilpotent shift below A - BK).
    let m = delayed_closed_loop(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, DIST, 3).unwrap();
    let rs = spectral_radius("stack", &m).unwrap();
    // The zero eigenvalues of the shift stay far below r0; the rest is round-off.
    assert!((rs - r0).abs() < 1e-12, "{rs} vs {r0}");
    // One drone that owns every state and input: every execution is delay-independent.
    let t = toy(3);
    let (owner, input_owner) = ([0; 7], [0; 4]);
    let r0 = delayed_spectral_radius(&t.a, &t.b, &t.k, &owner, &input_owner, DIST, 0).unwrap();
    for exec in [DIST, DRONE1] {
        let r = delayed_spectral_radius(&t.a, &t.b, &t.k, &owner, &input_owner, exec, 7).unwrap();
        assert_eq!(r, r0, "{exec:?}");
    }
    // ... but not on the ground, where everything travels both ways.
    let rg = delayed_spectral_radius(&t.a, &t.b, &t.k, &owner, &input_owner, GROUND, 7).unwrap();
    assert_ne!(rg, r0);
}

#[test]
fn every_lag_equal_makes_the_executions_agree() {
    // Drone 1 owns every state, drone 2 every input: each gain entry is d late distributed and on
    // drone 1 (the command travels), and 2 d' late on the ground, so Distributed(2 d') =
    // Central(Drone1)(2 d') = Central(Ground)(d').
    let t = toy(4);
    let (owner, input_owner) = ([0; 7], [1; 4]);
    for dd in 0..=4 {
        let r = |exec, d| {
            delayed_spectral_radius(&t.a, &t.b, &t.k, &owner, &input_owner, exec, d).unwrap()
        };
        let (rd, r1, rg) = (r(DIST, 2 * dd), r(DRONE1, 2 * dd), r(GROUND, dd));
        // The same polynomial's roots from different (but equivalent) matrices: round-off.
        assert!(
            (rd - rg).abs() < 1e-12 && (r1 - rg).abs() < 1e-12,
            "{rd} {r1} {rg}"
        );
    }
}

/// The closed loop simulated from the semantics as written (each drone's information xhat,
/// commands that travel), from a given history x[-D..=0]; returns x[0..=steps].
fn simulate_as_written(
    t: &Toy,
    exec: LoopExecution,
    d: usize,
    history: &[DVector<f64>],
    steps: usize,
) -> Vec<DVector<f64>> {
    let big_d = history.len() - 1;
    let n = t.a.nrows();
    // xs[i] = x[i - D].
    let mut xs: Vec<DVector<f64>> = history.to_vec();
    let x_at = |xs: &Vec<DVector<f64>>, k: isize| xs[(k + big_d as isize) as usize].clone();
    let info = |xs: &Vec<DVector<f64>>, k: isize, drone: usize| {
        let now = x_at(xs, k);
        let late = x_at(xs, k - d as isize);
        DVector::from_fn(n, |s, _| if t.owner[s] == drone { now[s] } else { late[s] })
    };
    for k in 0..steps as isize {
        let mut u = DVector::zeros(4);
        match exec {
            LoopExecution::Distributed => {
                for i in 0..2 {
                    let ui = -&t.k * info(&xs, k, i);
                    for r in 0..4 {
                        if t.input_owner[r] == i {
                            u[r] = ui[r];
                        }
                    }
                }
            }
            LoopExecution::Central(Station::Drone1) => {
                let now = -&t.k * info(&xs, k, 0);
                let sent = -&t.k * info(&xs, k - d as isize, 0);
                for r in 0..4 {
                    u[r] = if t.input_owner[r] == 0 {
                        now[r]
                    } else {
                        sent[r]
                    };
                }
            }
            LoopExecution::Central(Station::Ground) => {
                u = -&t.k * x_at(&xs, k - 2 * d as isize);
            }
        }
        let next = &t.a * x_at(&xs, k) + &t.b * u;
        xs.push(next);
    }
    xs.split_off(big_d)
}

#[test]
fn the_matrix_runs_the_delays_as_written() {
    let t = toy(5);
    let n = 7;
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut worst = 0.0_f64;
    for exec in ALL {
        for d in [1, 2, 3] {
            let big_d = exec.largest_lag(d);
            let history: Vec<DVector<f64>> = (0..=big_d)
                .map(|_| DVector::from_fn(n, |_, _| rng.random::<f64>() - 0.5))
                .collect();
            let steps = 40;
            let xs = simulate_as_written(&t, exec, d, &history, steps);
            let m =
                delayed_closed_loop(&t.a, &t.b, &t.k, &t.owner, &t.input_owner, exec, d).unwrap();
            // X[0] = [x[0]; x[-1]; ...; x[-D]].
            let mut big_x = DVector::zeros(n * (big_d + 1));
            for l in 0..=big_d {
                big_x.rows_mut(l * n, n).copy_from(&history[big_d - l]);
            }
            for (k, x) in xs.iter().enumerate().skip(1) {
                big_x = &m * &big_x;
                let e = (big_x.rows(0, n) - x).amax() / x.amax().max(1.0);
                worst = worst.max(e);
                assert!(e < 1e-12, "{exec:?} d = {d} step {k}: {e:e}");
            }
        }
    }
    // Forty products of O(1) matrices, two different summation orders: round-off.
    println!(
        "stack iteration vs the delays simulated as written: largest relative error {worst:.1e}"
    );
}

#[test]
fn bad_arguments_are_named() {
    let t = toy(7);
    let e = |a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>, o: &[usize], io: &[usize], d| {
        delayed_spectral_radius(a, b, k, o, io, DIST, d).unwrap_err()
    };
    let (o, io) = (&t.owner[..], &t.input_owner[..]);
    let bad_a = DMatrix::zeros(6, 7);
    assert!(matches!(
        e(&bad_a, &t.b, &t.k, o, io, 1),
        DelayMarginError::Shape { matrix: "A", .. }
    ));
    let bad_k = DMatrix::zeros(4, 6);
    let msg = e(&t.a, &t.b, &bad_k, o, io, 1).to_string();
    assert!(msg.contains("K is 4x6, expected 4x7"), "{msg}");
    let empty = DMatrix::zeros(7, 0);
    assert!(matches!(
        e(&t.a, &empty, &DMatrix::zeros(0, 7), o, &[], 1),
        DelayMarginError::Empty { .. }
    ));
    assert!(matches!(
        e(&t.a, &t.b, &t.k, &o[..6], io, 1),
        DelayMarginError::OwnerLength {
            which: "owner",
            len: 6,
            expected: 7,
            ..
        }
    ));
    assert!(matches!(
        e(&t.a, &t.b, &t.k, o, &io[..3], 1),
        DelayMarginError::OwnerLength {
            which: "input_owner",
            ..
        }
    ));
    let msg = e(&t.a, &t.b, &t.k, &[0, 1, 2, 0, 0, 0, 0], io, 1).to_string();
    assert!(msg.contains("owner[2] = 2"), "{msg}");
    let mut nan_b = t.b.clone();
    nan_b[(3, 2)] = f64::NAN;
    assert!(matches!(
        e(&t.a, &nan_b, &t.k, o, io, 1),
        DelayMarginError::NonFinite {
            matrix: "B",
            row: 3,
            col: 2
        }
    ));
    let msg = e(&t.a, &t.b, &t.k, o, io, MAX_MARGIN_DELAY + 1).to_string();
    assert!(msg.contains("MAX_MARGIN_DELAY"), "{msg}");
    let err = delay_margin(&t.a, &t.b, &t.k, o, io, GROUND, MAX_MARGIN_DELAY + 1).unwrap_err();
    assert!(matches!(
        err,
        DelayMarginError::DelayTooLarge {
            delay: 101,
            max: 100
        }
    ));
    let err = delayed_closed_loop(&t.a, &t.b, &t.k, o, io, GROUND, MAX_MARGIN_DELAY + 1);
    assert!(err.is_err());
}

#[test]
fn paper_two_drone_margins() {
    let g = fleet_gains(
        &FleetParams::regular(2, &Params::default()),
        &FleetDesignSpec::paper(2),
    )
    .unwrap();
    let (a, b) = (&g.discrete.a_d, &g.discrete.b_ud);
    let owner = state_owner(&FleetLayout::new(2));
    let input_owner: Vec<usize> = (0..8).map(|r| r / 4).collect();
    let max_delay = 20;
    let cases = [
        (
            "LQR, central on drone 1",
            &g.lqr,
            DRONE1,
            g.lqr_spectral_radius,
        ),
        ("LQR, distributed", &g.lqr, DIST, g.lqr_spectral_radius),
        (
            "LQR, central on the ground",
            &g.lqr,
            GROUND,
            g.lqr_spectral_radius,
        ),
        (
            "Nash, distributed",
            &g.nash_drone_order,
            DIST,
            g.nash_spectral_radius,
        ),
        (
            "Nash, central on drone 1",
            &g.nash_drone_order,
            DRONE1,
            g.nash_spectral_radius,
        ),
    ];
    for (name, k, exec, r0) in cases {
        let dm = delay_margin(a, b, k, &owner, &input_owner, exec, max_delay).unwrap();
        println!("{name}: margin {:?} samples", dm.margin);
        let line: Vec<String> = dm.radius.iter().map(|r| format!("{r:.6}")).collect();
        println!("  radius d = 0..={max_delay}: {}", line.join(" "));
        // d = 0 is the design's closed loop (same matrix, other summation order).
        assert!(
            (dm.radius[0] - r0).abs() < 1e-12,
            "{name}: {} vs {r0}",
            dm.radius[0]
        );
        // The stack gives the same radius at small delays (the input-side realization is an
        // exact reduction): eigenvalues of matrices of size <= 182, dominant one simple.
        for d in 1..=3 {
            let m = delayed_closed_loop(a, b, k, &owner, &input_owner, exec, d).unwrap();
            let rs = spectral_radius("stack", &m).unwrap();
            assert!(
                (rs - dm.radius[d]).abs() < 1e-9,
                "{name} d = {d}: {rs} vs {}",
                dm.radius[d]
            );
        }
        match dm.margin {
            Some(m) => {
                assert!(dm.radius[..=m].iter().all(|&r| r < 1.0));
                if m < max_delay {
                    assert!(dm.radius[m + 1] >= 1.0);
                }
            }
            None => assert!(dm.radius[0] >= 1.0),
        }
    }
}
