//! The LQR baseline on the paper's design point: the discrete Table 1 model (alpha_F = 0,
//! beta = 45 deg, 50 Hz ZOH) with the centralized weights `Q~ = Q_1 + Q_2`, `R~ = blkdiag(R_11, R_22)`
//! (the paper's printed diagonals, from `rollnash_scenarios::weights`), and the agreement of the infinite-horizon gain
//! with the first-stage gain of dgame's finite-horizon open-loop game with a single player (P = 1)
//! over a long horizon.

use dgame::{Game, Player, Solver, SolverSettings};
use nalgebra::DMatrix;
use rollnash_baselines::Lqr;
use rollnash_linalg::{to_faer, to_nalgebra};
use rollnash_linearize::design_point;
use rollnash_model::{Model, Params};
use rollnash_scenarios::weights::PaperWeights;

fn paper_problem() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let model = Model::new(Params::default(), 0.0).expect("Table 1 is valid");
    let (_, _, dis) = design_point(&model, 45f64.to_radians(), 50.0).expect("design point");
    let w = PaperWeights::new(1.0, 1.0);
    let (q, r) = w.lqr_weights().expect("finite weights");
    (dis.a_d, dis.b_ud, q, r)
}

#[test]
fn lqr_on_the_paper_design_point() {
    let (a, b, q, r) = paper_problem();
    let lqr = Lqr::design(&a, &b, &q, &r).expect("the paper's LQR exists");
    println!(
        "paper LQR: spectral radius {:.12}, residual {:e}, {} doubling steps, max |K| {:.6}",
        lqr.closed_loop_spectral_radius,
        lqr.residual,
        lqr.iterations,
        lqr.k.amax()
    );
    assert_eq!(lqr.k.shape(), (8, 26));
    assert!(lqr.closed_loop_spectral_radius < 1.0);
    // Independent residual (explicit inverse).
    let p = &lqr.p;
    let s_inv = (&r + b.transpose() * p * &b)
        .try_inverse()
        .expect("invertible");
    let res =
        a.transpose() * p * &a - p - a.transpose() * p * &b * s_inv * b.transpose() * p * &a + &q;
    assert!(
        res.norm() < 1e-9 * p.norm(),
        "relative residual {:e}",
        res.norm() / p.norm()
    );
    // An independent spectral radius (nalgebra's Schur iteration).
    let acl = &a - &b * &lqr.k;
    let rho = nalgebra::linalg::Schur::try_new(acl, f64::EPSILON, 1_000_000)
        .expect("converges on the closed loop")
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    assert!(
        (rho - lqr.closed_loop_spectral_radius).abs() < 1e-9,
        "{rho}"
    );
}

/// With one player, dgame's open-loop recursion is the Riccati difference equation; its first-stage
/// gain over a horizon much longer than the closed loop's time constant equals the DARE gain.
#[test]
fn lqr_gain_is_the_long_horizon_limit_of_the_single_player_game() {
    let (a, b, q, r) = paper_problem();
    let lqr = Lqr::design(&a, &b, &q, &r).expect("the paper's LQR exists");
    // The gap decays like rho^(2N); pick N so that rho^(2N) < 1e-14.
    let rho = lqr.closed_loop_spectral_radius;
    let horizon = ((1e-14f64).ln() / (2.0 * rho.ln())).ceil() as usize + 50;
    println!("closed-loop rho {rho}, horizon {horizon}");
    let game = Game::builder(horizon)
        .dynamics(to_faer(&a))
        .player(
            Player::new(to_faer(&b))
                .state_weight(to_faer(&q))
                .terminal_weight(to_faer(&q))
                .input_weight(to_faer(&r)),
        )
        .build()
        .expect("valid game");
    let mut solver = Solver::new(game, SolverSettings::default()).expect("solver");
    solver.solve().expect("solves");
    let h = solver.first_stage_gain().expect("solved");
    let h = to_nalgebra(h);
    let err = (&h - &lqr.k).amax();
    println!("max |H_1[0] - K| = {err:e} (max |K| = {:e})", lqr.k.amax());
    assert!(err < 1e-8 * lqr.k.amax(), "max |H - K| = {err:e}");
}
