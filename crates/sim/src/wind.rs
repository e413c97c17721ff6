//! The wind of a scenario's `[wind]` table ([`WindSpec`], docs/robustness.md "Wind") at run time:
//! the air velocity at each control sample, and the quadratic drag it puts on the payload and on
//! every drone.
//!
//! Air velocity (ground frame, m/s) at the control samples t_j = j / f_s, j = 0..M-1, held over
//! each control period: `v_air[j] = steady + gust(t_j) + turbulence[j]`.
//!
//! - Gust ([`gust_velocity`]): the 1-cosine discrete gust of EASA CS-25.341(a),
//!   v(t) = A/2 (1 - cos(pi (t - t0) / H)) on [t0, t0 + 2H], 0 elsewhere (peak A at t0 + H).
//! - Turbulence: the Dryden model of MIL-F-8785C (3.7.2, low altitude h < 1000 ft), frozen and
//!   carried past the formation at the airspeed V (Taylor's hypothesis). With h in feet and W20
//!   the wind speed at 20 ft ([`dryden_scales`]): L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2
//!   (ft, converted to m), sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w /
//!   (0.177 + 0.000823 h)^0.4. One-sided temporal PSDs ([`dryden_psd`], omega in rad/s,
//!   int_0^inf Phi d omega = sigma^2), with tau = L / V:
//!
//!   ```text
//!   Phi_u(omega) = sigma_u^2 (2 tau_u / pi) / (1 + (tau_u omega)^2)
//!   Phi_v(omega) = sigma_v^2 (tau_v / pi) (1 + 3 (tau_v omega)^2) / (1 + (tau_v omega)^2)^2
//!   Phi_w(omega) likewise with tau_w, sigma_w
//!   ```
//!
//!   (the spatial forms of MIL-F-8785C at Omega = omega / V, divided by V). Each component is the
//!   output of its shaping filter driven by white noise, discretized exactly at the control
//!   period dt = 1 / f_s, so that the sampled sequence has exactly the autocovariance of the
//!   continuous process at the sample times:
//!
//!   ```text
//!   u (first order), R_u(t) = sigma_u^2 e^{-|t|/tau_u}: the Gauss-Markov recursion
//!     u[k+1] = a u[k] + sigma_u sqrt(1 - a^2) n[k],  a = e^{-dt/tau_u},  u[0] = sigma_u n
//!   v, w (second order, double pole), R(t) = sigma^2 e^{-|t|/tau} (1 - |t| / (2 tau)):
//!     H(s) = sigma sqrt(tau) (1 + sqrt(3) tau s) / (1 + tau s)^2, realized by the state z of
//!     z1' = -z1/tau + n, z2' = -z2/tau + z1 (scaled to unit stationary variances), x = dt/tau:
//!     A_d = e^{A dt} = e^{-x} [[1, 0], [sqrt(2) x, 1]]
//!     Q_d = int_0^dt e^{As} B B^T e^{A^T s} ds = [[P1(2x), P2(2x)/sqrt(2)], [P2(2x)/sqrt(2), P3(2x)]]
//!     z[k+1] = A_d z[k] + chol(Q_d) n[k],  z[0] = chol(P) n,  P = [[1, 1/sqrt(2)], [1/sqrt(2), 1]]
//!     output sigma (sqrt(3/2) z1 + (1 - sqrt(3))/2 z2)
//!   ```
//!
//!   with P_m the regularized lower incomplete gamma function, P_m(y) = 1 - e^{-y} sum_{k<m}
//!   y^k/k!, evaluated without cancellation (its series for small y).
//!
//!   u points along `heading_deg` in the horizontal plane, v 90 degrees to its left (horizontal),
//!   w up; they are mapped to the ground frame. The noise comes from
//!   `rand_chacha::ChaCha8Rng::seed_from_u64(turbulence.seed)` through
//!   `rand_distr::Normal::new(0.0, 1.0)`, its own stream (the disturbance's and the sensors'
//!   seeds do not change it), in this order: the stationary start (u, then v's two states, then
//!   w's two states: 5 draws) gives sample 0; then for each later sample the noises of the step
//!   into it, in the same order (u, v1, v2, w1, w2). Anyone with those two crates can regenerate
//!   the exact sequence.
//!
//! Drag ([`drag_force`], [`Drag`]): F = 1/2 rho_air C_D A |v_rel| v_rel, v_rel = v_air - v_body,
//! isotropic, on the payload (its C_D A) and on each drone (the drones' C_D A), at every RK4 stage
//! of the plant, with the bodies' velocities from [`rollnash_model::Fleet::velocities_into`].

