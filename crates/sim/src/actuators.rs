//! Actuator limits at run time (docs/robustness.md, "Actuators"): the per-input box
//! [`ActuatorLimits`] derived from a scenario's [`ActuatorSpec`] and the drones' trim, and the
//! allocation-free clamp [`Saturation`] that the plant applies to every commanded input and that
//! counts, per input, how often it bit.
//!
//! The rotor model (an X quadrotor, four rotors of thrust f_i in [f_min, f_max], arm length l from
//! the centre to a rotor, drag torque k_tau f_i per rotor):
//!
//! - Fz = f_1 + f_2 + f_3 + f_4, so Fz in [4 f_min, 4 f_max].
//! - The X layout puts every rotor at l / sqrt 2 from both body axes, so
//!   Mx = (l / sqrt 2)(f_1 - f_2 - f_3 + f_4) (and My likewise with its own signs) and
//!   Mz = k_tau (f_1 - f_2 + f_3 - f_4).
//! - Around the hover thrust per rotor f_h = Fz_trim / 4, each rotor can move by
//!   delta = min(f_h - f_min, f_max - f_h) in either direction without leaving its range; with
//!   every rotor moved by +-delta, |Mx|, |My| <= 4 (l / sqrt 2) delta and |Mz| <= 4 k_tau delta,
//!   and these bounds hold whatever the other moments (a conservative, decoupled box: the exact
//!   reachable set is a polytope that trades the moments against each other and against Fz).
//!
//! References: R. Mahony, V. Kumar, P. Corke, "Multirotor aerial vehicles", IEEE Robotics &
//! Automation Magazine 19(3), 2012 (the rotor-to-wrench map); the defaults of [`ActuatorSpec`].
//!
//! The limits are the plant's: the controllers do not know them, so a saturated command shows up
//! as the clamped-sample fraction of [`Saturation::fractions`], not as a constraint of the design.

use crate::error::{ScenarioError, fmt_num};
use crate::practical::ActuatorSpec;
use serde::Serialize;

/// Inputs per drone, in the order [Fz, Mx, My, Mz].
const INPUTS_PER_DRONE: usize = 4;

fn invalid(field: &str, value: impl std::fmt::Display, reason: String) -> ScenarioError {
    ScenarioError::InvalidField {
        field: field.to_string(),
        value: value.to_string(),
        reason,
    }
}

/// The applied-input box of N drones: input r is kept in `[lower[r], upper[r]]` (4N entries, drone
/// order, [Fz (N), Mx, My, Mz (N m)] per drone, absolute inputs, not deviations from the trim).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActuatorLimits {
    /// Lower limit of each input.
    pub lower: Vec<f64>,
    /// Upper limit of each input.
    pub upper: Vec<f64>,
}

