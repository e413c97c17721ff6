//! Feedback Nash certificate: every player's best response to the others' feedback laws.
//!
//! With the other players' laws u_j = -K_j\[k\] x - k_j\[k\] (j != i) fixed, player i faces a standard
//! LQ problem on their closed loop,
//!
//! x\[k+1\] = Ã x + B_i u_i + ẽ,  Ã = A - sum_{j != i} B_j K_j,  ẽ = c - sum_{j != i} B_j k_j,
//!
//! with stage cost 1/2 x^T Q~ x + q~^T x + 1/2 u_i^T R_ii u_i (+ const), where
//! Q~ = Q_i + sum_{j != i} K_j^T R_ij K_j and q~ = -Q_i r_i + sum_{j != i} K_j^T R_ij k_j (the
//! others' inputs are state feedback, so their R_ij terms are state costs). Its solution is the
//! symmetric Riccati recursion (independent of the game recursion, faer's high-level Cholesky):
//!
//! V\[N\] = S_i, v\[N\] = -S_i r_i\[N\];  G = R_ii + B_i^T V' B_i (must be positive definite),
//! L = G^{-1} B_i^T V' Ã, l = G^{-1} B_i^T (V' ẽ + v'),
//! V = Q~ + Ã^T V' Ã - Ã^T V' B_i L,  v = q~ + Ã^T (V' (ẽ - B_i l) + v'),
//!
//! and at a feedback Nash equilibrium L\[k\] = K_i\[k\], l\[k\] = k_i\[k\] and V\[k\] = P_i\[k\] at every
//! stage (not only along one trajectory, unlike the open-loop certificate). For the stationary
//! equilibrium the same recursion is iterated to its fixed point (the algebraic Riccati equation).
//! These checks allocate (diagnostics, not hot paths).

use faer::linalg::solvers::Solve;
use faer::{Col, Mat, MatRef, Side};

use super::stationary::max_abs;
use super::stationary::{
    StationaryFeedback, check_work, relative_change, stationary_certificate_iteration_flops,
};
use crate::error::{BuildError, SolveError};
use crate::game::Game;
use crate::settings::SolverSettings;
use crate::solution::Solution;

/// One player's distance from its best response.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FeedbackPlayerGap {
    /// The player (0-based).
    pub player: usize,
    /// max over stages and entries of |L\[k\] - K_i\[k\]|.
    pub gain_gap: f64,
    /// `gain_gap / max(1, max |K_i[k]|)`.
    pub gain_gap_rel: f64,
    /// max over stages and entries of |l\[k\] - k_i\[k\]| (0 for the stationary certificate).
    pub feedforward_gap: f64,
    /// `feedforward_gap / max(1, max |k_i[k]|)`.
    pub feedforward_gap_rel: f64,
    /// max over stages of ||V\[k\] - P_i\[k\]||_max / max(1, ||P_i\[k\]||_max).
    pub value_gap_rel: f64,
}

/// Per-player gaps of a feedback equilibrium.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FeedbackCertificate {
    /// One entry per player.
    pub players: Vec<FeedbackPlayerGap>,
}

impl FeedbackCertificate {
    /// Largest relative gain gap over the players.
    pub fn max_gain_gap_rel(&self) -> f64 {
        self.players
            .iter()
            .map(|p| p.gain_gap_rel)
            .fold(0.0, crate::certificate::max_nan)
    }
    /// Largest relative feedforward gap over the players.
    pub fn max_feedforward_gap_rel(&self) -> f64 {
        self.players
            .iter()
            .map(|p| p.feedforward_gap_rel)
            .fold(0.0, crate::certificate::max_nan)
    }
    /// The larger of [`Self::max_gain_gap_rel`] and [`Self::max_feedforward_gap_rel`].
    pub fn max_gap_rel(&self) -> f64 {
        crate::certificate::max_nan(self.max_gain_gap_rel(), self.max_feedforward_gap_rel())
    }
    /// Whether [`Self::max_gap_rel`] is at most `tolerance` (e.g.
    /// [`crate::DEFAULT_CERTIFICATE_TOLERANCE`]).
    pub fn verified(&self, tolerance: f64) -> bool {
        self.max_gap_rel() <= tolerance
    }
    /// Largest relative value-matrix gap over the players.
    pub fn max_value_gap_rel(&self) -> f64 {
        self.players
            .iter()
            .map(|p| p.value_gap_rel)
            .fold(0.0, crate::certificate::max_nan)
    }
}

fn sym(m: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |r, c| 0.5 * (m[(r, c)] + m[(c, r)]))
}