use crate::error::{ScenarioError, fmt_num};
use crate::limits::MAX_SAMPLES;
use crate::practical::{DragSpec, GustSpec, TurbulenceSpec, WindSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rollnash_model::{Fleet, FleetError, MAX_DRONES};

/// One foot in metres (exact, international foot).
pub const FOOT_M: f64 = 0.3048;

fn invalid(field: &str, value: impl std::fmt::Display, reason: &str) -> ScenarioError {
    ScenarioError::InvalidField {
        field: field.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

/// The 1-cosine gust's air velocity at time `t` (s): A/2 (1 - cos(pi (t - t0) / H)) for
/// t0 <= t <= t0 + 2H, else 0 (t0 = `start_s`, H = `gradient_s`, A = `amplitude_m_s`).
pub fn gust_velocity(gust: &GustSpec, t: f64) -> [f64; 3] {
    let s = t - gust.start_s;
    if s >= 0.0 && s <= 2.0 * gust.gradient_s {
        let f = 0.5 * (1.0 - (std::f64::consts::PI * s / gust.gradient_s).cos());
        gust.amplitude_m_s.map(|a| a * f)
    } else {
        [0.0; 3]
    }
}

/// The Dryden turbulence's intensities and scale lengths (MIL-F-8785C, low altitude; module
/// docs), in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenScales {
    /// Longitudinal intensity sigma_u (m/s).
    pub sigma_u: f64,
    /// Lateral intensity sigma_v (m/s).
    pub sigma_v: f64,
    /// Vertical intensity sigma_w (m/s).
    pub sigma_w: f64,
    /// Longitudinal scale length L_u (m).
    pub l_u: f64,
    /// Lateral scale length L_v (m).
    pub l_v: f64,
    /// Vertical scale length L_w (m).
    pub l_w: f64,
    /// The speed V at which the frozen field passes (m/s).
    pub airspeed: f64,
}

impl DrydenScales {
    /// (sigma, L) of component 0 (u), 1 (v) or 2 (w); None for another index.
    pub fn component(&self, component: usize) -> Option<(f64, f64)> {
        match component {
            0 => Some((self.sigma_u, self.l_u)),
            1 => Some((self.sigma_v, self.l_v)),
            2 => Some((self.sigma_w, self.l_w)),
            _ => None,
        }
    }
}

/// The scales of `spec` (MIL-F-8785C low-altitude form, module docs): with h = altitude in feet,
/// L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2, sigma_w = 0.1 W20,
/// sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, lengths returned in metres. For a
/// validated spec ([`WindSpec::validate`]); a spec without W20 gives NaN intensities.
pub fn dryden_scales(spec: &TurbulenceSpec) -> DrydenScales {
    let h_ft = spec.altitude_m / FOOT_M;
    let d = 0.177 + 0.000823 * h_ft;
    let sigma_w = 0.1 * spec.w20();
    let sigma_uv = sigma_w / d.powf(0.4);
    let l_uv = h_ft / d.powf(1.2) * FOOT_M;
    DrydenScales {
        sigma_u: sigma_uv,
        sigma_v: sigma_uv,
        sigma_w,
        l_u: l_uv,
        l_v: l_uv,
        // h feet is altitude_m metres: no round trip through feet.
        l_w: spec.altitude_m,
        airspeed: spec.airspeed(),
    }
}

/// The one-sided temporal PSD of component 0 (u), 1 (v) or 2 (w) at `omega_rad_s` (rad/s), in
/// (m/s)^2 / (rad/s): int_0^inf Phi(omega) d omega = sigma^2 (module docs). Even in omega; NaN
/// for a component index above 2.
pub fn dryden_psd(scales: &DrydenScales, component: usize, omega_rad_s: f64) -> f64 {
    let Some((sigma, l)) = scales.component(component) else {
        return f64::NAN;
    };
    let tau = l / scales.airspeed;
    let x2 = (tau * omega_rad_s) * (tau * omega_rad_s);
    let pi = std::f64::consts::PI;
    if component == 0 {
        sigma * sigma * (2.0 * tau / pi) / (1.0 + x2)
    } else {
        sigma * sigma * (tau / pi) * (1.0 + 3.0 * x2) / ((1.0 + x2) * (1.0 + x2))
    }
}

/// P(m, y) = 1 - e^{-y} sum_{k<m} y^k / k!, the regularized lower incomplete gamma function of
/// integer order m >= 1, for y >= 0, without cancellation: for y <= 2 its series
/// e^{-y} sum_{k>=m} y^k / k! (positive terms), above that the closed form (whose subtraction
/// loses at most a factor e^{-2} 5 / 0.32 < 3 of relative accuracy at m = 3).
fn lower_gamma_p(m: u32, y: f64) -> f64 {
    if m == 1 {
        return -(-y).exp_m1();
    }
    let e = (-y).exp();
    if y <= 2.0 {
        // First term y^m / m!.
        let mut term = 1.0;
        for k in 1..=m {
            term *= y / f64::from(k);
        }
        let mut sum = 0.0;
        let mut k = m;
        while term > sum * 1e-17 && k < m + 60 {
            sum += term;
            k += 1;
            term *= y / f64::from(k);
        }
        e * sum
    } else if e == 0.0 {
        // y is so large (> 745) that e^{-y} y^k underflows for every k < m (or y is infinite).
        1.0
    } else {
        let mut term = 1.0;
        let mut sum = 0.0;
        for k in 0..m {
            if k > 0 {
                term *= y / f64::from(k);
            }
            sum += term;
        }
        1.0 - e * sum
    }
}

/// The exact one-step discretization of the Dryden shaping filters at x = dt / tau (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Discrete {
    /// u: a = e^{-x} and b = sqrt(1 - a^2).
    a: f64,
    b: f64,
    /// v, w: A_d = e^{-x} [[1, 0], [sqrt(2) x, 1]] (a, its (2, 1) entry) ...
    ad21: f64,
    /// ... and the Cholesky factor of Q_d, [[l11, 0], [l21, l22]].
    l11: f64,
    l21: f64,
    l22: f64,
}

impl Discrete {
    fn new(x: f64) -> Self {
        let a = (-x).exp();
        let b = (-(-2.0 * x).exp_m1()).sqrt();
        // x e^{-x}: 0 once e^{-x} underflows (so an infinite x gives 0, not NaN).
        let ad21 = if a == 0.0 {
            0.0
        } else {
            std::f64::consts::SQRT_2 * x * a
        };
        let y = 2.0 * x;
        let (q11, q21, q22) = (
            lower_gamma_p(1, y),
            lower_gamma_p(2, y) / std::f64::consts::SQRT_2,
            lower_gamma_p(3, y),
        );
        let l11 = q11.sqrt();
        let l21 = if l11 > 0.0 { q21 / l11 } else { 0.0 };
        // Q_d is positive definite (Cauchy-Schwarz on 1 and s over [0, dt]); max() only guards
        // the last bit.
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        Self {
            a,
            b,
            ad21,
            l11,
            l21,
            l22,
        }
    }
}

/// The output weights of the second-order filter's scaled state: sqrt(3/2) and (1 - sqrt(3))/2.
const C1: f64 = 1.224_744_871_391_589;
const C2: f64 = -0.366_025_403_784_438_6;

/// The Dryden turbulence (ground frame, m/s) at every control sample of `out` (period `dt`),
/// added to it (module docs: filters, draw order).
fn add_turbulence(
    spec: &TurbulenceSpec,
    dt: f64,
    out: &mut [[f64; 3]],
) -> Result<(), ScenarioError> {
    let s = dryden_scales(spec);
    let x = |l: f64| s.airspeed * dt / l;
    let (du, dv, dw) = (
        Discrete::new(x(s.l_u)),
        Discrete::new(x(s.l_v)),
        Discrete::new(x(s.l_w)),
    );
    let normal =
        Normal::new(0.0, 1.0).map_err(|e| invalid("wind.turbulence", "{}", &e.to_string()))?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut n = || normal.sample(&mut rng);
    let (ch, sh) = heading(spec.heading_deg);
    let r = std::f64::consts::FRAC_1_SQRT_2;
    // Stationary start: u ~ N(0, 1) (scaled by sigma_u at output), z ~ N(0, [[1, r], [r, 1]]).
    let mut u = n();
    let stationary = |n1: f64, n2: f64| [n1, r * n1 + r * n2];
    let (v1, v2) = (n(), n());
    let mut zv = stationary(v1, v2);
    let (w1, w2) = (n(), n());
    let mut zw = stationary(w1, w2);
    let step2 = |z: [f64; 2], d: &Discrete, n1: f64, n2: f64| {
        [
            d.a * z[0] + d.l11 * n1,
            d.ad21 * z[0] + d.a * z[1] + d.l21 * n1 + d.l22 * n2,
        ]
    };
    for (j, o) in out.iter_mut().enumerate() {
        if j > 0 {
            u = du.a * u + du.b * n();
            let (v1, v2) = (n(), n());
            zv = step2(zv, &dv, v1, v2);
            let (w1, w2) = (n(), n());
            zw = step2(zw, &dw, w1, w2);
        }
        let tu = s.sigma_u * u;
        let tv = s.sigma_v * (C1 * zv[0] + C2 * zv[1]);
        let tw = s.sigma_w * (C1 * zw[0] + C2 * zw[1]);
        o[0] += ch * tu - sh * tv;
        o[1] += sh * tu + ch * tv;
        o[2] += tw;
    }
    Ok(())
}

/// cos and sin of a heading in degrees, exact at multiples of 90 degrees.
fn heading(deg: f64) -> (f64, f64) {
    let r = deg.rem_euclid(360.0);
    if r == 0.0 {
        (1.0, 0.0)
    } else if r == 90.0 {
        (0.0, 1.0)
    } else if r == 180.0 {
        (-1.0, 0.0)
    } else if r == 270.0 {
        (0.0, -1.0)
    } else {
        let (s, c) = deg.to_radians().sin_cos();
        (c, s)
    }
}

/// The air velocity (ground frame, m/s) at each control sample t_j = j / f_s, j = 0..samples-1,
/// held over its period: `steady + gust(t_j) + turbulence[j]` (module docs).
///
/// # Errors
/// [`ScenarioError::InvalidField`]: any `wind.*` field that [`WindSpec::validate`] rejects;
/// `f_s` not finite and > 0; `samples` above [`crate::limits::MAX_SAMPLES`]; `wind` when a sample
/// is not finite (the sum overflows).
pub fn air_velocity(
    spec: &WindSpec,
    f_s: f64,
    samples: usize,
) -> Result<Vec<[f64; 3]>, ScenarioError> {
    spec.validate()?;
    if !(f_s.is_finite() && f_s > 0.0) {
        return Err(invalid("f_s", fmt_num(f_s), "must be finite and > 0"));
    }
    if samples > MAX_SAMPLES {
        return Err(invalid(
            "samples",
            samples,
            &format!("must be at most {MAX_SAMPLES} (rollnash_scenarios::limits::MAX_SAMPLES)"),
        ));
    }
    let mut out = vec![spec.steady_m_s; samples];
    if let Some(g) = &spec.gust {
        for (j, o) in out.iter_mut().enumerate() {
            let v = gust_velocity(g, j as f64 / f_s);
            for i in 0..3 {
                o[i] += v[i];
            }
        }
    }
    if let Some(t) = &spec.turbulence {
        add_turbulence(t, 1.0 / f_s, &mut out)?;
    }
    if let Some((j, v)) = out
        .iter()
        .enumerate()
        .find(|(_, v)| !v.iter().all(|c| c.is_finite()))
    {
        return Err(invalid(
            "wind",
            format!("[{}, {}, {}]", fmt_num(v[0]), fmt_num(v[1]), fmt_num(v[2])),
            &format!(
                "the air velocity at sample {j} is not finite (steady + gust + turbulence overflows)"
            ),
        ));
    }
    Ok(out)
}

/// The quadratic drag on a body: F = 1/2 rho_air C_D A |v_rel| v_rel (N), v_rel = v_air - v_body
/// (ground frame, m/s); `rho_air` in kg/m^3, `cd_area` (C_D A) in m^2.
pub fn drag_force(rho_air: f64, cd_area: f64, v_air: &[f64; 3], v_body: &[f64; 3]) -> [f64; 3] {
    let r: [f64; 3] = core::array::from_fn(|i| v_air[i] - v_body[i]);
    let speed = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let k = 0.5 * rho_air * cd_area * speed;
    r.map(|v| k * v)
}

/// The drag on the payload and on every drone at a state, allocation-free: the closed loop calls
/// [`Drag::forces`] at every RK4 stage (the bodies' velocities change within a control period,
/// the air velocity is held).
#[derive(Clone, Debug, PartialEq)]
pub struct Drag {
    rho_air: f64,
    payload_cd_area: f64,
    drone_cd_area: f64,
    /// The drones' velocities (sized at setup).
    velocities: Vec<[f64; 3]>,
}

impl Drag {
    /// The drag model of `spec` (validated by [`WindSpec::validate`]) for `drones` drones (at most
    /// [`rollnash_model::MAX_DRONES`] buffers are made; a larger count fails in [`Drag::forces`]).
    pub fn new(spec: &DragSpec, drones: usize) -> Self {
        Self {
            rho_air: spec.air_density_kg_m3,
            payload_cd_area: spec.payload_cd_area_m2,
            drone_cd_area: spec.drone_cd_area_m2,
            velocities: vec![[0.0; 3]; drones.min(MAX_DRONES)],
        }
    }

    /// Overwrites `payload_force` with the drag on the payload and `drone_forces` (one per drone,
    /// Drone 1 first) with the drag on each drone, at state `x` of `fleet` in the air velocity
    /// `v_air` (ground frame, m/s): [`drag_force`] with each body's velocity from
    /// [`Fleet::velocities_into`]. Add the payload's to the disturbance w and hand the drones' to
    /// [`rollnash_model::FleetWork::set_drone_forces`]. Allocation-free.
    ///
    /// # Errors
    /// [`FleetError::Length`] for an `x` or `drone_forces` of the wrong length, or a fleet whose
    /// drone count is not the one given to [`Drag::new`] (`"drag buffers"`);
    /// [`FleetError::NonFinite`] (`"air velocity"`) for a NaN or infinite `v_air`.
    pub fn forces(
        &mut self,
        fleet: &Fleet,
        x: &[f64],
        v_air: &[f64; 3],
        payload_force: &mut [f64; 3],
        drone_forces: &mut [[f64; 3]],
    ) -> Result<(), FleetError> {
        let n = fleet.layout().drones();
        if self.velocities.len() != n {
            return Err(FleetError::Length {
                what: "drag buffers",
                expected: n,
                found: self.velocities.len(),
            });
        }
        if drone_forces.len() != n {
            return Err(FleetError::Length {
                what: "drone forces",
                expected: n,
                found: drone_forces.len(),
            });
        }
        if let Some(i) = v_air.iter().position(|v| !v.is_finite()) {
            return Err(FleetError::NonFinite {
                what: "air velocity",
                index: i,
                name: format!("v_air.{}", ["x", "y", "z"][i]),
            });
        }
        let v_p = fleet.velocities_into(x, &mut self.velocities)?;
        *payload_force = drag_force(self.rho_air, self.payload_cd_area, v_air, &v_p);
        for (f, v) in drone_forces.iter_mut().zip(&self.velocities) {
            *f = drag_force(self.rho_air, self.drone_cd_area, v_air, v);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q_d against a composite Simpson rule of its integrand, in the scaled coordinates
    /// (z1 = sqrt(2/tau) x1, z2 = 2 tau^{-3/2} x2, so that the stationary covariance is
    /// [[1, 1/sqrt 2], [1/sqrt 2, 1]]): with s' = s / tau the integrand is
    /// e^{-2 s'} [[2, 2 sqrt2 s'], [2 sqrt2 s', 4 s'^2]] over s' in [0, x]; and the stationary
    /// covariance is kept by one step.
    #[test]
    fn noise_covariance_is_the_integral_and_keeps_the_stationary_covariance() {
        for x in [1e-6, 1e-3, 0.0154, 0.3, 1.0, 2.5, 7.0, 40.0] {
            let d = Discrete::new(x);
            let q = [d.l11 * d.l11, d.l11 * d.l21, d.l21 * d.l21 + d.l22 * d.l22];
            let m = 20_000;
            let h = x / m as f64;
            let f = |s: f64| {
                let e = (-2.0 * s).exp();
                [
                    2.0 * e,
                    2.0 * std::f64::consts::SQRT_2 * s * e,
                    4.0 * s * s * e,
                ]
            };
            let mut sum = [0.0; 3];
            for i in 0..=m {
                let w = if i == 0 || i == m {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let v = f(i as f64 * h);
                for c in 0..3 {
                    sum[c] += w * v[c] * h / 3.0;
                }
            }
            for c in 0..3 {
                let rel = (q[c] - sum[c]).abs() / sum[c].abs().max(1e-300);
                // Simpson's error h^4 max|f''''| / 180 relative, plus round-off of m terms.
                assert!(
                    rel < 1e-9,
                    "x = {x}, entry {c}: {} vs {} ({rel:e})",
                    q[c],
                    sum[c]
                );
            }
            // P = A_d P A_d^T + Q_d for P = [[1, r], [r, 1]].
            let r = std::f64::consts::FRAC_1_SQRT_2;
            let (a, b) = (d.a, d.ad21);
            let p11 = a * a + q[0];
            let p21 = a * (b + a * r) + q[1];
            let p22 = b * b + 2.0 * a * b * r + a * a + q[2];
            assert!((p11 - 1.0).abs() < 1e-15, "x = {x}: {p11}");
            assert!((p21 - r).abs() < 1e-15, "x = {x}: {p21}");
            assert!((p22 - 1.0).abs() < 1e-15, "x = {x}: {p22}");
            // u's recursion keeps unit variance.
            assert!((d.a * d.a + d.b * d.b - 1.0).abs() < 1e-15);
        }
    }

    /// The discrete output's autocovariance c A_d^m P c^T equals the continuous
    /// sigma^2 e^{-t/tau} (1 - t / (2 tau)) at t = m dt, and u's a^m equals e^{-t/tau}.
    #[test]
    fn sampled_autocovariance_is_the_continuous_one() {
        let x = 0.0154;
        let d = Discrete::new(x);
        let r = std::f64::consts::FRAC_1_SQRT_2;
        // The columns of A_d^m P (col[k] is column k), starting from P.
        let mut col = [[1.0, r], [r, 1.0]];
        for m in 0..400 {
            let cov =
                C1 * (C1 * col[0][0] + C2 * col[0][1]) + C2 * (C1 * col[1][0] + C2 * col[1][1]);
            let t = m as f64 * x;
            let exact = (-t).exp() * (1.0 - 0.5 * t);
            assert!((cov - exact).abs() < 1e-13, "lag {m}: {cov} vs {exact}");
            // A_d^{m+1} P = A_d (A_d^m P): A_d on each column.
            for c in &mut col {
                *c = [d.a * c[0], d.ad21 * c[0] + d.a * c[1]];
            }
        }
        assert!((d.a.powi(100) - (-100.0 * x).exp()).abs() < 1e-14);
    }

    #[test]
    fn incomplete_gamma_is_continuous_across_the_switch() {
        for m in [2, 3] {
            let below = lower_gamma_p(m, 2.0);
            let above = lower_gamma_p(m, 2.0 + 1e-12);
            assert!((below - above).abs() < 1e-11 * below, "m = {m}");
        }
        assert_eq!(lower_gamma_p(3, f64::INFINITY), 1.0);
        assert_eq!(lower_gamma_p(2, 0.0), 0.0);
        // P(3, y) ~ y^3 / 6 for small y.
        let y = 1e-5;
        assert!((lower_gamma_p(3, y) / (y * y * y / 6.0) - 1.0).abs() < 1e-5);
    }
}
