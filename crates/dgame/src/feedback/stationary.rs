//! The stationary (infinite-horizon) feedback Nash equilibrium of a time-invariant game: the
//! coupled algebraic Riccati equations
//!
//! (R_ii + B_i^T P_i B_i) H_i + B_i^T P_i sum_{j != i} B_j H_j = B_i^T P_i A,
//! P_i = Q_i + sum_j H_j^T R_ij H_j + F^T P_i F,   F = A - sum_j B_j H_j,
//!
//! solved by iterating the finite-horizon recursion ([`super::step`]) from P_i^(0) = S_i to a fixed
//! point (the coupled Riccati iteration; Engwerda, *LQ Dynamic Optimization and Differential Games*,
//! Wiley 2005; Basar and Olsder 1999, Ch. 6, for the finite-horizon equilibrium whose limit this
//! is). The coupled equations can have several solutions; the iteration finds the limit of
//! the finite-horizon equilibria with terminal weights S_i, when that limit exists. It is accepted
//! only when the closed loop F is Schur stable (spectral radius < 1).

use faer::Mat;

use super::FeedbackSettings;
use super::step::{Next, Out, Step, StepError};
use crate::error::{DgameError, Players};
use crate::game::Game;

/// Largest total work of [`stationary_feedback_nash`], and of [`super::certify_stationary`]:
/// [`FeedbackSettings::max_iterations`] times the flops of one iteration
/// ([`stationary_iteration_flops`], [`stationary_certificate_iteration_flops`]) at most 1e11
/// flops, about ten seconds on the project's machine (the iteration ran at about 1e10 flop/s for
/// n = 40). Checked before the first iteration ([`DgameError::TooMuchWork`]). The paper's game
/// (n = 26, sum m_i = 8, P = 2) at the default 100 000 iterations needs 2.2e10 (the certificate
/// 3.3e10).
pub const MAX_STATIONARY_FLOPS: f64 = 1e11;

/// Floating-point operations of one iteration of [`stationary_feedback_nash`] for a game with `n`
/// states, `m_total` = sum m_i inputs and `players` players (multiply-add = 2 flops; M = sum
/// m_i): 2 n^2 M (T_i = B_i^T P_i), 2 n M (M + n + 1) (T [B | A | c]), (8/3) M^3 (LU and the
/// inverse), 2 M^2 (n + 1) (the gains), 2 n M (n + 1) (the closed loop), and per player
/// 2 (n + 1) (2 n^2 + n M + M^2) (P_i with the cross weights) and n^2 (the residual): about
/// 4 P n^3 for n >> M.
pub fn stationary_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    2.0 * n * n * m
        + 2.0 * n * m * (m + n + 1.0)
        + 8.0 / 3.0 * m * m * m
        + 2.0 * m * m * (n + 1.0)
        + 2.0 * n * m * (n + 1.0)
        + p * (2.0 * (n + 1.0) * (2.0 * n * n + n * m + m * m) + n * n)
}

/// Floating-point operations of one step of every player's algebraic Riccati iteration in
/// [`super::certify_stationary`] (an upper bound, with m_i <= M): per player 6 n^3 (the
/// products with the others' closed loop), 4 n^2 M + 2 n M^2 (that closed loop and its state
/// cost) and 8 n^2, and over the players 10 n^2 M + 4 n M^2 + M^3 / 3 (B_i^T V B_i, the gains and
/// the Cholesky factors): about 6 P n^3 for n >> M.
pub fn stationary_certificate_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    let (n, m, p) = (n as f64, m_total as f64, players as f64);
    p * (6.0 * n * n * n + 4.0 * n * n * m + 2.0 * n * m * m + 8.0 * n * n)
        + 10.0 * n * n * m
        + 4.0 * n * m * m
        + m * m * m / 3.0
}

/// Flops of one iteration of the costlier of the two stationary loops, the solve
/// ([`stationary_iteration_flops`]) or its certificate ([`stationary_certificate_iteration_flops`]):
/// what one iteration of [`FeedbackSettings::max_iterations`] may cost in both.
pub fn stationary_worst_iteration_flops(n: usize, m_total: usize, players: usize) -> f64 {
    stationary_iteration_flops(n, m_total, players)
        .max(stationary_certificate_iteration_flops(n, m_total, players))
}

