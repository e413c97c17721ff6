//! Coalitions (`dgame::coalition`): all singletons give the same game, the grand coalition is the
//! centralized finite-horizon LQR, a two-coalition game is a Nash equilibrium between coalitions
//! whose costs are their members' summed costs, and every partition error.

mod common;

use common::{kkt_solve, random_game, rel_err, uniform};
use dgame::faer::linalg::solvers::Solve;
use dgame::faer::{Mat, MatRef};
use dgame::{
    BuildError, CoalitionError, Game, Partition, Solver, SolverSettings, StageData, coalition_game,
};

fn solved(game: Game) -> Solver {
    let mut s = Solver::new(game, SolverSettings::default()).unwrap();
    s.solve().unwrap();
    s
}

fn bit_equal(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> bool {
    a.nrows() == b.nrows()
        && a.ncols() == b.ncols()
        && (0..a.ncols())
            .all(|j| (0..a.nrows()).all(|i| a[(i, j)].to_bits() == b[(i, j)].to_bits()))
}

#[test]
fn all_singletons_give_the_same_game() {
    let mut seed = 300;
    for tv in [false, true] {
        for affine in [false, true] {
            for decouple in [false, true] {
                let rg = random_game(seed, 7, &[2, 1, 3], 9, tv, affine);
                seed += 1;
                let game = Game::new(rg.spec).unwrap();
                let singles = coalition_game(&game, &[vec![0], vec![1], vec![2]]).unwrap();
                assert_eq!(singles.input_dims(), game.input_dims());
                for i in 0..3 {
                    assert_eq!(singles.has_reference(i), game.has_reference(i));
                }
                let settings = SolverSettings::default().with_decouple(decouple);
                let mut s0 = Solver::new(game, settings).unwrap();
                let mut s1 = Solver::new(singles, settings).unwrap();
                s0.solve().unwrap();
                s1.solve().unwrap();
                let (h0, h1) = (
                    s0.first_stage_gain().unwrap(),
                    s1.first_stage_gain().unwrap(),
                );
                assert!(
                    bit_equal(h0, h1),
                    "tv {tv} affine {affine}: first-stage gains differ"
                );
                let (mut u0, mut u1) = ([0.0; 6], [0.0; 6]);
                s0.first_stage_input(&rg.x0, &mut u0).unwrap();
                s1.first_stage_input(&rg.x0, &mut u1).unwrap();
                assert_eq!(u0.map(f64::to_bits), u1.map(f64::to_bits));
                let c0 = s0.equilibrium(&rg.x0).unwrap().costs().to_vec();
                let c1 = s1.equilibrium(&rg.x0).unwrap().costs().to_vec();
                assert_eq!(c0, c1);
            }
        }
    }
}

/// Finite-horizon centralized LQR by the Riccati difference equation on the summed weights:
/// V[N] = S, K[k] = (R[k] + B[k]^T V[k+1] B[k])^{-1} B[k]^T V[k+1] A[k],
/// V[k] = Q[k] + A[k]^T V[k+1] (A[k] - B[k] K[k]); returns K[0].
fn centralized_first_gain(game: &Game, order: &[usize]) -> Mat<f64> {
    let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
    let dims = game.input_dims();
    let m: usize = dims.iter().sum();
    let mut v = Mat::<f64>::zeros(n, n);
    for i in 0..np {
        v += game.s(i);
    }
    let mut k0 = Mat::zeros(m, n);
    for k in (0..nh).rev() {
        // Inputs stacked in `order`; R block diagonal, block (j, j) = sum_i R_ij.
        let mut b = Mat::<f64>::zeros(n, m);
        let mut r = Mat::<f64>::zeros(m, m);
        let mut off = 0;
        for &j in order {
            b.as_mut()
                .subcols_mut(off, dims[j])
                .copy_from(game.b_i(j, k));
            for i in 0..np {
                if let Some(rij) = game.r(i, j, k) {
                    let mut blk = r.as_mut().submatrix_mut(off, off, dims[j], dims[j]);
                    blk += rij;
                }
            }
            off += dims[j];
        }
        let a = game.a(k);
        let g = &r + b.transpose() * &v * &b;
        let kk = g.partial_piv_lu().solve(b.transpose() * &v * a);
        let mut q = Mat::<f64>::zeros(n, n);
        for i in 0..np {
            q += game.q(i, k);
        }
        v = &q + a.transpose() * &v * (a - &b * &kk);
        k0 = kk;
    }
    k0
}

#[test]
fn grand_coalition_is_the_centralized_lqr() {
    let mut seed = 400;
    for tv in [false, true] {
        for order in [[0usize, 1, 2], [2, 0, 1]] {
            // Cross weights R_ij (i != j) are present for odd i + j: they enter the grand
            // coalition's own weight.
            let rg = random_game(seed, 8, &[2, 3, 1], 12, tv, false);
            seed += 1;
            let game = Game::new(rg.spec).unwrap();
            let grand = coalition_game(&game, &[order.to_vec()]).unwrap();
            assert_eq!(grand.players(), 1);
            let k_ref = centralized_first_gain(&game, &order);
            let s = solved(grand);
            let h = s.first_stage_gain().unwrap();
            let scale = k_ref.norm_max();
            let err = (h - &k_ref).norm_max() / scale;
            assert!(scale > 1e-3, "a trivial gain tests nothing ({scale:e})");
            assert!(
                err < 1e-10,
                "tv {tv} order {order:?}: relative error {err:e}"
            );
        }
    }
}

/// A 3-player game with a drift, players 1 and 3 tracking the same reference (player 2 none) and a
/// non-symmetric weight of player 1 on player 3's input.
fn three_player_game(seed: u64, tv: bool) -> (Game, Vec<f64>) {
    let mut rg = random_game(seed, 9, &[2, 2, 3], 10, tv, true);
    rg.spec.references[2] = rg.spec.references[0].clone();
    let mut g = common::rng(seed + 1000);
    let mut cross = uniform(&mut g, 3, 3);
    for i in 0..3 {
        cross[(i, i)] += 2.0;
    }
    assert!(cross[(0, 1)] != cross[(1, 0)]);
    rg.spec.r[0][2] = Some(StageData::Invariant(cross));
    (Game::new(rg.spec).unwrap(), rg.x0)
}

#[test]
fn two_coalitions_are_a_nash_equilibrium_of_summed_costs() {
    for (seed, tv) in [(500, false), (501, true)] {
        let (game, x0) = three_player_game(seed, tv);
        let parts = [vec![2, 0], vec![1]];
        let cg = coalition_game(&game, &parts).unwrap();
        assert_eq!(cg.input_dims(), &[5, 2]);
        assert!(cg.has_reference(0) && !cg.has_reference(1) && cg.has_drift());
        // Inputs stacked in the listed order: u_3 above u_1.
        let rows = Partition::new(3, &parts)
            .unwrap()
            .input_rows(game.input_dims())
            .unwrap();
        assert_eq!(rows, vec![4, 5, 6, 0, 1, 2, 3]);
        assert!(bit_equal(cg.b_i(0, 3).subcols(0, 3), game.b_i(2, 3)));
        assert!(bit_equal(cg.b_i(0, 3).subcols(3, 2), game.b_i(0, 3)));
        let (u_kkt, x_kkt) = kkt_solve(&cg, &x0);
        let mut s = solved(cg.clone());
        let cert = s.certificate(&x0).unwrap().into_open_loop().unwrap();
        assert!(cert.max_input_gap_rel() < 1e-9, "{cert:?}");
        assert!(cert.max_cost_improvement_rel() < 1e-9, "{cert:?}");
        let eq = s.equilibrium(&x0).unwrap();
        assert!(rel_err(eq.inputs(), u_kkt.as_ref()) < 1e-9);
        assert!(rel_err(eq.states(), x_kkt.as_ref()) < 1e-9);
        // Back to the original input order, then each coalition's cost is its members' sum.
        let u = eq.inputs();
        let mut u_orig = Mat::<f64>::zeros(game.total_inputs(), u.ncols());
        for (r, &o) in rows.iter().enumerate() {
            for k in 0..u.ncols() {
                u_orig[(o, k)] = u[(r, k)];
            }
        }
        let x = eq.states();
        for (c, members) in parts.iter().enumerate() {
            let summed: f64 = members
                .iter()
                .map(|&i| dgame::certificate::cost(&game, i, x, u_orig.as_ref()))
                .sum();
            let own = eq.costs()[c];
            let err = (own - summed).abs() / summed.abs().max(1.0);
            assert!(
                err < 1e-12,
                "tv {tv} coalition {c}: {own} vs {summed} ({err:e})"
            );
            let direct = dgame::certificate::cost(&cg, c, x, u);
            assert!((direct - own).abs() / own.abs().max(1.0) < 1e-12);
        }
    }
}

#[test]
fn own_weight_is_block_diagonal_symmetric_and_sums_the_members() {
    let (game, _) = three_player_game(600, false);
    let cg = coalition_game(&game, &[vec![0, 2], vec![1]]).unwrap();
    let r = cg.r(0, 0, 0).unwrap();
    assert_eq!((r.nrows(), r.ncols()), (5, 5));
    // Block (1, 1): R_11 + R_31 (random_game sets R_ij for odd i + j only, so R_31 is absent).
    assert!(bit_equal(r.submatrix(0, 0, 2, 2), game.r(0, 0, 0).unwrap()));
    // Block (3, 3): R_33 + sym(R_13).
    let (r33, r13) = (game.r(2, 2, 0).unwrap(), game.r(0, 2, 0).unwrap());
    for a in 0..3 {
        for b in 0..3 {
            let expected = r33[(a, b)] + 0.5 * r13[(a, b)] + 0.5 * r13[(b, a)];
            assert!((r[(2 + a, 2 + b)] - expected).abs() < 1e-15);
            assert_eq!(r[(2 + a, 2 + b)], r[(2 + b, 2 + a)]);
        }
    }
    // Zero off the block diagonal.
    for a in 0..2 {
        for b in 2..5 {
            assert_eq!((r[(a, b)], r[(b, a)]), (0.0, 0.0));
        }
    }
    // Weight of coalition {1, 3} on coalition {2}'s input: R_12 + R_32 (both present).
    let r_cd = cg.r(0, 1, 0).unwrap();
    let expected = game.r(0, 1, 0).unwrap() + game.r(2, 1, 0).unwrap();
    assert!(bit_equal(r_cd, expected.as_ref()));
    // Weight of {2} on {1, 3}: R_21 on u_1, R_23 on u_3, zero between them.
    let r_dc = cg.r(1, 0, 0).unwrap();
    assert!(bit_equal(
        r_dc.submatrix(0, 0, 2, 2),
        game.r(1, 0, 0).unwrap()
    ));
    assert!(bit_equal(
        r_dc.submatrix(2, 2, 3, 3),
        game.r(1, 2, 0).unwrap()
    ));
    assert_eq!(r_dc.submatrix(0, 2, 2, 3).norm_max(), 0.0);
    // Q and S summed.
    let q = game.q(0, 0) + game.q(2, 0);
    assert!(bit_equal(cg.q(0, 0), q.as_ref()));
    let s = game.s(0) + game.s(2);
    assert!(bit_equal(cg.s(0), s.as_ref()));
    // No member weights the other coalition's input: no weight. Here {1} on {3} (R_13 absent in
    // random_game: it sets R_ij for odd i + j, 0-based) and {3} on {1} (R_31 absent).
    let rg = random_game(601, 5, &[1, 2, 1], 4, false, false);
    let g = Game::new(rg.spec).unwrap();
    assert!(g.r(0, 2, 0).is_none() && g.r(2, 0, 0).is_none());
    let cg = coalition_game(&g, &[vec![0], vec![2], vec![1]]).unwrap();
    assert!(cg.r(0, 1, 0).is_none() && cg.r(1, 0, 0).is_none());
    assert!(bit_equal(cg.r(0, 2, 0).unwrap(), g.r(0, 1, 0).unwrap()));
}

#[test]
fn partition_errors_name_the_player_and_coalition() {
    let rg = random_game(700, 4, &[1, 1, 1], 5, false, false);
    let game = Game::new(rg.spec).unwrap();
    let cases: [(&[Vec<usize>], CoalitionError, &str); 6] = [
        (
            &[vec![0, 2]],
            CoalitionError::PlayerMissing { player: 1 },
            "player 2 is in no coalition (a partition lists every player once)",
        ),
        (
            &[vec![0, 1], vec![2, 1]],
            CoalitionError::PlayerRepeated {
                player: 1,
                first_coalition: 0,
                coalition: 1,
            },
            "player 2 is listed twice (in coalition 1 and in coalition 2)",
        ),
        (
            &[vec![0, 0], vec![1, 2]],
            CoalitionError::PlayerRepeated {
                player: 0,
                first_coalition: 0,
                coalition: 0,
            },
            "player 1 is listed twice (in coalition 1 and in coalition 1)",
        ),
        (
            &[vec![0], vec![1, 3], vec![2]],
            CoalitionError::PlayerOutOfRange {
                coalition: 1,
                player: 3,
                players: 3,
            },
            "coalition 2 lists player 4, but the game has 3 players",
        ),
        (
            &[vec![0, 1, 2], vec![]],
            CoalitionError::EmptyCoalition { coalition: 1 },
            "coalition 2 is empty (every coalition needs at least one player)",
        ),
        (
            &[],
            CoalitionError::PlayerMissing { player: 0 },
            "player 1 is in no coalition (a partition lists every player once)",
        ),
    ];
    for (parts, err, msg) in cases {
        let e = coalition_game(&game, parts).unwrap_err();
        assert_eq!(e, err);
        assert_eq!(e.to_string(), msg);
        assert_eq!(Partition::new(3, parts).unwrap_err(), err);
    }
    // A partition of another game's players.
    let p = Partition::new(2, &[vec![0, 1]]).unwrap();
    assert_eq!(
        dgame::coalition_game_of(&game, &p).unwrap_err(),
        CoalitionError::PlayerMissing { player: 2 }
    );
    assert_eq!(p.input_rows(&[1, 1, 1]), None);
    assert_eq!(p.coalition_of(1), Some(0));
    assert_eq!(p.coalition_of(2), None);
}

#[test]
fn different_references_are_refused_naming_the_coalition_and_players() {
    // random_game gives players 1 and 3 different references and player 2 none.
    let rg = random_game(800, 5, &[1, 2, 1], 6, false, true);
    let game = Game::new(rg.spec).unwrap();
    let e = coalition_game(&game, &[vec![1], vec![0, 2]]).unwrap_err();
    assert_eq!(
        e,
        CoalitionError::ReferencesDiffer {
            coalition: 1,
            player: 0,
            other: 2,
            stage: 0,
            row: 0
        }
    );
    assert_eq!(
        e.to_string(),
        "coalition 2: players 1 and 3 track different references (r_1[0] and r_3[0] differ in entry \
         0); a coalition's summed cost has one reference only when all its members track the same one"
    );
    // A member without a reference tracks zero: differs from player 1's.
    let e = coalition_game(&game, &[vec![0, 1], vec![2]]).unwrap_err();
    assert!(matches!(
        e,
        CoalitionError::ReferencesDiffer {
            coalition: 0,
            player: 0,
            other: 1,
            ..
        }
    ));
    // Equal up to the last stage: the stage and entry are named.
    let mut spec = game.to_spec();
    spec.references[2] = spec.references[0].clone();
    if let Some(StageData::Varying(v)) = &mut spec.references[2] {
        v[6][3] += 1e-9;
    }
    let g2 = Game::new(spec).unwrap();
    assert_eq!(
        coalition_game(&g2, &[vec![0, 2], vec![1]]).unwrap_err(),
        CoalitionError::ReferencesDiffer {
            coalition: 0,
            player: 0,
            other: 2,
            stage: 6,
            row: 3
        }
    );
    // A zero reference equals none.
    let mut spec = game.to_spec();
    spec.references[0] = Some(StageData::Invariant(dgame::faer::Col::zeros(5)));
    let g3 = Game::new(spec).unwrap();
    let cg = coalition_game(&g3, &[vec![0, 1], vec![2]]).unwrap();
    assert!(cg.has_reference(0));
    // A non-finite reference written through reference_mut is a game error.
    let mut g4 = game.clone();
    g4.reference_mut(1).unwrap()[(2, 3)] = f64::NAN;
    assert!(matches!(
        coalition_game(&g4, &[vec![0], vec![1], vec![2]]).unwrap_err(),
        CoalitionError::Game(BuildError::NonFinite { .. })
    ));
}
