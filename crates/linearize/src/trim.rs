//! Trim (equilibrium) of the model for a formation angle alpha_F and a cable elevation beta.
//!
//! Fixed by the conventions ("Equilibrium (trim)"): `alpha_1 = alpha_2 = 0`, `beta_1 = beta_2 = beta`,
//! `phi_i = 0`, `psi_i = alpha_F`, all rates 0, moments 0, no disturbance, Drone 1 at the origin.
//! Free: `z = [theta_1, theta_2, Fz_1, Fz_2]`, solved from `ddq(x_eq(z), u_eq(z), 0) = 0` (13 equations,
//! 4 unknowns, consistent) by Gauss-Newton with the exact Jacobian `d ddq / dz` (num-dual forward
//! mode through [`Model::accelerations`]) and a backtracking line search.
//!
//! Closed form (for checking, not used by the solver): the payload's force balance gives equal cable
//! tensions `T = m_P g / (2 sin beta)`; Drone i's thrust balances its weight and the cable pull,
//! `Fz_i R_i e_z = m_Qi g e_z + T rho_i`, so
//! `tan theta_1 = (m_P / (2 tan beta)) / (m_Q1 + m_P / 2)`, `tan theta_2 = -(m_P / (2 tan beta)) / (m_Q2 + m_P / 2)`,
//! `Fz_i = g sqrt((m_Qi + m_P/2)^2 + (m_P / (2 tan beta))^2)`. Table 1: theta_1 = -theta_2 = 8.746162 deg,
//! Fz_1 = Fz_2 = 6.451520 N.

use nalgebra::DVector;
use num_dual::Dual64;
use rollnash_model::index::{
    ALPHA1, ALPHA2, BETA1, BETA2, FZ1, FZ2, PHI1, PHI2, PSI1, PSI2, THETA1, THETA2, X1, Y1, Z1, pos,
};
use rollnash_model::{Model, ModelError, NQ, NU, NW, NX, join_state};
use serde::{Deserialize, Serialize};

/// What to trim about: the formation angle and the cable elevation (radians).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrimSpec {
    /// Formation angle alpha_F (rad).
    pub alpha_f: f64,
    /// Cable elevation beta (rad), in (0, pi/2).
    pub beta: f64,
}

impl Default for TrimSpec {
    /// alpha_F = 0, beta = 45 deg (the paper's design point).
    fn default() -> Self {
        Self {
            alpha_f: 0.0,
            beta: 45f64.to_radians(),
        }
    }
}

/// Settings of the trim solver.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrimSettings {
    /// Maximum Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Largest accepted `max_i |f_i(x_eq, u_eq, 0)|` (m/s^2 and rad/s^2).
    pub residual_tolerance: f64,
}

impl Default for TrimSettings {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            residual_tolerance: 1e-12,
        }
    }
}

/// An equilibrium: state, input, and the angles it was computed for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trim {
    /// x_eq (26, state order of `rollnash_model::index::STATE_NAMES`).
    pub x: [f64; NX],
    /// u_eq (8): `[Fz1, 0, 0, 0, Fz2, 0, 0, 0]`.
    pub u: [f64; NU],
    /// Formation angle alpha_F (rad) of the model it belongs to.
    pub alpha_f: f64,
    /// Cable elevation beta (rad).
    pub beta: f64,
    /// `max_i |f_i(x_eq, u_eq, 0)|` at the solution.
    pub residual: f64,
    /// Gauss-Newton iterations taken.
    pub iterations: usize,
}

impl Trim {
    /// theta_1 (rad).
    pub fn theta1(&self) -> f64 {
        self.x[pos(THETA1)]
    }
    /// theta_2 (rad).
    pub fn theta2(&self) -> f64 {
        self.x[pos(THETA2)]
    }
    /// Fz_1 (N).
    pub fn fz1(&self) -> f64 {
        self.u[FZ1]
    }
    /// Fz_2 (N).
    pub fn fz2(&self) -> f64 {
        self.u[FZ2]
    }
}

