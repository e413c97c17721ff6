//! Nash certificate: how far an equilibrium is from every player's best response.
//!
//! For player i, the other players' open-loop equilibrium inputs u_j\[k\] (j != i) are held fixed and
//! enter the dynamics as a known drift, x\[k+1\] = A x\[k\] + B_i u_i\[k\] + e_i\[k\] with
//! e_i\[k\] = c\[k\] + sum_{j != i} B_j u_j\[k\]. Player i's best response then solves a standard
//! finite-horizon LQ tracking problem, solved here by the symmetric Riccati recursion
//! (independent of the game recursion):
//!
//! V\[N\] = S_i, v\[N\] = -S_i r_i\[N\];  G = R_ii + B_i^T V' B_i (must be positive definite),
//! K = G^{-1} B_i^T V' A, g = G^{-1} B_i^T (V' e + v'),
//! V = Q_i + A^T V' A - A^T V' B_i K,  v = A^T (V' (e - B_i g) + v') - Q_i r_i,
//! u_i\[k\] = -K\[k\] x\[k\] - g\[k\].
//!
//! At an open-loop Nash equilibrium the best response equals the equilibrium input and improves
//! the player's cost by nothing. This check allocates (it is a diagnostic, not a hot path).

use faer::linalg::solvers::Solve;
use faer::{Col, Mat, Side};

pub use crate::cost::cost;
use crate::equilibrium::Equilibrium;
use crate::error::{BuildError, SolveError};
use crate::game::Game;

/// One player's distance to its best response.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlayerGap {
    /// The player (0-based).
    pub player: usize,
    /// max over k and components of |u_i^BR\[k\] - u_i\[k\]|.
    pub input_gap: f64,
    /// `input_gap / max(1, max |u_i[k]|)`.
    pub input_gap_rel: f64,
    /// Gamma_i at the equilibrium.
    pub cost_equilibrium: f64,
    /// Gamma_i when player i plays its best response (others fixed).
    pub cost_best_response: f64,
    /// Gamma_i(equilibrium) - Gamma_i(best response) (>= 0 up to rounding).
    pub cost_improvement: f64,
    /// `cost_improvement / max(1, |Gamma_i|)`.
    pub cost_improvement_rel: f64,
}

/// Per-player gaps of an equilibrium.
///
/// ```
/// # use dgame::{Game, Player, Solver, SolverSettings};
/// # use faer::Mat;
/// # let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
/// # let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
/// # let eye = Mat::<f64>::identity(2, 2);
/// # let one = Mat::<f64>::identity(1, 1);
/// # let player = || Player::new(b.clone()).state_weight(eye.clone())
/// #     .terminal_weight(eye.clone()).input_weight(one.clone());
/// # let game = Game::builder(20).dynamics(a).player(player()).player(player()).build()?;
/// let mut solver = Solver::new(game, SolverSettings::default())?;
/// solver.solve()?;
/// // Each player's best response to the others' equilibrium inputs is its equilibrium input.
/// let cert = solver.certificate(&[1.0, 0.0])?;
/// assert!(cert.max_gap_rel() < 1e-9); // either equilibrium's one number
/// assert!(cert.verified(dgame::DEFAULT_CERTIFICATE_TOLERANCE));
/// let cert = cert.open_loop().expect("an open-loop solver");
/// assert!(cert.max_input_gap_rel() < 1e-9);
/// assert!(cert.max_cost_improvement_rel() < 1e-9);
/// # Ok::<(), dgame::DgameError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NashCertificate {
    /// One entry per player.
    pub players: Vec<PlayerGap>,
}

impl NashCertificate {
    /// Largest relative input gap over the players.
    pub fn max_input_gap_rel(&self) -> f64 {
        self.players
            .iter()
            .map(|p| p.input_gap_rel)
            .fold(0.0, max_nan)
    }
    /// Largest relative cost improvement (absolute value) over the players.
    pub fn max_cost_improvement_rel(&self) -> f64 {
        self.players
            .iter()
            .map(|p| p.cost_improvement_rel.abs())
            .fold(0.0, max_nan)
    }
    /// The one number to test: the larger of [`Self::max_input_gap_rel`] and
    /// [`Self::max_cost_improvement_rel`].
    pub fn max_gap_rel(&self) -> f64 {
        max_nan(self.max_input_gap_rel(), self.max_cost_improvement_rel())
    }
    /// Whether [`Self::max_gap_rel`] is at most `tolerance` (e.g.
    /// [`DEFAULT_CERTIFICATE_TOLERANCE`]).
    pub fn verified(&self, tolerance: f64) -> bool {
        self.max_gap_rel() <= tolerance
    }
}

