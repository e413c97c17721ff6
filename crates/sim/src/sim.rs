//! The closed loop (conventions, "Plant simulation"): the nonlinear model
//! [`rollnash_model::Model::dynamics`] integrated with [`rollnash_model::integrate::rk4`],
//! `substeps` (20) equal steps per control period, the input u[j] and the disturbance w[j] held over
//! [j/f_s, (j+1)/f_s).
//!
//! At each sample j = 0..M-1 the loop records x[j], u[j] = controller.control(j, x[j], x_ref[j..]),
//! w[j], x_ref[j], the tensions (T_1, T_2) = `cable_tensions(x[j], u[j], w[j])`, the body positions at
//! x[j] and the wall time of the control call. The wall time is statistics only: nothing computed from
//! it enters the trajectory or the metrics, so a run is deterministic.
//!
//! Failures are flagged with their time, never hidden ([`crate::metrics::Flags`]):
//! - slack: a recorded tension <= 0; the first time and the number of such samples are kept and the
//!   run continues;
//! - diverged: a non-finite state, Drone 1 farther than `max_position_error_m` from its reference, any of
//!   the ten angles (phi_i, theta_i, psi_i, alpha_i, beta_i) farther than `max_angle_error_deg` from
//!   its reference value, or a model evaluation error (e.g. a singular mass matrix); the run stops;
//!   checked on every new state x[j+1], j = 0..M-1 (including x[M]);
//! - diverged also: a non-finite cable tension at a recorded sample (the sample is not recorded);
//! - controller error (e.g. no Nash solution) or a non-finite input; the run stops.
//!
//! The step loop allocates nothing: the trajectory buffers are reserved for M samples beforehand.

use crate::controller::Controller;
use crate::metrics::{Metrics, compute_metrics};
use crate::realize::{DesignReference, Realization};
pub use crate::trajectory::Trajectory;
use crate::trajectory::{EventFlag, Flags, SlackFlag};
use rollnash_model::index::{PHI1, PSI2, X1, Y1, Z1, pos};
use rollnash_model::integrate::rk4;
use rollnash_model::{Model, NX, fmt_num, split_state};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Closed-loop settings (the defaults are the conventions' and the documented divergence bounds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimOptions {
    /// RK4 sub-steps per control period (default 20, i.e. 1 kHz at f_s = 50 Hz).
    pub substeps: usize,
    /// Divergence bound on |xi_Q1 - r| (m, default 10).
    pub max_position_error_m: f64,
    /// Divergence bound on each angle's deviation from its reference value (deg, default 80; the ZYX
    /// Euler angles are singular at theta = 90 deg and alpha_i at beta_i = 90 deg).
    pub max_angle_error_deg: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            substeps: 20,
            max_position_error_m: 10.0,
            max_angle_error_deg: 80.0,
        }
    }
}

/// Wall-time statistics of the control calls against the real-time budget 1 / f_s.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveTimeStats {
    /// Number of control calls timed.
    pub count: usize,
    /// Median (s); the mean of the two middle values for an even count.
    pub median_s: f64,
    /// 99th percentile (s), nearest rank: the ceil(0.99 count)-th smallest.
    pub p99_s: f64,
    /// Maximum (s).
    pub max_s: f64,
    /// The budget, one control period 1 / f_s (s).
    pub budget_s: f64,
    /// Number of calls slower than the budget.
    pub over_budget: usize,
}

impl SolveTimeStats {
    /// Statistics of `times` (s) against `budget_s`.
    pub fn from_times(times: &[f64], budget_s: f64) -> Self {
        let n = times.len();
        if n == 0 {
            return Self {
                budget_s,
                ..Self::default()
            };
        }
        let mut s = times.to_vec();
        s.sort_unstable_by(f64::total_cmp);
        let median_s = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        Self {
            count: n,
            median_s,
            p99_s: s[rank - 1],
            max_s: s[n - 1],
            budget_s,
            over_budget: s.iter().filter(|&&t| t > budget_s).count(),
        }
    }
}