impl ActuatorLimits {
    /// The limits of the rotor model of `spec` (module docs) at the trim input `trim_u` (4N
    /// entries, drone order): per drone j, `f_h = trim_u[4j] / 4`,
    /// delta = min(f_h - f_min, f_max - f_h); Fz in [4 f_min, 4 f_max] (or the explicit
    /// `fz_min_n` / `fz_max_n`), |Mx|, |My| <= 4 (arm / sqrt 2) delta and |Mz| <= 4 k_tau delta
    /// (or the explicit `moment_max_nm`).
    ///
    /// # Errors
    /// [`ScenarioError::InvalidField`], naming the `actuators.*` field and the numbers: an invalid
    /// spec ([`ActuatorSpec::validate`]); `trim_u` empty, not a multiple of 4 long or not finite;
    /// a drone's trim thrust outside the thrust range or a trim moment outside its limit (the
    /// formation cannot hover); a headroom delta <= 0 (the rotors have no margin at hover).
    pub fn from_spec(spec: &ActuatorSpec, trim_u: &[f64]) -> Result<Self, ScenarioError> {
        spec.validate()?;
        if trim_u.is_empty() || !trim_u.len().is_multiple_of(INPUTS_PER_DRONE) {
            return Err(invalid(
                "actuators",
                format!("a trim input of {} entries", trim_u.len()),
                "the limits need the trim input of N >= 1 drones, 4 entries [Fz, Mx, My, Mz] per drone".to_string(),
            ));
        }
        if let Some((i, v)) = trim_u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(invalid(
                "actuators",
                format!("trim input entry {i} = {}", fmt_num(*v)),
                "the trim input must be finite".to_string(),
            ));
        }
        let (f_min, f_max) = (spec.rotor_thrust_min_n, spec.rotor_thrust_max_n);
        let (fz_lo, lo_field) = match spec.fz_min_n {
            Some(v) => (v, "actuators.fz_min_n"),
            None => (4.0 * f_min, "actuators.rotor_thrust_min_n"),
        };
        let (fz_hi, hi_field) = match spec.fz_max_n {
            Some(v) => (v, "actuators.fz_max_n"),
            None => (4.0 * f_max, "actuators.rotor_thrust_max_n"),
        };
        let how = |explicit: bool, rotor: &str| {
            if explicit {
                String::new()
            } else {
                format!(" (4 * actuators.{rotor})")
            }
        };
        let mut lower = Vec::with_capacity(trim_u.len());
        let mut upper = Vec::with_capacity(trim_u.len());
        for (j, u) in trim_u.chunks_exact(INPUTS_PER_DRONE).enumerate() {
            let fz = u[0];
            if fz > fz_hi {
                return Err(invalid(
                    hi_field,
                    fmt_num(if spec.fz_max_n.is_some() {
                        fz_hi
                    } else {
                        f_max
                    }),
                    format!(
                        "drone {}'s trim thrust {} N is above actuators Fz_max = {} N{}: the formation cannot hover",
                        j + 1,
                        fmt_num(fz),
                        fmt_num(fz_hi),
                        how(spec.fz_max_n.is_some(), "rotor_thrust_max_n"),
                    ),
                ));
            }
            if fz < fz_lo {
                return Err(invalid(
                    lo_field,
                    fmt_num(if spec.fz_min_n.is_some() {
                        fz_lo
                    } else {
                        f_min
                    }),
                    format!(
                        "drone {}'s trim thrust {} N is below actuators Fz_min = {} N{}: the formation cannot hover",
                        j + 1,
                        fmt_num(fz),
                        fmt_num(fz_lo),
                        how(spec.fz_min_n.is_some(), "rotor_thrust_min_n"),
                    ),
                ));
            }
            let f_h = fz / 4.0;
            let (down, up) = (f_h - f_min, f_max - f_h);
            let delta = down.min(up);
            // The rotor limit that binds at hover: the field to name when the moments are short.
            let (rotor_field, rotor_value) = if up <= down {
                ("actuators.rotor_thrust_max_n", f_max)
            } else {
                ("actuators.rotor_thrust_min_n", f_min)
            };
            let moment_max = match spec.moment_max_nm {
                Some(m) => m,
                None => {
                    if delta.is_nan() || delta <= 0.0 {
                        return Err(invalid(
                            rotor_field,
                            fmt_num(rotor_value),
                            format!(
                                "drone {}'s hover thrust per rotor f_h = {} N leaves no headroom delta = min(f_h - f_min, f_max - f_h) = {} N in [f_min, f_max] = [{}, {}] N: the rotors cannot make a moment at hover",
                                j + 1,
                                fmt_num(f_h),
                                fmt_num(delta),
                                fmt_num(f_min),
                                fmt_num(f_max),
                            ),
                        ));
                    }
                    let roll_pitch = 4.0 * spec.arm_m / std::f64::consts::SQRT_2 * delta;
                    [
                        roll_pitch,
                        roll_pitch,
                        4.0 * spec.torque_coefficient_m * delta,
                    ]
                }
            };
            // A trim that needs more moment than the rotors give cannot hover either (the
            // paper's trims have zero moments; a tilted formation may not).
            for (i, (&m, &max)) in u[1..].iter().zip(&moment_max).enumerate() {
                if m.abs() > max {
                    let (field, value) = match spec.moment_max_nm {
                        Some(_) => (format!("actuators.moment_max_nm[{i}]"), max),
                        None => (rotor_field.to_string(), rotor_value),
                    };
                    return Err(invalid(
                        &field,
                        fmt_num(value),
                        format!(
                            "drone {}'s trim {} = {} N m is outside the limit +-{} N m: the formation cannot hover",
                            j + 1,
                            ["Mx", "My", "Mz"][i],
                            fmt_num(m),
                            fmt_num(max),
                        ),
                    ));
                }
            }
            lower.extend_from_slice(&[fz_lo, -moment_max[0], -moment_max[1], -moment_max[2]]);
            upper.extend_from_slice(&[fz_hi, moment_max[0], moment_max[1], moment_max[2]]);
        }
        Ok(Self { lower, upper })
    }

    /// The number of inputs (4N).
    pub fn len(&self) -> usize {
        self.lower.len().min(self.upper.len())
    }

    /// True when there is no input.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The plant's input clamp with its per-input count of clamped samples. [`Saturation::apply`]
