//! Exact decoupling: games built from independent blocks (then hidden by a random permutation of
//! the states and of each player's inputs) are split into exactly those blocks, and the decoupled
//! solve equals the dense one (`SolverSettings::decouple = false`) in every output, including the
//! conditioning, the errors and the affine terms.

mod common;

use common::{Opts, planted, rng};
use dgame::{Game, GameSpec, SolveError, Solver, SolverSettings, StageData, decoupled_blocks};
use faer::{Mat, MatRef};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

fn solvers(spec: &GameSpec, psi: bool) -> (Solver, Solver) {
    let mk = |decouple| {
        let settings = SolverSettings::default()
            .with_compute_psi(psi)
            .with_decouple(decouple);
        Solver::new(Game::new(spec.clone()).unwrap(), settings).unwrap()
    };
    (mk(true), mk(false))
}

fn rel_diff(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    let scale = b.norm_max().max(1e-300);
    (a - b).norm_max() / scale
}

/// max that propagates NaN (f64::max drops it, which would let a NaN output pass).
trait NanMax {
    fn nan_max(self, other: f64) -> f64;
}
impl NanMax for f64 {
    fn nan_max(self, other: f64) -> f64 {
        if self.is_nan() || other.is_nan() {
            f64::NAN
        } else {
            self.max(other)
        }
    }
}

fn groups_of(s: &Solver) -> Vec<(Vec<usize>, Vec<usize>)> {
    let mut g: Vec<_> = s
        .blocks()
        .iter()
        .map(|b| (b.states().to_vec(), b.inputs().to_vec()))
        .collect();
    g.sort();
    g
}

/// Every output of the two solves, compared entry by entry.
fn assert_same(dec: &mut Solver, dense: &mut Solver, x0: &[f64], tol: f64, what: &str) {
    let np = dense.game().players();
    let nh = dense.game().horizon();
    let (a, b) = (dec.solution().unwrap(), dense.solution().unwrap());
    let mut worst = 0.0f64;
    for k in 0..nh {
        worst = worst.nan_max(rel_diff(a.gain_stacked(k), b.gain_stacked(k)));
        worst = worst.nan_max(rel_diff(a.transition(k), b.transition(k)));
        if dense.game().is_affine() {
            worst = worst.nan_max(rel_diff(
                a.feedforward_stacked(k).as_mat(),
                b.feedforward_stacked(k).as_mat(),
            ));
            worst = worst.nan_max(rel_diff(
                a.transition_offset(k).as_mat(),
                b.transition_offset(k).as_mat(),
            ));
        }
        let (ca, cb) = (a.stage_conditioning(k), b.stage_conditioning(k));
        worst = worst.nan_max((ca.pivot_ratio - cb.pivot_ratio).abs() / cb.pivot_ratio);
        worst = worst.nan_max((ca.rcond - cb.rcond).abs() / cb.rcond);
    }
    for k in 0..=nh {
        for i in 0..np {
            worst = worst.nan_max(rel_diff(a.cost_to_go(i, k), b.cost_to_go(i, k)));
            if dense.game().is_affine() {
                worst = worst.nan_max(rel_diff(
                    a.costate_offset(i, k).unwrap().as_mat(),
                    b.costate_offset(i, k).unwrap().as_mat(),
                ));
            }
        }
        if let (Some(pa), Some(pb)) = (a.psi(k), b.psi(k)) {
            worst = worst.nan_max(rel_diff(pa, pb));
        }
    }
    let (da, db) = (a.diagnostics(), b.diagnostics());
    assert_eq!(da.min_rcond_stage, db.min_rcond_stage, "{what}");
    assert_eq!(da.min_pivot_stage, db.min_pivot_stage, "{what}");
    let ea = dec.equilibrium(x0).unwrap().clone();
    let eb = dense.equilibrium(x0).unwrap().clone();
    worst = worst.nan_max(rel_diff(ea.states(), eb.states()));
    worst = worst.nan_max(rel_diff(ea.inputs(), eb.inputs()));
    for (ga, gb) in ea.costs().iter().zip(eb.costs()) {
        worst = worst.nan_max((ga - gb).abs() / gb.abs());
    }
    // Written so that a NaN fails.
    assert!(worst < tol, "{what}: largest relative difference {worst:e}");
}