/// The outcome of one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// Scenario name.
    pub scenario: String,
    /// Controller name ([`Controller::name`]).
    pub controller: String,
    /// The recorded samples.
    pub trajectory: Trajectory,
    /// The design trim data the metrics compare against.
    pub design: DesignReference,
    /// Table 2 metrics and the failure flags.
    pub metrics: Metrics,
    /// Formation and swing against the plant's own trim ([`crate::metrics::PlantTrimMetrics`]):
    /// set by the scenario runs (`rollnash_scenarios::run::run_loaded`), which know the plant's
    /// trim; `None` from [`simulate`] itself, which is given only the design's.
    pub plant_trim: Option<crate::metrics::PlantTrimMetrics>,
    /// Wall-time statistics of the control calls (not deterministic; not part of the metrics).
    pub solve_time: SolveTimeStats,
}

/// Runs the closed loop of `real` on `plant` with `controller` (module docs).
pub fn simulate<C: Controller + ?Sized>(
    plant: &Model,
    real: &Realization,
    controller: &mut C,
    opts: &SimOptions,
) -> SimResult {
    simulate_into(
        plant,
        real,
        controller,
        opts,
        Trajectory::with_capacity(real.f_s, real.samples),
    )
}

/// The largest |coordinate| (m) of Drone 1's position a run accepts. The state holds absolute
/// positions, so far from the origin double precision (relative 2.2e-16) cannot resolve the
/// formation: at 1e6 m a position is resolved to 2e-10 m, at 1e16 m not to the 1 m of a cable,
/// and a start at 1e300 m would report a perfect run of a formation that no longer exists.
pub const MAX_ABS_POSITION_M: f64 = 1e6;

/// Why Drone 1's position `p` is beyond [`MAX_ABS_POSITION_M`], or None.
pub(crate) fn position_beyond_range(p: [f64; 3]) -> Option<String> {
    let (axis, v) = ["x", "y", "z"]
        .into_iter()
        .zip(p)
        .find(|(_, v)| v.abs() > MAX_ABS_POSITION_M)?;
    Some(format!(
        "Drone 1's {axis} = {} m is beyond the +-{} m a run resolves (double precision loses the formation's geometry there)",
        fmt_num(v),
        fmt_num(MAX_ABS_POSITION_M)
    ))
}

/// `v` with `digits` decimals when that is short (|v| < 1e6), else as [`fmt_num`] (1e300, not
/// 300 digits).
pub(crate) fn fmt_fixed(v: f64, digits: usize) -> String {
    if v.is_finite() && v.abs() < 1e6 {
        format!("{v:.digits$}")
    } else {
        fmt_num(v)
    }
}

/// A distance (m) in a divergence message: millimetres.
fn fmt_m(v: f64) -> String {
    fmt_fixed(v, 3)
}

fn out_of_bounds(x: &[f64; NX], xr: &[f64; NX], opts: &SimOptions) -> Option<String> {
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Some(format!("non-finite state x[{k}] = {}", x[k]));
    }
    if let Some(reason) = position_beyond_range([x[pos(X1)], x[pos(Y1)], x[pos(Z1)]]) {
        return Some(reason);
    }
    let mut d2 = 0.0;
    for c in [X1, Y1, Z1] {
        let e = x[pos(c)] - xr[pos(c)];
        d2 += e * e;
    }
    if d2.sqrt() > opts.max_position_error_m {
        return Some(format!(
            "Drone 1 is {} m from its reference (bound {} m)",
            fmt_m(d2.sqrt()),
            fmt_num(opts.max_position_error_m)
        ));
    }
    let bound = opts.max_angle_error_deg.to_radians();
    for c in PHI1..=PSI2 {
        let e = x[pos(c)] - xr[pos(c)];
        if e.abs() > bound {
            return Some(format!(
                "{} is {} deg from its reference (bound {} deg)",
                rollnash_model::index::COORD_NAMES[c],
                fmt_fixed(e.to_degrees(), 1),
                fmt_num(opts.max_angle_error_deg)
            ));
        }
    }
    None
}

