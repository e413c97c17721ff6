//! Trim, exact linearization and zero-order hold of the N-drone model
//! ([`rollnash_model::Fleet`]; conventions: docs/conventions.md, section 14).
//!
//! **Trim, in closed form.** Every alpha_j = 0, beta_j = beta, psi_j = alpha_F, all rates zero. At
//! rest each body's forces balance:
//!
//! ```text
//! payload:  sum_j T_j rho_j = m_P g e_z            (3 equations, N tensions)
//! drone j:  F_j = m_Qj g e_z + T_j rho_j,  F_j = Fz_j R_j e_3
//! ```
//!
//! The tensions are the smallest-norm solution of the payload's equation (unique for N <= 3 when
//! the cables span space; cables that do not, e.g. all in one vertical plane, get the smallest-norm
//! solution through the pseudo-inverse; for N >= 4 the one with the smallest sum of squared tensions, as the
//! conventions fix it): `T = (A^T A)^-1 A^T b` for N <= 3 and `T = A^T (A A^T)^-1 b` for N >= 4, with
//! `A = [rho_1 .. rho_N]`, `b = m_P g e_z`. Then `Fz_j = |F_j|`, and the thrust direction
//! `F_j / Fz_j = Rz(psi_j) [sin theta_j cos phi_j, -sin phi_j, cos theta_j cos phi_j]` gives roll and
//! pitch. The result is checked: `max |f(x_eq, u_eq, 0)|` must be below 1e-12.
//!
//! **Linearization.** `A = df/dx`, `B_u = df/du`, `B_w = df/dw` at the trim, one column per dual-number
//! evaluation of [`rollnash_model::Fleet::dynamics`] (exact, no differences).
//!
//! For two drones the paper's pipeline keeps using [`crate::trim()`] and [`crate::linearize()`] on
//! the closed-form [`rollnash_model::Model`]; the tests check that this module agrees with them.

use crate::zoh::zoh;
use crate::{DiscreteModel, LinearizeError};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use num_dual::Dual64;
use rollnash_model::{Fleet, FleetError, fmt_num};
use serde::Serialize;

/// Largest accepted trim residual `max_i |f_i(x_eq, u_eq, 0)|`.
pub const TRIM_TOLERANCE: f64 = 1e-12;

/// Why the N-drone trim or linearization failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetTrimError {
    /// beta is outside (0, 90) deg.
    #[error("no trim: cable elevation beta = {} deg must be in (0, 90) deg", fmt_num(*.beta_deg))]
    InvalidBeta {
        /// The value given (degrees).
        beta_deg: f64,
    },
    /// The cables do not span the payload's weight (e.g. all of them in one vertical plane with
    /// the weight outside it), so no tensions hold the payload.
    #[error("no trim: the cables cannot hold the payload (payload equation residual {} N)", fmt_num(*.residual))]
    TensionsUndetermined {
        /// |sum_j T_j rho_j - m_P g e_z| of the best tensions.
        residual: f64,
    },
    /// A cable would have to push (T_j <= 0): no taut equilibrium at this geometry.
    #[error("no trim: cable {drone} would be slack (tension {} N)", fmt_num(*.tension))]
    SlackCable {
        /// The drone (1-based).
        drone: usize,
        /// Its tension.
        tension: f64,
    },
    /// The model failed at the trim.
    #[error("no trim: {0}")]
    Model(FleetError),
    /// The closed-form trim does not satisfy the equations (a bug guard).
    #[error("no trim: residual {} above {}", fmt_num(*.residual), fmt_num(*.tolerance))]
    Residual {
        /// `max |f(x_eq, u_eq, 0)|`.
        residual: f64,
        /// [`TRIM_TOLERANCE`].
        tolerance: f64,
    },
    /// The zero-order hold failed.
    #[error("discretization: {0}")]
    Discretize(LinearizeError),
}

/// An equilibrium of N drones.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FleetTrim {
    /// Formation angle alpha_F (rad).
    pub alpha_f: f64,
    /// Cable elevation beta (rad).
    pub beta: f64,
    /// x_eq (state order of `FleetLayout::state_names`).
    pub x: Vec<f64>,
    /// u_eq (input order of `FleetLayout::input_names`).
    pub u: Vec<f64>,
    /// The cable tensions T_j (N), Drone 1 first.
    pub tensions: Vec<f64>,
    /// `max |f(x_eq, u_eq, 0)|`.
    pub residual: f64,
}