#[test]
fn planted_blocks_are_found_and_solved_like_the_dense_game() {
    // (blocks as (states, inputs per player), time-varying, affine).
    type Case = (Vec<(usize, Vec<usize>)>, bool, bool);
    let cases: Vec<Case> = vec![
        (vec![(12, vec![2, 2]), (14, vec![2, 2])], false, false),
        (vec![(12, vec![2, 2]), (14, vec![2, 2])], true, true),
        (vec![(5, vec![1]), (7, vec![2]), (3, vec![1])], false, true),
        (vec![(4, vec![1, 1, 1]), (9, vec![2, 1, 3])], true, false),
        (
            vec![(3, vec![1, 1]), (6, vec![2, 1]), (8, vec![1, 2])],
            false,
            true,
        ),
    ];
    for (c, (blocks, tv, affine)) in cases.iter().enumerate() {
        let opts = Opts::new(*tv, *affine);
        let p = planted(100 + c as u64, blocks, 30, &opts);
        let (mut dec, mut dense) = solvers(&p.spec, true);
        let mut expected = p.groups.clone();
        expected.sort();
        assert_eq!(groups_of(&dec), expected, "case {c}: the planted blocks");
        assert_eq!(dense.blocks().len(), 1, "decouple = false: one block");
        dec.solve().unwrap();
        dense.solve().unwrap();
        assert_same(&mut dec, &mut dense, &p.x0, 1e-10, &format!("case {c}"));
        let cert = dec.certificate(&p.x0).unwrap().into_open_loop().unwrap();
        assert!(cert.max_input_gap_rel() < 1e-9, "case {c}: certificate");
    }
}

#[test]
fn a_group_without_every_player_is_merged() {
    // The middle block has no input of player 1: it merges with the smallest group that has one
    // (the first), leaving two groups.
    let blocks = vec![(3, vec![1, 1]), (4, vec![2, 0]), (6, vec![1, 2])];
    let opts = Opts::new(false, true);
    let p = planted(7, &blocks, 20, &opts);
    let (mut dec, mut dense) = solvers(&p.spec, false);
    let mut expected = vec![union(&p.groups[0], &p.groups[1]), p.groups[2].clone()];
    expected.sort();
    assert_eq!(groups_of(&dec), expected);
    dec.solve().unwrap();
    dense.solve().unwrap();
    assert_same(&mut dec, &mut dense, &p.x0, 1e-10, "merged");
}

#[test]
fn coupled_games_are_one_block() {
    let rg = common::random_game(3, 10, &[2, 3], 10, false, true);
    let game = Game::new(rg.spec).unwrap();
    assert_eq!(decoupled_blocks(&game).len(), 1);
    // One non-zero entry of A between two planted blocks couples them.
    let blocks = vec![(4, vec![1, 1]), (5, vec![1, 1])];
    let opts = Opts::new(false, false);
    let mut p = planted(5, &blocks, 10, &opts);
    let (s_a, s_b) = (p.groups[0].0[0], p.groups[1].0[0]);
    if let StageData::Invariant(a) = &mut p.spec.a {
        a[(s_a, s_b)] = 1e-300;
    }
    assert_eq!(decoupled_blocks(&Game::new(p.spec).unwrap()).len(), 1);
}

#[test]
fn new_references_give_the_same_feedforward_as_the_dense_game() {
    let blocks = vec![(6, vec![1, 2]), (8, vec![2, 1])];
    let opts = Opts::new(false, true);
    let p = planted(11, &blocks, 25, &opts);
    let (mut dec, mut dense) = solvers(&p.spec, false);
    dec.solve().unwrap();
    dense.solve().unwrap();
    let mut g: ChaCha8Rng = rng(12);
    let n = 14;
    let new_ref = Mat::from_fn(n, 26, |_, _| g.random_range(-2.0..2.0));
    for s in [&mut dec, &mut dense] {
        s.game_mut().reference_mut(1).unwrap().copy_from(&new_ref);
    }
    dec.update_feedforward().unwrap();
    dense.update_feedforward().unwrap();
    assert_same(&mut dec, &mut dense, &p.x0, 1e-10, "update_feedforward");
    // A full re-solve copies the new references into the sub-games.
    dec.solve().unwrap();
    dense.solve().unwrap();
    assert_same(
        &mut dec,
        &mut dense,
        &p.x0,
        1e-10,
        "solve after new references",
    );
    for s in [&mut dec, &mut dense] {
        s.game_mut().clear_references();
        s.solve().unwrap();
    }
    assert_same(&mut dec, &mut dense, &p.x0, 1e-10, "references cleared");
}

fn singular_error(e: SolveError) -> (usize, Vec<usize>, f64, f64) {
    match e {
        SolveError::SingularStage {
            stage,
            players,
            pivot_ratio,
            rcond,
        } => (stage, players.0, pivot_ratio, rcond),
        other => panic!("expected SingularStage, got {other}"),
    }
}

/// Two blocks whose stage systems are well conditioned on their own, with R_ii of the first block
/// 1e16 times that of the second (the B_i^T P_i B_j terms keep the second block invertible): the
/// full K[k] is badly conditioned.
fn scaled_apart() -> common::Planted {
    let blocks = vec![(5, vec![1, 1]), (6, vec![1, 1])];
    let opts = Opts {
        tv: false,
        affine: false,
        r_scale: vec![1e8, 1e-8],
        cross_in_blocks: false,
    };
    planted(21, &blocks, 10, &opts)
}

