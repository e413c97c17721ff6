//! `Game::set_stage_dynamics` / `Solver::set_stage_dynamics`: replacing a time-varying game's
//! stage dynamics in place gives the game built with those dynamics (bit-equal gains and
//! feedforwards, and the whole-horizon first-order conditions), and every refusal is named.

mod common;

use common::{kkt_solve, random_game, rel_err};
use dgame::{BuildError, Game, SolveError, Solver, SolverSettings};
use faer::Mat;

fn dense() -> SolverSettings {
    SolverSettings::default().with_decouple(false)
}

/// The stacked B[k] of a spec.
fn stacked_b(spec: &dgame::GameSpec, k: usize) -> Mat<f64> {
    let n = spec.a.at(k).nrows();
    let m: usize = spec.b.iter().map(|b| b.at(k).ncols()).sum();
    let mut out = Mat::zeros(n, m);
    let mut off = 0;
    for b in &spec.b {
        let bk = b.at(k);
        out.as_mut().subcols_mut(off, bk.ncols()).copy_from(bk);
        off += bk.ncols();
    }
    out
}

#[test]
fn replaced_stages_equal_the_game_built_with_them() {
    let m = [2, 3];
    let target = random_game(11, 5, &m, 12, true, true);
    let other = random_game(12, 5, &m, 12, true, true);
    // `other` with target's costs and references: only the dynamics differ.
    let mut start = other.spec.clone();
    start.q = target.spec.q.clone();
    start.s = target.spec.s.clone();
    start.r = target.spec.r.clone();
    start.references = target.spec.references.clone();
    let mut solver = Solver::new(Game::new(start).unwrap(), dense()).unwrap();
    solver.solve().unwrap();
    for k in 0..12 {
        let c = target.spec.c.as_ref().map(|c| c.at(k).clone());
        solver
            .set_stage_dynamics(
                k,
                target.spec.a.at(k).as_ref(),
                stacked_b(&target.spec, k).as_ref(),
                c.as_ref().map(|c| c.as_ref()),
            )
            .unwrap();
    }
    assert_eq!(
        solver.first_stage_gain().unwrap_err(),
        SolveError::NotSolved,
        "a changed game must be solved again"
    );
    solver.solve().unwrap();
    let mut fresh = Solver::new(Game::new(target.spec.clone()).unwrap(), dense()).unwrap();
    fresh.solve().unwrap();
    assert_eq!(
        solver.first_stage_gain().unwrap(),
        fresh.first_stage_gain().unwrap(),
        "bit-equal first-stage gains"
    );
    let (mut u1, mut u2) = (vec![0.0; 5], vec![0.0; 5]);
    solver.first_stage_input(&target.x0, &mut u1).unwrap();
    fresh.first_stage_input(&target.x0, &mut u2).unwrap();
    assert_eq!(u1, u2);
    // And both satisfy the whole-horizon first-order conditions of the target game.
    let (u_kkt, _) = kkt_solve(fresh.game(), &target.x0);
    let u_kkt0 = u_kkt.col(0).to_owned();
    let u_col = faer::Col::from_fn(5, |i| u1[i]);
    let err = rel_err(u_col.as_mat(), u_kkt0.as_mat());
    println!("stage-updated game vs whole-horizon KKT solve: first input relative error {err:.1e}");
    assert!(err < 1e-9, "{err:e}");
}

#[test]
fn refusals_are_named_and_change_nothing() {
    let m = [2, 2];
    let tv = random_game(21, 4, &m, 6, true, true);
    let mut game = Game::new(tv.spec.clone()).unwrap();
    let before = game.to_spec();
    let a = tv.spec.a.at(0).clone();
    let b = stacked_b(&tv.spec, 0);
    let c = tv.spec.c.as_ref().unwrap().at(0).clone();
    let reason = |e: BuildError| match e {
        BuildError::StageUpdate { reason, .. } => reason,
        e => panic!("not a StageUpdate: {e}"),
    };
    assert!(
        reason(
            game.set_stage_dynamics(6, a.as_ref(), b.as_ref(), Some(c.as_ref()))
                .unwrap_err()
        )
        .contains("below the horizon")
    );
    assert!(
        reason(
            game.set_stage_dynamics(0, a.as_ref(), b.as_ref(), None)
                .unwrap_err()
        )
        .contains("give c[k]")
    );
    let bad = Mat::<f64>::zeros(4, 3);
    assert!(matches!(
        game.set_stage_dynamics(0, a.as_ref(), bad.as_ref(), Some(c.as_ref())),
        Err(BuildError::Shape { .. })
    ));
    let mut nan = a.clone();
    nan[(1, 2)] = f64::NAN;
    let e = game
        .set_stage_dynamics(0, nan.as_ref(), b.as_ref(), Some(c.as_ref()))
        .unwrap_err();
    assert!(e.to_string().contains("A[0]"), "{e}");
    assert_eq!(game.to_spec(), before, "nothing changed on an error");

    // A game stored once for every stage.
    let ti = random_game(22, 4, &m, 6, false, false);
    let mut g = Game::new(ti.spec.clone()).unwrap();
    let e = g
        .set_stage_dynamics(
            0,
            ti.spec.a.at(0).as_ref(),
            stacked_b(&ti.spec, 0).as_ref(),
            None,
        )
        .unwrap_err();
    assert!(reason(e).contains("once for every stage"));

    // A solver that split the game into blocks (a planted two-block time-varying game).
    let planted = common::planted(
        23,
        &[(2, vec![1, 1]), (3, vec![1, 1])],
        6,
        &common::Opts::new(true, false),
    );
    let spec = planted.spec.clone();
    let mut split =
        Solver::new(Game::new(spec.clone()).unwrap(), SolverSettings::default()).unwrap();
    assert_eq!(split.blocks().len(), 2, "the planted game splits");
    let e = split
        .set_stage_dynamics(0, spec.a.at(0).as_ref(), stacked_b(&spec, 0).as_ref(), None)
        .unwrap_err();
    assert!(reason(e).contains("independent blocks"));
}