/// The linear model of N drones at a trim: `dx = A x + B_u u + B_w w` (deviations).
#[derive(Clone, Debug, PartialEq)]
pub struct FleetLinear {
    /// The trim.
    pub trim: FleetTrim,
    /// A (n x n, n = 2 (3 + 5N)).
    pub a: DMatrix<f64>,
    /// B_u (n x 4N), drone by drone.
    pub b_u: DMatrix<f64>,
    /// B_w (n x 3).
    pub b_w: DMatrix<f64>,
}

/// The trim of `fleet` at cable elevation `beta` (rad) for its alpha_F (see the module docs).
///
/// # Errors
/// [`FleetTrimError::InvalidBeta`], [`FleetTrimError::TensionsUndetermined`],
/// [`FleetTrimError::SlackCable`], [`FleetTrimError::Model`] (also for a formation that cannot
/// hang at rest, [`rollnash_model::FleetParams::check_formation`]), [`FleetTrimError::Residual`].
pub fn fleet_trim(fleet: &Fleet, beta: f64) -> Result<FleetTrim, FleetTrimError> {
    if !(beta.is_finite() && beta > 0.0 && beta < std::f64::consts::FRAC_PI_2) {
        return Err(FleetTrimError::InvalidBeta {
            beta_deg: beta.to_degrees(),
        });
    }
    // A formation that cannot hang at rest is named by its azimuths, not by the solve's residual.
    fleet
        .params()
        .check_formation()
        .map_err(FleetTrimError::Model)?;
    let lay = fleet.layout();
    let (n, p) = (lay.drones(), fleet.params());
    let alpha_f = fleet.alpha_f();
    let mut q = vec![0.0; lay.nq()];
    for j in 0..n {
        q[lay.cable(j) + 1] = beta;
        q[lay.attitude(j) + 2] = alpha_f;
    }
    let rho = fleet.cable_directions(&q).map_err(FleetTrimError::Model)?;
    let a = DMatrix::from_fn(3, n, |i, j| rho[j][i]);
    let b = Vector3::new(0.0, 0.0, p.m_p * p.g);
    let undetermined = |residual| FleetTrimError::TensionsUndetermined { residual };
    let spanning: Option<DVector<f64>> = if n <= 3 {
        let ata = a.transpose() * &a;
        let rhs = a.transpose() * b;
        ata.cholesky().map(|c| c.solve(&rhs))
    } else {
        let aat: Matrix3<f64> = (&a * a.transpose()).fixed_view::<3, 3>(0, 0).into_owned();
        aat.cholesky().map(|c| a.transpose() * c.solve(&b))
    };
    let bv = DVector::from_column_slice(b.as_slice());
    let residual_of = |t: &DVector<f64>| (&a * t - &bv).amax();
    // NaN fails too.
    let fits = |r: f64| !r.is_nan() && r <= 1e-9 * b.amax();
    let t = match spanning {
        Some(t) if fits(residual_of(&t)) => t,
        // Cables that do not span space (e.g. all in one vertical plane): the normal equations are
        // singular, and the smallest-norm tensions come from the pseudo-inverse instead.
        _ => {
            let svd = a.clone().svd(true, true);
            let eps = 1e-12 * svd.singular_values.max();
            let t = svd
                .solve(&bv, eps)
                .map_err(|_| undetermined(f64::INFINITY))?;
            let r = residual_of(&t);
            if !fits(r) {
                return Err(undetermined(r));
            }
            t
        }
    };
    let mut u = vec![0.0; lay.nu()];
    for (j, d) in p.drones.iter().enumerate() {
        if t[j].is_nan() || t[j] <= 0.0 {
            return Err(FleetTrimError::SlackCable {
                drone: j + 1,
                tension: t[j],
            });
        }
        let f: [f64; 3] =
            std::array::from_fn(|i| t[j] * rho[j][i] + if i == 2 { d.m_q * p.g } else { 0.0 });
        let fz = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        // Undo the yaw: d' = Rz(-alpha_F) F_j / Fz_j = [sin th cos ph, -sin ph, cos th cos ph].
        let (s, c) = alpha_f.sin_cos();
        let dx = (c * f[0] + s * f[1]) / fz;
        let dy = (-s * f[0] + c * f[1]) / fz;
        let dz = f[2] / fz;
        let phi = (-dy).atan2((dx * dx + dz * dz).sqrt());
        let theta = dx.atan2(dz);
        let at = lay.attitude(j);
        q[at] = phi;
        q[at + 1] = theta;
        u[4 * j] = fz;
    }
    let x: Vec<f64> = (0..lay.nx())
        .map(|i| if i % 2 == 0 { q[i / 2] } else { 0.0 })
        .collect();
    let mut work = fleet.workspace::<f64>();
    let mut dx = vec![0.0; lay.nx()];
    fleet
        .dynamics(&x, &u, &[0.0; 3], &mut work, &mut dx)
        .map_err(FleetTrimError::Model)?;
    let residual = dx.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if residual.is_nan() || residual > TRIM_TOLERANCE {
        return Err(FleetTrimError::Residual {
            residual,
            tolerance: TRIM_TOLERANCE,
        });
    }
    Ok(FleetTrim {
        alpha_f,
        beta,
        x,
        u,
        tensions: t.iter().copied().collect(),
        residual,
    })
}