/// Player i's closed loop of the others at stage k: (Ã, ẽ, Q~, q~) given the others' [K_j | k_j].
fn others_loop(
    game: &Game,
    i: usize,
    k: usize,
    gains: MatRef<'_, f64>,
) -> (Mat<f64>, Col<f64>, Mat<f64>, Col<f64>) {
    let n = game.state_dim();
    let mut at = game.a(k).to_owned();
    let mut et = Col::<f64>::zeros(n);
    if let Some(c) = game.c(k) {
        et.copy_from(c);
    }
    let mut qt = game.q(i, k).to_owned();
    let mut qlin: Col<f64> = -(game.q(i, k) * game.reference(i).col(k));
    for j in (0..game.players()).filter(|&j| j != i) {
        let (off, mj) = (game.input_offsets()[j], game.input_dims()[j]);
        let kj = gains.submatrix(off, 0, mj, n);
        let fj = gains.col(n).subrows(off, mj);
        at -= game.b_i(j, k) * kj;
        et -= game.b_i(j, k) * fj;
        if let Some(rij) = game.r(i, j, k) {
            qt += kj.transpose() * rij * kj;
            qlin += kj.transpose() * (rij * fj);
        }
    }
    (at, et, qt, qlin)
}

/// (V, v, L, l) of one Riccati step.
type RiccatiStep = (Mat<f64>, Col<f64>, Mat<f64>, Col<f64>);

/// One step of player i's Riccati recursion: (V, v, L, l) from (V', v').
fn riccati_step(
    game: &Game,
    i: usize,
    k: usize,
    gains: MatRef<'_, f64>,
    v: &Mat<f64>,
    vv: &Col<f64>,
) -> Result<RiccatiStep, SolveError> {
    let (at, et, qt, qlin) = others_loop(game, i, k, gains);
    let bi = game.b_i(i, k);
    let rii = game
        .r(i, i, k)
        .ok_or(BuildError::MissingOwnWeight { player: i })?;
    let g = rii + bi.transpose() * v * bi;
    let llt = sym(&g)
        .llt(Side::Lower)
        .map_err(|_| SolveError::NotConvex {
            player: i,
            stage: k,
        })?;
    let l = llt.solve(bi.transpose() * v * &at);
    let lf = llt.solve(bi.transpose() * (v * &et + vv));
    let v_new = sym(&(&qt + at.transpose() * v * &at - at.transpose() * v * bi * &l));
    let vv_new = &qlin + at.transpose() * (v * (&et - bi * &lf) + vv);
    Ok((v_new, vv_new, l, lf))
}

/// Certificate of a finite-horizon feedback solution of `game` (from [`crate::Solver`], feedback).
///
/// # Errors
/// [`SolveError::NotConvex`] when a player's own problem is not strictly convex at a stage (then
/// the laws solve the first-order conditions but are no Nash equilibrium);
/// [`SolveError::NonFiniteFeedbackCertificate`] on overflow;
/// [`SolveError::WrongEquilibrium`] for an open-loop solution.
pub fn certify_feedback(game: &Game, sol: &Solution) -> Result<FeedbackCertificate, SolveError> {
    if sol.equilibrium() != crate::InformationStructure::Feedback {
        return Err(SolveError::WrongEquilibrium {
            what: "feedback certificates",
            needs: crate::InformationStructure::Feedback,
            found: sol.equilibrium(),
        });
    }
    let (np, nh) = (game.players(), game.horizon());
    let mut players = Vec::with_capacity(np);
    for i in 0..np {
        let mut v = game.s(i).to_owned();
        let mut vv: Col<f64> = -(game.s(i) * game.reference(i).col(nh));
        let (mut gain_gap, mut ff_gap, mut value_gap) = (0.0f64, 0.0f64, 0.0f64);
        let (mut k_scale, mut f_scale) = (0.0f64, 0.0f64);
        for k in (0..nh).rev() {
            let (v_new, vv_new, l, lf) = riccati_step(game, i, k, sol.gains[k].as_ref(), &v, &vv)?;
            let ki = sol.gain(i, k);
            let fi = sol.feedforward(i, k);
            gain_gap = gain_gap.max(max_abs((&l - ki).as_ref()));
            ff_gap = ff_gap.max(max_abs((&lf - fi).as_mat()));
            k_scale = k_scale.max(max_abs(ki));
            f_scale = f_scale.max(max_abs(fi.as_mat()));
            let pk = sol.cost_to_go(i, k);
            value_gap = value_gap.max(max_abs((&v_new - pk).as_ref()) / max_abs(pk).max(1.0));
            v = v_new;
            vv = vv_new;
        }
        if !(gain_gap.is_finite() && ff_gap.is_finite() && value_gap.is_finite()) {
            return Err(SolveError::NonFiniteFeedbackCertificate { player: i });
        }
        players.push(FeedbackPlayerGap {
            player: i,
            gain_gap,
            gain_gap_rel: gain_gap / k_scale.max(1.0),
            feedforward_gap: ff_gap,
            feedforward_gap_rel: ff_gap / f_scale.max(1.0),
            value_gap_rel: value_gap,
        });
    }
    Ok(FeedbackCertificate { players })
}

