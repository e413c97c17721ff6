//! Two players, two masses joined by a spring: player 1 moves mass 1 to a reference, player 2
//! keeps mass 2 next to mass 1. Solves the open-loop Nash game with dgame alone and prints the
//! first-stage gains, the costs and the Nash certificate.
//!
//! Run: `cargo run -p dgame --example two_player`

use dgame::faer::{Col, Mat};
use dgame::{DgameError, Game, Player, Solver, SolverSettings};

fn main() -> Result<(), DgameError> {
    let dt = 0.1;
    // State [p1, v1, p2, v2]; unit masses, unit spring, explicit Euler.
    let a = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) | (1, 1) | (2, 2) | (3, 3) => 1.0,
        (0, 1) | (2, 3) => dt,
        (1, 0) | (3, 2) => -dt,
        (1, 2) | (3, 0) => dt,
        _ => 0.0,
    });
    let b1 = Mat::from_fn(4, 1, |i, _| if i == 1 { dt } else { 0.0 });
    let b2 = Mat::from_fn(4, 1, |i, _| if i == 3 { dt } else { 0.0 });
    let q1 = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) => 1.0,
        (1, 1) => 0.1,
        _ => 0.0,
    });
    // (p2 - p1)^2 + 0.1 v2^2.
    let q2 = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 0) | (2, 2) => 1.0,
        (0, 2) | (2, 0) => -1.0,
        (3, 3) => 0.1,
        _ => 0.0,
    });
    let scalar = |v: f64| Mat::from_fn(1, 1, |_, _| v);
    let horizon = 50;
    let game = Game::builder(horizon)
        .dynamics(a)
        .player(
            Player::new(b1)
                .state_weight(q1.clone())
                .terminal_weight(q1 * 10.0)
                .input_weight(scalar(0.1))
                .cross_weight(1, scalar(0.05))
                // Player 1 wants p1 = 1.
                .reference(Col::from_fn(4, |i| if i == 0 { 1.0 } else { 0.0 })),
        )
        // Player 2 has no reference (its Q_2 is relative).
        .player(
            Player::new(b2)
                .state_weight(q2.clone())
                .terminal_weight(q2 * 10.0)
                .input_weight(scalar(0.2)),
        )
        .build()?;
    let mut solver = Solver::new(game, SolverSettings::default())?;
    let sol = solver.solve()?;
    for i in 0..2 {
        let h = sol.gain(i, 0);
        let row: Vec<String> = (0..h.ncols())
            .map(|j| format!("{:+.4}", h[(0, j)]))
            .collect();
        println!(
            "H_{}[0] = [{}],  h_{}[0] = {:+.4}",
            i + 1,
            row.join(", "),
            i + 1,
            sol.feedforward(i, 0)[0]
        );
    }
    let d = sol.diagnostics();
    println!(
        "worst stage conditioning: pivot ratio {:.3e} (stage {}), rcond {:.3e} (stage {})",
        d.min_pivot_ratio, d.min_pivot_stage, d.min_rcond, d.min_rcond_stage
    );
    let x0 = [0.0, 0.0, 0.5, 0.0];
    let eq = solver.equilibrium(&x0)?;
    let xn = eq.states().col(horizon);
    println!("x[0] = {x0:?}");
    println!(
        "x[N] = [{:.4}, {:.4}, {:.4}, {:.4}]",
        xn[0], xn[1], xn[2], xn[3]
    );
    println!(
        "u_1[0] = {:+.4}, u_2[0] = {:+.4}",
        eq.input(0)[(0, 0)],
        eq.input(1)[(0, 0)]
    );
    println!(
        "costs: Gamma_1 = {:.6}, Gamma_2 = {:.6}",
        eq.costs()[0],
        eq.costs()[1]
    );
    let cert = solver.certificate(&x0)?;
    // An open-loop solver's certificate is the open-loop one.
    let Some(cert) = cert.open_loop() else {
        unreachable!("the solver was built with the open-loop settings")
    };
    for p in &cert.players {
        println!(
            "certificate player {}: best-response input gap {:.2e}, cost improvement {:.2e}",
            p.player + 1,
            p.input_gap,
            p.cost_improvement
        );
    }
    Ok(())
}