/// The exact Jacobians of the N-drone dynamics at `trim` (one dual-number evaluation per column).
///
/// # Errors
/// [`FleetTrimError::Model`] when the model fails at the trim (wrong sizes for this fleet).
pub fn fleet_linearize(fleet: &Fleet, trim: &FleetTrim) -> Result<FleetLinear, FleetTrimError> {
    let lay = fleet.layout();
    let (nx, nu) = (lay.nx(), lay.nu());
    let x: Vec<Dual64> = trim.x.iter().map(|&v| Dual64::from(v)).collect();
    let u: Vec<Dual64> = trim.u.iter().map(|&v| Dual64::from(v)).collect();
    let w = vec![Dual64::from(0.0); 3];
    let mut work = fleet.workspace::<Dual64>();
    let mut dx = vec![Dual64::from(0.0); nx];
    let mut column =
        |x: &[Dual64], u: &[Dual64], w: &[Dual64]| -> Result<Vec<f64>, FleetTrimError> {
            fleet
                .dynamics(x, u, w, &mut work, &mut dx)
                .map_err(FleetTrimError::Model)?;
            Ok(dx.iter().map(|d| d.eps).collect())
        };
    let mut jac = |len: usize, which: usize| -> Result<DMatrix<f64>, FleetTrimError> {
        let mut m = DMatrix::zeros(nx, len);
        for k in 0..len {
            let seed = |v: &[Dual64], on: bool| -> Vec<Dual64> {
                v.iter()
                    .enumerate()
                    .map(|(i, d)| {
                        if on && i == k {
                            Dual64::new(d.re, 1.0)
                        } else {
                            *d
                        }
                    })
                    .collect()
            };
            let col = column(
                &seed(&x, which == 0),
                &seed(&u, which == 1),
                &seed(&w, which == 2),
            )?;
            m.column_mut(k).copy_from_slice(&col);
        }
        Ok(m)
    };
    let a = jac(nx, 0)?;
    let b_u = jac(nu, 1)?;
    let b_w = jac(3, 2)?;
    Ok(FleetLinear {
        trim: trim.clone(),
        a,
        b_u,
        b_w,
    })
}

impl FleetLinear {
    /// The zero-order hold at `f_s` (Hz): one matrix exponential of `[[A, B_u, B_w], [0, 0, 0]] / f_s`.
    ///
    /// # Errors
    /// [`FleetTrimError::Discretize`] with the cause (a bad `f_s`, a non-finite result).
    pub fn discretize(&self, f_s: f64) -> Result<DiscreteModel, FleetTrimError> {
        if !(f_s.is_finite() && f_s > 0.0) {
            return Err(FleetTrimError::Discretize(
                LinearizeError::InvalidSampleRate { f_s },
            ));
        }
        let dt = 1.0 / f_s;
        let (nx, nu) = (self.a.nrows(), self.b_u.ncols());
        let mut b = DMatrix::zeros(nx, nu + self.b_w.ncols());
        b.columns_mut(0, nu).copy_from(&self.b_u);
        b.columns_mut(nu, self.b_w.ncols()).copy_from(&self.b_w);
        let (a_d, b_d) = zoh(&self.a, &b, dt).map_err(FleetTrimError::Discretize)?;
        Ok(DiscreteModel {
            dt,
            a_d,
            b_ud: b_d.columns(0, nu).into_owned(),
            b_wd: b_d.columns(nu, self.b_w.ncols()).into_owned(),
        })
    }
}