/// Why no trim was found.
#[derive(Debug, thiserror::Error)]
pub enum TrimError {
    /// beta is not in the open interval (0, 90) deg (or not finite): the cables cannot hold the
    /// payload in a symmetric taut configuration.
    #[error("no trim: cable elevation beta = {beta_deg} deg must be in (0, 90) deg")]
    InvalidBeta {
        /// The requested beta (deg).
        beta_deg: f64,
    },
    /// The dynamics could not be evaluated at an iterate.
    #[error("no trim: the dynamics failed at Gauss-Newton iteration {iteration}: {error}")]
    Model {
        /// The iteration.
        iteration: usize,
        /// The model's error (part of the message, not a separate `source()`).
        error: ModelError,
    },
    /// The Jacobian d ddq / d[theta_1, theta_2, Fz_1, Fz_2] is rank deficient.
    #[error(
        "no trim: singular Jacobian at iteration {iteration} (singular values ratio {ratio:e})"
    )]
    SingularJacobian {
        /// The iteration.
        iteration: usize,
        /// Smallest / largest singular value.
        ratio: f64,
    },
    /// No decrease of the residual could be found along the Gauss-Newton step.
    #[error("no trim: line search failed at iteration {iteration} (residual {residual:e})")]
    LineSearchFailed {
        /// The iteration.
        iteration: usize,
        /// The residual reached.
        residual: f64,
    },
    /// The residual is above the tolerance after the solver stopped.
    #[error(
        "no trim: residual max|f(x_eq, u_eq, 0)| = {residual:e} above the tolerance {tolerance:e} after {iterations} iterations"
    )]
    ResidualTooLarge {
        /// Residual reached.
        residual: f64,
        /// The tolerance.
        tolerance: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// A thrust came out <= 0 (drone `drone`, 1 or 2): not a physical hover.
    #[error("no trim: thrust Fz_{drone} = {thrust} N is not positive")]
    NonPositiveThrust {
        /// 1 or 2.
        drone: usize,
        /// The thrust (N).
        thrust: f64,
    },
    /// The settings are unusable.
    #[error("invalid trim setting {field}")]
    InvalidSettings {
        /// The field of [`TrimSettings`].
        field: &'static str,
    },
}