/// Like [`simulate`], recording into `buffer` (cleared first, its capacity reused), which is returned
/// inside the [`SimResult`]; lets a sweep reuse one set of buffers per thread.
pub fn simulate_into<C: Controller + ?Sized>(
    plant: &Model,
    real: &Realization,
    controller: &mut C,
    opts: &SimOptions,
    mut buffer: Trajectory,
) -> SimResult {
    // A hand-built Realization with short arrays runs over what it has (and is not `completed`).
    let m = real.samples.min(real.refs.len()).min(real.w.len());
    let dt = 1.0 / real.f_s;
    buffer.clear();
    buffer.f_s = real.f_s;
    buffer.reserve(m);
    let traj = &mut buffer;
    let mut flags = Flags::default();
    let mut x = real.x0;
    let mut slack: Option<SlackFlag> = None;

    if let Some(reason) = real.refs.first().and_then(|xr| out_of_bounds(&x, xr, opts)) {
        flags.diverged = Some(EventFlag {
            t_s: 0.0,
            sample: 0,
            reason: format!("start state: {reason}"),
        });
    } else {
        for j in 0..m {
            let t_j = j as f64 * dt;
            let refs = &real.refs[j..];
            let start = Instant::now();
            let result = controller.control(j, &x, refs);
            let elapsed = start.elapsed().as_secs_f64();
            let u = match result {
                Ok(u) => u,
                Err(e) => {
                    flags.controller_error = Some(EventFlag {
                        t_s: t_j,
                        sample: j,
                        reason: e.to_string(),
                    });
                    break;
                }
            };
            if let Some(k) = u.iter().position(|v| !v.is_finite()) {
                flags.controller_error = Some(EventFlag {
                    t_s: t_j,
                    sample: j,
                    reason: format!("non-finite input u[{k}] = {}", u[k]),
                });
                break;
            }
            let w = real.w[j];
            let tension = match plant.cable_tensions(&x, &u, &w) {
                Ok(t) => t,
                Err(e) => {
                    flags.diverged = Some(EventFlag {
                        t_s: t_j,
                        sample: j,
                        reason: format!("cable tensions: {e}"),
                    });
                    break;
                }
            };
            // A finite state can still give non-finite tensions (rates near overflow): the
            // taut-cable model has lost meaning there, so the run stops as diverged.
            if let Some(i) = tension.iter().position(|t| !t.is_finite()) {
                flags.diverged = Some(EventFlag {
                    t_s: t_j,
                    sample: j,
                    reason: format!("cable tension T_{} = {} is not finite", i + 1, tension[i]),
                });
                break;
            }
            if tension[0] <= 0.0 || tension[1] <= 0.0 {
                match &mut slack {
                    Some(s) => s.count += 1,
                    None => {
                        slack = Some(SlackFlag {
                            first_t_s: t_j,
                            first_sample: j,
                            first_cable: if tension[0] <= 0.0 { 1 } else { 2 },
                            count: 1,
                        })
                    }
                }
            }
            let (q, _) = split_state(&x);
            traj.x.push(x);
            traj.u.push(u);
            traj.w.push(w);
            traj.x_ref.push(refs[0]);
            traj.tension.push(tension);
            traj.bodies.push(plant.positions(&q));
            traj.solve_s.push(elapsed);

            match rk4(|s| plant.dynamics(s, &u, &w), &x, dt, opts.substeps) {
                Ok(next) => x = next,
                Err(e) => {
                    flags.diverged = Some(EventFlag {
                        t_s: t_j + dt,
                        sample: j + 1,
                        reason: format!("dynamics over [{t_j}, {}] s: {e}", t_j + dt),
                    });
                    break;
                }
            }
            // refs has M + N >= M + 1 entries; past its end the last reference is used.
            let xr = real
                .refs
                .get(j + 1)
                .or(real.refs.last())
                .unwrap_or(&refs[0]);
            if let Some(reason) = out_of_bounds(&x, xr, opts) {
                flags.diverged = Some(EventFlag {
                    t_s: (j + 1) as f64 * dt,
                    sample: j + 1,
                    reason,
                });
                break;
            }
        }
    }
    flags.samples = traj.len();
    flags.completed = traj.len() == real.samples;
    flags.slack = slack;
    let metrics = compute_metrics(traj, &real.design, flags);
    let solve_time = SolveTimeStats::from_times(&traj.solve_s, dt);
    SimResult {
        scenario: real.name.clone(),
        controller: controller.name().to_string(),
        trajectory: buffer,
        design: real.design,
        metrics,
        plant_trim: None,
        solve_time,
    }
}
