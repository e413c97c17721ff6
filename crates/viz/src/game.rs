//! Text reports of a solved game (what `cargo xtask solve-game` prints): the open-loop summary
//! ([`SolveReport`]: sizes and kind, independent sub-games, the stage systems' conditioning, every
//! player's first-stage gain `H_i[0]` and feedforward `h_i[0]`, the first inputs `u_i[0]` and costs
//! `Gamma_i`, the final state `x[N]` and the Nash certificate), the feedback and stationary
//! summaries, the certificate's [`Verdict`] (its line and its JSON fields), the JSON objects of
//! `--json` and the median time of repeated solves.
//!
//! The gap of a verdict is the certificate's largest relative gap over the players: open-loop
//! max(input_gap_rel, |cost_improvement_rel|) ([`NashCertificate::max_gap_rel`]), feedback max(gain_gap_rel,
//! feedforward_gap_rel) ([`feedback_verdict`]). Players are numbered 1..P in the text and in the
//! JSON.

use crate::game_json::{SolutionFile, StationaryFile};
use dgame::{
    Block, Equilibrium, FeedbackCertificate, Game, NashCertificate, Solution, SolveError, Solver,
    SolverSettings, StationaryFeedback,
};
use std::fmt;

/// The parts of a solved open-loop game that [`SolveReport`]'s text shows (named, so that none
/// can be swapped for another).
pub struct SolveReport<'a> {
    /// What the game is called in the first line (e.g. its file name).
    pub name: &'a str,
    /// The game.
    pub game: &'a Game,
    /// The independent sub-games it was solved as ([`dgame::Solver::blocks`]).
    pub blocks: &'a [Block],
    /// The solution (gains and feedforward).
    pub solution: &'a Solution,
    /// The equilibrium for the initial state.
    pub equilibrium: &'a Equilibrium,
    /// The Nash certificate, or why it is unavailable (e.g. a non-convex game).
    pub certificate: &'a Result<NashCertificate, SolveError>,
    /// False when the initial state was not given and x0 = 0 was used (the text says so).
    pub x0_given: bool,
}

