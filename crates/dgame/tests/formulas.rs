//! The recursion against closed-form references: the paper's P = 2 formulas, the textbook
//! M_i[k] form, finite-horizon LQR (P = 1) and the stabilizing DARE solution.

mod common;

use common::{random_game, rel_err};
use dgame::{Game, GameSpec, Solver, SolverSettings, StageData};
use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef};

fn solve_lu(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    a.partial_piv_lu().solve(b)
}

#[test]
fn two_players_equal_paper_formulas_step_by_step() {
    for (seed, tv) in [(11, false), (12, true)] {
        let rg = random_game(seed, 7, &[2, 3], 15, tv, false);
        let game = Game::new(rg.spec).unwrap();
        let settings = SolverSettings::default().with_compute_psi(true);
        let mut solver = Solver::new(game.clone(), settings).unwrap();
        solver.solve().unwrap();
        let sol = solver.solution().unwrap().clone();
        let nh = game.horizon();
        let mut p1 = game.s(0).to_owned();
        let mut p2 = game.s(1).to_owned();
        for k in (0..nh).rev() {
            let (a, b1, b2) = (game.a(k), game.b_i(0, k), game.b_i(1, k));
            let r11 = game.r(0, 0, k).unwrap();
            let r22 = game.r(1, 1, k).unwrap();
            let g1 = r11 + b1.transpose() * &p1 * b1;
            let g2 = r22 + b2.transpose() * &p2 * b2;
            let f1 = b1.transpose() * &p1 * a;
            let f2 = b2.transpose() * &p2 * a;
            let e1 = b1.transpose() * &p1 * b2;
            let e2 = b2.transpose() * &p2 * b1;
            let g2i_e2 = solve_lu(g2.as_ref(), e2.as_ref());
            let g2i_f2 = solve_lu(g2.as_ref(), f2.as_ref());
            let g1i_e1 = solve_lu(g1.as_ref(), e1.as_ref());
            let g1i_f1 = solve_lu(g1.as_ref(), f1.as_ref());
            let h1 = solve_lu(
                (&g1 - &e1 * &g2i_e2).as_ref(),
                (&f1 - &e1 * &g2i_f2).as_ref(),
            );
            let h2 = solve_lu(
                (&g2 - &e2 * &g1i_e1).as_ref(),
                (&f2 - &e2 * &g1i_f1).as_ref(),
            );
            assert!(rel_err(sol.gain(0, k), h1.as_ref()) < 1e-10, "H_u1[{k}]");
            assert!(rel_err(sol.gain(1, k), h2.as_ref()) < 1e-10, "H_u2[{k}]");
            let phi = a - b1 * &h1 - b2 * &h2;
            p1 = game.q(0, k) + a.transpose() * &p1 * &phi;
            p2 = game.q(1, k) + a.transpose() * &p2 * &phi;
            assert!(
                rel_err(sol.cost_to_go(0, k), p1.as_ref()) < 1e-10,
                "P_1[{k}]"
            );
            assert!(
                rel_err(sol.cost_to_go(1, k), p2.as_ref()) < 1e-10,
                "P_2[{k}]"
            );
        }
        // u_i[k] = -H_ui[k] psi[k] x[0].
        let eq = solver.equilibrium(&rg.x0).unwrap();
        let x0 = Mat::from_fn(7, 1, |r, _| rg.x0[r]);
        for k in 0..nh {
            let psi = sol.psi(k).unwrap();
            for i in 0..2 {
                let u = -(sol.gain(i, k) * psi * &x0);
                let got = eq.input(i).subcols(k, 1);
                assert!(rel_err(got, u.as_ref()) < 1e-10, "u_{i}[{k}] vs -H psi x0");
            }
        }
    }
}

#[test]
fn cost_to_go_is_not_symmetrized() {
    let rg = random_game(21, 6, &[2, 2], 10, false, false);
    let mut solver = Solver::new(Game::new(rg.spec).unwrap(), SolverSettings::default()).unwrap();
    let sol = solver.solve().unwrap();
    let p = sol.cost_to_go(0, 0);
    let asym = rel_err(p, p.transpose());
    assert!(asym > 1e-6, "P_1[0] is unexpectedly symmetric ({asym:e})");
}