/// The iteration cap that fits the work limit: `Some(K)` with K = floor([`MAX_STATIONARY_FLOPS`]
/// / w), w = [`stationary_worst_iteration_flops`], when 1 <= K < `max_iterations` (the solve and
/// its certificate then stop within the limit after K iterations instead of being refused);
/// `None` when `max_iterations` iterations already fit, or when not even one does (the solve
/// then refuses the game with [`DgameError::TooMuchWork`]).
pub fn stationary_iteration_cap(
    n: usize,
    m_total: usize,
    players: usize,
    max_iterations: usize,
) -> Option<usize> {
    let fits =
        (MAX_STATIONARY_FLOPS / stationary_worst_iteration_flops(n, m_total, players)).floor();
    // Bounded by max_iterations (a usize) when returned, so the cast is exact.
    (fits >= 1.0 && fits < max_iterations as f64).then_some(fits as usize)
}

/// Refuses `iterations` iterations of `per_iteration` flops each over [`MAX_STATIONARY_FLOPS`].
pub(crate) fn check_work(
    what: &'static str,
    game: &Game,
    iterations: usize,
    per_iteration: f64,
) -> Result<(), DgameError> {
    let flops = iterations as f64 * per_iteration;
    if flops > MAX_STATIONARY_FLOPS {
        return Err(DgameError::TooMuchWork {
            what,
            n: game.state_dim(),
            m_total: game.total_inputs(),
            players: game.players(),
            iterations,
            per_iteration,
            flops,
            limit: MAX_STATIONARY_FLOPS,
        });
    }
    Ok(())
}

/// The stationary feedback Nash equilibrium: u_i = -H_i x.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct StationaryFeedback {
    /// H_i (m_i x n), one per player.
    pub gains: Vec<Mat<f64>>,
    /// P_i (n x n, symmetric), one per player: V_i(x) = 1/2 x^T P_i x.
    pub cost_to_go: Vec<Mat<f64>>,
    /// Number of Riccati steps taken.
    pub iterations: usize,
    /// max_i ||T_i(P) - P_i||_max / max(1, ||P_i||_max) at the returned P (T: one step of the
    /// recursion): the relative residual of the coupled algebraic Riccati equations.
    pub residual: f64,
    /// Spectral radius of the closed loop F = A - sum_j B_j H_j (< 1).
    pub spectral_radius: f64,
}

impl StationaryFeedback {
    /// Stacked gain [H_1; ...; H_P] (sum m_i x n).
    pub fn gain_stacked(&self) -> Mat<f64> {
        let mt: usize = self.gains.iter().map(Mat::nrows).sum();
        let n = self.gains.first().map_or(0, Mat::ncols);
        let mut h = Mat::zeros(mt, n);
        let mut off = 0;
        for g in &self.gains {
            h.as_mut().subrows_mut(off, g.nrows()).copy_from(g);
            off += g.nrows();
        }
        h
    }
}

/// Spectral radius max |lambda| of a square matrix (faer's eigenvalues).
pub(crate) fn spectral_radius(m: faer::MatRef<'_, f64>) -> Result<f64, DgameError> {
    let ev = m
        .to_owned()
        .eigenvalues()
        .map_err(|_| DgameError::EigenvaluesFailed)?;
    Ok(ev.iter().fold(0.0f64, |a, z| a.max(z.re.hypot(z.im))))
}

