//! Feedback (stagewise, Markov-perfect) Nash equilibria of the same games as the open-loop solver.
//!
//! In the feedback information structure every player observes the state x\[k\] at every stage and
//! plays a law of it; a feedback Nash equilibrium is a set of laws u_i\[k\] = -K_i\[k\] x - k_i\[k\]
//! from which no player gains by deviating at any stage and state (Basar and Olsder, *Dynamic
//! Noncooperative Game Theory*, 2nd ed., SIAM 1999, Ch. 6: the feedback Nash equilibrium of
//! affine-quadratic difference games, derived by dynamic programming). The value functions
//! are V_i\[k\](x) = 1/2 x^T P_i\[k\] x - p_i\[k\]^T x + const_i\[k\], from V_i\[N\](x) =
//! 1/2 (x - r_i\[N\])^T S_i (x - r_i\[N\]), and at every stage k, with Z_i = P_i\[k+1\], z_i = p_i\[k+1\],
//! the first-order conditions of all players together are one linear system for all gains,
//!
//! (R_ii + B_i^T Z_i B_i) \[K_i | k_i\] + B_i^T Z_i sum_{j != i} B_j \[K_j | k_j\]
//!     = \[B_i^T Z_i A | B_i^T (Z_i c - z_i)\],   i = 1..P,
//!
//! (the stage matrix has the open-loop form, with the feedback P_i), and with F = A - sum_j B_j K_j,
//! d = c - sum_j B_j k_j:
//!
//! P_i\[k\] = Q_i + sum_j K_j^T R_ij K_j + F^T Z_i F   (symmetric; stored exactly symmetric),
//! p_i\[k\] = Q_i r_i + F^T (z_i - Z_i d) - sum_j K_j^T R_ij k_j,
//! const_i\[k\] = const_i\[k+1\] + 1/2 r_i^T Q_i r_i + 1/2 sum_j k_j^T R_ij k_j + 1/2 d^T Z_i d - z_i^T d.
//!
//! Unlike the open-loop equilibrium, the cross weights R_ij (i != j) enter P_i and so the gains of
//! every later (earlier in time) stage: player i's cost depends on u_j = -K_j x - k_j, and x is
//! what player i steers. The equilibrium exists (and is unique among affine laws) when every stage
//! matrix is non-singular; it is a Nash equilibrium when in addition every player's own problem is
//! strictly convex (R_ii + B_i^T Z_i B_i positive definite), which [`certify_feedback`] checks.
//!
//! - The finite-horizon recursion is the [`crate::Solver`] with
//!   [`crate::InformationStructure::Feedback`] ([`crate::SolverSettings::feedback`]): the one solver
//!   core, allocation-free after construction, with the same accessors as the open-loop solve
//!   (gains, feedforward, the value functions in [`crate::Solution::value`], the equilibrium for
//!   an x\[0\], the first-stage law for receding-horizon use).
//! - [`stationary_feedback_nash`]: the stationary (infinite-horizon) feedback Nash gains of a
//!   time-invariant game, by Lyapunov iterations (a recursion step, then every player's Stein
//!   equation for its gains) with the coupled Riccati iteration of the same recursion as the
//!   fallback ([`StationaryMethod`]), with the closed loop's spectral radius.
//! - [`certify_feedback`], [`certify_stationary`]: each player's best response (a Riccati recursion on
//!   the others' closed loop) against its equilibrium law.
//!
//! Exact decoupling: a game that splits into independent sub-games is solved one sub-game at a
//! time ([`crate::SolverSettings::decouple`], on by default). The split is
//! [`crate::decouple::feedback_decoupled_blocks`], which also links the inputs that a cross weight
//! R_ij couples (R_ij enters P_i here); the paper's game, whose R_ij are diagonal, splits into the
//! same longitudinal (12 states) and lateral (14 states) blocks as for the open-loop solver.
//! [`crate::Solver::update_feedforward`] recomputes only the affine terms for new references.
//!
//! [`stationary_feedback_nash`] splits a decoupled game the same way. Not done: a stationary
//! feedforward (the stationary gains do not depend on c or r_i).
//!
//! ```
//! use dgame::faer::Mat;
//! use dgame::{Game, InformationStructure, Player, Solver, SolverSettings, stationary_feedback_nash};
//! let a = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
//! let b = Mat::from_fn(2, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
//! let eye = Mat::<f64>::identity(2, 2);
//! let r = |v: f64| Mat::from_fn(1, 1, |_, _| v);
//! let game = Game::builder(20)
//!     .dynamics(a)
//!     .player(Player::new(b.clone()).state_weight(eye.clone()).terminal_weight(eye.clone()).input_weight(r(1.0)))
//!     .player(Player::new(b).state_weight(eye.clone()).terminal_weight(eye).input_weight(r(2.0)))
//!     .build()?;
//! let mut solver = Solver::new(game.clone(), SolverSettings::feedback())?;
//! solver.solve()?;                                        // K_i[k], k_i[k], P_i[k], p_i[k]
//! assert_eq!(solver.solution()?.equilibrium(), InformationStructure::Feedback);
//! let mut u0 = [0.0; 2];
//! solver.first_stage_input(&[1.0, 0.0], &mut u0)?;        // u[0] = -K[0] x0 - k[0]
//! let costs = solver.equilibrium(&[1.0, 0.0])?.costs().to_vec();
//! let v = solver.solution()?.value(0, 0, &[1.0, 0.0])?;   // V_1[0](x0) = Gamma_1
//! assert!((v - costs[0]).abs() < 1e-12 * costs[0]);
//! assert!(solver.certificate(&[1.0, 0.0])?.verified(dgame::DEFAULT_CERTIFICATE_TOLERANCE));
//! let st = stationary_feedback_nash(&game, SolverSettings::feedback())?; // H_i, P_i, spectral radius
//! assert!(st.spectral_radius < 1.0);
//! # Ok::<(), dgame::DgameError>(())
//! ```