#[test]
fn blocks_scaled_apart_are_rejected_like_the_dense_stage_system() {
    // A tolerance just above the full K[k]'s rcond must reject the decoupled solve at the same
    // stage, with the same rcond and players, through the combined check (no block fails alone).
    let p = scaled_apart();
    let settings = |decouple, rcond_tolerance| {
        SolverSettings::default()
            .with_rcond_tolerance(rcond_tolerance)
            .with_decouple(decouple)
    };
    let solver = |decouple, tol| {
        Solver::new(Game::new(p.spec.clone()).unwrap(), settings(decouple, tol)).unwrap()
    };
    // With a tolerance below it both accept, with the same conditioning.
    let (mut dec, mut dense) = (solver(true, 0.0), solver(false, 0.0));
    assert_eq!(dec.blocks().len(), 2);
    dec.solve().unwrap();
    dense.solve().unwrap();
    assert_same(&mut dec, &mut dense, &p.x0, 1e-9, "scaled blocks");
    let worst = dense.solution().unwrap().diagnostics().min_rcond;
    assert!(
        worst < 1e-7,
        "the full stage system is ill-conditioned: {worst:e}"
    );
    let tol = 10.0 * worst;
    let (mut dec, mut dense) = (solver(true, tol), solver(false, tol));
    let (kd, pd, _, rd) = singular_error(dec.solve().unwrap_err());
    let (kn, pn, _, rn) = singular_error(dense.solve().unwrap_err());
    assert_eq!(kd, kn, "stage");
    assert_eq!(pd, pn, "players");
    assert!((rd - rn).abs() <= 1e-8 * rn, "rcond {rd:e} vs {rn:e}");
}

#[test]
fn a_singular_block_is_reported_at_the_dense_solve_s_stage() {
    // Player 1's only input in the second block has R = 0 and B = 0 from stage 6 on (time-varying):
    // the stage systems k = 6..9 are singular, the first failure met is k = 9.
    let blocks = vec![(5, vec![1, 1]), (6, vec![1, 1])];
    let opts = Opts::new(true, false);
    let mut p = planted(31, &blocks, 10, &opts);
    // The second block's input of player 1, in player 1's numbering.
    let off1 = 2;
    let u = p.groups[1].1.iter().copied().find(|&u| u >= off1).unwrap() - off1;
    if let StageData::Varying(r) = &mut p.spec.r[1][1].as_mut().unwrap() {
        for rk in r.iter_mut().skip(6) {
            rk[(u, u)] = 0.0;
        }
    }
    if let StageData::Varying(b) = &mut p.spec.b[1] {
        for bk in b.iter_mut().skip(6) {
            bk.col_mut(u).fill(0.0);
        }
    }
    let (mut dec, mut dense) = solvers(&p.spec, false);
    // Before stage 6 the input reaches the states, so the groups are as planted.
    assert_eq!(dec.blocks().len(), 2);
    let (kd, pd, ..) = singular_error(dec.solve().unwrap_err());
    let (kn, pn, ..) = singular_error(dense.solve().unwrap_err());
    assert_eq!((kd, kn), (9, 9));
    assert_eq!(pd, pn);
    assert_eq!(pd, vec![1]);
}

/// Sorted union of two groups.
fn union(a: &(Vec<usize>, Vec<usize>), b: &(Vec<usize>, Vec<usize>)) -> (Vec<usize>, Vec<usize>) {
    let (mut s, mut u) = (a.0.clone(), a.1.clone());
    s.extend(&b.0);
    u.extend(&b.1);
    s.sort_unstable();
    u.sort_unstable();
    (s, u)
}

