//! A stale control is never returned: after a reference change the solution, the equilibrium, the
//! first-stage input and the certificate are refused ([`SolveError::FeedforwardStale`]) until
//! `update_feedforward` or `solve` runs, and then they match a fresh solve with the new references.

mod common;

use dgame::{BuildError, Game, GameSpec, SolveError, Solver, SolverSettings};

/// A random affine game (drift, references for players 1 and 3) and its x0.
fn game(seed: u64) -> (GameSpec, Vec<f64>) {
    let rg = common::random_game(seed, 6, &[2, 1, 2], 12, false, true);
    (rg.spec, rg.x0)
}

fn solved(spec: &GameSpec, decouple: bool) -> Solver {
    let settings = SolverSettings::default().with_decouple(decouple);
    let mut s = Solver::new(Game::new(spec.clone()).unwrap(), settings).unwrap();
    s.solve().unwrap();
    s
}

fn first_input(s: &Solver, x0: &[f64]) -> Result<Vec<f64>, SolveError> {
    let mut u = vec![0.0; s.game().total_inputs()];
    s.first_stage_input(x0, &mut u).map(|()| u)
}

fn assert_stale(s: &mut Solver, x0: &[f64]) {
    let stale = Err(SolveError::FeedforwardStale);
    assert_eq!(first_input(s, x0).map(|_| ()), stale);
    assert_eq!(s.solution().map(|_| ()), stale);
    assert_eq!(s.equilibrium(x0).map(|_| ()), stale);
    assert_eq!(s.certificate(x0).map(|_| ()), stale);
    // The gains do not depend on the references: still available.
    assert!(s.first_stage_gain().is_ok());
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn the_issue_scenario_through_game_mut_is_refused_until_updated() {
    let (spec, x0) = game(11);
    let mut s = solved(&spec, true);
    let before = first_input(&s, &x0).unwrap();
    // Exactly the sequence of the issue: new references, no update.
    s.game_mut().reference_mut(0).unwrap().fill(1.0);
    assert_stale(&mut s, &x0);
    let updated = s
        .update_feedforward()
        .map(|_| ())
        .and_then(|()| first_input(&s, &x0));
    let updated = updated.unwrap();
    assert_ne!(before, updated, "the reference change moves the control");
    // Same control as a solver built and solved with the new references.
    let mut fresh = Solver::new(Game::new(spec).unwrap(), SolverSettings::default()).unwrap();
    fresh.reference_mut(0).unwrap().fill(1.0);
    fresh.solve().unwrap();
    let expect = first_input(&fresh, &x0).unwrap();
    assert!(
        max_rel(&updated, &expect) < 1e-12,
        "{updated:?} vs {expect:?}"
    );
    let (c1, c2) = (
        s.equilibrium(&x0).unwrap().costs().to_vec(),
        fresh.equilibrium(&x0).unwrap().costs().to_vec(),
    );
    assert!(max_rel(&c1, &c2) < 1e-12, "{c1:?} vs {c2:?}");
}

#[test]
fn every_way_of_changing_references_marks_the_feedforward_stale() {
    let (spec, x0) = game(12);
    for decouple in [true, false] {
        let mut s = solved(&spec, decouple);
        s.reference_mut(2).unwrap()[(1, 3)] = 0.5;
        assert_stale(&mut s, &x0);
        s.update_feedforward().unwrap();
        assert!(first_input(&s, &x0).is_ok());
        s.clear_references();
        assert_stale(&mut s, &x0);
        // solve() also makes it current.
        s.solve().unwrap();
        assert!(first_input(&s, &x0).is_ok());
        assert!(s.solution().is_ok());
        // game_mut() alone marks it stale (the caller may write references through it).
        let _ = s.game_mut();
        assert_stale(&mut s, &x0);
        s.update_feedforward().unwrap();
        assert!(s.equilibrium(&x0).is_ok());
        assert!(s.certificate(&x0).is_ok());
    }
}

#[test]
fn a_failed_update_leaves_the_feedforward_stale() {
    let (spec, x0) = game(13);
    let mut s = solved(&spec, true);
    s.reference_mut(0).unwrap()[(2, 4)] = f64::NAN;
    assert!(matches!(
        s.update_feedforward().unwrap_err(),
        SolveError::Input(BuildError::NonFinite { .. })
    ));
    assert_stale(&mut s, &x0);
    // A reference so large that h overflows f64.
    s.reference_mut(0).unwrap().fill(1e308);
    assert!(matches!(
        s.update_feedforward().unwrap_err(),
        SolveError::NonFiniteSolution { .. }
    ));
    assert_stale(&mut s, &x0);
    s.reference_mut(0).unwrap().fill(0.0);
    s.update_feedforward().unwrap();
    assert!(first_input(&s, &x0).is_ok());
}

#[test]
fn before_any_solve_nothing_is_available() {
    let (spec, x0) = game(14);
    let mut s = Solver::new(Game::new(spec).unwrap(), SolverSettings::default()).unwrap();
    s.reference_mut(0).unwrap().fill(1.0);
    let not = Err(SolveError::NotSolved);
    assert_eq!(s.update_feedforward().map(|_| ()), not);
    assert_eq!(first_input(&s, &x0).map(|_| ()), not);
    assert_eq!(s.first_stage_gain().map(|_| ()), not);
    assert_eq!(s.solution().map(|_| ()), not);
}