#[test]
fn textbook_m_form_gives_same_gains() {
    for (seed, m) in [
        (31u64, &[2usize, 3][..]),
        (32, &[1, 2, 2]),
        (33, &[2, 1, 1, 2]),
    ] {
        let rg = random_game(seed, 6, m, 12, seed % 2 == 0, false);
        let game = Game::new(rg.spec).unwrap();
        let mut solver = Solver::new(game.clone(), SolverSettings::default()).unwrap();
        let sol = solver.solve().unwrap().clone();
        let (n, np) = (game.state_dim(), game.players());
        let mut mm: Vec<Mat<f64>> = (0..np).map(|i| game.s(i).to_owned()).collect();
        for k in (0..game.horizon()).rev() {
            let a = game.a(k);
            let mut lambda = Mat::<f64>::identity(n, n);
            for j in 0..np {
                let bj = game.b_i(j, k);
                let rinv_bt = solve_lu(game.r(j, j, k).unwrap(), bj.transpose());
                lambda += bj * rinv_bt * &mm[j];
            }
            let li_a = solve_lu(lambda.as_ref(), a);
            for i in 0..np {
                let bi = game.b_i(i, k);
                let h = solve_lu(
                    game.r(i, i, k).unwrap(),
                    (bi.transpose() * &mm[i] * &li_a).as_ref(),
                );
                assert!(
                    rel_err(sol.gain(i, k), h.as_ref()) < 1e-10,
                    "seed {seed}: H_{i}[{k}]"
                );
            }
            for i in 0..np {
                mm[i] = game.q(i, k) + a.transpose() * &mm[i] * &li_a;
                assert!(
                    rel_err(sol.cost_to_go(i, k), mm[i].as_ref()) < 1e-10,
                    "seed {seed}: M_{i}[{k}]"
                );
            }
        }
    }
}

fn lqr_game(seed: u64, n: usize, m: usize, horizon: usize, rho: f64) -> Game {
    let mut g = common::rng(seed);
    let a = common::dynamics(&mut g, n, rho);
    let b = common::uniform(&mut g, n, m);
    let q = common::spd(&mut g, n, 0.2);
    let r = common::spd(&mut g, m, 0.5);
    Game::new(GameSpec {
        horizon,
        a: StageData::Invariant(a),
        b: vec![StageData::Invariant(b)],
        c: None,
        q: vec![StageData::Invariant(q.clone())],
        s: vec![q],
        r: vec![vec![Some(StageData::Invariant(r))]],
        references: Vec::new(),
    })
    .unwrap()
}

/// One step of the symmetric (textbook) Riccati difference equation.
fn riccati_step(game: &Game, p: &Mat<f64>) -> (Mat<f64>, Mat<f64>) {
    let (a, b) = (game.a(0), game.b(0));
    let r = game.r(0, 0, 0).unwrap();
    let k = solve_lu(
        (r + b.transpose() * p * b).as_ref(),
        (b.transpose() * p * a).as_ref(),
    );
    let pn = game.q(0, 0) + a.transpose() * p * a - a.transpose() * p * b * &k;
    (pn, k)
}

#[test]
fn one_player_equals_finite_horizon_lqr() {
    let game = lqr_game(41, 8, 3, 30, 1.1);
    let mut solver = Solver::new(game.clone(), SolverSettings::default()).unwrap();
    let sol = solver.solve().unwrap();
    let mut p = game.s(0).to_owned();
    for k in (0..30).rev() {
        let (pn, kk) = riccati_step(&game, &p);
        assert!(rel_err(sol.gain(0, k), kk.as_ref()) < 1e-10, "K[{k}]");
        assert!(rel_err(sol.cost_to_go(0, k), pn.as_ref()) < 1e-10, "P[{k}]");
        p = pn;
    }
}

#[test]
fn one_player_long_horizon_equals_stabilizing_dare() {
    // Open-loop unstable A (spectral radius ~1.3): the stabilizing DARE solution is the limit.
    let game = lqr_game(42, 6, 2, 600, 1.3);
    let mut p = game.s(0).to_owned();
    let mut k_inf = Mat::zeros(2, 6);
    let mut converged = false;
    for _ in 0..100_000 {
        let (pn, kk) = riccati_step(&game, &p);
        let d = rel_err(pn.as_ref(), p.as_ref());
        p = pn;
        k_inf = kk;
        if d < 1e-15 {
            converged = true;
            break;
        }
    }
    assert!(converged, "Riccati iteration did not converge");
    // DARE residual of the limit.
    let (p_next, _) = riccati_step(&game, &p);
    assert!(rel_err(p_next.as_ref(), p.as_ref()) < 1e-13);
    let mut solver = Solver::new(game, SolverSettings::default()).unwrap();
    let sol = solver.solve().unwrap();
    assert!(rel_err(sol.cost_to_go(0, 0), p.as_ref()) < 1e-9);
    assert!(rel_err(sol.gain(0, 0), k_inf.as_ref()) < 1e-9);
    // Closed loop A - B K is stable: its powers decay.
    let phi = sol.transition(0).to_owned();
    let mut pw = Mat::<f64>::identity(6, 6);
    for _ in 0..200 {
        pw = &phi * &pw;
    }
    assert!(pw.norm_max() < 1e-6, "A - B K_inf is not stable");
}
