//! The linearization report (`cargo xtask linearize`): the trim, the linear and discrete models
//! at one design point, as one JSON object ([`Report::to_json`]) or as a readable summary
//! ([`Report::summary`]: trim, cable tensions and positions, the eigenvalues of A, the spectral
//! radius of A_d and the reachable dimension of (A_d, B_ud) at several tolerances).

use crate::analysis::{eigenvalues, reachable_subspace};
use crate::fleet::{FleetLinear, FleetTrim, FleetTrimError, fleet_linearize, fleet_trim};
use crate::serde_rows::to_rows;
use crate::{DiscreteModel, LinearModel, LinearizeError, Trim, TrimError, linearize, trim};
use rollnash_model::index::{self, pos};
use rollnash_model::{Fleet, FleetError, FleetParams, Model, ModelError, NW, ParamError, Params};
use std::fmt::Write as _;

/// Relative singular-value tolerance of the reachable-subspace rank decisions in the summary.
pub const REACH_TOL: f64 = 1e-10;

/// The other relative tolerances the summary reports the reachable dimension at.
pub const REACH_TOLS: [f64; 3] = [1e-6, 1e-8, 1e-12];

/// Why a report could not be computed (each step's message, with its cause as the source).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The parameters or the formation angle are invalid.
    #[error("invalid parameters")]
    Params(#[source] ParamError),
    /// The trim failed.
    #[error("trim failed")]
    Trim(#[source] TrimError),
    /// The linearization failed.
    #[error("linearization failed")]
    Linearize(#[source] LinearizeError),
    /// The discretization failed.
    #[error("discretization failed")]
    Discretize(#[source] LinearizeError),
    /// The model could not be evaluated at the trim (cable tensions).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A reachability computation failed.
    #[error(transparent)]
    Analysis(#[from] LinearizeError),
    /// An eigenvalue computation failed.
    #[error(transparent)]
    Eigen(#[from] rollnash_linalg::EigenError),
}

/// The trim, the linear model and its zero-order hold at one design point.
#[derive(Clone, Debug)]
pub struct Report {
    /// The parameters (their `f_s` is the sampling frequency of the hold).
    pub params: Params,
    /// Formation angle alpha_F (degrees).
    pub alpha_f_deg: f64,
    /// Cable elevation beta at the trim (degrees).
    pub beta_deg: f64,
    /// The model built from `params` and alpha_F.
    pub model: Model,
    /// The trim at beta.
    pub trim: Trim,
    /// The continuous-time linear model at the trim.
    pub linear: LinearModel,
    /// Its zero-order hold at `params.f_s`.
    pub discrete: DiscreteModel,
}

impl Report {
    /// Trims, linearizes and discretizes at `params.f_s` the model with `params` at the formation
    /// angle `alpha_f_deg` and the cable elevation `beta_deg` (degrees).
    pub fn compute(params: Params, alpha_f_deg: f64, beta_deg: f64) -> Result<Self, ReportError> {
        let model =
            Model::new(params.clone(), alpha_f_deg.to_radians()).map_err(ReportError::Params)?;
        let t = trim(&model, beta_deg.to_radians()).map_err(ReportError::Trim)?;
        let linear = linearize(&model, &t).map_err(ReportError::Linearize)?;
        let discrete = linear
            .discretize(params.f_s)
            .map_err(ReportError::Discretize)?;
        Ok(Self {
            params,
            alpha_f_deg,
            beta_deg,
            model,
            trim: t,
            linear,
            discrete,
        })
    }

    /// The whole linear model as one JSON object: `params`, `state_names`, `input_names`,
    /// `trim: {x, u}`, `tensions` (at the trim, N), `A`, `B_u`, `B_w`, `A_d`, `B_ud`, `B_wd`
    /// (matrices as arrays of rows).
    pub fn to_json(&self) -> serde_json::Value {
        let (lin, dis) = (&self.linear, &self.discrete);
        // The trim passed the model's checks, so its tensions exist; a failure would be a bug, and
        // is shown as null rather than hidden.
        let tensions = self
            .model
            .cable_tensions(&self.trim.x, &self.trim.u, &[0.0; NW])
            .ok()
            .map(|t| t.to_vec());
        model_json(
            serde_json::json!(self.params),
            serde_json::json!(index::STATE_NAMES),
            serde_json::json!(index::INPUT_NAMES),
            serde_json::json!({ "x": self.trim.x.to_vec(), "u": self.trim.u.to_vec() }),
            serde_json::json!(tensions),
            [&lin.a, &lin.b_u, &lin.b_w, &dis.a_d, &dis.b_ud, &dis.b_wd],
        )
    }

    /// The readable summary (lines ended by newlines); `source` says where the parameters came
    /// from (a file name, or "Table 1 defaults").
    pub fn summary(&self, source: &str) -> Result<String, ReportError> {
        let (params, t, lin, dis) = (&self.params, &self.trim, &self.linear, &self.discrete);
        let mut s = String::new();
        let _ = writeln!(s, "rollnash linearize");
        let _ = writeln!(
            s,
            "  alpha_F = {} deg, beta = {} deg, f_s = {} Hz (dt = {} s), parameters: {}",
            self.alpha_f_deg, self.beta_deg, params.f_s, dis.dt, source
        );
        let _ = writeln!(
            s,
            "  m_Q1 = {} kg, m_Q2 = {} kg, m_P = {} kg, L_r = {} m, g = {} m/s^2",
            params.m_q1, params.m_q2, params.m_p, params.l_r, params.g
        );
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Trim (Gauss-Newton with exact AD Jacobian, {} iterations; max|f(x_eq, u_eq, 0)| = {:.3e}):",
            t.iterations, t.residual
        );
        let _ = writeln!(
            s,
            "  theta1 = {:+.6} deg   theta2 = {:+.6} deg   Fz1 = {:.6} N   Fz2 = {:.6} N",
            t.theta1().to_degrees(),
            t.theta2().to_degrees(),
            t.fz1(),
            t.fz2()
        );
        let _ = writeln!(
            s,
            "  fixed: phi1 = phi2 = 0, psi1 = psi2 = alpha_F = {:.6} deg, alpha1 = alpha2 = 0, beta1 = beta2 = {:.6} deg, rates 0, moments 0",
            t.x[pos(index::PSI1)].to_degrees(),
            t.x[pos(index::BETA1)].to_degrees()
        );
        let tens = self.model.cable_tensions(&t.x, &t.u, &[0.0; NW])?;
        let bodies = self.model.positions(&rollnash_model::split_state(&t.x).0);
        let _ = writeln!(
            s,
            "  cable tensions T1 = {:.6} N, T2 = {:.6} N (m_P g / (2 sin beta) = {:.6} N)",
            tens[0],
            tens[1],
            params.m_p * params.g / (2.0 * self.beta_deg.to_radians().sin())
        );
        let fmt3 = |v: [f64; 3]| format!("({:+.6}, {:+.6}, {:+.6})", v[0], v[1], v[2]);
        let _ = writeln!(
            s,
            "  positions (m): Drone 1 {}, payload {}, Drone 2 {}",
            fmt3(bodies.drone1),
            fmt3(bodies.payload),
            fmt3(bodies.drone2)
        );
        let _ = writeln!(s);
        let eig = eigenvalues("A", &lin.a)?;
        let _ = writeln!(
            s,
            "Eigenvalues of A (26, continuous time, 1/s), sorted by real part:"
        );
        for (i, z) in eig.iter().enumerate() {
            let _ = writeln!(s, "  {:2}: {:+.9} {:+.9} i", i + 1, z.re, z.im);
        }
        let max_re = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        let n_zero = eig.iter().filter(|z| z.norm() < 1e-6).count();
        let _ = writeln!(
            s,
            "  max real part {max_re:+.3e}; {n_zero} eigenvalues with |lambda| < 1e-6 (rigid-body/integrator modes)"
        );
        let _ = writeln!(
            s,
            "  (zero eigenvalues sit in Jordan blocks, so rounding splits them by up to ~sqrt(eps) ~ 1e-8)"
        );
        let eig_d = eigenvalues("A_d", &dis.a_d)?;
        let rho_d = eig_d.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let _ = writeln!(s, "  spectral radius of A_d = e^(A dt): {rho_d:.12}");
        let _ = writeln!(s);
        let reach = reachable_subspace(&dis.a_d, &dis.b_ud, REACH_TOL)?;
        let _ = writeln!(
            s,
            "Reachable subspace of (A_d, B_ud): dimension {} of {} (orthogonal staircase; a direction counts when its singular value exceeds {:.0e} * max(||A_d||_F, ||B_ud||_F) = {:.3e})",
            reach.dimension,
            lin.a.nrows(),
            REACH_TOL,
            reach.threshold
        );
        let mut dims = Vec::new();
        for tol in REACH_TOLS {
            dims.push(format!(
                "{tol:e}: {}",
                reachable_subspace(&dis.a_d, &dis.b_ud, tol)?.dimension
            ));
        }
        let _ = writeln!(
            s,
            "  same at other relative tolerances: {}",
            dims.join(", ")
        );
        let reach_1 = reachable_subspace(&dis.a_d, &dis.b_u1(), REACH_TOL)?.dimension;
        let reach_2 = reachable_subspace(&dis.a_d, &dis.b_u2(), REACH_TOL)?.dimension;
        let _ = writeln!(
            s,
            "  from Drone 1's inputs alone (B_u1): {reach_1}; from Drone 2's alone (B_u2): {reach_2}"
        );
        Ok(s)
    }
}

/// The linearization report of N >= 2 drones ([`crate::fleet`]) at one design point, for any
/// [`FleetParams`] (a regular formation from `FleetParams::regular`, or a parameter file's drones).
#[derive(Clone, Debug)]
pub struct FleetReport {
    /// The fleet's parameters.
    pub params: FleetParams,
    /// Formation angle alpha_F (degrees).
    pub alpha_f_deg: f64,
    /// Cable elevation beta at the trim (degrees).
    pub beta_deg: f64,
    /// The model.
    pub fleet: Fleet,
    /// The trim.
    pub trim: FleetTrim,
    /// The linear model at the trim.
    pub linear: FleetLinear,
    /// Its zero-order hold at `params.f_s`.
    pub discrete: DiscreteModel,
}

impl FleetReport {
    /// Trims, linearizes and discretizes `params` at alpha_F and beta (degrees).
    ///
    /// # Errors
    /// [`FleetReportError`]: the parameters, the trim or the discretization.
    pub fn compute(
        params: FleetParams,
        alpha_f_deg: f64,
        beta_deg: f64,
    ) -> Result<Self, FleetReportError> {
        let fleet = Fleet::new(params.clone(), alpha_f_deg.to_radians())
            .map_err(FleetReportError::Params)?;
        let trim = fleet_trim(&fleet, beta_deg.to_radians()).map_err(FleetReportError::Trim)?;
        let linear = fleet_linearize(&fleet, &trim).map_err(FleetReportError::Trim)?;
        let discrete = linear
            .discretize(params.f_s)
            .map_err(FleetReportError::Trim)?;
        Ok(Self {
            params,
            alpha_f_deg,
            beta_deg,
            fleet,
            trim,
            linear,
            discrete,
        })
    }

    /// One JSON object with the keys of [`Report::to_json`] at the sizes of N drones (`params` is
    /// the fleet's: `m_p`, `g`, `f_s`, `drones`), plus `drones` (N).
    pub fn to_json(&self) -> serde_json::Value {
        let lay = self.fleet.layout();
        let (lin, dis) = (&self.linear, &self.discrete);
        let mut v = model_json(
            serde_json::json!(self.params),
            serde_json::json!(lay.state_names()),
            serde_json::json!(lay.input_names()),
            serde_json::json!({ "x": self.trim.x, "u": self.trim.u }),
            serde_json::json!(self.trim.tensions),
            [&lin.a, &lin.b_u, &lin.b_w, &dis.a_d, &dis.b_ud, &dis.b_wd],
        );
        v["drones"] = serde_json::json!(lay.drones());
        v
    }

    /// The readable summary: sizes, the trim of every drone, the tensions, the spectral radius of
    /// A_d and the reachable dimension of (A_d, B_ud); `source` says where the parameters came from
    /// (and how the formation was built).
    ///
    /// # Errors
    /// [`FleetReportError::Analysis`] when an eigenvalue or rank computation fails.
    pub fn summary(&self, source: &str) -> Result<String, FleetReportError> {
        let lay = self.fleet.layout();
        let (t, dis) = (&self.trim, &self.discrete);
        let mut s = String::new();
        let _ = writeln!(s, "rollnash linearize: {} drones", lay.drones());
        let _ = writeln!(
            s,
            "  alpha_F = {} deg, beta = {} deg, f_s = {} Hz (dt = {} s), parameters: {}",
            self.alpha_f_deg, self.beta_deg, self.params.f_s, dis.dt, source
        );
        let _ = writeln!(
            s,
            "  {} states, {} inputs; m_P = {} kg, g = {} m/s^2",
            lay.nx(),
            lay.nu(),
            self.params.m_p,
            self.params.g
        );
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "Trim (closed form, smallest-norm tensions; max|f(x_eq, u_eq, 0)| = {:.3e}):",
            t.residual
        );
        for (j, d) in self.params.drones.iter().enumerate() {
            let a = lay.attitude(j);
            let _ = writeln!(
                s,
                "  drone {}: azimuth {:>7.3} deg, phi {:+.6} deg, theta {:+.6} deg, Fz {:.6} N, tension {:.6} N",
                j + 1,
                d.azimuth_deg,
                t.x[2 * a].to_degrees(),
                t.x[2 * (a + 1)].to_degrees(),
                t.u[4 * j],
                t.tensions[j]
            );
        }
        let eig_d =
            eigenvalues("A_d", &dis.a_d).map_err(|e| FleetReportError::Analysis(e.to_string()))?;
        let rho_d = eig_d.iter().map(|z| z.norm()).fold(0.0, f64::max);
        let _ = writeln!(s);
        let _ = writeln!(s, "Spectral radius of A_d = e^(A dt): {rho_d:.12}");
        let reach = reachable_subspace(&dis.a_d, &dis.b_ud, REACH_TOL)
            .map_err(|e| FleetReportError::Analysis(e.to_string()))?;
        let _ = writeln!(
            s,
            "Reachable subspace of (A_d, B_ud): dimension {} of {} (relative tolerance {:.0e})",
            reach.dimension,
            lay.nx(),
            REACH_TOL
        );
        let _ = writeln!(s, "\n(--json prints the full matrices)");
        Ok(s)
    }
}

/// Why an N-drone report could not be computed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FleetReportError {
    /// The parameters are invalid.
    #[error("invalid parameters: {0}")]
    Params(FleetError),
    /// The trim, the linearization or the discretization failed.
    #[error("{0}")]
    Trim(FleetTrimError),
    /// An eigenvalue or reachability computation failed.
    #[error("analysis: {0}")]
    Analysis(String),
}

/// The JSON object of a linearization report: the given fields and the six matrices
/// `[A, B_u, B_w, A_d, B_ud, B_wd]` as arrays of rows.
fn model_json(
    params: serde_json::Value,
    state_names: serde_json::Value,
    input_names: serde_json::Value,
    trim: serde_json::Value,
    tensions: serde_json::Value,
    m: [&nalgebra::DMatrix<f64>; 6],
) -> serde_json::Value {
    serde_json::json!({
        "params": params,
        "state_names": state_names,
        "input_names": input_names,
        "trim": trim,
        "tensions": tensions,
        "A": to_rows(m[0]),
        "B_u": to_rows(m[1]),
        "B_w": to_rows(m[2]),
        "A_d": to_rows(m[3]),
        "B_ud": to_rows(m[4]),
        "B_wd": to_rows(m[5]),
    })
}
