//! `Solver::try_clone`: the copy holds the same solution (bit for bit) and the same stale mark, and
//! works on its own buffers afterwards.

mod common;

use dgame::{Game, SolveError, Solver, SolverSettings};

fn first_input(s: &Solver, x0: &[f64]) -> Result<Vec<f64>, SolveError> {
    let mut u = vec![0.0; s.game().total_inputs()];
    s.first_stage_input(x0, &mut u).map(|()| u)
}

#[test]
fn a_clone_of_a_solved_solver_needs_no_solve_and_matches_bit_for_bit() {
    for decouple in [false, true] {
        let rg = common::random_game(7, 6, &[2, 1, 2], 12, false, true);
        let settings = SolverSettings::default().with_decouple(decouple);
        let mut original = Solver::new(Game::new(rg.spec.clone()).unwrap(), settings).unwrap();
        assert_eq!(
            original.try_clone().unwrap().first_stage_gain().map(|_| ()),
            Err(SolveError::NotSolved),
            "an unsolved solver clones unsolved"
        );
        original.solve().unwrap();
        let mut copy = original.try_clone().unwrap();
        assert_eq!(
            first_input(&copy, &rg.x0).unwrap(),
            first_input(&original, &rg.x0).unwrap()
        );
        let (ha, hb) = (
            original.first_stage_gain().unwrap(),
            copy.first_stage_gain().unwrap(),
        );
        assert_eq!(ha, hb);
        assert_eq!(
            original.equilibrium(&rg.x0).unwrap().costs(),
            copy.equilibrium(&rg.x0).unwrap().costs()
        );

        // The stale mark is copied, and the copy's feedforward update matches the original's.
        original.reference_mut(0).unwrap().fill(0.25);
        let mut stale_copy = original.try_clone().unwrap();
        assert_eq!(
            first_input(&stale_copy, &rg.x0),
            Err(SolveError::FeedforwardStale)
        );
        stale_copy.update_feedforward().unwrap();
        original.update_feedforward().unwrap();
        assert_eq!(
            first_input(&stale_copy, &rg.x0).unwrap(),
            first_input(&original, &rg.x0).unwrap()
        );

        // The buffers are the copy's own: changing the copy leaves the original as it was.
        let before = first_input(&original, &rg.x0).unwrap();
        copy.reference_mut(0).unwrap().fill(-3.0);
        copy.solve().unwrap();
        assert_ne!(first_input(&copy, &rg.x0).unwrap(), before);
        assert_eq!(first_input(&original, &rg.x0).unwrap(), before);
    }
}