/// Trim state and input for unknowns `z = [theta_1, theta_2, Fz_1, Fz_2]`, generic over the scalar.
fn assemble<T: rollnash_model::Scalar>(
    alpha_f: f64,
    beta: f64,
    z: &[T; 4],
) -> ([T; NQ], [T; NQ], [T; NU]) {
    let zero = T::from(0.0);
    let mut q = [zero; NQ];
    q[X1] = zero;
    q[Y1] = zero;
    q[Z1] = zero;
    q[PHI1] = zero;
    q[PHI2] = zero;
    q[PSI1] = T::from(alpha_f);
    q[PSI2] = T::from(alpha_f);
    q[ALPHA1] = zero;
    q[ALPHA2] = zero;
    q[BETA1] = T::from(beta);
    q[BETA2] = T::from(beta);
    q[THETA1] = z[0];
    q[THETA2] = z[1];
    let mut u = [zero; NU];
    u[FZ1] = z[2];
    u[FZ2] = z[3];
    (q, [zero; NQ], u)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The trim of `model` (its alpha_F) at cable elevation `beta` (rad), default [`TrimSettings`].
///
/// # Errors
/// See [`TrimError`]: beta outside (0, 90) deg, failure of the dynamics, singular Jacobian,
/// non-convergence (residual above 1e-12), non-positive thrust.
pub fn trim(model: &Model, beta: f64) -> Result<Trim, TrimError> {
    trim_with(model, beta, &TrimSettings::default())
}

/// As [`trim`] with explicit settings.
///
/// # Errors
/// As [`trim`], plus [`TrimError::InvalidSettings`].
pub fn trim_with(model: &Model, beta: f64, settings: &TrimSettings) -> Result<Trim, TrimError> {
    if !(beta.is_finite() && beta > 0.0 && beta < std::f64::consts::FRAC_PI_2) {
        return Err(TrimError::InvalidBeta {
            beta_deg: beta.to_degrees(),
        });
    }
    if settings.max_iterations == 0 {
        return Err(TrimError::InvalidSettings {
            field: "max_iterations",
        });
    }
    if !(settings.residual_tolerance.is_finite() && settings.residual_tolerance > 0.0) {
        return Err(TrimError::InvalidSettings {
            field: "residual_tolerance",
        });
    }
    let p = model.params();
    let alpha_f = model.alpha_f();
    let w0 = [0.0; NW];
    let eval = |z: &[f64; 4], iteration: usize| -> Result<[f64; NQ], TrimError> {
        let (q, dq, u) = assemble(alpha_f, beta, z);
        model
            .accelerations(&q, &dq, &u, &w0)
            .map_err(|error| TrimError::Model { iteration, error })
    };
    // Start from the untilted hover: thrusts carry each drone and half the payload.
    let mut z = [
        0.0,
        0.0,
        (p.m_q1 + 0.5 * p.m_p) * p.g,
        (p.m_q2 + 0.5 * p.m_p) * p.g,
    ];
    let mut r = eval(&z, 0)?;
    let mut res = max_abs(&r);
    let mut iterations = 0;
    let wd = crate::ad::constant(&w0);
    while iterations < settings.max_iterations && res > 0.01 * settings.residual_tolerance {
        iterations += 1;
        let (jac, _) = crate::ad::jacobian(&z, |zd: &[Dual64; 4]| {
            let (q, dq, u) = assemble(alpha_f, beta, zd);
            model.accelerations(&q, &dq, &u, &wd)
        })
        .map_err(|error| TrimError::Model {
            iteration: iterations,
            error,
        })?;
        let svd = nalgebra::linalg::SVD::try_new(jac, true, true, f64::EPSILON, 10_000).ok_or(
            TrimError::SingularJacobian {
                iteration: iterations,
                ratio: f64::NAN,
            },
        )?;
        let smax = svd.singular_values.max();
        let smin = svd.singular_values.min();
        let ratio = if smax > 0.0 { smin / smax } else { 0.0 };
        if ratio.is_nan() || ratio < 1e-12 {
            return Err(TrimError::SingularJacobian {
                iteration: iterations,
                ratio,
            });
        }
        let rv = DVector::from_column_slice(&r);
        let step: DVector<f64> = svd
            .solve(&rv, 0.0)
            .map_err(|_| TrimError::SingularJacobian {
                iteration: iterations,
                ratio,
            })?;
        // Backtracking: accept the first step length that lowers the residual.
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let zn: [f64; 4] = core::array::from_fn(|i| z[i] - t * step[i]);
            // Stay away from the Euler-angle singularity theta = +-90 deg.
            if zn[0].abs() < 1.5
                && zn[1].abs() < 1.5
                && let Ok(rn) = eval(&zn, iterations)
            {
                let resn = max_abs(&rn);
                if resn < res {
                    z = zn;
                    r = rn;
                    res = resn;
                    accepted = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !accepted {
            // At the rounding floor no step lowers the residual: stop and judge the residual.
            if res <= settings.residual_tolerance {
                break;
            }
            return Err(TrimError::LineSearchFailed {
                iteration: iterations,
                residual: res,
            });
        }
    }
    let (q, dq, u) = assemble(alpha_f, beta, &z);
    let x = join_state(&q, &dq);
    let f = model
        .dynamics(&x, &u, &w0)
        .map_err(|error| TrimError::Model {
            iteration: iterations,
            error,
        })?;
    let residual = max_abs(&f);
    if residual.is_nan() || residual > settings.residual_tolerance {
        return Err(TrimError::ResidualTooLarge {
            residual,
            tolerance: settings.residual_tolerance,
            iterations,
        });
    }
    for (drone, thrust) in [(1, u[FZ1]), (2, u[FZ2])] {
        if thrust.is_nan() || thrust <= 0.0 {
            return Err(TrimError::NonPositiveThrust { drone, thrust });
        }
    }
    Ok(Trim {
        x,
        u,
        alpha_f,
        beta,
        residual,
        iterations,
    })
}