/// Entries of a vector or matrix row, `{:+.width$e}` each, comma-separated.
fn entries(v: impl Iterator<Item = f64>, width: usize) -> String {
    v.map(|x| format!("{x:+.width$e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The "decouples into K independent sub-games" line (with its newline), empty for one block.
fn blocks_line(blocks: &[Block]) -> String {
    if blocks.len() <= 1 {
        return String::new();
    }
    let sizes: Vec<String> = blocks
        .iter()
        .map(|b| format!("{} states + {} inputs", b.states().len(), b.inputs().len()))
        .collect();
    format!(
        "  decouples into {} independent sub-games: {}\n",
        blocks.len(),
        sizes.join(", ")
    )
}

/// "1 player", "2 players", ...
fn players_text(np: usize) -> String {
    if np == 1 {
        "1 player".to_string()
    } else {
        format!("{np} players")
    }
}

impl fmt::Display for SolveReport<'_> {
    /// The summary, one line ended by a newline each.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (game, sol, eq) = (self.game, self.solution, self.equilibrium);
        let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
        writeln!(
            f,
            "game: {} ({}, n = {n}, m = {:?}, N = {nh})",
            self.name,
            players_text(np),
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
        f.write_str(&blocks_line(self.blocks))?;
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

/// The median of `k` timed calls of `solve` (s): the middle time for odd `k`, the mean of the two
/// middle ones for even `k`; `k = 0` gives NaN. The first error stops the timing. The one timing
/// loop of every `--repeat`.
fn median_seconds<E>(k: u64, mut solve: impl FnMut() -> Result<(), E>) -> Result<f64, E> {
    let mut times = Vec::with_capacity(usize::try_from(k).unwrap_or(0));
    for _ in 0..k {
        let t = std::time::Instant::now();
        solve()?;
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

/// Solves the game `k` times and returns the median wall time of one solve (s; gains and
/// feedforward of the solver's equilibrium, [`dgame::Solver::solve`]; the median as
/// [`median_seconds`]).
pub fn median_solve_seconds(solver: &mut Solver, k: u64) -> Result<f64, SolveError> {
    median_seconds(k, || solver.solve().map(|_| ()))
}

/// Computes the stationary feedback Nash equilibrium of `game` `k` times with `settings` and
/// returns the median wall time of one solve (s, [`dgame::stationary_feedback_nash`]; the median
/// as [`median_seconds`]).
pub fn median_stationary_solve_seconds(
    game: &Game,
    settings: SolverSettings,
    k: u64,
) -> Result<f64, SolveError> {
    median_seconds(k, || {
        dgame::stationary_feedback_nash(game, settings).map(|_| ())
    })
}

/// The timing line of `--repeat K` (microseconds, one decimal).
pub fn timing_line(k: u64, median_s: f64) -> String {
    format!(
        "median wall time of one solve over {k} solves: {:.1} us",
        median_s * 1e6
    )
}

/// The `timing` object of the JSON output.
fn timing_json(k: u64, median_s: f64) -> serde_json::Value {
    serde_json::json!({"repeat": k, "median_solve_seconds": median_s})
}

/// The certificate's verdict: the largest relative gap checked against the tolerance, or why
/// there is no certificate.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Verdict {
    /// gap <= tol.
    Verified {
        /// The largest relative gap.
        gap: f64,
        /// The tolerance (`--certificate-tol`).
        tol: f64,
    },
    /// gap > tol (or NaN).
    GapTooLarge {
        /// The largest relative gap.
        gap: f64,
        /// The tolerance (`--certificate-tol`).
        tol: f64,
    },
    /// No certificate (a non-convex game, an overflowing best response).
    Unavailable(String),
}

impl Verdict {
    /// The verdict of a certificate with largest relative gap `gap`, or of its error.
    pub fn of(gap: Result<f64, String>, tol: f64) -> Self {
        match gap {
            Ok(gap) if gap <= tol => Verdict::Verified { gap, tol },
            Ok(gap) => Verdict::GapTooLarge { gap, tol },
            Err(e) => Verdict::Unavailable(e),
        }
    }

    /// Whether the equilibrium is verified.
    pub fn verified(&self) -> bool {
        matches!(self, Verdict::Verified { .. })
    }

    /// The verdict line of the text output.
    pub fn line(&self) -> String {
        match self {
            Verdict::Verified { gap, tol } => {
                format!("Nash equilibrium: verified (gap {gap:.3e} <= tol {tol:e})")
            }
            Verdict::GapTooLarge { gap, tol } => format!(
                "Nash equilibrium: NOT verified (certificate gap {gap:.3e} > tol {tol:e}; a player's \
                 best response differs from its equilibrium strategy)"
            ),
            Verdict::Unavailable(e) => format!(
                "Nash equilibrium: NOT verified (certificate unavailable: {e}; the printed \
                 solution solves the first-order conditions but need not be an equilibrium)"
            ),
        }
    }

    /// Adds `verified`, `tolerance` and `gap` to a JSON `certificate` object and numbers its
    /// `players[].player` 1..P (the text's numbering).
    pub fn annotate(&self, cert: &mut serde_json::Value, tol: f64) {
        let Some(map) = cert.as_object_mut() else {
            return;
        };
        map.insert("verified".into(), serde_json::json!(self.verified()));
        map.insert("tolerance".into(), serde_json::json!(tol));
        if let Verdict::Verified { gap, .. } | Verdict::GapTooLarge { gap, .. } = self {
            map.insert("gap".into(), serde_json::json!(gap));
        }
        if let Some(players) = map.get_mut("players").and_then(|p| p.as_array_mut()) {
            for p in players {
                if let Some(n) = p.get("player").and_then(serde_json::Value::as_u64) {
                    p["player"] = serde_json::json!(n + 1);
                }
            }
        }
    }
}

/// The verdict of an open-loop certificate (or of its error) at tolerance `tol`.
pub fn open_loop_verdict(cert: &Result<NashCertificate, SolveError>, tol: f64) -> Verdict {
    Verdict::of(
        cert.as_ref()
            .map(NashCertificate::max_gap_rel)
            .map_err(|e| e.to_string()),
        tol,
    )
}

/// The verdict of a feedback certificate (largest relative gain or feedforward gap).
pub fn feedback_verdict(cert: Result<&FeedbackCertificate, &SolveError>, tol: f64) -> Verdict {
    Verdict::of(
        cert.map(FeedbackCertificate::max_gap_rel)
            .map_err(|e| e.to_string()),
        tol,
    )
}

/// A feedback certificate's line of the text output (no newline).
pub fn certificate_line(cert: Result<&FeedbackCertificate, &SolveError>) -> String {
    match cert {
        Ok(c) => format!(
            "certificate: largest relative gap of a player's best response to the others' laws: gain {:.3e}, feedforward {:.3e}",
            c.max_gain_gap_rel(),
            c.max_feedforward_gap_rel()
        ),
        Err(e) => format!("certificate unavailable: {e}"),
    }
}

/// The `--json` object of an open-loop solve: the [`SolutionFile`] (the certificate annotated
/// by `verdict`), with `x0`, the sub-games' `blocks`, `certificate_error` when there is no
/// certificate, and `timing` (`(K, median seconds)`) with `--repeat`.
pub fn open_loop_json(
    solver: &Solver,
    solution: &Solution,
    equilibrium: &Equilibrium,
    certificate: &Result<NashCertificate, SolveError>,
    verdict: &Verdict,
    tol: f64,
    x0: &[f64],
    all_stages: bool,
    timing: Option<(u64, f64)>,
) -> Result<serde_json::Value, serde_json::Error> {
    let mut out = SolutionFile::new(solution, Some(equilibrium), all_stages);
    out.set_open_loop_certificate(certificate.as_ref());
    let mut value = serde_json::to_value(&out)?;
    verdict.annotate(&mut value["diagnostics"]["certificate"], tol);
    if let serde_json::Value::Object(map) = &mut value {
        map.insert("x0".into(), serde_json::json!(x0));
        let blocks: Vec<_> = solver
            .blocks()
            .iter()
            .map(|b| serde_json::json!({"states": b.states(), "inputs": b.inputs()}))
            .collect();
        map.insert("blocks".into(), serde_json::json!(blocks));
        if let Err(e) = certificate {
            map.insert("certificate_error".into(), serde_json::json!(e.to_string()));
        }
        if let Some((k, med)) = timing {
            map.insert("timing".into(), timing_json(k, med));
        }
    }
    Ok(value)
}

/// The `--json` object of a finite-horizon feedback solve: the [`SolutionFile`] (the certificate
/// annotated by `verdict`), with `x0` and `timing` with `--repeat`.
pub fn feedback_json(
    solution: &Solution,
    equilibrium: &Equilibrium,
    certificate: Result<&FeedbackCertificate, &SolveError>,
    verdict: &Verdict,
    tol: f64,
    x0: &[f64],
    all_stages: bool,
    timing: Option<(u64, f64)>,
) -> Result<serde_json::Value, serde_json::Error> {
    let mut out = SolutionFile::new(solution, Some(equilibrium), all_stages);
    out.set_feedback_certificate(certificate);
    let mut value = serde_json::to_value(&out)?;
    verdict.annotate(&mut value["certificate"], tol);
    if let serde_json::Value::Object(map) = &mut value {
        map.insert("x0".into(), serde_json::json!(x0));
        if let Some((k, med)) = timing {
            map.insert("timing".into(), timing_json(k, med));
        }
    }
    Ok(value)
}

/// The `--json` object of a stationary feedback solve: the [`StationaryFile`], the certificate
/// annotated by `verdict`, and with
/// `--repeat K` the `timing` object.
pub fn stationary_json(
    st: &StationaryFeedback,
    certificate: Result<&FeedbackCertificate, &SolveError>,
    verdict: &Verdict,
    tol: f64,
    timing: Option<(u64, f64)>,
) -> Result<serde_json::Value, serde_json::Error> {
    let out = StationaryFile::new(st, certificate);
    let mut value = serde_json::to_value(&out)?;
    verdict.annotate(&mut value["certificate"], tol);
    if let (serde_json::Value::Object(map), Some((k, med))) = (&mut value, timing) {
        map.insert("timing".into(), timing_json(k, med));
    }
    Ok(value)
}

/// The text of a stationary feedback solve, one line ended by a newline each: the game, the
/// coupled Riccati iteration (steps, relative residual, closed-loop spectral radius), each
/// player's gain size and largest |entry|, the certificate line, the verdict line and, with
/// `--repeat`, the timing line.
pub fn stationary_text(
    name: &str,
    game: &Game,
    st: &StationaryFeedback,
    certificate: Result<&FeedbackCertificate, &SolveError>,
    verdict: &Verdict,
    timing: Option<(u64, f64)>,
) -> String {
    let mut s = format!(
        "{name}: stationary feedback Nash equilibrium of {}, n = {}\n",
        players_text(game.players()),
        game.state_dim()
    );
    s += &format!(
        "coupled Riccati equations by {}: {} steps, relative residual {:.3e}, closed-loop spectral radius {:.6}\n",
        match st.method {
            dgame::StationaryMethod::Lyapunov => "Lyapunov iterations",
            _ => "the fixed-point iteration",
        },
        st.iterations,
        st.residual,
        st.spectral_radius
    );
    for (i, h) in st.gains.iter().enumerate() {
        s += &format!(
            "player {}: H_{} is {}x{}, max |entry| {:.6e}\n",
            i + 1,
            i + 1,
            h.nrows(),
            h.ncols(),
            h.col_iter()
                .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
                .fold(0.0_f64, |m, v| m.max(v.abs()))
        );
    }
    s += &(certificate_line(certificate) + "\n" + &verdict.line() + "\n");
    if let Some((k, med)) = timing {
        s += &format!("{}\n", timing_line(k, med));
    }
    s
}

/// The text of a finite-horizon feedback solve, one line ended by a newline each: the game, its
/// independent sub-games, each player's cost, the certificate line, the verdict line and, with
/// `--repeat`, the timing line.
pub fn feedback_text(
    name: &str,
    solver: &Solver,
    equilibrium: &Equilibrium,
    certificate: Result<&FeedbackCertificate, &SolveError>,
    verdict: &Verdict,
    timing: Option<(u64, f64)>,
) -> String {
    let g = solver.game();
    let mut s = format!(
        "{name}: feedback Nash equilibrium of {}, n = {}, horizon {}\n",
        players_text(g.players()),
        g.state_dim(),
        g.horizon()
    );
    s += &blocks_line(solver.blocks());
    for (i, c) in equilibrium.costs().iter().enumerate() {
        s += &format!("player {}: cost Gamma_{} = {c:.9e}\n", i + 1, i + 1);
    }
    s += &(certificate_line(certificate) + "\n" + &verdict.line() + "\n");
    if let Some((k, med)) = timing {
        s += &(timing_line(k, med) + "\n");
    }
    s
}

/// The stderr line said before a capped stationary solve
/// ([`dgame::feedback::stationary_iteration_cap`]): `cap` iterations instead of `requested`, each
/// of `per_iteration` flops.
pub fn stationary_cap_line(cap: usize, requested: usize, per_iteration: f64) -> String {
    format!(
        "solve-game: at most {cap} iterations (not {requested}): {cap} iterations of {per_iteration:.3e} flops fit the work limit {:.0e} flops (dgame::feedback::MAX_STATIONARY_FLOPS)",
        dgame::feedback::MAX_STATIONARY_FLOPS
    )
}
