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
/// overflowed: an unstabilizable game); [`DgameError::UnstableClosedLoop`] when the fixed point's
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