/// max(a, b), NaN if either is NaN (`f64::max` drops a NaN, which would let a NaN gap pass a
/// tolerance).
pub(crate) fn max_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The tolerance on a certificate's largest relative gap ([`Certificate::max_gap_rel`]) below
/// which an equilibrium counts as verified: solve-game's default `--certificate-tol`. Round-off
/// gaps are about 1e-15 for well-conditioned games and 4e-12 for the stationary iteration of
/// docs/examples/two_player_game.json, so 1e-8 leaves four orders of magnitude.
pub const DEFAULT_CERTIFICATE_TOLERANCE: f64 = 1e-8;

/// Certificate of `eq` (an equilibrium of `game`, from [`crate::Solver::equilibrium`]).
///
/// Fails with [`SolveError::NotConvex`] if a player's own problem is not strictly convex (then
/// the first-order conditions the recursion solves need not describe a minimum), and with
/// [`SolveError::NonFiniteCertificate`] if a best response overflows f64.
pub fn certify(game: &Game, eq: &Equilibrium) -> Result<NashCertificate, SolveError> {
    let (n, np, nh) = (game.state_dim(), game.players(), game.horizon());
    let x_eq = eq.states();
    let u_eq = eq.inputs();
    let mut players = Vec::with_capacity(np);
    for i in 0..np {
        let (off, mi) = (game.input_offsets()[i], game.input_dims()[i]);
        // Known drift from the others' equilibrium inputs.
        let e: Vec<Col<f64>> = (0..nh)
            .map(|k| {
                let mut ek = Col::<f64>::zeros(n);
                if let Some(c) = game.c(k) {
                    ek.copy_from(c);
                }
                for j in (0..np).filter(|&j| j != i) {
                    let (oj, mj) = (game.input_offsets()[j], game.input_dims()[j]);
                    ek += game.b_i(j, k) * u_eq.col(k).subrows(oj, mj);
                }
                ek
            })
            .collect();
        let mut v = game.s(i).to_owned();
        let mut vv: Col<f64> = -(game.s(i) * game.reference(i).col(nh));
        let mut gains: Vec<(Mat<f64>, Col<f64>)> = Vec::with_capacity(nh);
        for k in (0..nh).rev() {
            let (a, bi) = (game.a(k), game.b_i(i, k));
            let rii = game
                .r(i, i, k)
                .ok_or(BuildError::MissingOwnWeight { player: i })?;
            let g = rii + bi.transpose() * &v * bi;
            let llt = g.llt(Side::Lower).map_err(|_| SolveError::NotConvex {
                player: i,
                stage: k,
            })?;
            let kk = llt.solve(bi.transpose() * &v * a);
            let gg = llt.solve(bi.transpose() * (&v * &e[k] + &vv));
            let v_new = game.q(i, k) + a.transpose() * &v * a - a.transpose() * &v * bi * &kk;
            let vv_new = a.transpose() * (&v * (&e[k] - bi * &gg) + &vv)
                - game.q(i, k) * game.reference(i).col(k);
            v = v_new;
            vv = vv_new;
            gains.push((kk, gg));
        }
        gains.reverse();
        // Forward pass with player i's best response.
        let mut x = Mat::<f64>::zeros(n, nh + 1);
        let mut u = u_eq.to_owned();
        x.col_mut(0).copy_from(x_eq.col(0));
        let mut input_gap = 0.0f64;
        for k in 0..nh {
            let (kk, gg) = &gains[k];
            let ui: Col<f64> = -(kk * x.col(k) + gg);
            for r in 0..mi {
                input_gap = input_gap.max((ui[r] - u_eq[(off + r, k)]).abs());
                u[(off + r, k)] = ui[r];
            }
            let xn = game.a(k) * x.col(k) + game.b_i(i, k) * &ui + &e[k];
            x.col_mut(k + 1).copy_from(&xn);
        }
        let scale_u = eq.input(i).norm_max().max(1.0);
        let cost_equilibrium = eq.costs()[i];
        let cost_best_response = cost(game, i, x.as_ref(), u.as_ref());
        let cost_improvement = cost_equilibrium - cost_best_response;
        // f64::max skips NaN, so the best response's inputs and states are checked themselves.
        let finite = input_gap.is_finite()
            && cost_best_response.is_finite()
            && cost_improvement.is_finite()
            && u.as_ref().is_all_finite()
            && x.as_ref().is_all_finite();
        if !finite {
            return Err(SolveError::NonFiniteCertificate {
                player: i,
                input_gap,
                cost_best_response,
            });
        }
        players.push(PlayerGap {
            player: i,
            input_gap,
            input_gap_rel: input_gap / scale_u,
            cost_equilibrium,
            cost_best_response,
            cost_improvement,
            cost_improvement_rel: cost_improvement / cost_equilibrium.abs().max(1.0),
        });
    }
    Ok(NashCertificate { players })
}

