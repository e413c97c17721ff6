//! Sensor noise: what the `[sensors]` table of a scenario does to the state the controllers see
//! (docs/robustness.md, "Sensors").
//!
//! At each control sample j the measured state is y[j] = x[j] + b + s * sigma * n[j]: b the
//! constant bias of each state's group, s the `noise_scale`, sigma the group's standard deviation
//! (degrees converted to radians) and n[j] standard normal, drawn once per state in state order,
//! sample after sample, from `ChaCha8Rng::seed_from_u64(sensors.seed)` through
//! `rand_distr::StandardNormal` (rand_chacha 0.10, rand_distr 0.6). The stream is the sensors'
//! own: the disturbance, the packet losses and the turbulence each have their own seed. A state
//! whose sigma is 0 still consumes its draw, so changing one group's sigma leaves the others'
//! noise as it was.

use crate::practical::{SensorGroups, SensorSpec, state_group};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rollnash_model::FleetLayout;

/// The groups' values in SI units (m, m/s, rad, rad/s), in [`SensorGroups::named`]'s order.
fn si(groups: &SensorGroups) -> [f64; 6] {
    [
        groups.position_m,
        groups.velocity_m_s,
        groups.attitude_deg.to_radians(),
        groups.attitude_rate_deg_s.to_radians(),
        groups.cable_angle_deg.to_radians(),
        groups.cable_rate_deg_s.to_radians(),
    ]
}

/// The measurement model of one run (module docs). Allocation-free per sample.
#[derive(Clone, Debug)]
pub struct SensorNoise {
    sigma: Vec<f64>,
    bias: Vec<f64>,
    rng: ChaCha8Rng,
}

impl SensorNoise {
    /// The noise of a validated `spec` for the states of `layout`.
    pub fn new(spec: &SensorSpec, layout: &FleetLayout) -> Self {
        let group = state_group(layout);
        let (sigma, bias) = (si(&spec.sigma), si(&spec.bias));
        Self {
            sigma: group.iter().map(|&g| spec.noise_scale * sigma[g]).collect(),
            bias: group.iter().map(|&g| bias[g]).collect(),
            rng: ChaCha8Rng::seed_from_u64(spec.seed),
        }
    }

    /// The standard deviation of each state's noise (SI units, noise_scale applied).
    pub fn sigma(&self) -> &[f64] {
        &self.sigma
    }

    /// The bias of each state (SI units).
    pub fn bias(&self) -> &[f64] {
        &self.bias
    }

    /// The next measurement of the true state `x` into `y` (same length as the layout's state;
    /// shorter slices are measured over their common length).
    pub fn measure(&mut self, x: &[f64], y: &mut [f64]) {
        for (i, (yi, xi)) in y.iter_mut().zip(x).enumerate() {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            let (s, b) = (
                self.sigma.get(i).copied().unwrap_or(0.0),
                self.bias.get(i).copied().unwrap_or(0.0),
            );
            *yi = xi + b + s * n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_group_sigmas_and_its_own_stream() {
        let lay = FleetLayout::new(2);
        let spec = SensorSpec::default();
        let mut a = SensorNoise::new(&spec, &lay);
        let x = vec![0.5; lay.nx()];
        let (mut y, mut sum2) = (vec![0.0; lay.nx()], vec![0.0; lay.nx()]);
        let m = 20_000;
        for _ in 0..m {
            a.measure(&x, &mut y);
            for i in 0..y.len() {
                sum2[i] += (y[i] - x[i]) * (y[i] - x[i]);
            }
        }
        let names = lay.state_names();
        for (i, s2) in sum2.iter().enumerate() {
            let rms = (s2 / m as f64).sqrt();
            // The sample standard deviation of 20000 normals is within 1 % of sigma at about
            // 1.4 standard errors (se = sigma / sqrt(2 m) = 0.5 %); 3 % is six standard errors.
            assert!(
                (rms / a.sigma()[i] - 1.0).abs() < 0.03,
                "{}: rms {rms} vs sigma {}",
                names[i],
                a.sigma()[i]
            );
        }
        let x1 = names.iter().position(|s| s == "x1").unwrap();
        let theta2 = names.iter().position(|s| s == "theta2").unwrap();
        assert_eq!(a.sigma()[x1], 0.001);
        assert_eq!(a.sigma()[theta2], 0.2_f64.to_radians());
        // Same seed, same bits; another seed, other noise.
        let (mut b, mut c) = (
            SensorNoise::new(&spec, &lay),
            SensorNoise::new(
                &SensorSpec {
                    seed: 9,
                    ..spec.clone()
                },
                &lay,
            ),
        );
        let (mut yb, mut yc, mut yb2) = (
            vec![0.0; lay.nx()],
            vec![0.0; lay.nx()],
            vec![0.0; lay.nx()],
        );
        b.measure(&x, &mut yb);
        c.measure(&x, &mut yc);
        SensorNoise::new(&spec, &lay).measure(&x, &mut yb2);
        assert_eq!(yb, yb2);
        assert_ne!(yb, yc);
    }

    #[test]
    fn a_zero_sigma_keeps_the_other_groups_noise() {
        let lay = FleetLayout::new(3);
        let spec = SensorSpec::default();
        let quiet = SensorSpec {
            sigma: SensorGroups {
                position_m: 0.0,
                ..SensorGroups::SUITE
            },
            bias: SensorGroups {
                attitude_deg: 1.0,
                ..SensorGroups::ZERO
            },
            ..SensorSpec::default()
        };
        let x = vec![0.0; lay.nx()];
        let (mut ya, mut yb) = (vec![0.0; lay.nx()], vec![0.0; lay.nx()]);
        SensorNoise::new(&spec, &lay).measure(&x, &mut ya);
        SensorNoise::new(&quiet, &lay).measure(&x, &mut yb);
        let group = state_group(&lay);
        for i in 0..lay.nx() {
            match group[i] {
                0 => assert_eq!(yb[i], 0.0),
                2 => assert_eq!(yb[i], ya[i] + 1.0_f64.to_radians()),
                _ => assert_eq!(yb[i], ya[i]),
            }
        }
    }
}
