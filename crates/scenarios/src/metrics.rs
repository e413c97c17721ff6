//! Table 2 metrics (conventions, "Metrics"), over the recorded control samples j = 0..M-1 (the state
//! x[j] at which u[j] is computed), and the failure flags of a run.
//!
//! With M the number of recorded samples, r[j] Drone 1's reference position, x_eq / u_eq the design trim,
//! d_trim = xi_Q2 - xi_Q1 at the design trim:
//! - pos_rmse_m = sqrt(1/M sum_j |xi_Q1[j] - r[j]|^2) (3-D);
//! - swing_rmse_deg = sqrt(1/(4M) sum_j sum_{a in alpha1, beta1, alpha2, beta2} (a[j] - a_eq)^2), degrees;
//! - effort = sqrt(1/M sum_j |u[j]|^2) (all 8 inputs, trim included);
//! - effort_delta = sqrt(1/M sum_j |u[j] - u_eq|^2);
//! - formation_rmse_m = sqrt(1/M sum_j |(xi_Q2[j] - xi_Q1[j]) - d_trim|^2);
//! - min_tension_n, max_tension_n: the extremes of T_1[j], T_2[j] over the samples.
//!
//! If a run stopped early (divergence, controller error), the metrics cover the samples recorded
//! before the stop and [`Flags::completed`] is false. With no sample at all the metrics are NaN
//! (serialized as JSON `null`).

use crate::realize::DesignReference;
use crate::trajectory::Trajectory;
pub use crate::trajectory::{EventFlag, Flags, SlackFlag};
use rollnash_model::index::{CABLE_ANGLES, pos};
use serde::{Deserialize, Deserializer, Serialize};

fn f64_or_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The Table 2 metrics of one run (field names as in metrics.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// RMSE of Drone 1's 3-D position against the reference (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub pos_rmse_m: f64,
    /// RMS deviation of the four cable angles from the trim (deg).
    #[serde(deserialize_with = "f64_or_null")]
    pub swing_rmse_deg: f64,
    /// RMS norm of the full input u (trim included; N and N m mixed, as in the paper's Table 2).
    #[serde(deserialize_with = "f64_or_null")]
    pub effort: f64,
    /// RMS norm of u - u_eq.
    #[serde(deserialize_with = "f64_or_null")]
    pub effort_delta: f64,
    /// RMSE of Drone 2's position relative to Drone 1 against the trim relative position (m).
    #[serde(deserialize_with = "f64_or_null")]
    pub formation_rmse_m: f64,
    /// Smallest cable tension over the samples and both cables (N).
    #[serde(deserialize_with = "f64_or_null")]
    pub min_tension_n: f64,
    /// Largest cable tension over the samples and both cables (N).
    #[serde(deserialize_with = "f64_or_null")]
    pub max_tension_n: f64,
    /// Failure flags.
    pub flags: Flags,
}

/// Computes the metrics over the recorded samples of `traj` (module docs give the formulas).
pub fn compute_metrics(traj: &Trajectory, design: &DesignReference, flags: Flags) -> Metrics {
    let m = traj.len();
    let mut pos_sq = 0.0;
    let mut swing = 0.0;
    let mut effort = 0.0;
    let mut effort_delta = 0.0;
    let mut formation = 0.0;
    let mut t_min = f64::INFINITY;
    let mut t_max = f64::NEG_INFINITY;
    for j in 0..m {
        let x = &traj.x[j];
        let r = &traj.x_ref[j];
        let b = &traj.bodies[j];
        for i in 0..3 {
            let e = b.drone1[i] - r[pos(i)];
            pos_sq += e * e;
            let f = (b.drone2[i] - b.drone1[i]) - design.drone2_offset[i];
            formation += f * f;
        }
        for &c in CABLE_ANGLES.iter() {
            let e = (x[pos(c)] - design.x_trim[pos(c)]).to_degrees();
            swing += e * e;
        }
        for (k, &uk) in traj.u[j].iter().enumerate() {
            effort += uk * uk;
            let d = uk - design.u_eq[k];
            effort_delta += d * d;
        }
        for &t in traj.tension[j].iter() {
            t_min = t_min.min(t);
            t_max = t_max.max(t);
        }
    }
    let mean = if m == 0 { f64::NAN } else { 1.0 / m as f64 };
    if m == 0 {
        t_min = f64::NAN;
        t_max = f64::NAN;
    }
    Metrics {
        pos_rmse_m: (pos_sq * mean).sqrt(),
        swing_rmse_deg: (swing * mean / CABLE_ANGLES.len() as f64).sqrt(),
        effort: (effort * mean).sqrt(),
        effort_delta: (effort_delta * mean).sqrt(),
        formation_rmse_m: (formation * mean).sqrt(),
        min_tension_n: t_min,
        max_tension_n: t_max,
        flags,
    }
}