/// The certificate of either equilibrium, as [`crate::Solver::certificate`] returns it: the
/// open-loop best responses along the equilibrium from x\[0\] ([`NashCertificate`]), or the
/// feedback best-response laws at every stage and state ([`crate::FeedbackCertificate`]).
///
/// `#[non_exhaustive]`: the constrained equilibrium will add its kind.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Certificate {
    /// Of an open-loop solution.
    OpenLoop(NashCertificate),
    /// Of a feedback solution.
    Feedback(crate::FeedbackCertificate),
}

impl Certificate {
    /// The equilibrium certified.
    pub fn equilibrium(&self) -> crate::InformationStructure {
        match self {
            Certificate::OpenLoop(_) => crate::InformationStructure::OpenLoop,
            Certificate::Feedback(_) => crate::InformationStructure::Feedback,
        }
    }
    /// The largest relative gap over the players, the one number a caller tests against a
    /// tolerance: open-loop, the larger of [`NashCertificate::max_input_gap_rel`] and
    /// [`NashCertificate::max_cost_improvement_rel`]; feedback,
    /// [`crate::FeedbackCertificate::max_gap_rel`] (gains and feedforward terms).
    pub fn max_gap_rel(&self) -> f64 {
        match self {
            Certificate::OpenLoop(c) => c.max_gap_rel(),
            Certificate::Feedback(c) => c.max_gap_rel(),
        }
    }
    /// Whether [`Self::max_gap_rel`] is at most `tolerance` ([`DEFAULT_CERTIFICATE_TOLERANCE`] is
    /// solve-game's default); a NaN gap is not verified.
    pub fn verified(&self, tolerance: f64) -> bool {
        self.max_gap_rel() <= tolerance
    }
    /// The open-loop certificate, `None` for feedback.
    pub fn open_loop(&self) -> Option<&NashCertificate> {
        match self {
            Certificate::OpenLoop(c) => Some(c),
            Certificate::Feedback(_) => None,
        }
    }
    /// The open-loop certificate by value, `None` for feedback.
    pub fn into_open_loop(self) -> Option<NashCertificate> {
        match self {
            Certificate::OpenLoop(c) => Some(c),
            Certificate::Feedback(_) => None,
        }
    }
    /// The feedback certificate by value, `None` for open-loop.
    pub fn into_feedback(self) -> Option<crate::FeedbackCertificate> {
        match self {
            Certificate::Feedback(c) => Some(c),
            Certificate::OpenLoop(_) => None,
        }
    }
    /// The feedback certificate, `None` for open-loop.
    pub fn feedback(&self) -> Option<&crate::FeedbackCertificate> {
        match self {
            Certificate::Feedback(c) => Some(c),
            Certificate::OpenLoop(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gap(input_gap_rel: f64, cost_improvement_rel: f64) -> PlayerGap {
        PlayerGap {
            player: 0,
            input_gap: input_gap_rel,
            input_gap_rel,
            cost_equilibrium: 1.0,
            cost_best_response: 1.0,
            cost_improvement: cost_improvement_rel,
            cost_improvement_rel,
        }
    }

    /// The verdict is `max_gap_rel <= tolerance` over both gaps of every player, and a NaN gap
    /// (which `f64::max` would drop) is never verified.
    #[test]
    fn verified_tests_the_largest_gap_and_refuses_nan() {
        let c = Certificate::OpenLoop(NashCertificate {
            players: vec![gap(1e-12, -3e-9), gap(2e-10, 0.0)],
        });
        assert_eq!(c.max_gap_rel(), 3e-9);
        assert!(c.verified(DEFAULT_CERTIFICATE_TOLERANCE) && c.verified(3e-9));
        assert!(!c.verified(2.9e-9));
        for bad in [
            vec![gap(f64::NAN, 0.0)],
            vec![gap(0.0, 0.0), gap(0.0, f64::NAN)],
        ] {
            let c = NashCertificate { players: bad };
            assert!(c.max_gap_rel().is_nan());
            assert!(!c.verified(f64::INFINITY));
        }
    }
}