mod certificate;
mod stationary;
pub(crate) mod step;

use faer::{MatMut, Par};

use crate::error::SolveError;
use crate::game::Game;
use crate::settings::SolverSettings;
use crate::solution::{Diagnostics, Solution};
use step::{Next, Out, Step};

pub use crate::settings::{MAX_ITERATIONS, StationaryMethod};
pub use certificate::{
    FeedbackCertificate, FeedbackPlayerGap, certify_feedback, certify_stationary,
};
pub use stationary::{
    MAX_LYAPUNOV_STEPS, MAX_STATIONARY_FLOPS, StationaryFeedback, lyapunov_step_flops,
    stationary_certificate_iteration_flops, stationary_feedback_nash, stationary_iteration_cap,
    stationary_iteration_flops, stationary_worst_iteration_flops,
};

/// The dense backward recursion of `g` into `s` (the whole game, or one sub-game of a decoupled
/// one). Allocation-free. Fails with [`SolveError::SingularStage`] at the first (largest) failing
/// stage and with [`SolveError::NonFiniteSolution`] on overflow.
pub(crate) fn backward(
    g: &Game,
    step: &mut Step,
    s: &mut Solution,
    settings: &SolverSettings,
) -> Result<(), SolveError> {
    let (np, nh) = (g.players(), g.horizon());
    let affine = g.is_affine();
    let par = settings.par;
    let tol = settings.stage_tolerances();
    step::terminal(
        g,
        s.p[nh].as_mut(),
        s.lin[nh].as_mut(),
        &mut s.consts[nh * np..],
        par,
    );
    let mut diag = Diagnostics::none();
    for k in (0..nh).rev() {
        let (p_lo, p_hi) = s.p.split_at_mut(k + 1);
        let (l_lo, l_hi) = s.lin.split_at_mut(k + 1);
        let (c_lo, c_hi) = s.consts.split_at_mut((k + 1) * np);
        let next = Next {
            p: p_hi[0].as_ref(),
            lin: l_hi[0].as_ref(),
            consts: &c_hi[..np],
        };
        let out = Out {
            kinv: s.kinv[k].as_mut(),
            gains: s.gains[k].as_mut(),
            phi: s.phi[k].as_mut(),
            p: p_lo[k].as_mut(),
            lin: l_lo[k].as_mut(),
            consts: &mut c_lo[k * np..],
        };
        let (cond, norms) = step
            .run(g, k, affine, next, out, tol, par)
            .map_err(|e| step::stage_error(e, k))?;
        s.conditioning[k] = cond;
        s.norms[k] = norms;
        diag.record(k, cond);
    }
    if !s.p[0].as_ref().is_all_finite() {
        return Err(SolveError::NonFiniteSolution {
            quantity: "cost-to-go P_i",
            stage: 0,
        });
    }
    if !s.lin[0].as_ref().is_all_finite() || !s.consts[..np].iter().all(|c| c.is_finite()) {
        return Err(SolveError::NonFiniteSolution {
            quantity: "value offsets p_i",
            stage: 0,
        });
    }
    s.diagnostics = diag;
    Ok(())
}