/// Certificate of a stationary feedback equilibrium of the time-invariant `game`: each player's
/// algebraic Riccati equation on the others' closed loop, iterated from S_i to
/// `settings.stationary.tolerance` (at most `settings.stationary.max_iterations` steps), against H_i and P_i.
///
/// # Errors
/// [`SolveError::NotTimeInvariant`], [`SolveError::NotConvex`] (stage = the iteration),
/// [`SolveError::NotConverged`], [`SolveError::NonFiniteFeedbackCertificate`],
/// [`BuildError::PlayerCount`] / [`BuildError::Shape`] when `stationary` does not fit the game;
/// [`SolveError::TooMuchWork`], before the first step, when `settings.stationary.max_iterations` steps of
/// every player would take more than [`super::MAX_STATIONARY_FLOPS`].
pub fn certify_stationary(
    game: &Game,
    stationary: &StationaryFeedback,
    settings: SolverSettings,
) -> Result<FeedbackCertificate, SolveError> {
    settings.validate()?;
    if !game.is_time_invariant() {
        return Err(SolveError::NotTimeInvariant);
    }
    let (n, np, mt) = (game.state_dim(), game.players(), game.total_inputs());
    check_work(
        "stationary feedback certificate",
        game,
        settings.stationary.max_iterations,
        stationary_certificate_iteration_flops(n, mt, np),
    )?;
    if stationary.gains.len() != np {
        return Err(BuildError::PlayerCount {
            what: "H",
            expected: np,
            found: stationary.gains.len(),
        }
        .into());
    }
    // [H | 0] stacked, in the layout of the finite-horizon gains (no feedforward).
    let mut gains = Mat::<f64>::zeros(mt, n + 1);
    for (i, h) in stationary.gains.iter().enumerate() {
        let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
        if h.nrows() != mi || h.ncols() != n {
            return Err(BuildError::Shape {
                matrix: crate::error::MatrixName::new(crate::error::MatrixKind::U).player(i),
                expected_rows: mi,
                expected_cols: n,
                rows: h.nrows(),
                cols: h.ncols(),
            }
            .into());
        }
        gains.as_mut().submatrix_mut(off, 0, mi, n).copy_from(h);
    }
    // Without drift and references: the stationary gains ignore the affine terms.
    let plain = strip_affine(game)?;
    let mut players = Vec::with_capacity(np);
    for i in 0..np {
        let mut v = plain.s(i).to_owned();
        let vv = Col::<f64>::zeros(n);
        let mut it = 0;
        let (l, v_fix) = loop {
            let (v_new, _, l, _) =
                riccati_step(&plain, i, 0, gains.as_ref(), &v, &vv).map_err(|e| match e {
                    SolveError::NotConvex { player, .. } => {
                        SolveError::NotConvex { player, stage: it }
                    }
                    e => e,
                })?;
            it += 1;
            let change = relative_change(v.as_ref(), v_new.as_ref(), 1, n);
            if !change.is_finite() {
                return Err(SolveError::NonFiniteFeedbackCertificate { player: i });
            }
            if change <= settings.stationary.tolerance {
                break (l, v);
            }
            if it >= settings.stationary.max_iterations {
                return Err(SolveError::NotConverged {
                    iterations: it,
                    residual: change,
                    tolerance: settings.stationary.tolerance,
                });
            }
            v = v_new;
        };
        let hi = stationary.gains[i].as_ref();
        let gain_gap = max_abs((&l - hi).as_ref());
        let value_gap = stationary.cost_to_go.get(i).map_or(f64::INFINITY, |p| {
            max_abs((&v_fix - p).as_ref()) / max_abs(p.as_ref()).max(1.0)
        });
        players.push(FeedbackPlayerGap {
            player: i,
            gain_gap,
            gain_gap_rel: gain_gap / max_abs(hi).max(1.0),
            feedforward_gap: 0.0,
            feedforward_gap_rel: 0.0,
            value_gap_rel: value_gap,
        });
    }
    Ok(FeedbackCertificate { players })
}

/// The game without drift and references (same A, B_i, Q_i, S_i, R_ij).
fn strip_affine(game: &Game) -> Result<Game, BuildError> {
    let mut spec = game.to_spec();
    spec.c = None;
    spec.references = Vec::new();
    Game::new(spec)
}