#[test]
fn every_kind_of_coupling_data_joins_groups() {
    // Three planted blocks whose A and B split three ways; one entry of one other matrix (Q_1, S_2,
    // R_11, A at one stage only, Q_1 at stage 0 only) joins blocks 0 and 2 into one group.
    let blocks = vec![(4, vec![1, 1]), (5, vec![1, 2]), (3, vec![2, 1])];
    for case in ["Q", "S", "R", "A one stage", "Q stage 0"] {
        let opts = Opts::new(case.contains("stage"), true);
        let mut p = planted(41, &blocks, 12, &opts);
        let (g0, g2) = (p.groups[0].clone(), p.groups[2].clone());
        let (a, b) = (g0.0[0], g2.0[0]);
        let set_sym = |m: &mut Mat<f64>, i: usize, j: usize, v: f64| {
            m[(i, j)] = v;
            m[(j, i)] = v;
        };
        let one_of = |d: &mut StageData<Mat<f64>>, stage: usize, i: usize, j: usize| match d {
            StageData::Invariant(m) => set_sym(m, i, j, 0.05),
            StageData::Varying(v) => set_sym(&mut v[stage], i, j, 0.05),
            _ => unreachable!("StageData has two forms"),
        };
        match case {
            "Q" => one_of(&mut p.spec.q[0], 0, a, b),
            "S" => set_sym(&mut p.spec.s[1], a, b, 0.05),
            "R" => {
                // Player 0's inputs in blocks 0 and 2 (player 0's inputs come first in u).
                let (u, v) = (g0.1[0], g2.1[0]);
                one_of(p.spec.r[0][0].as_mut().unwrap(), 0, u, v);
            }
            "A one stage" => {
                if let StageData::Varying(v) = &mut p.spec.a {
                    v[7][(a, b)] = 0.05;
                }
            }
            "Q stage 0" => one_of(&mut p.spec.q[0], 0, a, b),
            _ => unreachable!(),
        }
        let (mut dec, mut dense) = solvers(&p.spec, false);
        let mut expected = vec![union(&g0, &g2), p.groups[1].clone()];
        expected.sort();
        assert_eq!(groups_of(&dec), expected, "{case}");
        dec.solve().unwrap();
        dense.solve().unwrap();
        assert_same(&mut dec, &mut dense, &p.x0, 1e-10, case);
    }
}

#[test]
fn groups_lacking_a_player_merge_with_one_that_has_it() {
    // Each planted block has inputs of one player only: {0, 2} and {1, 3} make a valid split (merging
    // by size alone would end in one dense group).
    let blocks = vec![
        (1, vec![1, 0]),
        (2, vec![1, 0]),
        (3, vec![0, 1]),
        (4, vec![0, 1]),
    ];
    let opts = Opts::new(false, false);
    let p = planted(51, &blocks, 15, &opts);
    let (mut dec, mut dense) = solvers(&p.spec, false);
    let mut expected = vec![
        union(&p.groups[0], &p.groups[2]),
        union(&p.groups[1], &p.groups[3]),
    ];
    expected.sort();
    assert_eq!(groups_of(&dec), expected);
    dec.solve().unwrap();
    dense.solve().unwrap();
    assert_same(&mut dec, &mut dense, &p.x0, 1e-10, "greedy merge");
}

#[test]
fn a_block_that_fails_validation_on_its_own_falls_back_to_the_dense_solve() {
    // Q_1 holds 1e4 in block 0 and an asymmetry of 1e-7 in block 1: within the full matrix's
    // relative tolerance (1e-10 * 1e4), not within the block's (1e-10 * ~1).
    let blocks = vec![(4, vec![1, 1]), (5, vec![1, 1])];
    let opts = Opts::new(false, false);
    let mut p = planted(61, &blocks, 10, &opts);
    let (g0, g1) = (p.groups[0].0.clone(), p.groups[1].0.clone());
    if let StageData::Invariant(q) = &mut p.spec.q[0] {
        q[(g0[0], g0[0])] = 1e4;
        q[(g1[0], g1[1])] += 1e-7;
    }
    let (mut dec, mut dense) = solvers(&p.spec, false);
    assert_eq!(dec.blocks().len(), 1, "solved densely");
    dec.solve().unwrap();
    dense.solve().unwrap();
    // Both ran the dense recursion: identical.
    assert_same(&mut dec, &mut dense, &p.x0, f64::MIN_POSITIVE, "fallback");
}

#[test]
fn a_full_pivot_ratio_below_tolerance_is_rejected_at_the_dense_stage() {
    // The scaled-apart blocks of the rcond test, judged by the pivot ratio instead.
    let p = scaled_apart();
    let solver = |decouple, pivot_tolerance| {
        let settings = SolverSettings::default()
            .with_pivot_tolerance(pivot_tolerance)
            .with_rcond_tolerance(0.0)
            .with_decouple(decouple);
        Solver::new(Game::new(p.spec.clone()).unwrap(), settings).unwrap()
    };
    let mut dense = solver(false, 0.0);
    dense.solve().unwrap();
    let worst = dense.solution().unwrap().diagnostics().min_pivot_ratio;
    assert!(worst < 1e-7, "{worst:e}");
    let (mut dec, mut dense) = (solver(true, 10.0 * worst), solver(false, 10.0 * worst));
    let (kd, pd, rd, _) = singular_error(dec.solve().unwrap_err());
    let (kn, _, rn, _) = singular_error(dense.solve().unwrap_err());
    assert_eq!(kd, kn, "stage");
    assert!((rd - rn).abs() <= 1e-8 * rn, "pivot ratio {rd:e} vs {rn:e}");
    assert_eq!(
        pd,
        vec![0, 1],
        "a combined pivot failure names every player"
    );
}