/// The affine part of the feedback recursion alone (see [`crate::Solver::update_feedforward`]),
/// reusing M\[k\]^{-1}, [K | .], [F | .] and P_i\[k\] already in `s`. `vx` is n x 3, `vu` is
/// M x 3. Allocation-free.
pub(crate) fn feedforward(
    g: &Game,
    s: &mut Solution,
    mut vx: MatMut<'_, f64>,
    mut vu: MatMut<'_, f64>,
    par: Par,
) -> Result<(), SolveError> {
    use faer::Accum;
    use faer::linalg::matmul::matmul;
    use faer::reborrow::{Reborrow, ReborrowMut};
    let (n, np, nh) = (g.state_dim(), g.players(), g.horizon());
    let (off, dims) = (g.input_offsets(), g.input_dims());
    step::terminal(
        g,
        s.p[nh].as_mut(),
        s.lin[nh].as_mut(),
        &mut s.consts[nh * np..],
        par,
    );
    for k in (0..nh).rev() {
        let (l_lo, l_hi) = s.lin.split_at_mut(k + 1);
        let (c_lo, c_hi) = s.consts.split_at_mut((k + 1) * np);
        let (zl_next, c_next) = (l_hi[0].as_ref(), &c_hi[..np]);
        let (lin_k, c_k) = (&mut l_lo[k], &mut c_lo[k * np..(k + 1) * np]);
        let z_next = s.p[k + 1].as_ref();
        let (mut f, rest) = vu.rb_mut().split_at_col_mut(1);
        let (mut kf, mut rk) = rest.split_at_col_mut(1);
        // f_i = B_i^T (Z_i c - z_i).
        for i in 0..np {
            let mut w = vx.rb_mut().col_mut(0);
            for (wr, zr) in w.rb_mut().iter_mut().zip(zl_next.col(i).iter()) {
                *wr = -zr;
            }
            if let Some(c) = g.c(k) {
                matmul(
                    w.rb_mut().as_mat_mut(),
                    Accum::Add,
                    z_next.subrows(i * n, n),
                    c.as_mat(),
                    1.0,
                    par,
                );
            }
            matmul(
                f.rb_mut().subrows_mut(off[i], dims[i]),
                Accum::Replace,
                g.b_transpose(k).subrows(off[i], dims[i]),
                w.as_mat(),
                1.0,
                par,
            );
        }
        // k = M^{-1} f.
        matmul(
            kf.rb_mut(),
            Accum::Replace,
            s.kinv[k].as_ref(),
            f.rb(),
            1.0,
            par,
        );
        if !kf.rb().is_all_finite() {
            return Err(SolveError::NonFiniteSolution {
                quantity: "feedback gains [K | k]",
                stage: k,
            });
        }
        s.gains[k].as_mut().col_mut(n).copy_from(kf.rb().col(0));
        // d = c - B k.
        let phi = &mut s.phi[k];
        {
            let mut d = phi.as_mut().col_mut(n);
            match g.c(k) {
                Some(c) => d.copy_from(c),
                None => d.fill(0.0),
            }
            matmul(d.as_mat_mut(), Accum::Add, g.b(k), kf.rb(), -1.0, par);
        }
        let phi = phi.as_ref();
        let d = phi.col(n);
        let kk = s.gains[k].as_ref().subcols(0, n);
        for i in 0..np {
            // rk = R_i k (block j: R_ij k_j; zero for an absent R_ij).
            for j in 0..np {
                let mut blk = rk.rb_mut().subrows_mut(off[j], dims[j]);
                match g.r(i, j, k) {
                    Some(rij) => matmul(
                        blk.rb_mut(),
                        Accum::Replace,
                        rij,
                        kf.rb().subrows(off[j], dims[j]),
                        1.0,
                        par,
                    ),
                    None => blk.fill(0.0),
                }
            }
            let (mut y, mut qr) = vx.rb_mut().split_at_col_mut(1);
            let mut y = y.rb_mut().col_mut(0);
            // y = Z_i d - z_i; const terms 1/2 d^T Z_i d - z_i^T d = 1/2 d^T (y - z_i).
            matmul(
                y.rb_mut().as_mat_mut(),
                Accum::Replace,
                z_next.subrows(i * n, n),
                d.as_mat(),
                1.0,
                par,
            );
            let zi = zl_next.col(i);
            let mut cst = 0.0;
            for r in 0..n {
                y[r] -= zi[r];
                cst += 0.5 * d[r] * (y[r] - zi[r]);
            }
            for r in 0..kf.nrows() {
                cst += 0.5 * kf[(r, 0)] * rk[(r, 0)];
            }
            // p_i = Q_i r_i - F^T y - K^T R_i k.
            let mut lin = lin_k.as_mut().col_mut(i);
            matmul(
                lin.rb_mut().as_mat_mut(),
                Accum::Replace,
                phi.subcols(0, n).transpose(),
                y.rb().as_mat(),
                -1.0,
                par,
            );
            matmul(
                lin.rb_mut().as_mat_mut(),
                Accum::Add,
                kk.transpose(),
                rk.rb(),
                -1.0,
                par,
            );
            if g.has_reference(i) {
                let rr = g.reference(i).col(k);
                let mut qr = qr.rb_mut().col_mut(0);
                matmul(
                    qr.rb_mut().as_mat_mut(),
                    Accum::Replace,
                    g.q(i, k),
                    rr.as_mat(),
                    1.0,
                    par,
                );
                for r in 0..n {
                    lin[r] += qr[r];
                    cst += 0.5 * rr[r] * qr[r];
                }
            }
            c_k[i] = c_next[i] + cst;
        }
    }
    if !s.lin[0].as_ref().is_all_finite() || !s.consts[..np].iter().all(|c| c.is_finite()) {
        return Err(SolveError::NonFiniteSolution {
            quantity: "value offsets p_i",
            stage: 0,
        });
    }
    Ok(())
}
