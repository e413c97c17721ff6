//! A solved game as readable text (what `cargo xtask solve-game` prints without `--json`): the
//! game's sizes and kind, its independent sub-games, the stage systems' conditioning, every
//! player's first-stage gain `H_i[0]` and feedforward `h_i[0]`, the equilibrium's first inputs
//! `u_i[0]` and costs `Gamma_i`, the final state `x[N]` and the Nash certificate.

use crate::certificate::NashCertificate;
use crate::decouple::Block;
use crate::equilibrium::Equilibrium;
use crate::error::DgameError;
use crate::game::Game;
use crate::solution::Solution;
use std::fmt;

/// The parts of a solved game that [`SolveReport`]'s text shows (named, so that none can be
/// swapped for another).
pub struct SolveReport<'a> {
    /// What the game is called in the first line (e.g. its file name).
    pub name: &'a str,
    /// The game.
    pub game: &'a Game,
    /// The independent sub-games it was solved as ([`crate::Solver::blocks`]).
    pub blocks: &'a [Block],
    /// The solution (gains and feedforward).
    pub solution: &'a Solution,
    /// The equilibrium for the initial state.
    pub equilibrium: &'a Equilibrium,
    /// The Nash certificate, or why it is unavailable (e.g. a non-convex game).
    pub certificate: &'a Result<NashCertificate, DgameError>,
    /// False when the initial state was not given and x0 = 0 was used (the text says so).
    pub x0_given: bool,
}

/// Entries of a vector or matrix row, `{:+.5e}` each, comma-separated.
fn entries(v: impl Iterator<Item = f64>, width: usize) -> String {
    v.map(|x| format!("{x:+.width$e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for SolveReport<'_> {
    /// The summary, one line ended by a newline each.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (game, sol, eq) = (self.game, self.solution, self.equilibrium);
        let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
        writeln!(
            f,
            "game: {} ({np} players, n = {n}, m = {:?}, N = {nh})",
            self.name,
            game.input_dims()
        )?;
        writeln!(
            f,
            "  {}, {}",
            if game.is_time_invariant() {
                "time-invariant"
            } else {
                "time-varying"
            },
            if game.is_affine() {
                "with affine terms (drift and/or references)"
            } else {
                "no affine terms"
            }
        )?;
        if !self.x0_given {
            writeln!(f, "  (no x0 in the file: using x0 = 0)")?;
        }
        if self.blocks.len() > 1 {
            let sizes: Vec<String> = self
                .blocks
                .iter()
                .map(|b| format!("{} states + {} inputs", b.states().len(), b.inputs().len()))
                .collect();
            writeln!(
                f,
                "  decouples into {} independent sub-games: {}",
                self.blocks.len(),
                sizes.join(", ")
            )?;
        }
        let d = sol.diagnostics();
        writeln!(
            f,
            "stage systems: min |pivot| ratio {:.3e} (stage {}), min rcond {:.3e} (stage {})",
            d.min_pivot_ratio, d.min_pivot_stage, d.min_rcond, d.min_rcond_stage
        )?;
        for i in 0..np {
            let h = sol.gain(i, 0);
            writeln!(f, "H_{}[0] ({} x {}):", i + 1, h.nrows(), h.ncols())?;
            for r in 0..h.nrows() {
                writeln!(f, "  [{}]", entries((0..h.ncols()).map(|c| h[(r, c)]), 5))?;
            }
            let hf = sol.feedforward(i, 0);
            let hf = entries((0..hf.nrows()).map(|r| hf[r]), 5);
            writeln!(f, "h_{}[0] = [{hf}]", i + 1)?;
        }
        for i in 0..np {
            let u = eq.input(i);
            writeln!(
                f,
                "u_{}[0] = [{}]   Gamma_{} = {:.9e}",
                i + 1,
                entries((0..u.nrows()).map(|r| u[(r, 0)]), 5),
                i + 1,
                eq.costs()[i]
            )?;
        }
        let xn = eq.states().col(nh);
        writeln!(f, "x[N] = [{}]", entries((0..n).map(|r| xn[r]), 4))?;
        match self.certificate {
            Ok(c) => {
                for p in &c.players {
                    writeln!(
                        f,
                        "certificate player {}: input gap {:.3e} (rel {:.3e}), cost improvement {:.3e} (rel {:.3e})",
                        p.player + 1,
                        p.input_gap,
                        p.input_gap_rel,
                        p.cost_improvement,
                        p.cost_improvement_rel
                    )?;
                }
            }
            Err(e) => writeln!(f, "certificate unavailable: {e}")?,
        }
        Ok(())
    }
}

/// Solves the game `k` times and returns the median wall time of one solve (s; gains and
/// feedforward, [`crate::Solver::solve`]); `k = 0` gives NaN. The first error stops the timing.
pub fn median_solve_seconds(solver: &mut crate::Solver, k: u64) -> Result<f64, DgameError> {
    let mut times = Vec::with_capacity(usize::try_from(k).unwrap_or(0));
    for _ in 0..k {
        let t = std::time::Instant::now();
        solver.solve()?;
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let n = times.len();
    Ok(match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => times[n / 2],
        _ => 0.5 * (times[n / 2 - 1] + times[n / 2]),
    })
}