/// allocates nothing (the counters are sized in [`Saturation::new`]).
#[derive(Clone, Debug)]
pub struct Saturation {
    limits: ActuatorLimits,
    counts: Vec<usize>,
    samples: usize,
}

impl Saturation {
    /// A clamp for `limits`, no sample counted yet.
    pub fn new(limits: ActuatorLimits) -> Self {
        let counts = vec![0; limits.len()];
        Self {
            limits,
            counts,
            samples: 0,
        }
    }

    /// One control sample: `applied[r]` = `commanded[r]` clamped into `[lower[r], upper[r]]`, and
    /// input r's count grows by one when `commanded[r]` was strictly outside that range. A NaN
    /// command is passed through unchanged (the closed loop flags it) and not counted.
    ///
    /// Only the first `limits().len()` inputs are clamped; should the slices be longer (a caller's
    /// bug), the extra entries of `applied` get their commanded values and should they be shorter
    /// the missing inputs are skipped: no panic on any length.
    pub fn apply(&mut self, commanded: &[f64], applied: &mut [f64]) {
        self.samples += 1;
        let limits = self.limits.lower.iter().zip(&self.limits.upper);
        for (((c, a), (&lo, &hi)), n) in commanded
            .iter()
            .zip(applied.iter_mut())
            .zip(limits)
            .zip(&mut self.counts)
        {
            // Not f64::clamp: it panics on lo > hi, which public fields cannot rule out.
            *a = if *c < lo {
                *n += 1;
                lo
            } else if *c > hi {
                *n += 1;
                hi
            } else {
                *c
            };
        }
        let done = self.counts.len();
        if let (Some(c), Some(a)) = (commanded.get(done..), applied.get_mut(done..)) {
            for (a, c) in a.iter_mut().zip(c) {
                *a = *c;
            }
        }
    }

    /// The number of samples [`Saturation::apply`] has seen.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Per input, the samples in which it was clamped.
    pub fn counts(&self) -> &[usize] {
        &self.counts
    }

    /// Per input, the fraction of samples in which it was clamped (count / samples; 0 before the
    /// first sample).
    pub fn fractions(&self) -> Vec<f64> {
        self.counts
            .iter()
            .map(|&c| {
                if self.samples == 0 {
                    0.0
                } else {
                    c as f64 / self.samples as f64
                }
            })
            .collect()
    }

    /// The limits it clamps to.
    pub fn limits(&self) -> &ActuatorLimits {
        &self.limits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_above_upper_does_not_panic() {
        let mut s = Saturation::new(ActuatorLimits {
            lower: vec![1.0],
            upper: vec![0.0],
        });
        let mut a = [0.0];
        s.apply(&[0.5], &mut a);
        assert_eq!(a, [1.0]);
        assert_eq!(s.counts(), &[1]);
    }
}
