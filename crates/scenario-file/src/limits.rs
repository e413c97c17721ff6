//! The documented size limits of a scenario (docs/scenarios.md, "Limits"), checked by
//! [`crate::Scenario::validate`] before anything is allocated; an error gives the value and the limit.
//!
//! They are far above real use (the paper: f_s = 50 Hz, 30 s = 1500 samples, horizon 100) and low
//! enough that an accepted scenario cannot exhaust memory: a run keeps about 0.9 KiB per control
//! sample (trajectory and realization: x, u, w, x_ref, tensions, body positions, solve time) and the
//! rolling Nash game about 30 KiB per horizon step (per-stage gains, cost-to-go and closed-loop
//! matrices of the 26-state, 2 x 4-input game), so the largest accepted run needs about
//! 0.9 GiB + 0.3 GiB.

/// Largest number of control samples M = round(duration_s * f_s) of a run (e.g. 5.5 h at 50 Hz).
pub const MAX_SAMPLES: usize = 1_000_000;

/// Largest `controller.horizon_steps` N (100 times the paper's 100).
pub const MAX_HORIZON_STEPS: usize = 10_000;

/// Largest number of distinct scheduled points of a run (`[schedule]`): the design points an
/// adaptive controller (`frozen`, `ltv`) designs, and the turned formations of a plant's
/// alpha_F schedule, each counted over the samples j = 0..M-1+N. Each design point is a full
/// design (about 3 ms and 8 n x n matrices at two drones; docs/performance.md), so a ramp over
/// many samples is what this bounds: 1000 points of the turning star's 442 fit.
pub const MAX_SCHEDULE_POINTS: usize = 1000;

/// Largest number of data rows of a waypoint CSV (`reference.file`).
pub const MAX_WAYPOINTS: usize = 1_000_000;

/// Largest square-wave time in samples: round(start_s * f_s) and round(period_s * f_s) (a start or a
/// period longer than any accepted run is allowed up to this, 231 days at 50 Hz).
pub const MAX_WAVE_SAMPLES: usize = 1_000_000_000;

/// Smallest control frequency f_s (Hz), `design.f_s` and `plant.f_s` ([`rollnash_model::Params::F_S_MIN_HZ`]).
pub const F_S_MIN_HZ: f64 = rollnash_model::Params::F_S_MIN_HZ;

/// Largest control frequency f_s (Hz) ([`rollnash_model::Params::F_S_MAX_HZ`]).
pub const F_S_MAX_HZ: f64 = rollnash_model::Params::F_S_MAX_HZ;

/// Smallest weight factor: `controller.rho_w1`, `controller.rho_w2` and every
/// `controller.q_scaling` factor (and a tuning spec's parameter ranges, `--rho-w`).
pub const WEIGHT_FACTOR_MIN: f64 = 1e-6;

/// Largest weight factor. Far beyond it a stage system of the game is singular in double
/// precision (rho_w1 = 1e300 gives "no Nash solution at stage 99"); 1e8 still designs, so the
/// range leaves a margin of 100 either side of 1e-6..=1e6.
pub const WEIGHT_FACTOR_MAX: f64 = 1e6;

/// Smallest `sensors.process_noise_floor` (a standard deviation per sample, state units): its
/// square, the filter's variance, stays far above f64's smallest normal number.
pub const PROCESS_NOISE_FLOOR_MIN: f64 = 1e-12;

/// Largest `sensors.process_noise_floor`: 1 km (or rad) per sample, a filter that trusts nothing;
/// its square (1e6) keeps the filter's covariance finite (1e300 overflowed it to inf).
pub const PROCESS_NOISE_FLOOR_MAX: f64 = 1e3;

/// `round(v)` as a sample count or index when it is finite, >= 0 and <= `max`; None otherwise.
/// The one float-to-integer conversion of the crate (no unchecked `as usize`).
pub fn checked_samples(v: f64, max: usize) -> Option<usize> {
    let r = v.round();
    // max as f64 is exact for every limit above (< 2^53).
    if r.is_finite() && r >= 0.0 && r <= max as f64 {
        Some(r as usize)
    } else {
        None
    }
}