/// The stationary feedback Nash gains of a time-invariant `game` (its horizon, drift and references
/// are not used: the gains do not depend on them).
///
/// # Errors
/// [`DgameError::InvalidSetting`] for bad settings; [`DgameError::NotTimeInvariant`] when A, a B_i,
/// Q_i or R_ij varies; [`DgameError::SingularIteration`] when a stage system of the iteration is
/// singular or ill-conditioned; [`DgameError::NotConverged`] when the iteration does not reach
/// `settings.tolerance` within `settings.max_iterations` steps (residual infinite when the iterates
/// overflowed: an unstabilizable game); [`DgameError::TooMuchWork`], before the first iteration,
/// when `settings.max_iterations` iterations would take more than [`MAX_STATIONARY_FLOPS`]; [`DgameError::UnstableClosedLoop`] when the fixed point's
/// closed loop is not Schur stable; [`DgameError::EigenvaluesFailed`] if faer's eigenvalue
/// iteration fails.
pub fn stationary_feedback_nash(
    game: &Game,
    settings: FeedbackSettings,
) -> Result<StationaryFeedback, DgameError> {
    settings.validate()?;
    if !game.is_time_invariant() {
        return Err(DgameError::NotTimeInvariant);
    }
    let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
    check_work(
        "stationary feedback iteration",
        game,
        settings.max_iterations,
        stationary_iteration_flops(n, mt, np),
    )?;
    let par = settings.par;
    let tol = settings.stage_tolerances();
    let mut work = Step::new(game, par);
    let mut cur = Mat::<f64>::zeros(np * n, n);
    let mut nxt = Mat::<f64>::zeros(np * n, n);
    let lin0 = Mat::<f64>::zeros(n, np);
    let mut lin = Mat::<f64>::zeros(n, np);
    let consts0 = vec![0.0; np];
    let mut consts = vec![0.0; np];
    let mut kinv = Mat::<f64>::zeros(mt, mt);
    let mut gains = Mat::<f64>::zeros(mt, n + 1);
    let mut phi = Mat::<f64>::zeros(n, n + 1);
    for i in 0..np {
        cur.as_mut().subrows_mut(i * n, n).copy_from(game.s(i));
    }
    let mut residual = f64::INFINITY;
    let mut iterations = 0;
    while iterations < settings.max_iterations {
        let next = Next {
            p: cur.as_ref(),
            lin: lin0.as_ref(),
            consts: &consts0,
        };
        let out = Out {
            kinv: kinv.as_mut(),
            gains: gains.as_mut(),
            phi: phi.as_mut(),
            p: nxt.as_mut(),
            lin: lin.as_mut(),
            consts: &mut consts,
        };
        match work.run(game, 0, false, next, out, tol, par) {
            Ok(_) => {}
            Err(StepError::Singular(f)) => {
                return Err(DgameError::SingularIteration {
                    iteration: iterations,
                    players: Players(f.players),
                    pivot_ratio: f.conditioning.pivot_ratio,
                    rcond: f.conditioning.rcond,
                });
            }
            Err(StepError::NonFiniteGains) => {
                return Err(DgameError::NotConverged {
                    iterations,
                    residual: f64::INFINITY,
                    tolerance: settings.tolerance,
                });
            }
        }
        iterations += 1;
        residual = relative_change(cur.as_ref(), nxt.as_ref(), np, n);
        if !residual.is_finite() {
            return Err(DgameError::NotConverged {
                iterations,
                residual: f64::INFINITY,
                tolerance: settings.tolerance,
            });
        }
        if residual <= settings.tolerance {
            break;
        }
        core::mem::swap(&mut cur, &mut nxt);
    }
    if residual > settings.tolerance {
        return Err(DgameError::NotConverged {
            iterations,
            residual,
            tolerance: settings.tolerance,
        });
    }
    // `gains` and `phi` are K(cur) and its closed loop; `residual` is ||T(cur) - cur||.
    let spectral_radius = spectral_radius(phi.as_ref().subcols(0, n))?;
    if spectral_radius.is_nan() || spectral_radius >= 1.0 {
        return Err(DgameError::UnstableClosedLoop { spectral_radius });
    }
    let off = game.input_offsets();
    let dims = game.input_dims();
    Ok(StationaryFeedback {
        gains: (0..np)
            .map(|i| gains.as_ref().submatrix(off[i], 0, dims[i], n).to_owned())
            .collect(),
        cost_to_go: (0..np)
            .map(|i| cur.as_ref().subrows(i * n, n).to_owned())
            .collect(),
        iterations,
        residual,
        spectral_radius,
    })
}

/// max_i ||b_i - a_i||_max / max(1, ||a_i||_max) over the stacked n x n blocks (NaN propagates).
pub(crate) fn relative_change(
    a: faer::MatRef<'_, f64>,
    b: faer::MatRef<'_, f64>,
    np: usize,
    n: usize,
) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..np {
        let (mut diff, mut scale) = (0.0f64, 0.0f64);
        for c in 0..n {
            for r in i * n..(i + 1) * n {
                let d = (b[(r, c)] - a[(r, c)]).abs();
                if d.is_nan() || d > diff {
                    diff = d;
                }
                scale = scale.max(a[(r, c)].abs());
            }
        }
        let rel = diff / scale.max(1.0);
        if rel.is_nan() || rel > worst {
            worst = rel;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iteration_cap_fits_the_work_limit() {
        // The paper's game at the default 100 000 iterations fits: no cap.
        assert_eq!(stationary_iteration_cap(26, 8, 2, 100_000), None);
        // A two-player n = 50 game does not: capped to the iterations that fit.
        let per = stationary_worst_iteration_flops(50, 8, 2);
        let k = stationary_iteration_cap(50, 8, 2, 100_000).expect("capped");
        assert_eq!(k, (MAX_STATIONARY_FLOPS / per).floor() as usize);
        assert!((1..100_000).contains(&k));
        assert!(k as f64 * per <= MAX_STATIONARY_FLOPS);
        assert!((k + 1) as f64 * per > MAX_STATIONARY_FLOPS);
        // The worst loop is the certificate's for n >> M.
        assert_eq!(per, stationary_certificate_iteration_flops(50, 8, 2));
        // Not one iteration fits: no cap (the solve refuses the game).
        assert_eq!(stationary_iteration_cap(100_000, 8, 2, 100_000), None);
        // A cap never exceeds the requested count.
        assert_eq!(stationary_iteration_cap(50, 8, 2, k), None);
    }
}
