//! The disturbance force on the payload, one value per control sample j = 0..M-1 (held over the
//! control period [j/f_s, (j+1)/f_s)).
//!
//! Generated disturbance (conventions, "Scenarios"): d[j] = A * s[j] + n[j] along one axis, where
//! - s[j] is the 0/1 square wave, computed in integer samples to avoid floating-point drift:
//!   s[j] = 1 iff j >= j_on and (j - j_on) mod j_period < j_on_len, with j_on = round(start_s f_s),
//!   j_period = round(period_s f_s), j_on_len = round(duty period_s f_s) (the paper: 50, 200, 100);
//! - n[j] is white Gaussian noise drawn once per sample, in order j = 0, 1, ..., M-1, from
//!   `rand_chacha::ChaCha8Rng::seed_from_u64(seed)` (rand_chacha 0.10) through
//!   `rand_distr::Normal::new(0.0, sigma_n)` (rand_distr 0.6) and `Distribution::sample`.
//!   Anyone with those two crates can regenerate the exact sequence.
//!
//! Recorded disturbance: a CSV file with header `t,Fx,Fy,Fz` and exactly M rows, row j at
//! t = j / f_s (checked to 1e-6 s), forces in N in the ground frame; read by [`crate::inputs`].

use crate::config::{NoiseSpec, SquareWaveSpec};
use crate::error::{ScenarioError, fmt_num};
use crate::limits::{MAX_WAVE_SAMPLES, checked_samples};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The square wave in samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SquareWaveSamples {
    /// First sample that is on.
    pub j_on: usize,
    /// Period in samples (>= 1).
    pub j_period: usize,
    /// Number of on samples per period.
    pub j_on_len: usize,
}

impl SquareWaveSamples {
    /// Rounds the spec's times to samples at f_s (a validated spec gives j_period >= 1). Times
    /// that are not finite or negative count as 0 samples, times above
    /// [`crate::limits::MAX_WAVE_SAMPLES`] samples as that limit (validation rejects both).
    pub fn from_spec(spec: &SquareWaveSpec, f_s: f64) -> Self {
        let to_samples = |v: f64| {
            let r = v * f_s;
            if r.is_finite() && r > MAX_WAVE_SAMPLES as f64 {
                MAX_WAVE_SAMPLES
            } else {
                checked_samples(r, MAX_WAVE_SAMPLES).unwrap_or(0)
            }
        };
        Self {
            j_on: to_samples(spec.start_s),
            j_period: to_samples(spec.period_s).max(1),
            j_on_len: to_samples(spec.duty * spec.period_s),
        }
    }

    /// Whether the wave is on at sample j.
    pub fn is_on(&self, j: usize) -> bool {
        j >= self.j_on && (j - self.j_on) % self.j_period < self.j_on_len
    }
}

/// Adds the noise sequence n[0..out.len()] of `spec` to `out`, in sample order.
pub fn add_noise(spec: &NoiseSpec, out: &mut [f64]) -> Result<(), ScenarioError> {
    let normal = Normal::new(0.0, spec.sigma_n).map_err(|e| ScenarioError::InvalidField {
        field: "disturbance.noise.sigma_n".to_string(),
        value: fmt_num(spec.sigma_n),
        reason: e.to_string(),
    })?;
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    for v in out.iter_mut() {
        *v += normal.sample(&mut rng);
    }
    Ok(())
}

/// The scalar generated disturbance d[j] (N), j = 0..m-1: square wave plus noise (either may be absent).
pub fn generated_scalar(
    square: Option<&SquareWaveSpec>,
    noise: Option<&NoiseSpec>,
    f_s: f64,
    m: usize,
) -> Result<Vec<f64>, ScenarioError> {
    let mut d = vec![0.0; m];
    if let Some(sq) = square {
        let s = SquareWaveSamples::from_spec(sq, f_s);
        for (j, v) in d.iter_mut().enumerate() {
            if s.is_on(j) {
                *v = sq.amplitude_n;
            }
        }
    }
    if let Some(n) = noise {
        add_noise(n, &mut d)?;
    }
    Ok(d)
}
